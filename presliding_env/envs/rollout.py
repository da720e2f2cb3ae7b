"""Run an SB3-style policy (``predict``) on benchmark scenarios, all moves in one vector env.

Every scenario is one sub-environment of a :class:`PreslidingAxisVectorEnv`; the policy sees
the whole batch of observations at once (one ``predict`` call per control step), and the
kernel records each sub-env's trajectory until its reference ends.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..record import N_REC, Trajectory


def rollout_policy(
    policy: Any, scenarios: Sequence[Any], seed: int, env_kwargs: dict[str, Any] | None = None
) -> list[Trajectory]:
    """Deterministic rollouts of ``policy`` on ``scenarios``; sub-env i is seeded ``seed + i``,
    and each scenario's encoder noise is its own stream of ``seed`` and its name, the noise the
    benchmark's batch gives it (``reset`` option ``noise_seed``).

    ``policy.env_kwargs`` (if present) or ``env_kwargs`` configure the env (base controller,
    residual limit, observation options); randomization is off — the scenario fixes the plant.
    ``policy.normalize_obs`` (if present) is applied to observations before ``predict``.
    """
    from .vector_env import PreslidingAxisVectorEnv

    kwargs = dict(getattr(policy, "env_kwargs", None) or env_kwargs or {})
    kwargs.pop("randomize", None)
    n = len(scenarios)
    venv = PreslidingAxisVectorEnv(num_envs=n, autoreset_mode="Disabled", **kwargs)
    n_steps = max(sc.reference.n_steps for sc in scenarios)
    venv.record = np.zeros((n, n_steps, N_REC))
    obs, _ = venv.reset(seed=seed, options={"scenarios": list(scenarios), "noise_seed": seed})
    normalize = getattr(policy, "normalize_obs", None)
    state = None
    start = np.ones((n,), dtype=bool)
    for _ in range(n_steps):
        o = normalize(obs) if normalize else obs
        action, state = policy.predict(o, state=state, episode_start=start, deterministic=True)
        start[:] = False
        obs, _, terminated, truncated, _ = venv.step(np.asarray(action, dtype=np.float32).reshape(n, 1))
        if np.all(terminated | truncated):
            break
    out = [venv.trajectory(i) for i in range(n)]
    venv.close()
    return out
