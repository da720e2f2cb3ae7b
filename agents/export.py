"""``python -m agents export``: a trained policy as a torch-free drive plug-in file.

Writes an ``.npz`` (no pickle) that :class:`presliding_env.drive_policy.DrivePolicy` loads
with numpy and numba only: the network as a :mod:`presliding_env.policy_program` program
(compiled by :class:`agents.exact_policy.ExactPolicy`), the frozen observation normalization
and, as JSON, the base controller, axis, sensor and observation options of the policy's env.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from presliding_env.drive_policy import FORMAT
from presliding_env.envs.axis_env import PreslidingAxisEnv

FORMATS = ("npz",)


class ExportError(ValueError):
    """A policy that cannot run as a drive plug-in."""


def export_arrays(agent: Any) -> dict[str, np.ndarray]:
    """The arrays of the export file of a loaded agent (:func:`agents.model_io.load_agent`)."""
    from .exact_policy import ExactPolicy, UnsupportedPolicy

    try:
        exact = ExactPolicy(agent.model.policy)
    except UnsupportedPolicy as exc:
        raise ExportError(f"{agent.name}: {exc}") from None
    kwargs = dict(agent.env_kwargs)
    kwargs.pop("randomize", None)
    env = PreslidingAxisEnv(**kwargs)
    if env.privileged:
        raise ExportError(f"{agent.name} observes privileged state (privileged=True), which no drive measures")
    n_obs = env.observation_space.shape[0]
    if agent.normalizer is not None:
        mean, std, clip = agent.normalizer.mean, agent.normalizer.std, agent.normalizer.clip
    else:
        mean, std, clip = np.zeros(n_obs), np.ones(n_obs), 1e30
    meta = {
        "format": FORMAT,
        "name": agent.name,
        "env_id": agent.env_id,
        "base_controller": env.controller.to_dict(),
        "axis": env.axis.to_dict(),
        "sensors": env.sensors.to_dict(),
        "torque_scale": float(env.torque_scale),
        "symlog_at": int(env.symlog_at),
        "preview_at": int(env.preview_at),
        "preview_steps": int(env.preview_steps),
        "obs_clip": float(clip),
        "width": int(exact._width),
        "n_actions": int(np.prod(exact.action_shape)),
    }
    return {
        "meta": np.array(json.dumps(meta)),
        "ops": np.asarray(exact.ops, dtype=np.int64),
        "weights": np.asarray(exact.weights, dtype=np.float64),
        "obs_mean": np.asarray(mean, dtype=np.float64),
        "obs_std": np.asarray(std, dtype=np.float64),
    }


def export(model_dir: str | Path, out: str | Path, fmt: str = "npz") -> Path:
    """Export the agent in ``model_dir`` (run, checkpoint or zoo folder) to ``out``."""
    from .model_io import load_agent

    if fmt not in FORMATS:
        raise ExportError(f"--format {fmt!r} is not supported; choose one of {', '.join(FORMATS)}")
    agent = load_agent(model_dir)
    out = Path(out)
    if out.suffix != ".npz":
        raise ExportError(f"--out {out}: the file name must end in .npz")
    out.parent.mkdir(parents=True, exist_ok=True)
    np.savez(out, **export_arrays(agent))
    return out
