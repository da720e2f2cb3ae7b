"""Property-based fuzz (hypothesis): any plant parameters, reset options and actions either
raise ValueError up front or give finite trajectories, observations and rewards."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import presliding_env as pe
from presliding_env.envs.axis_env import PreslidingAxisEnv

FUZZ = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.floats(-1e3, 1e3),
    st.sampled_from([0.0, -0.0, 1e-12, 1e12, -1.0]),
)
AXIS_FIELDS = (
    "motor_inertia",
    "table_inertia",
    "screw_stiffness_nm_mm",
    "backlash_mm",
    "table_viscous",
    "torque_limit_nm",
)


@FUZZ
@given(st.dictionaries(st.sampled_from(AXIS_FIELDS), floats, max_size=3), st.sampled_from(list(pe.FRICTION_MODELS)))
def test_axis_parameters_raise_or_simulate_finitely(fields, model):
    try:
        axis = pe.AxisParams(**fields)
    except ValueError as exc:
        assert any(name in str(exc) for name in fields), str(exc)
        return
    tr = pe.simulate(pe.settling_move(0.2, hold_s=0.02), "p-pi-fffo", axis=axis, friction=model)
    assert np.all(np.isfinite(tr.data))


@FUZZ
@given(
    st.fixed_dictionaries(
        {},
        optional={
            "distance_mm": floats,
            "start_mm": floats,
            "approach_mm": floats,
            "bogus": floats,
            "params": st.sampled_from([None, {}, {"axis": {}}, 3]),
        },
    )
)
def test_reset_options_raise_or_reset_finitely(options):
    env = PreslidingAxisEnv(hold_s=0.02)
    try:
        obs, info = env.reset(seed=0, options=options)
    except ValueError:
        return
    assert np.all(np.isfinite(obs)) and math.isfinite(info["distance_mm"])
    obs, reward, *_ = env.step(np.zeros(1, np.float32))
    assert np.all(np.isfinite(obs)) and math.isfinite(reward)


actions = st.one_of(
    floats,
    st.lists(floats, min_size=0, max_size=3),
    st.just("a"),
    st.just(None),
)


@FUZZ
@given(st.lists(actions, min_size=1, max_size=30))
def test_actions_raise_or_step_finitely(sequence):
    env = PreslidingAxisEnv(hold_s=0.02, max_distance_mm=0.1)
    env.reset(seed=1)
    for a in sequence:
        try:
            obs, reward, terminated, truncated, info = env.step(a)
        except ValueError as exc:
            assert "action" in str(exc)
            continue
        assert np.all(np.isfinite(obs)) and np.all(np.abs(obs) <= 10.0) and math.isfinite(reward)
        if terminated or truncated:
            env.reset()


@pytest.mark.parametrize("model", list(pe.FRICTION_MODELS))
def test_friction_dict_fuzz_of_each_model(model):
    @FUZZ
    @given(
        st.dictionaries(
            st.sampled_from(sorted(f.name for f in dataclasses.fields(pe.FRICTION_MODELS[model])) + ["bogus"]),
            floats,
            max_size=2,
        )
    )
    def check(fields):
        try:
            fr = pe.make_friction({"model": model, **fields})
        except ValueError:
            return
        tr = pe.simulate(pe.settling_move(0.05, hold_s=0.02), "p-pi", friction=fr)
        assert np.all(np.isfinite(tr.data))

    check()
