"""The envs and configs from clients nobody here wrote: RL Baselines3 Zoo and torchrl."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import presliding_env  # noqa: F401  (registers the ids)

ROOT = Path(__file__).resolve().parents[1]
CONFIG_DIR = ROOT / "agents" / "configs"
CONFIGS = sorted(CONFIG_DIR.glob("*.yml"))


RECIPE_IDS = {  # project entry -> the id whose registered defaults are its env_kwargs
    "PreslidingAxis-v0": "PreslidingAxisMild-v0",
    "PreslidingAxisFFFO-v0": "PreslidingAxisFFFOMild-v0",
    "PreslidingAxisDuty-v0": ("PreslidingAxisDutyAG-v0", "PreslidingAxisDutyAGSymlog-v0"),
}


def _entries(config):
    import yaml

    table = yaml.safe_load(config.read_text())
    return {k: v for k, v in table.items() if k.startswith("PreslidingAxis")}


@pytest.mark.parametrize("config", CONFIGS, ids=lambda p: p.stem)
def test_every_recipe_has_an_id_whose_defaults_are_its_env_kwargs(config):
    """RL Zoo builds its evaluation env from the id alone.  Each entry with env_kwargs has a twin
    entry on a registered id whose defaults are exactly the base id's plus those env_kwargs, and
    that twin has no env_kwargs, so Zoo's training and evaluation envs are the same env."""
    import gymnasium as gym

    entries = _entries(config)
    twins = 0
    for key, entry in entries.items():
        if not entry.get("env_kwargs"):
            continue
        candidates = RECIPE_IDS[key] if isinstance(RECIPE_IDS[key], tuple) else (RECIPE_IDS[key],)
        want = {**gym.spec(key).kwargs, **entry["env_kwargs"]}
        twin = [c for c in candidates if c in entries and gym.spec(c).kwargs == want]
        assert len(twin) == 1, (key, candidates)
        rest = {k: v for k, v in entry.items() if k != "env_kwargs"}
        assert {k: v for k, v in entries[twin[0]].items() if k != "env_kwargs"} == rest
        assert entries[twin[0]]["env_kwargs"] == {}
        twins += 1
    assert twins >= 2


# The RL Zoo runs below share one process, one `rl_zoo3.train` call after the other: six processes
# each paid about 3 s of start-up (torch, SB3, Zoo, the env kernels) for 1-4 s of work.
ZOO_RUNS = {  # name -> rl_zoo3.train arguments after --algo
    **{c.stem: [c.stem, "--env", "PreslidingAxisMild-v0", "--conf-file", str(c), "-n", "300", "--eval-freq", "100",
                "--hyperparams", "n_envs:2"] for c in CONFIGS},
    "ppo-duty": ["ppo", "--env", "PreslidingAxisDutyAGSymlog-v0", "--conf-file", str(CONFIG_DIR / "ppo.yml"),
                 "-n", "1024", "--eval-freq", "512", "--hyperparams", "n_envs:2", "n_steps:256", "batch_size:128"],
}  # fmt: skip
ZOO_DRIVER = """
import json, sys, traceback
import rl_zoo3.train as zoo
runs, logs = json.loads(sys.argv[1]), sys.argv[2]
for name, args in runs.items():
    print("=== begin", name, flush=True)
    sys.argv = ["train", "--algo", *args, "--gym-packages", "presliding_env", "--eval-episodes", "1",
                "-f", f"{logs}/{name}", "--seed", "0"]
    try:
        zoo.train()
        print("=== end", name, "ok", flush=True)
    except BaseException:
        traceback.print_exc(file=sys.stdout)
        print("=== end", name, "failed", flush=True)
"""


@pytest.fixture(scope="module")
def zoo_runs(tmp_path_factory):
    """Every run of ``ZOO_RUNS`` in one subprocess: name -> (its output, its log folder)."""
    pytest.importorskip("rl_zoo3")
    pytest.importorskip("sb3_contrib")  # tqc
    logs = tmp_path_factory.mktemp("zoo")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-c", ZOO_DRIVER, json.dumps(ZOO_RUNS), str(logs)]
    r = subprocess.run(cmd, cwd=logs, capture_output=True, text=True, env=env, timeout=900)
    out = {}
    for name in ZOO_RUNS:
        begin, end = f"=== begin {name}\n", f"=== end {name} "
        assert begin in r.stdout, f"the Zoo process stopped before {name}: {r.stderr[-2000:]}"
        section = r.stdout.split(begin, 1)[1].split(end, 1)
        assert len(section) == 2 and section[1].startswith("ok"), f"{name}: {section[0][-2000:]}"
        out[name] = (section[0], logs / name)
    return out


@pytest.mark.xdist_group("zoo")
@pytest.mark.parametrize("config", CONFIGS, ids=lambda p: p.stem)
def test_rl_zoo_trains_and_evaluates_every_shipped_config(config, zoo_runs):
    """``rl_zoo3.train`` with its evaluation on, on each config's recipe id: the evaluation env
    is the training env (the same id, no env_kwargs), and it evaluates."""
    said, logs = zoo_runs[config.stem]
    env_id = "PreslidingAxisMild-v0"
    assert "Normalization activated: {'norm_obs': True, 'norm_reward': False" in said  # our meaning
    assert "Eval num_timesteps=" in said and "eval_env_kwargs" not in said
    assert list((logs / config.stem).glob(f"{env_id}_*/{env_id}.zip"))


@pytest.mark.xdist_group("zoo")
def test_rl_zoo_evaluates_the_ppo_duty_recipe_on_its_own_env(zoo_runs):
    """The PPO duty recipe (symlog observation, 9 entries) on its recipe id evaluates under Zoo
    as it is; on the project's key without ``--eval-env-kwargs`` Zoo's evaluation env was the
    7-entry registered default and the run stopped at its first evaluation."""
    said, _ = zoo_runs["ppo-duty"]
    assert "Eval num_timesteps=1024" in said


@pytest.mark.parametrize("config", CONFIGS, ids=lambda p: p.stem)
def test_agents_reads_the_same_configs_with_the_same_meaning(config):
    pytest.importorskip("stable_baselines3")
    if config.stem == "tqc":
        pytest.importorskip("sb3_contrib")
    from agents.config import load_config

    run, kwargs = load_config(config.stem, "PreslidingAxis-v0")
    assert run["normalize"] == {"norm_obs": True, "norm_reward": False}
    assert run["eval_freq"] == 20000 and "eval_freq" not in kwargs
    assert "noise_type" not in kwargs or kwargs["noise_type"] == "normal"


def test_torchrl_batched_gym_env_and_wrapper_on_the_native_vector_env():
    pytest.importorskip("torchrl")
    from torchrl.envs import GymEnv, GymWrapper

    from presliding_env.envs.vector_env import PreslidingAxisVectorEnv

    env = GymEnv("presliding_env:PreslidingAxis-v0", num_envs=4)
    td = env.rollout(100, break_when_any_done=False)
    assert tuple(td.shape) == (4, 100) and "error_mm" in td.keys()
    for mode in ("SameStep", "Disabled"):
        wrapped = GymWrapper(PreslidingAxisVectorEnv(4, autoreset_mode=mode, max_episode_steps=30))
        td = wrapped.rollout(100, break_when_any_done=False)
        assert tuple(td.shape) == (4, 100)
        assert int(td["next", "done"].sum()) >= 4


def test_vector_record_video_and_sb3_video_recorder(tmp_path):
    pytest.importorskip("moviepy")
    import gymnasium as gym
    import numpy as np
    from gymnasium.wrappers.vector import RecordVideo

    venv = gym.make_vec("PreslidingAxis-v0", num_envs=4, vectorization_mode="vector_entry_point",
                        render_mode="rgb_array", hold_s=0.03, max_distance_mm=0.5)  # fmt: skip
    frames = venv.render()
    assert len(frames) == 4
    venv = RecordVideo(venv, str(tmp_path / "gym"), episode_trigger=lambda e: e == 0, record_first_only=True)
    venv.reset(seed=0)
    for _ in range(120):
        venv.step(np.zeros((4, 1)))
    venv.close()
    assert list((tmp_path / "gym").glob("*.mp4"))

    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.vec_env import VecVideoRecorder

    from presliding_env.sb3 import SB3VecEnv

    sb3 = SB3VecEnv("PreslidingAxis-v0", n_envs=2, render_mode="rgb_array", hold_s=0.03)
    assert len(sb3.get_images()) == 2 and sb3.render().shape == (480, 640, 3)
    rec = VecVideoRecorder(sb3, str(tmp_path / "sb3"), record_video_trigger=lambda s: s == 0, video_length=50)
    rec.reset()
    for _ in range(60):
        rec.step(np.zeros((2, 1)))
    rec.close()
    assert list((tmp_path / "sb3").glob("*.mp4"))


def test_frames_show_the_episode_so_far():
    import gymnasium as gym
    import numpy as np

    env = gym.make("PreslidingAxis-v0", render_mode="rgb_array")
    env.reset(seed=0)
    blank = env.render()
    for _ in range(100):
        env.step(np.zeros(1, np.float32))
    frame = env.render()
    assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8
    assert (frame != blank).any(axis=2).sum() > 200  # traces were painted


SPAWN_SCRIPT = """
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv
if __name__ == "__main__":
    import presliding_env  # noqa: F401  (the parent only: spawned workers never run this)
    v = make_vec_env(ENV_ID, n_envs=2, vec_env_cls=SubprocVecEnv, vec_env_kwargs={"start_method": "spawn"})
    print("obs", v.reset().shape)
    v.close()
"""


@pytest.mark.parametrize("env_id", ["PreslidingAxis-v0", "presliding_env:PreslidingAxis-v0"])
def test_spawned_workers_need_the_module_prefix_and_say_so(env_id, tmp_path):
    """The README's worker-process rule: with the import only under the main guard, the bare id
    fails in the spawned worker with gymnasium's NameNotFound (then the parent's
    ConnectionResetError); the ``presliding_env:`` form works."""
    pytest.importorskip("stable_baselines3")
    script = tmp_path / "spawn.py"
    script.write_text(SPAWN_SCRIPT.replace("ENV_ID", repr(env_id)))
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=300)
    if ":" in env_id:
        assert r.returncode == 0 and "obs (2, 7)" in r.stdout, r.stderr[-2000:]
    else:
        assert r.returncode != 0
        assert "NameNotFound: Environment `PreslidingAxis` doesn't exist" in r.stderr
        assert "ConnectionResetError" in r.stderr
