"""cfg/Localizer.cfg is the source of truth for the localizer tunables: every field must be a
LocalizerParams member with the same default (the nodelet copies every config field into the
struct; the Python tools and benches use the struct's defaults directly)."""
import os
import re

import pytest
from cfg_parse import ROOT, cfg_defaults, cfg_entries

_core = pytest.importorskip("composite_nav._core")


def header_defaults():
    """`type name = value;` members of struct LocalizerParams in localizer.h."""
    text = open(os.path.join(ROOT, "include", "composite_nav", "localizer.h")).read()
    body = text[text.index("struct LocalizerParams"):]
    body = body[: body.index("};")]
    out = {}
    for m in re.finditer(r"^\s*(int|bool|double|unsigned)\s+(\w+)\s*=\s*([^;]+);", body, re.M):
        typ, name, val = m.groups()
        val = val.strip()
        out[name] = (val == "true") if typ == "bool" else float(val.rstrip("uU"))
    return out


# Members the bindings do not expose yet (checked against the header instead; see the report).
NOT_BOUND = {"init_likelihood_power", "converged_updates", "lost_likelihood_ratio"}


def test_localizer_cfg_matches_params_struct():
    d = cfg_defaults("Localizer.cfg")
    p = _core.LocalizerParams()
    hdr = header_defaults()
    checked = 0
    for key, val in d.items():
        if hasattr(p, key):
            got = getattr(p, key)
        else:
            assert key in NOT_BOUND, f"cfg parameter {key} is neither bound nor a known unbound member"
            assert key in hdr, f"cfg parameter {key} is not a LocalizerParams member"
            got = hdr[key]
        assert got == pytest.approx(val), f"{key}: cfg {val} vs struct {got}"
        checked += 1
    assert checked == len(d) and checked >= 39


def test_every_struct_member_is_in_the_cfg():
    d = cfg_defaults("Localizer.cfg")
    missing = sorted(set(header_defaults()) - set(d))
    assert not missing, f"LocalizerParams members without a cfg field: {missing}"


def test_cfg_defaults_validate():
    p = _core.LocalizerParams()
    for key, val in cfg_defaults("Localizer.cfg").items():
        if hasattr(p, key):
            setattr(p, key, val)
    p.validate()


def test_cfg_descriptions_are_accepted_by_dynamic_reconfigure():
    """No apostrophes or quotes (the generator rejects them); [reinit] fields say so."""
    reinit = {"max_particles", "kld_adaptive"}
    seen = set()
    for name, desc, _ in cfg_entries("Localizer.cfg"):
        assert "'" not in desc and '"' not in desc, name
        if name in reinit:
            assert "changing it re-initialises the filter at the current estimate" in desc, name
            seen.add(name)
    assert seen == reinit
