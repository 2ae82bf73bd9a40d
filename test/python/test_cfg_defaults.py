"""cfg/*.cfg is the single source of truth for defaults: the C++ Params structs must
declare the same defaults (the nodelets copy every field from the config; the Python
tools and the closed loop use the structs directly)."""
import pytest
from cfg_parse import cfg_defaults

_core = pytest.importorskip("composite_nav._core")


def test_vision_cfg_matches_params_struct():
    d = cfg_defaults("Vision.cfg")
    p = _core.VisionParams()
    cam = _core.CameraModel()
    checked = 0
    for key, val in d.items():
        obj = p if hasattr(p, key) else cam if hasattr(cam, key) else None
        if obj is None:
            assert key in ("use_mounting",), f"cfg parameter {key} has no struct field"
            continue
        got = getattr(obj, key)
        got = int(got) if not isinstance(got, (int, float, bool)) else got  # enums
        assert got == pytest.approx(val), f"{key}: cfg {val} vs struct {got}"
        checked += 1
    assert checked >= 40
