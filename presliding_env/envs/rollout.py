"""Run an SB3-style policy (``predict``) on one benchmark scenario through the env."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..simulate import Trajectory


def rollout_policy(policy: Any, scenario: Any, seed: int, env_kwargs: dict[str, Any] | None = None) -> Trajectory:
    from .axis_env import PreslidingAxisEnv

    kwargs = dict(getattr(policy, "env_kwargs", None) or env_kwargs or {})
    kwargs.pop("randomize", None)
    env = PreslidingAxisEnv(**kwargs)
    obs, _ = env.reset(seed=seed, options={"scenario": scenario})
    normalize = getattr(policy, "normalize_obs", None)
    state = None
    start = np.ones((1,), dtype=bool)
    for _ in range(scenario.reference.n_steps):
        o = normalize(obs) if normalize else obs
        action, state = policy.predict(o, state=state, episode_start=start, deterministic=True)
        start = np.zeros((1,), dtype=bool)
        obs, _, terminated, _, _ = env.step(np.asarray(action, dtype=np.float32).reshape(1))
        if terminated:
            break
    rows = env.trajectory()
    if rows.shape[0] < scenario.reference.n_steps:  # end stop: hold the last row
        pad = np.repeat(rows[-1:], scenario.reference.n_steps - rows.shape[0], axis=0)
        rows = np.concatenate([rows, pad])
    return Trajectory(rows, scenario.reference, env._p, env._s.copy())
