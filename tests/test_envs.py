import copy
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest

import presliding_env  # noqa: F401  (registers the ids)
from presliding_env import layout as L
from presliding_env.benchmark import evaluate, make_suite
from presliding_env.envs.episode import REWARD_KEYS

IDS = ["PreslidingAxis-v0", "PreslidingAxisFFFO-v0", "PreslidingAxisTorque-v0", "PreslidingAxisProfile-v0"]


def test_gymnasium_checker_warnings_as_errors():
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make("PreslidingAxis-v0").unwrapped)


def test_sb3_checker_no_warnings():
    sb3 = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3.check_env(gym.make("PreslidingAxis-v0"))


@pytest.mark.parametrize("env_id", IDS)
def test_every_id_constructs_and_steps(env_id):
    env = gym.make(env_id)
    obs, info = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    for _ in range(20):
        obs, r, te, tr, info = env.step(env.action_space.sample())
        assert np.isfinite(r)
    for key in ("position_mm", "table_position_mm", "reference_mm", "error_mm", "torque_nm", "friction_nm", "in_band"):
        assert key in info
    env.close()
    env.close()


def test_import_free_make():
    env = gym.make("presliding_env:PreslidingAxis-v0")
    assert env.spec.max_episode_steps == presliding_env.SAFETY_STEP_LIMIT


def rollout(env, seed, n=300, opts=None):
    obs, _ = env.reset(seed=seed, options=opts)
    rng = np.random.default_rng(0)
    out = [obs]
    for _ in range(n):
        obs, r, *_ = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
        out.append(obs)
    return np.array(out)


def test_same_seed_same_trajectory_and_randomization():
    a = rollout(gym.make("PreslidingAxis-v0", randomize="wide", noise_std_mm=1e-4), 7)
    b = rollout(gym.make("PreslidingAxis-v0", randomize="wide", noise_std_mm=1e-4), 7)
    c = rollout(gym.make("PreslidingAxis-v0", randomize="wide", noise_std_mm=1e-4), 8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_a_drawn_computation_delay_reaches_the_plant_and_replays():
    """randomize={"delay_probability": p}: about p of the episodes compute one period late; the
    draw is in params_info, so a replay has it too; the other draws stay as without the key."""
    env = gym.make("PreslidingAxis-v0", randomize={"friction_scale": (0.8, 1.2), "delay_probability": 0.5})
    plain = gym.make("PreslidingAxis-v0", randomize={"friction_scale": (0.8, 1.2)})
    delays = []
    for seed in range(40):
        env.reset(seed=seed)
        plain.reset(seed=seed)
        info = env.unwrapped.episode.params_info
        delays.append(info["sensors"]["delay_steps"])
        assert info["friction"] == plain.unwrapped.episode.params_info["friction"]
        assert env.unwrapped.episode.params[L.DELAY] == delays[-1]
    assert 10 <= sum(delays) <= 30
    always = gym.make("PreslidingAxis-v0", randomize={"delay_probability": 1.0})
    always.reset(seed=0)
    params = always.unwrapped.episode.params_info
    assert params["sensors"]["delay_steps"] == 1
    replay = gym.make("PreslidingAxis-v0")
    replay.reset(seed=0, options={"params": params})
    assert replay.unwrapped.episode.params[L.DELAY] == 1


def test_reward_while_holding_rewards_only_the_settling_window():
    """reward_while="holding": the error term is 0 on every step whose next reference sample
    moves and the same as "always" on the others; the trajectory itself does not change."""
    out = {}
    for rw in ("always", "holding"):
        env = gym.make("PreslidingAxis-v0", reward_while=rw)
        env.reset(seed=0, options={"distance_mm": 1.0, "approach_mm": 0.5})
        v_ref = env.unwrapped.episode.v_ref
        terms, obs = [], []
        for k in range(300):
            o, _, _, _, info = env.step(np.full(1, 0.1, np.float32))
            terms.append((v_ref[k + 1] != 0.0, info["reward_error"]))
            obs.append(o)
        out[rw] = (terms, np.array(obs))
    np.testing.assert_array_equal(out["always"][1], out["holding"][1])
    moving = [(a[1], h[1]) for a, h in zip(out["always"][0], out["holding"][0], strict=True) if a[0]]
    still = [(a[1], h[1]) for a, h in zip(out["always"][0], out["holding"][0], strict=True) if not a[0]]
    assert moving and all(h == 0.0 for _, h in moving) and any(a != 0.0 for a, _ in moving)
    assert still and all(a == h for a, h in still)
    with pytest.raises(ValueError, match="reward_while"):
        gym.make("PreslidingAxis-v0", reward_while="never")


def test_params_replay():
    env = gym.make("PreslidingAxis-v0", randomize="wide")
    _, info = env.reset(seed=3)
    params = env.unwrapped.episode.params_info
    o1 = rollout(env, 11, opts={"params": params, "distance_mm": 0.3, "start_mm": 100.0, "approach_mm": 1.0})
    env2 = gym.make("PreslidingAxis-v0")
    o2 = rollout(env2, 11, opts={"params": params, "distance_mm": 0.3, "start_mm": 100.0, "approach_mm": 1.0})
    np.testing.assert_array_equal(o1, o2)


def test_pickle_and_deepcopy():
    env = gym.make("PreslidingAxis-v0")
    env.reset(seed=0)
    env.step(np.zeros(1, np.float32))
    e2 = copy.deepcopy(env)
    e3 = pickle.loads(pickle.dumps(env))
    a = env.step(np.ones(1, np.float32))[0]
    np.testing.assert_array_equal(a, e2.step(np.ones(1, np.float32))[0])
    np.testing.assert_array_equal(a, e3.step(np.ones(1, np.float32))[0])


def test_bad_inputs():
    with pytest.raises(ValueError, match="max_residual_nm"):
        gym.make("PreslidingAxis-v0", max_residual_nm=5.0)
    with pytest.raises(ValueError, match="friction"):
        gym.make("PreslidingAxis-v0", friction="sticky")
    with pytest.raises(ValueError, match="task"):
        gym.make("PreslidingAxis-v0", task="juggle")
    with pytest.raises(ValueError, match="randomize"):
        gym.make("PreslidingAxis-v0", randomize="insane")
    env = gym.make("PreslidingAxis-v0")
    env.reset(seed=0)
    for bad in (np.array([np.nan], np.float32), np.array([np.inf]), [0.1, 0.2], "0.5x", None):
        with pytest.raises(ValueError, match="finite"):
            env.unwrapped.step(bad)
    env.step(0.25)  # a plain float is one finite value
    _, _, _, _, info = env.step(np.array([3.0], np.float32))
    assert info["clipped_actions"] == 1


def test_reward_monotone_and_maximal_in_band():
    from presliding_env.envs.kernels import reward_error_term

    e = np.geomspace(1e-4, 400, 200)
    r = np.array([reward_error_term(x) for x in e])
    assert np.all(np.diff(r) <= 0)
    assert r[e <= 0.01].min() == r.max() == 1.0
    assert r.min() >= -1.0


def test_render_shape():
    env = gym.make("PreslidingAxis-v0", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(50):
        env.step(np.zeros(1, np.float32))
    img = env.render()
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8 and img.std() > 0


class ZeroPolicy:
    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.zeros((len(obs), 1), np.float32), state


def test_policy_path_equals_numba_path_for_zero_residual():
    """A predict()-policy that outputs zero is scored exactly like P-PI on the same suite."""
    suite = make_suite("settle", 0, "reduced")
    a = evaluate(ZeroPolicy(), suite, name="p-pi")
    b = evaluate("p-pi", suite)
    assert [r["settling_time_s"] for r in a] == [r["settling_time_s"] for r in b]
    assert [r["iae_mm_s"] for r in a] == pytest.approx([r["iae_mm_s"] for r in b], rel=1e-12, abs=1e-15)


def test_episode_ends_with_the_reference_hold_window():
    env = gym.make("PreslidingAxis-v0", hold_s=0.15)
    env.reset(seed=0, options={"distance_mm": 1.0, "approach_mm": 0.0})
    n = env.unwrapped.episode.reference.n_steps
    for k in range(n):
        obs, _, term, trunc, info = env.step(np.zeros(1, np.float32))
        assert not term
        assert trunc == (k == n - 1)
    assert obs[6] == 1.0  # time since stop saturates at 0.1 s
    assert info["reference_mm"] == env.unwrapped.episode.reference.x_ref_mm[-1]


def test_overshoot_penalty_and_reward_terms_add_up():
    env = gym.make("PreslidingAxis-v0", w_overshoot=1.0, hold_s=0.05)
    env.reset(seed=0, options={"distance_mm": 0.05, "approach_mm": 0.0})
    seen = []
    for _ in range(150):  # full positive residual drives the axis past its 0.05 mm target
        _, r, term, trunc, info = env.step(np.ones(1, np.float32))
        assert r == pytest.approx(sum(info[k] for k in REWARD_KEYS))
        seen.append(info["reward_overshoot"])
        if term or trunc:
            break
    assert min(seen) == -1.0 and max(seen) == 0.0


def test_observation_spec_is_the_one_source():
    import pathlib

    from presliding_env.envs import observation as O
    from presliding_env.envs.axis_env import OBS_NAMES, PRIVILEGED_NAMES, PreslidingAxisEnv

    assert OBS_NAMES == tuple(e.name for e in O.OBSERVATION if not (e.privileged or e.symlog or e.preview))
    assert PRIVILEGED_NAMES == tuple(e.name for e in O.OBSERVATION if e.privileged)
    table = O.observation_table()
    doc = "\n".join(line.strip() for line in (PreslidingAxisEnv.__doc__ or "").splitlines())
    assert table in doc
    readme = (pathlib.Path(__file__).resolve().parents[1] / "README.md").read_text()
    assert table in readme, "README's observation table differs from presliding_env.envs.observation"
    # each scale is the one the kernel divides by
    env = gym.make("PreslidingAxis-v0", privileged=True)
    env.reset(seed=0, options={"distance_mm": 0.004, "approach_mm": 0.0, "start_mm": 200.0})
    obs, *_ = env.step(np.zeros(1, np.float32))
    e = env.unwrapped.episode
    k = e.step_index
    x_hat = e.state[presliding_env.layout.X_MEAS]
    assert obs[0] == np.float32((e.x_ref[k] - x_hat) / O.SCALE["error_scaled"])
    assert obs[7] == np.float32(e.state[presliding_env.layout.FRICTION_NM] / O.SCALE["friction_scaled"])


@pytest.mark.parametrize("privileged", [False, True])
def test_symlog_observations_resolve_microns_and_come_last(privileged):
    """``symlog_obs`` appends sign·log10(1 + |e|/1 µm) and sign·log10(1 + |v̂|/(1 mm/s)) after
    the other entries; the rest of the observation is unchanged."""
    from presliding_env.envs import observation as O

    plain = gym.make("PreslidingAxis-v0", privileged=privileged)
    env = gym.make("PreslidingAxis-v0", privileged=privileged, symlog_obs=True)
    n = plain.observation_space.shape[0]
    assert env.observation_space.shape == (n + 2,)
    opts = {"distance_mm": -0.3, "approach_mm": 0.0, "start_mm": 200.0}
    plain.reset(seed=3, options=opts)
    env.reset(seed=3, options=opts)
    seen = []
    for _ in range(200):
        o_plain, *_ = plain.step(np.zeros(1, np.float32))
        obs, *_ = env.step(np.zeros(1, np.float32))
        np.testing.assert_array_equal(obs[:n], o_plain)
        e_mm = float(obs[0]) * O.SCALE["error_scaled"]
        v = float(obs[1]) * O.SCALE["velocity_scaled"]
        assert obs[n] == pytest.approx(np.sign(e_mm) * np.log10(1 + abs(e_mm) / 0.001), abs=1e-5)
        assert obs[n + 1] == pytest.approx(np.sign(v) * np.log10(1 + abs(v) / 1.0), abs=1e-5)
        seen.append(obs[n])
    assert min(seen) < -1.0  # a 0.3 mm move in the negative direction: the error reads negative
    with pytest.raises(ValueError, match="symlog_obs"):
        gym.make("PreslidingAxis-v0", symlog_obs="yes")


@pytest.mark.parametrize("distance", [350.0, -349.0])
def test_episode_length_follows_the_reference(distance):
    """A 350 mm move with a long hold ends exactly at its hold window's end, never earlier."""
    env = gym.make("PreslidingAxis-v0", max_distance_mm=350.0, hold_s=2.0)
    start = 20.0 if distance > 0 else 380.0
    env.reset(seed=0, options={"distance_mm": distance, "start_mm": start, "approach_mm": 0.0})
    n = env.unwrapped.episode.reference.n_steps
    assert n > 4000  # beyond the 1400 steps that used to cut it
    steps, truncated = 0, False
    while not truncated:
        *_, terminated, truncated, _ = env.step(np.zeros(1, np.float32))
        steps += 1
        assert not terminated
    assert steps == n
    assert env.spec.max_episode_steps > 100 * 2000 + 1000  # the safety net is above any allowed hold


def test_the_axis_is_an_env_keyword():
    import presliding_env as pe

    env = gym.make("PreslidingAxis-v0", axis=pe.AxisParams(kind="rigid")).unwrapped
    env.reset(seed=0)
    assert env.episode.params_info["axis"]["kind"] == "rigid"
    env = gym.make("PreslidingAxis-v0", axis={"backlash_mm": 0.01, "motor_inertia": 2e-5}).unwrapped
    env.reset(seed=0)
    assert env.episode.params_info["axis"]["backlash_mm"] == 0.01
    assert env.episode.params_info["axis"]["motor_inertia"] == 2e-5
    assert gym.make("PreslidingAxis-v0").unwrapped.axis == pe.AxisParams()  # the paper's axis
    for kwargs, match in (
        ({"axis": {"bogus": 1}}, "unexpected keyword argument 'bogus'"),
        ({"axis": {"backlash_mm": 5}}, "backlash_mm=5 is out of range"),
        ({"axis": {}, "backlash_mm": 0.01}, "give backlash_mm inside axis"),
        ({"axis": 3}, "must be an AxisParams or a dict"),
        ({"axis": {"control_period_s": 1e-3}}, "sampled at 0.0005 s"),
    ):
        with pytest.raises(ValueError, match=match):
            gym.make("PreslidingAxis-v0", **kwargs)


def test_reference_preview_observation():
    """``preview_steps=H`` appends where the reference will be at 5 points over the next H
    periods, log-scaled (what a drive's interpolator knows); off by default."""
    from presliding_env.envs.kernels import symlog

    env = gym.make("PreslidingAxis-v0", preview_steps=40)
    assert env.observation_space.shape == (12,)
    assert gym.make("PreslidingAxis-v0").observation_space.shape == (7,)
    obs, _ = env.reset(seed=0, options={"distance_mm": 3.0})
    xr = env.unwrapped.episode.x_ref
    seen_motion = False
    for _ in range(8):
        k = env.unwrapped.episode.step_index
        want = [np.clip(symlog(xr[k + (i + 1) * 8] - xr[k], 0.001), -10, 10) for i in range(5)]
        np.testing.assert_allclose(obs[-5:], want, atol=1e-6)
        seen_motion |= bool(np.any(np.array(want) != 0.0))
        for _ in range(25):
            obs, *_ = env.step(np.zeros(1, np.float32))
    assert seen_motion
    with pytest.raises(ValueError, match=r"preview_steps=201 is out of range; allowed range \[0, 200\]"):
        gym.make("PreslidingAxis-v0", preview_steps=201)
