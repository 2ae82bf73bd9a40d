"""One home per tunable (doc/PARAMETERS.md): for the fusion, the vision and the localizer, the
parameter table (include/composite_nav/params/*.def, read by cfg/param_table.py) agrees with
everything generated from it: the dynamic_reconfigure config, the bound C++ struct (defaults,
`fields`), validate()'s range check, and doc/PARAMETERS.md."""
import importlib.util
import math
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "cfg"))
import param_table  # noqa: E402

from composite_nav import _core  # noqa: E402  (required: a run without the bindings fails)
import composite_nav.cfg  # noqa: E402,F401  (the generated reconfigure configs)
from composite_nav.cfg import FusionConfig, LocalizerConfig, VisionConfig  # noqa: E402

# table -> (generated config, bound struct, .cfg file, parameters the .cfg declares by hand for
# the nodelet; they are not struct fields and doc/PARAMETERS.md lists them apart)
COMPONENTS = {
    "navigation.def": (FusionConfig, "NavigationParams", "Fusion.cfg", {"wrapper_mode", "control_rate", "step_on_input", "max_odom_rate"}),
    "vision.def": (VisionConfig, "VisionParams", "Vision.cfg",
                   {"cam_x", "cam_y", "cam_z", "cam_pitch", "cam_roll", "use_mounting", "follow_route"}),
    "localizer.def": (LocalizerConfig, "LocalizerParams", "Localizer.cfg", set()),
}
TABLES = sorted(COMPONENTS)
CONFIG_TYPE = {"DOUBLE": "double", "INT": "int", "ENUM": "int", "BOOL": "bool"}
INT32_MAX = 2 ** 31 - 1


def entries(table):
    return param_table.load(table)


def numeric(table):
    return [e for e in entries(table) if e["kind"] != "BOOL"]


def struct(table):
    return getattr(_core, COMPONENTS[table][1])()


def stale(table):
    return ("(a stale build? the config is regenerated only when cfg/%s changes: touch it and rebuild)"
            % COMPONENTS[table][2])


# ------------------------------------------------------------------ the tables themselves
def test_geometry_is_shared_by_the_vision_and_the_fusion():
    geometry = entries("geometry.def")
    assert [e["name"] for e in geometry] == ["nav_fraction", "lookahead"]
    for table in ("navigation.def", "vision.def"):
        by_name = {e["name"]: e for e in entries(table)}
        for g in geometry:
            assert by_name[g["name"]] == g, (table, g["name"])


@pytest.mark.parametrize("table", TABLES)
def test_table_is_well_formed(table):
    es = entries(table)  # load() checks arguments, default within range, no duplicate
    assert es
    for e in es:
        assert e["name"].isidentifier(), e["name"]
        assert e["min"] <= e["default"] <= e["max"], e["name"]
        assert e["description"] and "\\" not in e["description"], e["name"]


# ------------------------------------------------------------------ the dynamic_reconfigure config
def _config_params(desc):
    out = list(desc["parameters"])
    for g in desc["groups"]:
        out.extend(_config_params(g))
    return out


@pytest.mark.parametrize("table", TABLES)
def test_generated_config_has_exactly_the_tables_entries(table):
    config, _, cfg_file, extras = COMPONENTS[table]
    es = entries(table)
    names = [e["name"] for e in es]
    assert set(config.defaults) == set(names) | extras, (
        "cfg/%s: only in the config %s, only in the table %s %s"
        % (cfg_file, sorted(set(config.defaults) - set(names) - extras), sorted(set(names) - set(config.defaults)),
           stale(table)))
    assert not set(names) & extras
    for e in es:
        n = e["name"]
        assert config.type[n] == CONFIG_TYPE[e["kind"]], (n, stale(table))
        assert config.defaults[n] == e["default"], (n, config.defaults[n], e["default"], stale(table))
        assert config.min[n] == e["min"], (n, config.min[n], e["min"], stale(table))
        assert config.max[n] == e["max"], (n, config.max[n], e["max"], stale(table))
    by_name = {p["name"]: p for p in _config_params(config.config_description)}
    for e in es:
        if e["kind"] == "ENUM":
            method = by_name[e["name"]]["edit_method"]
            for label, value, _ in e["labels"]:
                assert "'name': '%s'" % label in method and "'value': %d" % value in method, (e["name"], label)


def test_vision_mounting_defaults_equal_the_camera_model():
    cam = _core.CameraModel()
    for n in ("cam_x", "cam_y", "cam_z", "cam_pitch", "cam_roll"):
        assert VisionConfig.defaults[n] == pytest.approx(getattr(cam, n)), n
    assert VisionConfig.defaults["use_mounting"] is True
    assert VisionConfig.defaults["follow_route"] is True


# ------------------------------------------------------------------ the bound struct
def _value(v):
    """An attribute as the table writes it: enums as their integer value."""
    return v if isinstance(v, (bool, int, float)) else int(v)


@pytest.mark.parametrize("table", TABLES)
def test_struct_has_every_field_with_the_tables_default(table):
    cls = getattr(_core, COMPONENTS[table][1])
    names = [e["name"] for e in entries(table)]
    assert list(cls.fields) == names
    p = cls()
    assert list(p.fields) == names
    for e in entries(table):
        got = _value(getattr(p, e["name"]))
        if e["kind"] == "BOOL":
            assert got is e["default"], e["name"]
        else:
            assert got == e["default"], (e["name"], got, e["default"])
            assert type(got) is (float if e["kind"] == "DOUBLE" else int), e["name"]


# ------------------------------------------------------------------ validate()
@pytest.mark.parametrize("table", TABLES)
def test_validate_accepts_the_defaults(table):
    struct(table).validate()


def _outside(e):
    """Values just outside e's range (and NaN for a double)."""
    if e["kind"] == "DOUBLE":
        lo, hi = e["min"], e["max"]
        return [lo - 1e-6 * max(1.0, abs(lo)), hi + 1e-6 * max(1.0, abs(hi)), math.nan]
    return [e["min"] - 1, e["max"] + 1]


@pytest.mark.parametrize("table", TABLES)
def test_validate_rejects_a_value_just_outside_each_range(table):
    checked = 0
    for e in numeric(table):
        for bad in _outside(e):
            p = struct(table)
            n = e["name"]
            if e["kind"] == "ENUM":
                bad = type(getattr(p, n))(bad)
            elif e["kind"] == "INT" and bad > INT32_MAX:
                with pytest.raises(TypeError):  # not representable by the C++ int at all
                    setattr(p, n, bad)
                continue
            setattr(p, n, bad)
            with pytest.raises(ValueError) as err:
                p.validate()
            msg = str(err.value)
            assert "%s = " % n in msg and "must be in" in msg, (n, bad, msg)
            checked += 1
    assert checked >= 2 * len(numeric(table))


def test_localizer_reinit_fields_are_the_ones_the_table_says():
    """The descriptions of max_particles and kld_adaptive say that changing them
    re-initialises the filter; needs_reinit agrees, and no other field does so."""
    said = {e["name"] for e in entries("localizer.def") if "re-initialises the filter" in e["description"]}
    assert said == {"max_particles", "kld_adaptive"}
    for e in entries("localizer.def"):
        a, b = _core.LocalizerParams(), _core.LocalizerParams()
        if e["kind"] == "BOOL":
            setattr(b, e["name"], not e["default"])
        elif e["kind"] == "INT":
            setattr(b, e["name"], e["default"] + 1 if e["default"] < e["max"] else e["default"] - 1)
        else:
            setattr(b, e["name"], 0.5 * (e["default"] + e["max"]) if e["default"] < e["max"] else e["min"])
        assert _core.LocalizerParams.needs_reinit(a, b) == (e["name"] in said), e["name"]


# ------------------------------------------------------------------ doc/PARAMETERS.md
def test_parameters_doc_is_up_to_date():
    spec = importlib.util.spec_from_file_location("param_docs", os.path.join(ROOT, "scripts", "param_docs.py"))
    docs = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(docs)
    path = os.path.join(ROOT, "doc", "PARAMETERS.md")
    current = open(path).read() if os.path.exists(path) else ""
    assert current == docs.render(), (
        "doc/PARAMETERS.md is out of date with the parameter tables: regenerate it with "
        "`python3 scripts/param_docs.py > doc/PARAMETERS.md`")
    for table, (_, _, _, extras) in COMPONENTS.items():
        for n in [e["name"] for e in entries(table)] + sorted(extras):
            assert "| `%s` |" % n in current, n
