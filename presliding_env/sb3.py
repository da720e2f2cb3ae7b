"""Stable-Baselines3 ``VecEnv`` adapter for the native vector env (imports SB3 on use).

``SB3VecEnv("PreslidingAxis-v0", n_envs=64, **kwargs)`` — or wrap an existing
:class:`~presliding_env.envs.vector_env.PreslidingAxisVectorEnv` — gives SB3 the semantics it
expects: reset-on-done within the same step, ``infos[i]["terminal_observation"]`` and
``infos[i]["TimeLimit.truncated"]`` on the step an episode ends, plus ``is_success``.
Wrap it in ``VecMonitor`` for episode statistics and ``VecNormalize`` as usual.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from .envs.vector_env import PreslidingAxisVectorEnv


def make_vector_env(env_id: str, n_envs: int, **env_kwargs: Any) -> PreslidingAxisVectorEnv:
    """The native vector env of a registered id with SB3's same-step autoreset."""
    import presliding_env  # noqa: F401  (registers the ids)

    name = env_id.split(":", 1)[-1]
    if name not in gym.registry:
        raise ValueError(f"env id {env_id!r} is not registered")
    spec = gym.spec(name)
    kwargs = {**spec.kwargs, **env_kwargs}
    kwargs.setdefault("max_episode_steps", spec.max_episode_steps)
    return PreslidingAxisVectorEnv(num_envs=n_envs, autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)


class SB3VecEnv(VecEnv):
    """SB3 view of a :class:`PreslidingAxisVectorEnv` (one numba call per ``step``)."""

    def __init__(self, env: str | PreslidingAxisVectorEnv, n_envs: int = 1, **env_kwargs: Any) -> None:
        if isinstance(env, str):
            env = make_vector_env(env, n_envs, **env_kwargs)
        elif env.autoreset_mode != AutoresetMode.SAME_STEP:
            raise ValueError("SB3VecEnv needs a vector env built with autoreset_mode='SameStep'")
        self.venv = env
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self.render_mode = env.render_mode
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seeds = self._seeds
        seed_list = None if all(s is None for s in seeds) else list(seeds)
        options = self._options[0] if self._options and self._options[0] else None
        obs, _ = self.venv.reset(seed=seed_list, options=options)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
        done = terminated | truncated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if done.any():
            final = info["final_info"]
            for i in np.flatnonzero(done):
                infos[i] = {
                    "terminal_observation": info["final_obs"][i],
                    "TimeLimit.truncated": bool(truncated[i] and not terminated[i]),
                    "is_success": bool(final["is_success"][i]),
                }
        return obs, rewards.astype(np.float32), done, infos

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray]:
        """One frame per sub-env (drawn when indexed; see the native env's ``render``)."""
        frames = self.venv.render()
        if frames is None:
            raise ValueError("SB3VecEnv.get_images: build the env with render_mode='rgb_array'")
        return frames

    def render(self, mode: str | None = None) -> np.ndarray | None:
        """Sub-env 0's frame (what SB3's ``VecVideoRecorder`` records), not a tile of all."""
        frames = self.venv.render()
        return None if frames is None else frames[0]

    def _indices(self, indices: VecEnvIndices) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self.venv.envs[i], attr_name) for i in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for i in self._indices(indices):
            setattr(self.venv.envs[i], attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: VecEnvIndices = None, **kwargs: Any) -> list[Any]:
        return [getattr(self.venv.envs[i], method_name)(*args, **kwargs) for i in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._indices(indices)]
