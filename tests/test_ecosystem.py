"""The envs and configs from clients nobody here wrote: RL Baselines3 Zoo and torchrl."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

import presliding_env  # noqa: F401  (registers the ids)

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted((ROOT / "agents" / "configs").glob("*.yml"))


@pytest.mark.parametrize("config", CONFIGS, ids=lambda p: p.stem)
def test_rl_zoo_trains_every_shipped_config(config, tmp_path):
    pytest.importorskip("rl_zoo3")
    if config.stem == "tqc":
        pytest.importorskip("sb3_contrib")
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", config.stem, "--env", "PreslidingAxis-v0",
           "--gym-packages", "presliding_env", "--conf-file", str(config), "-n", "300", "--eval-freq", "-1",
           "-f", str(tmp_path / "logs"), "--seed", "0"]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "Normalization activated: {'norm_obs': True, 'norm_reward': False" in r.stdout  # our meaning
    assert list((tmp_path / "logs" / config.stem).glob("PreslidingAxis-v0_*/PreslidingAxis-v0.zip"))


def test_rl_zoo_evaluates_on_the_training_env_with_the_readme_form(tmp_path):
    """With ``--eval-env-kwargs`` repeating the entry's env_kwargs (README), Zoo's evaluation
    env is the training env: the PPO duty recipe (symlog observation, 9 entries) evaluates
    instead of failing on a 7-entry evaluation env."""
    pytest.importorskip("rl_zoo3")
    import yaml

    config = ROOT / "agents" / "configs" / "ppo.yml"
    kwargs = yaml.safe_load(config.read_text())["PreslidingAxisDuty-v0"]["env_kwargs"]
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "PreslidingAxisDuty-v0",
           "--gym-packages", "presliding_env", "--conf-file", str(config), "-n", "1024", "--eval-freq", "512",
           "--eval-episodes", "1", "-f", str(tmp_path / "logs"), "--seed", "0",
           "--hyperparams", "n_envs:2", "n_steps:256", "batch_size:128",
           "--eval-env-kwargs", *(f"{k}:{v!r}" for k, v in kwargs.items())]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert f"eval_env_kwargs={kwargs}" in r.stdout
    assert "Eval num_timesteps=1024" in r.stdout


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
