"""Reads the parameter tables (include/composite_nav/params/*.def) for the .cfg files and the
tests: the one home of each tunable's name, type, default, range, group and description.

A table line is CN_DOUBLE/CN_INT(name, default, min, max, "group", "description"),
CN_BOOL(name, default, "group", "description") or
CN_ENUM(name, CppType, default, "group", "description", "label=value:meaning|...");
`#include "composite_nav/params/x.def"` lines are followed. Anything else (comments, blank
lines) is ignored.
"""
import os
import re

PARAMS_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "include", "composite_nav",
                          "params")
_LINE = re.compile(r"^\s*CN_(DOUBLE|INT|BOOL|ENUM)\((.*)\)\s*$")
_INCLUDE = re.compile(r'^\s*#include\s+"composite_nav/params/([A-Za-z0-9_]+\.def)"\s*$')


class TableError(ValueError):
    pass


def _split_args(text, where):
    """Comma-separated arguments; commas inside double-quoted strings do not split."""
    out, cur, quoted = [], "", False
    for ch in text:
        if ch == '"':
            quoted = not quoted
        if ch == "," and not quoted:
            out.append(cur.strip())
            cur = ""
        else:
            cur += ch
    if quoted:
        raise TableError("%s: unterminated string" % where)
    out.append(cur.strip())
    return out


def _string(tok, where):
    if len(tok) < 2 or tok[0] != '"' or tok[-1] != '"':
        raise TableError("%s: expected a quoted string, got %r" % (where, tok))
    return tok[1:-1]


def _number(tok, kind, where):
    try:
        return int(tok) if kind == "INT" else float(tok)
    except ValueError:
        raise TableError("%s: expected a number, got %r" % (where, tok))


def load(name):
    """[{kind, name, type, default, min, max, group, description, labels}] of table `name`
    (e.g. "navigation.def"), includes expanded in place."""
    path = os.path.join(PARAMS_DIR, name)
    entries = []
    with open(path) as f:
        for no, line in enumerate(f, 1):
            where = "%s:%d" % (path, no)
            inc = _INCLUDE.match(line)
            if inc:
                entries.extend(load(inc.group(1)))
                continue
            m = _LINE.match(line)
            if not m:
                continue
            kind, args = m.group(1), _split_args(m.group(2), where)
            e = {"kind": kind, "name": args[0], "labels": None, "type": None}
            if kind in ("DOUBLE", "INT"):
                if len(args) != 6:
                    raise TableError("%s: CN_%s takes 6 arguments" % (where, kind))
                e.update(default=_number(args[1], kind, where), min=_number(args[2], kind, where),
                         max=_number(args[3], kind, where), group=_string(args[4], where),
                         description=_string(args[5], where))
            elif kind == "BOOL":
                if len(args) != 4 or args[1] not in ("true", "false"):
                    raise TableError("%s: CN_BOOL(name, true|false, group, description)" % where)
                e.update(default=args[1] == "true", min=False, max=True, group=_string(args[2], where),
                         description=_string(args[3], where))
            else:
                if len(args) != 6:
                    raise TableError("%s: CN_ENUM takes 6 arguments" % where)
                labels = []
                for item in _string(args[5], where).split("|"):
                    lv, _, meaning = item.partition(":")
                    label, _, value = lv.partition("=")
                    labels.append((label.strip(), int(value), meaning.strip()))
                if [v for _, v, _ in labels] != list(range(len(labels))):
                    raise TableError("%s: enum values must be 0, 1, ... in order" % where)
                e.update(type=args[1], default=_number(args[2], "INT", where), min=0, max=len(labels) - 1,
                         group=_string(args[3], where), description=_string(args[4], where), labels=labels)
            if not e["min"] <= e["default"] <= e["max"]:
                raise TableError("%s: default %r outside [%r, %r]" % (where, e["default"], e["min"], e["max"]))
            entries.append(e)
    names = [e["name"] for e in entries]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise TableError("%s: parameters declared twice: %s" % (path, dup))
    return entries


def add_to(gen, entries, groups=None):
    """Adds the entries to a dynamic_reconfigure ParameterGenerator, one group per table
    group (created on first use; `groups` maps names to existing groups)."""
    from dynamic_reconfigure.parameter_generator_catkin import bool_t, double_t, int_t
    groups = {} if groups is None else groups
    for e in entries:
        g = groups.get(e["group"])
        if g is None:
            g = groups[e["group"]] = gen.add_group(e["group"])
        if e["kind"] == "DOUBLE":
            g.add(e["name"], double_t, 0, e["description"], e["default"], e["min"], e["max"])
        elif e["kind"] == "INT":
            g.add(e["name"], int_t, 0, e["description"], e["default"], e["min"], e["max"])
        elif e["kind"] == "BOOL":
            g.add(e["name"], bool_t, 0, e["description"], e["default"])
        else:
            enum = gen.enum([gen.const(label, int_t, value, meaning) for label, value, meaning in e["labels"]],
                            e["description"])
            g.add(e["name"], int_t, 0, e["description"], e["default"], e["min"], e["max"], edit_method=enum)
    return groups
