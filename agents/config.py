"""Hyperparameter configs: ``agents/configs/<algo>.yml`` keyed by env id, RL Zoo style.

A config entry mixes run settings (``RUN_KEYS``) with keyword arguments of the SB3 algorithm.
``--hyperparams key=value`` overrides either kind; values are parsed as YAML
(``learning_rate=1e-3``, ``policy_kwargs={net_arch: [128, 128]}``).
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import yaml

CONFIG_DIR = Path(__file__).resolve().parent / "configs"
ALGOS = ("sac", "td3", "ppo", "tqc")
RUN_KEYS = ("n_timesteps", "n_envs", "normalize", "max_episode_steps", "env_kwargs", "eval_freq", "checkpoint_freq")


class ConfigError(ValueError):
    """A config file, key or override that cannot be used (message names it)."""


def algo_class(algo: str) -> Any:
    """The SB3 (or sb3-contrib for TQC) algorithm class of ``algo``."""
    if algo not in ALGOS:
        raise ConfigError(f"--algo {algo!r} is unknown; choose one of {', '.join(ALGOS)}")
    if algo == "tqc":
        from sb3_contrib import TQC

        return TQC
    import stable_baselines3 as sb3

    return {"sac": sb3.SAC, "td3": sb3.TD3, "ppo": sb3.PPO}[algo]


def parse_override(text: str) -> tuple[str, Any]:
    """'key=value' with a YAML value."""
    if "=" not in text:
        raise ConfigError(f"override {text!r}: use key=value")
    key, raw = text.split("=", 1)
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as exc:
        raise ConfigError(f"override {text!r}: value is not valid YAML ({exc.problem})") from None
    if isinstance(value, str):  # YAML 1.1 reads "1e-3" as a string; numbers win
        try:
            value = float(value)
        except ValueError:
            pass
    return key.strip(), value


def load_config(algo: str, env_id: str, overrides: list[str] | None = None, env_overrides: list[str] | None = None):
    """(run settings, algorithm kwargs) for ``algo`` on ``env_id`` after the overrides."""
    path = CONFIG_DIR / f"{algo}.yml"
    if not path.exists():
        raise ConfigError(f"no config file {path} for --algo {algo}")
    table = yaml.safe_load(path.read_text()) or {}
    key = env_id.split(":", 1)[-1]
    if key not in table:
        raise ConfigError(f"{path.name} has no entry for env {key!r}; entries: {', '.join(sorted(table))}")
    entry = copy.deepcopy(table[key])
    for text in overrides or []:
        k, v = parse_override(text)
        entry[k] = v
    run = {k: entry.pop(k) for k in RUN_KEYS if k in entry}
    run.setdefault("n_timesteps", 100_000)
    run.setdefault("n_envs", 1)
    run.setdefault("normalize", True)
    run.setdefault("eval_freq", 10_000)
    run.setdefault("checkpoint_freq", 10_000)
    run["env_kwargs"] = dict(run.get("env_kwargs") or {})
    for text in env_overrides or []:
        k, v = parse_override(text)
        run["env_kwargs"][k] = v
    for k in ("n_timesteps", "n_envs", "eval_freq", "checkpoint_freq"):
        if not isinstance(run[k], int) or run[k] < 1:
            raise ConfigError(f"{k}={run[k]!r} must be a positive integer")
    return run, entry
