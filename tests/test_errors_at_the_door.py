"""Bad input is refused where it enters, with one error naming the parameter and what is allowed."""

import math

import gymnasium as gym
import numpy as np
import pytest

import presliding_env as pe
from presliding_env.envs.axis_env import PreslidingAxisEnv
from presliding_env.references import Move, Reference


@pytest.mark.parametrize(
    "spec,match",
    [
        ({"backlash_mm": (0.0, 1.05)}, r"randomize\['backlash_mm'\] end 1.05.*backlash_mm"),
        ({"friction_scale": (0.8, 35)}, r"randomize\['friction_scale'\] end 35.*fs_nm"),
        ({"noise_std_mm": (0.0, 1.1)}, r"randomize\['noise_std_mm'\] end 1.1.*noise_std_mm"),
        ({"inertia_scale": (0.0, 1.0)}, r"randomize\['inertia_scale'\] end 0.*inertia"),
        ({"models": []}, r"randomize\['models'\].*non-empty"),
        ({"delay_probability": 1.5}, r"randomize\['delay_probability'\]=1.5 must be a number in \[0, 1\]"),
        ({"delay_probability": True}, r"randomize\['delay_probability'\]"),
        ({"models": "gms"}, r"randomize\['models'\].*non-empty list"),
        ({"models": [{"model": "gms", "alpha": 0.5}]}, r"alpha must be a sequence"),
        ({"backlash_mm": 0.1}, r"must be a pair"),
    ],
)
def test_randomize_spec_is_checked_whole_at_construction(spec, match):
    with pytest.raises(ValueError, match=match):
        PreslidingAxisEnv(randomize=spec)


def test_randomize_models_may_be_dicts_and_every_reset_succeeds():
    env = PreslidingAxisEnv(randomize={"models": [{"model": "gms"}, "lugre"], "friction_scale": (0.5, 1.5)})
    seen = set()
    for seed in range(20):
        _, info = env.reset(seed=seed)
        seen.add(env.episode.params_info["friction"]["model"])
    assert seen == {"gms", "lugre"}


def test_randomize_range_is_checked_around_the_env_friction():
    strong = {"model": "2sep", "fc_nm": 1.0, "fs_nm": 1.2}
    with pytest.raises(ValueError, match="friction_scale"):
        PreslidingAxisEnv(friction=strong, randomize={"friction_scale": (0.9, 1.7)})


@pytest.mark.parametrize(
    "options,match",
    [
        ({"distnce_mm": 1.0}, "distnce_mm.*unknown"),
        ({"start_mm": math.nan}, "start_mm"),
        ({"approach_mm": math.nan}, "approach_mm"),
        ({"approach_mm": 1e6}, "approach_mm"),
        ({"start_mm": 399.0, "distance_mm": 50.0}, "start_mm"),
        ({"params": {"axis": {}}}, "params must be a dict with keys axis, friction, sensors"),
        ({"params": {"axis": {"mass": 1}, "friction": "2sep", "sensors": {}}}, "mass"),
    ],
)
def test_reset_options_are_checked(options, match):
    env = PreslidingAxisEnv()
    with pytest.raises(ValueError, match=match):
        env.reset(seed=0, options=options)


def test_step_after_termination_needs_a_reset():
    env = PreslidingAxisEnv(base_controller="none")
    env.reset(seed=0, options={"distance_mm": -0.01, "start_mm": 10.5, "approach_mm": 0.0})
    terminated = False
    for _ in range(2000):
        _, _, terminated, truncated, _ = env.step(np.array([-1.0], np.float32))  # full torque into the end stop
        if terminated or truncated:
            break
    assert terminated
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1, np.float32))
    env.reset(seed=1)
    env.step(np.zeros(1, np.float32))


@pytest.mark.parametrize(
    "call,match",
    [
        (lambda: PreslidingAxisEnv(privileged="no"), "privileged must be True or False"),
        (lambda: pe.GMSParams(alpha=0.5), "alpha must be a sequence"),
        (lambda: pe.make_friction({"model": None}), r"friction\['model'\]=None"),
        (lambda: pe.simulate(np.zeros(10)), "reference must be a presliding_env.Reference"),
        (lambda: pe.simulate(pe.settling_move(1.0), axis="rigid"), "axis must be an AxisParams"),
        (lambda: pe.simulate_batch([]), "references is empty"),
        (lambda: Reference(np.zeros(5), dt=math.nan), "Reference.dt must be finite"),
        (lambda: Reference(np.array([0.0, math.nan]), dt=5e-4), "NaN"),
        (lambda: Reference(np.zeros(5), 5e-4, (Move(0, 1, 0, 3, 9),), (0,)), "do not fit"),
        (lambda: pe.simulate(pe.settling_move(1.0, start_mm=450.0)), "reference starts at 450 mm, outside the stroke"),
        (lambda: pe.simulate(pe.settling_move(1.0), initial_position_mm=-5.0), "simulate.initial_position_mm"),
        (lambda: pe.AxisParams(substeps=math.nan), "substeps must be an integer"),
    ],
)
def test_library_errors_name_the_users_parameter(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_unknown_env_kwarg_is_an_error():
    with pytest.raises(TypeError, match="bogus"):
        gym.make("PreslidingAxis-v0", bogus=1)


@pytest.mark.parametrize(
    "fields",
    [{"motor_inertia": 3e-308}, {"kind": "rigid", "motor_inertia": 3e-308, "table_inertia": 3e-308}],
)
def test_a_vanishing_inertia_is_refused_with_the_mode_it_cannot_resolve(fields):
    """An inertia so small that the nut's or the bearings' mode is infinitely fast (found by
    hypothesis; these are the smallest normal floats, a subnormal one is refused as such): a
    ValueError naming the mode and the fix, not an OverflowError."""
    import presliding_env as pe

    with pytest.raises(ValueError, match=r"mode ω = .* = inf rad/s .* use a softer"):
        pe.AxisParams(**fields)


def test_an_infinite_integer_hyperparameter_is_a_config_error():
    from agents.config import ConfigError, _check_int

    with pytest.raises(ConfigError, match=r"n_steps=inf must be an integer"):
        _check_int("n_steps", float("inf"))
