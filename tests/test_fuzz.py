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
from presliding_env.ilc import ILC

FUZZ = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.floats(-1e3, 1e3),
    st.sampled_from([0.0, -0.0, 1e-12, 1e12, -1.0, 5e-324, 2.2e-311, 2.2250738585072014e-308]),  # subnormals too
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


# -- the doors of the reliability round: kernels fed any lengths, references of any size ------
lengths = st.integers(0, 3000)


@FUZZ
@given(lengths, lengths, st.floats(0.01, 0.3))
def test_ilc_update_raises_or_returns_one_value_per_step(n_u, n_e, hold_s):
    ref = pe.settling_move(0.1, hold_s=hold_s)
    try:
        out = ILC().update(np.zeros(n_u), np.zeros(n_e), ref)
    except ValueError as exc:
        assert "must have shape" in str(exc)
        assert (n_u, n_e) != (ref.n_steps, ref.n_steps)
        return
    assert out.shape == (ref.n_steps,) and np.all(np.isfinite(out))


@FUZZ
@given(st.integers(1, 3), st.integers(0, 3000), st.integers(1, 14))
def test_vector_env_record_raises_or_records(n_envs, rows, cols):
    from presliding_env.envs.vector_env import PreslidingAxisVectorEnv

    venv = PreslidingAxisVectorEnv(n_envs, hold_s=0.02, max_distance_mm=0.5)
    venv.reset(seed=0)
    venv.record = np.zeros((n_envs, rows, cols))
    try:
        for _ in range(5):
            venv.step(np.zeros((n_envs, 1)))
    except ValueError as exc:
        assert "record must be" in str(exc)
        return
    assert np.all(np.isfinite(venv.record))


@FUZZ
@given(floats, floats, floats)
def test_profile_builder_raises_or_builds_a_bounded_finite_reference(target, speed, hold):
    from presliding_env.references import MAX_REFERENCE_STEPS, ProfileBuilder

    try:
        ref = ProfileBuilder(0.0).move_to(target, speed).hold(hold).build()
    except ValueError as exc:
        assert any(w in str(exc) for w in ("target_mm", "speed_mm_s", "duration_s", "limit is")), str(exc)
        return
    assert ref.n_steps <= MAX_REFERENCE_STEPS and np.all(np.isfinite(ref.x_ref_mm))


@FUZZ
@given(
    st.sampled_from(["batch_size", "gamma", "tau", "learning_rate", "train_freq", "buffer_size", "gradient_steps"]),
    st.one_of(floats, st.integers(-10, 10**21), st.text(max_size=5), st.lists(st.integers(-2, 3), max_size=3)),
)
def test_hyperparameter_values_raise_a_config_error_or_build(key, value):
    pytest.importorskip("stable_baselines3")
    import yaml

    from agents.config import ConfigError, check_buildable, load_config
    from agents.train import _materialize

    text = f"{key}={yaml.safe_dump(value, default_flow_style=True).strip().removesuffix('...').strip()}"
    try:
        _, hp = load_config("sac", "PreslidingAxis-v0", [text])
        check_buildable("sac", hp, _materialize)
    except ConfigError:
        return


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.sampled_from(
        [
            "p-pi-2dof",
            "p-pi-ag-2dof",
            "p-pi-ag-2dof-id",
            "p-pi-ag-2dof-la",
            "p-pi-ag-2dof-id-dd",
            "p-pi-fffo-2dof",
            "p-pi-fffo-ag-2dof",
        ]
    ),
    st.floats(1.0, 1e8),
    st.floats(-150.0, 150.0).filter(lambda d: abs(d) > 1e-4),
    st.sampled_from(list(pe.FRICTION_MODELS)),
)
def test_two_dof_controllers_simulate_finitely_and_the_trajectory_never_passes(name, accel, distance, model):
    """Any allowed acceleration limit, any move, any friction model: a finite trajectory, and
    the internal trajectory ends on the reference without having passed it."""
    from presliding_env import layout as L

    ctrl = pe.make_controller({"controller": name, "trajectory_accel_mm_s2": accel})
    ref = pe.settling_move(distance, start_mm=200.0, hold_s=0.05)
    tr = pe.simulate(ref, ctrl, friction=model)
    assert np.all(np.isfinite(tr.data))
    b = ctrl.bind()
    rs = []
    for x in ref.x_ref_mm:
        b.step(float(x), 200.0, 0.0)
        rs.append(b.state[L.TG_R])
    d = np.sign(distance)
    assert np.all(d * (np.array(rs) - ref.x_ref_mm) <= 1e-9)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.integers(0, 1),
    st.floats(-150.0, 150.0).filter(lambda d: abs(d) > 0.05),
    st.sampled_from(list(pe.FRICTION_MODELS)),
    st.floats(0.0, 0.04, allow_subnormal=False),  # a subnormal parameter is an error
    st.floats(0.8, 1.2),
    st.floats(0.0, 3e-4, allow_subnormal=False),
)
def test_the_delay_test_is_never_wrong_and_the_fallback_stays_finite(delay, distance, model, gap, scale, noise):
    """P-PI-AG-2DOF-ID-DD on a move from rest with any friction model, nut gap 0-40 µm,
    inertia ±20 % and encoder noise, with or without one period of delay: a finite
    trajectory, and a verdict, once given, names the drawn delay."""
    from presliding_env import layout as L

    axis = pe.AxisParams(backlash_mm=gap, motor_inertia=1.5e-5 * scale, table_inertia=1.6e-5 * scale)
    sensors = pe.SensorParams(delay_steps=delay, noise_std_mm=noise)
    ref = pe.settling_move(distance, start_mm=200.0, hold_s=0.1)
    tr = pe.simulate(ref, "p-pi-ag-2dof-id-dd", axis=axis, friction=model, sensors=sensors, seed=3)
    assert np.all(np.isfinite(tr.data))
    assert tr.final_state[L.DD_MODE] in (0.0, delay + 1.0)
