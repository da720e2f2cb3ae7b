"""Native vector env: make_vec wiring, lockstep equality with SyncVectorEnv, autoreset modes."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import presliding_env  # noqa: F401
from presliding_env.envs.vector_env import PreslidingAxisVectorEnv


def _pair(env_id, n, **kw):
    vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    sync = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", **kw)
    return vec, sync


def test_make_vec_returns_native_vector_env():
    vec = gym.make_vec("PreslidingAxis-v0", num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(vec.unwrapped, PreslidingAxisVectorEnv)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert vec.observation_space.shape == (3, 7) and vec.action_space.shape == (3, 1)
    assert vec.unwrapped.max_episode_steps == presliding_env.SAFETY_STEP_LIMIT


@pytest.mark.parametrize(
    "env_id,kw",
    [
        ("PreslidingAxis-v0", {"max_episode_steps": 250}),
        ("PreslidingAxisFFFO-v0", {"randomize": "wide", "max_episode_steps": 180, "privileged": True}),
        ("PreslidingAxisTorque-v0", {"max_episode_steps": 120}),
        ("PreslidingAxis-v0", {"hold_s": 0.02, "max_distance_mm": 0.5}),  # episodes end with the reference
        (
            "PreslidingAxisDuty-v0",
            {"preview_steps": 60, "symlog_obs": True, "privileged": True, "max_episode_steps": 200},
        ),
    ],
)
def test_lockstep_with_sync_vector_env(env_id, kw):
    """Same seed, same actions: the native vector env equals gymnasium's SyncVectorEnv of
    single envs bit for bit, through several NEXT_STEP autoresets (with noise and DR)."""
    vec, sync = _pair(env_id, 4, **kw)
    o1, _ = vec.reset(seed=11)
    o2, _ = sync.reset(seed=11)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(0)
    n_done = 0
    for _ in range(600):
        a = rng.uniform(-1.2, 1.2, (4, 1)).astype(np.float32)
        r1, r2 = vec.step(a), sync.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        if "error_mm" in r2[4]:
            m = r2[4]["_error_mm"]
            np.testing.assert_array_equal(r1[4]["error_mm"][m], r2[4]["error_mm"][m])
        n_done += int(np.sum(r1[2] | r1[3]))
    assert n_done >= 8  # autoresets really happened


def test_per_env_seeding_and_reproducibility():
    env = PreslidingAxisVectorEnv(num_envs=3, max_episode_steps=50)
    _, info = env.reset(seed=5)
    d1 = info["distance_mm"].copy()
    assert len(set(np.round(d1, 9))) == 3  # each sub-env draws its own move
    _, info = env.reset(seed=5)
    np.testing.assert_array_equal(info["distance_mm"], d1)
    single = gym.make("PreslidingAxis-v0")
    _, sinfo = single.reset(seed=6)
    assert sinfo["distance_mm"] == d1[1]


def test_same_step_autoreset_reports_final_obs():
    env = PreslidingAxisVectorEnv(num_envs=2, max_episode_steps=5, autoreset_mode="SameStep")
    env.reset(seed=0)
    for _ in range(5):
        obs, _, term, trunc, info = env.step(np.zeros((2, 1), np.float32))
    assert trunc.all() and not term.any()
    assert info["final_obs"].dtype == object and info["final_obs"].shape == (2,) and info["_final_obs"].all()
    assert all(o.shape == (7,) and o.dtype == np.float32 for o in info["final_obs"])
    assert not np.array_equal(np.stack(info["final_obs"]), obs)  # obs is already the new episode's first
    obs2, _, _, trunc2, _ = env.step(np.zeros((2, 1), np.float32))
    assert not trunc2.any()


def test_disabled_autoreset_freezes_finished_envs():
    env = PreslidingAxisVectorEnv(num_envs=2, max_episode_steps=3, autoreset_mode="Disabled")
    env.reset(seed=0)
    for _ in range(3):
        obs, *_ = env.step(np.zeros((2, 1), np.float32))
    obs_after, r, _, trunc, _ = env.step(np.ones((2, 1), np.float32))
    np.testing.assert_array_equal(obs_after, obs)
    assert trunc.all() and np.all(r == 0)


def test_bad_vector_arguments():
    with pytest.raises(ValueError, match="num_envs"):
        PreslidingAxisVectorEnv(num_envs=0)
    with pytest.raises(ValueError, match="autoreset_mode"):
        PreslidingAxisVectorEnv(num_envs=1, autoreset_mode="sometimes")
    env = PreslidingAxisVectorEnv(num_envs=2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([[0.0], [np.nan]], np.float32))


def test_sb3_adapter_terminal_observation_and_training():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    from presliding_env.sb3 import SB3VecEnv

    venv = SB3VecEnv("PreslidingAxis-v0", n_envs=4, max_episode_steps=20)
    venv.seed(3)
    first = venv.reset()
    for _ in range(20):
        obs, rew, done, infos = venv.step(np.zeros((4, 1), np.float32))
    assert done.all() and rew.dtype == np.float32
    assert all(i["TimeLimit.truncated"] and i["terminal_observation"].shape == (7,) for i in infos)
    venv.seed(3)
    np.testing.assert_array_equal(venv.reset(), first)  # SB3 seeding reaches the sub-envs
    model = PPO("MlpPolicy", VecMonitor(venv), n_steps=32, batch_size=64, n_epochs=1, seed=0)
    model.learn(256)
    assert model.num_timesteps >= 256


def test_parallel_and_serial_kernels_agree():
    envs = [PreslidingAxisVectorEnv(num_envs=6, parallel=flag, randomize="wide") for flag in (True, False)]
    outs = [e.reset(seed=2)[0] for e in envs]
    np.testing.assert_array_equal(*outs)
    rng = np.random.default_rng(1)
    for _ in range(300):
        a = rng.uniform(-1, 1, (6, 1))
        r = [e.step(a) for e in envs]
        for x, y in zip(r[0][:4], r[1][:4], strict=True):
            np.testing.assert_array_equal(x, y)


def _schema(info, batch=None):
    """{key: (dtype kind, shape)} of the non-mask entries."""
    out = {}
    for key, value in info.items():
        if key.startswith("_") or key in ("final_obs", "final_info"):
            continue
        arr = np.asarray(value)
        assert arr.dtype != object, key
        out[key] = (arr.dtype.kind if arr.dtype.kind != "i" else "f", arr.shape)
    return out


@pytest.mark.parametrize("env_id", ["PreslidingAxis-v0", "PreslidingAxisFFFO-v0", "PreslidingAxisTorque-v0",
                                    "PreslidingAxisProfile-v0"])  # fmt: skip
def test_single_env_info_is_flat_and_constant(env_id):
    from presliding_env.envs.episode import INFO_KEYS

    env = gym.make(env_id, privileged=True)
    _, info = env.reset(seed=0)
    first = _schema(info)
    assert set(first) == set(INFO_KEYS)
    for _ in range(30):
        *_, info = env.step(env.action_space.sample())
        assert _schema(info) == first
    assert info["distance_mm"] == env.unwrapped.episode.move.distance_mm


@pytest.mark.parametrize("mode", ["NextStep", "SameStep", "Disabled"])
def test_vector_info_is_flat_and_constant_in_every_autoreset_mode(mode):
    from presliding_env.envs.episode import INFO_KEYS

    venv = PreslidingAxisVectorEnv(num_envs=3, autoreset_mode=mode, max_episode_steps=20, hold_s=0.02)
    _, info = venv.reset(seed=0)
    first = _schema(info)
    assert set(first) == set(INFO_KEYS) and all(shape[0] == 3 for _, shape in first.values())
    for _ in range(60):
        *_, info = venv.step(np.zeros((3, 1)))
        assert _schema(info) == first
        if "final_info" in info:
            assert _schema(info["final_info"]) == first


def test_single_and_vector_info_share_one_schema_and_values():
    from presliding_env.envs.episode import INFO_KEYS

    single = gym.make("PreslidingAxis-v0", max_episode_steps=300)
    vec = PreslidingAxisVectorEnv(num_envs=2, max_episode_steps=300)
    _, i1 = single.reset(seed=4)
    _, iv = vec.reset(seed=4)
    for key in INFO_KEYS:
        assert np.array_equal(np.asarray(iv[key][0]), np.asarray(i1[key])), key
    rng = np.random.default_rng(0)
    for _ in range(200):
        a = rng.uniform(-1.5, 1.5, (2, 1)).astype(np.float32)  # some clipped
        _, _, _, _, i1 = single.step(a[0].astype(np.float32))
        _, _, _, _, iv = vec.step(a)
        assert set(i1) == set(INFO_KEYS)
        assert {k for k in iv if not k.startswith("_")} == set(INFO_KEYS)
        for key in INFO_KEYS:
            assert iv[key].shape[0] == 2
            assert np.array_equal(np.asarray(iv[key][0]), np.asarray(i1[key])), key


def test_vector_trajectory_is_public_and_matches_the_single_env():
    from presliding_env.record import N_REC

    vec = PreslidingAxisVectorEnv(num_envs=2, autoreset_mode="Disabled")
    vec.record = np.zeros((2, 50, N_REC))
    vec.reset(seed=2)
    single = gym.make("PreslidingAxis-v0")
    single.reset(seed=2)
    for _ in range(50):
        vec.step(np.zeros((2, 1)))
        single.step(np.zeros(1, np.float32))
    tr = vec.trajectory(0)
    assert np.array_equal(tr.data[:50], single.unwrapped.episode.trajectory().data[:50])
    assert vec.elapsed_steps.tolist() == [50, 50]
    with pytest.raises(ValueError, match="record"):
        PreslidingAxisVectorEnv(num_envs=1).trajectory(0)


def test_same_step_final_obs_and_final_info_containers_are_sync_vector_envs():
    """Containers as gymnasium's SyncVectorEnv builds them when only some sub-envs finish:
    final_obs an object array with None for the others, final_info rows zero for the others."""
    kw = dict(max_episode_steps=4, autoreset_mode="SameStep")
    ours = PreslidingAxisVectorEnv(num_envs=2, **kw)
    sync = gym.vector.SyncVectorEnv(
        [lambda s=s: gym.make("PreslidingAxis-v0", max_episode_steps=s) for s in (4, 6)], autoreset_mode="SameStep"
    )
    ours._limit = np.array([4, 6])  # the second sub-env runs longer, like the second SyncVectorEnv env
    ours.reset(seed=0)
    sync.reset(seed=0)
    for _ in range(4):
        *_, info = ours.step(np.zeros((2, 1), np.float32))
        *_, sinfo = sync.step(np.zeros((2, 1), np.float32))
    assert info["final_obs"].dtype == sinfo["final_obs"].dtype == object
    assert info["final_obs"][1] is None and sinfo["final_obs"][1] is None
    np.testing.assert_array_equal(info["final_obs"][0], sinfo["final_obs"][0])
    for key in ("distance_mm", "in_band", "error_mm"):
        np.testing.assert_array_equal(info["final_info"][key], sinfo["final_info"][key])
        np.testing.assert_array_equal(info["final_info"]["_" + key], sinfo["final_info"]["_" + key])


def test_threads_follow_the_cpus_and_give_the_same_results():
    import os

    from presliding_env.envs.vector_env import default_threads, usable_cpus

    assert usable_cpus() == len(os.sched_getaffinity(0)) and 1 <= default_threads() <= usable_cpus()
    assert not PreslidingAxisVectorEnv(64, threads=1).parallel  # one thread: serial by default
    assert PreslidingAxisVectorEnv(8, parallel=True).parallel and not PreslidingAxisVectorEnv(8).parallel
    assert PreslidingAxisVectorEnv(64).parallel == (default_threads() > 1)
    with pytest.raises(ValueError, match="threads"):
        PreslidingAxisVectorEnv(4, threads=0)
    with pytest.raises(ValueError, match="parallel must be True or False"):
        PreslidingAxisVectorEnv(4, parallel="yes")
    # threaded against serial in a process of two numba threads: the test session gives each
    # of its workers one (tests/conftest.py), where "threaded" would run on one thread
    code = (
        "import numba, numpy as np\n"
        "from presliding_env.envs.vector_env import PreslidingAxisVectorEnv\n"
        "assert numba.get_num_threads() == 2\n"
        "threaded = PreslidingAxisVectorEnv(64, parallel=True, threads=2, randomize='wide', hold_s=0.05)\n"
        "serial = PreslidingAxisVectorEnv(64, parallel=False, randomize='wide', hold_s=0.05)\n"
        "threaded.reset(seed=3)\n"
        "serial.reset(seed=3)\n"
        "rng = np.random.default_rng(0)\n"
        "for _ in range(150):\n"
        "    a = rng.uniform(-1, 1, (64, 1)).astype(np.float32)\n"
        "    o1, r1, *_ = threaded.step(a)\n"
        "    o2, r2, *_ = serial.step(a)\n"
        "    assert np.array_equal(o1, o2) and np.array_equal(r1, r2)\n"
        "print('same')\n"
    )
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_NUM_THREADS": "2"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0 and out.stdout.strip() == "same", out.stderr[-2000:]


def test_a_sweep_trial_of_one_cpu_steps_serially():
    code = (
        "import numba; numba.set_num_threads(1)\n"
        "from presliding_env.envs.vector_env import PreslidingAxisVectorEnv\n"
        "print(PreslidingAxisVectorEnv(256).parallel)"
    )
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_render_returns_a_snapshot():
    venv = PreslidingAxisVectorEnv(2, render_mode="rgb_array", max_episode_steps=30, hold_s=0.05)
    venv.reset(seed=0)
    for _ in range(10):
        venv.step(np.zeros((2, 1), np.float32))
    frames = venv.render()
    now = [frames[0].copy(), frames[1].copy()]
    for _ in range(25):  # past the episode end: both sub-envs reset and start over
        venv.step(np.ones((2, 1), np.float32))
    assert np.array_equal(frames[0], now[0]) and np.array_equal(frames[1], now[1])
    assert not np.array_equal(venv.render()[0], now[0])
