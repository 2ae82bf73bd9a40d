"""The closed loop (Table I) and the fusion nodelet consume their inputs through the same core
functions: what the closed loop fed its navigator, recorded in the nodelet's message terms and
replayed through composite_nav.nav.replay (the path the rostests replay_*.test check the
nodelets against), gives the same fused yaw and command at every step. And the replay does
notice a difference when there is one."""
import copy

import pytest

from composite_nav import _core
from composite_nav.nav import closed_loop as cl
from composite_nav.nav import replay as rp


@pytest.fixture(scope="module", params=[("strong_light", "improved"), ("strong_light", "paper"),
                                        ("waterlogged", "improved"), ("waterlogged", "paper")],
                ids=lambda p: "%s-%s" % p)
def recorded(request):
    scenario, variant = request.param
    r = cl.run(cl.RunConfig(scenario, "fusion", variant=variant, length=4.0, record=True))
    return r


def _replay(rec, **kw):
    return rp.replay(rec["params"], rec["route"], rec["observations"], rec["statuses"], rec["steps"], **kw)


def test_closed_loop_steps_equal_their_replay(recorded):
    rec = recorded.records
    res = _replay(rec)
    assert res.steps == len(recorded.t) == len(rec["steps"])
    # The paper variant in strong light stops for most of the run (its reliabilities rate the
    # glare-hit vision and the laser low: README); enough steps must still fuse.
    assert res.valid_steps >= 100, res.summary()
    assert res.missing_inputs == 0, res.summary()
    assert res.first_mismatch is None, res.summary()
    assert max(res.max_diff.values()) == 0.0, res.summary()


def test_replay_notices_a_changed_input(recorded):
    rec = dict(recorded.records)
    steps = rec["steps"]
    k = [i for i, st in enumerate(steps) if st.valid][len([st for st in steps if st.valid]) // 2]
    # Both sources of step k read 0.05 rad more (another frame, another pose): whatever the
    # weights, the fused yaw of that step moves.
    obs = dict(rec["observations"])
    o = copy.copy(obs[steps[k].vision_stamp])
    o.yaw_line += 0.05
    o.yaw_lookaheads = [y + 0.05 for y in o.yaw_lookaheads]
    obs[steps[k].vision_stamp] = o
    sts = dict(rec["statuses"])
    st = copy.copy(sts[steps[k].laser_stamp])
    st.pose = copy.copy(st.pose)
    st.pose.theta += 0.05
    sts[steps[k].laser_stamp] = st
    rec["observations"], rec["statuses"] = obs, sts
    res = _replay(rec)
    assert res.first_mismatch is not None, res.summary()
    first = int(res.first_mismatch.split()[1])
    assert first <= k, res.first_mismatch  # at the step that used them, or the first that did


def test_replay_notices_other_parameters(recorded):
    rec = dict(recorded.records)
    p = rec["params"]
    q = _core.NavigationParams()
    for name in _core.NavigationParams.fields:
        setattr(q, name, getattr(p, name))
    q.steer_gain = p.steer_gain * 1.2
    rec["params"] = q
    assert _replay(rec).first_mismatch is not None


def test_navigation_params_from_a_parameter_namespace():
    p = _core.navigation_preset(_core.Variant.Paper)
    config = {n: getattr(p, n) for n in _core.NavigationParams.fields}
    config = {k: (int(v) if not isinstance(v, (bool, int, float)) else v) for k, v in config.items()}
    q = rp.navigation_params(config)
    for n in _core.NavigationParams.fields:
        assert getattr(q, n) == getattr(p, n), n
    del config["gate_yaw"]
    with pytest.raises(KeyError, match="gate_yaw"):
        rp.navigation_params(config)
