"""Saving and loading trained agents: model zip + VecNormalize statistics + config.json.

A run or zoo directory holds ``model.zip`` (or ``best_model.zip``), ``vecnormalize.pkl``
(if observations were normalized) and ``config.json`` (algo, env id, env kwargs, the exact
hyperparameters, package versions, the command).  :func:`load_agent` turns it into an object
with SB3's ``predict`` that :func:`presliding_env.benchmark.evaluate` accepts.
"""

from __future__ import annotations

import json
import pickle
import platform
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from .config import ALGOS, algo_class

CONFIG_FILE = "config.json"
VECNORM_FILE = "vecnormalize.pkl"
MODEL_FILES = ("model.zip", "best_model.zip")
# env kwargs that shape what the policy sees and does; randomization and episode length do not
POLICY_ENV_KEYS = (
    "base_controller",
    "max_residual_nm",
    "privileged",
    "friction",
    "backlash_mm",
    "noise_std_mm",
    "quantize",
)


class AgentLoadError(ValueError):
    """A model path that is missing, incomplete or incompatible (message says which)."""


def package_versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in ("presliding-env", "numpy", "numba", "gymnasium", "stable-baselines3", "sb3-contrib", "torch"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return out


def write_config(run_dir: Path, info: dict[str, Any]) -> None:
    data = {**info, "versions": package_versions(), "command": " ".join(sys.argv)}
    (run_dir / CONFIG_FILE).write_text(json.dumps(data, indent=2, default=str))


class FrozenPolicy:
    """A model's deterministic policy with frozen observation normalization: what
    :func:`presliding_env.benchmark.evaluate` runs (``predict``, ``normalize_obs``, ``env_kwargs``)."""

    def __init__(self, model: Any, normalizer: Any, env_kwargs: dict[str, Any], name: str) -> None:
        self.model = model
        self.normalizer = normalizer
        self.env_kwargs = env_kwargs
        self.name = name

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        if self.normalizer is None:
            return obs
        return np.asarray(self.normalizer.normalize_obs(obs))

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        return self.model.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)


class Agent(FrozenPolicy):
    """A trained residual policy loaded from a run or zoo directory, with its config."""

    def __init__(self, model: Any, normalizer: Any, config: dict[str, Any], name: str) -> None:
        self.config = config
        self.env_id = config["env_id"]
        merged = {**_registered_kwargs(self.env_id), **config.get("env_kwargs", {})}
        super().__init__(model, normalizer, {k: v for k, v in merged.items() if k in POLICY_ENV_KEYS}, name)


def _registered_kwargs(env_id: str) -> dict[str, Any]:
    import gymnasium as gym

    import presliding_env  # noqa: F401

    key = env_id.split(":", 1)[-1]
    if key not in gym.registry:
        raise AgentLoadError(f"env id {env_id!r} in the model's config is not registered by presliding_env")
    return dict(gym.spec(key).kwargs)


def find_model_file(path: Path, prefer_best: bool = True) -> Path:
    if path.is_file():
        return path
    if not path.exists():
        raise AgentLoadError(f"model path {path} does not exist")
    names = MODEL_FILES[::-1] if prefer_best else MODEL_FILES
    for name in names:
        if (path / name).exists():
            return path / name
    raise AgentLoadError(f"{path} holds no model file ({' or '.join(MODEL_FILES)})")


def load_agent(path: str | Path, name: str | None = None, env_id: str | None = None, prefer_best: bool = True) -> Agent:
    """Load a run or zoo directory (or a model zip next to its config.json) as an :class:`Agent`.

    ``env_id``, if given, must match the env the model was trained on.
    """
    path = Path(path)
    model_file = find_model_file(path, prefer_best)
    run_dir = model_file.parent
    cfg_file = run_dir / CONFIG_FILE
    if not cfg_file.exists():
        raise AgentLoadError(f"{run_dir} has no {CONFIG_FILE}; it is not a presliding-env agent directory")
    try:
        config = json.loads(cfg_file.read_text())
        algo = config["algo"]
        trained_on = config["env_id"]
    except (json.JSONDecodeError, KeyError) as exc:
        raise AgentLoadError(f"{cfg_file} is not a valid agent config ({exc})") from None
    if algo not in ALGOS:
        raise AgentLoadError(f"{cfg_file}: algo {algo!r} is not one of {', '.join(ALGOS)}")
    if env_id is not None and env_id.split(":", 1)[-1] != trained_on.split(":", 1)[-1]:
        raise AgentLoadError(f"model {model_file} was trained on {trained_on}, not on {env_id}")
    try:
        model = algo_class(algo).load(model_file, device="cpu")
    except Exception as exc:  # SB3 raises many kinds for a broken zip
        raise AgentLoadError(f"cannot load {model_file} as a {algo.upper()} model: {exc}") from None
    normalizer = None
    vn_file = run_dir / VECNORM_FILE
    if model_file.name.startswith("best_") and (run_dir / ("best_" + VECNORM_FILE)).exists():
        vn_file = run_dir / ("best_" + VECNORM_FILE)
    if config.get("normalize", False):
        if not vn_file.exists():
            raise AgentLoadError(f"{run_dir} lacks {VECNORM_FILE}, which this model was trained with")
        with vn_file.open("rb") as fh:
            normalizer = pickle.load(fh)
        normalizer.training = False
        normalizer.norm_reward = False
    agent = Agent(model, normalizer, config, name or config.get("name") or run_dir.name)
    _check_spaces(agent, model_file)
    return agent


def _check_spaces(agent: Agent, model_file: Path) -> None:
    from presliding_env.envs.axis_env import PreslidingAxisEnv

    env = PreslidingAxisEnv(**agent.env_kwargs)
    if agent.model.observation_space.shape != env.observation_space.shape:
        raise AgentLoadError(
            f"{model_file}: model observations have shape {agent.model.observation_space.shape}, "
            f"the env gives {env.observation_space.shape} (different observation options or package version)"
        )
    if agent.model.action_space.shape != env.action_space.shape:
        raise AgentLoadError(f"{model_file}: model actions have shape {agent.model.action_space.shape}, env (1,)")
