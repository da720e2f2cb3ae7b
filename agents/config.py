"""Hyperparameter configs: ``agents/configs/<algo>.yml`` in RL Baselines3 Zoo's format.

An env entry holds Zoo's keys (``n_timesteps``, ``n_envs``, ``policy``, ``normalize``,
``env_kwargs``, ``noise_type`` / ``noise_std``) and keyword arguments of the SB3 algorithm, with
Zoo's meaning: ``normalize`` is ``true`` (observations and rewards), ``false``, or a dict of
VecNormalize arguments (the shipped configs: ``{norm_obs: true, norm_reward: false}``).  The
top-level ``agents_run_settings`` section holds what only ``python -m agents train`` uses
(``eval_freq``, ``eval_suites``, ``eval_at_start``, ``eval_at_minutes``, ``max_train_minutes``,
``checkpoint_freq``, ``keep_checkpoints``, optional ``max_episode_steps``; a sub-mapping named
after an env id holds settings for that id only); Zoo never reads it.  ``--hyperparams
key=value`` overrides any of them; values are parsed as YAML (``learning_rate=1e-3``,
``policy_kwargs={net_arch: [128, 128]}``).
"""

from __future__ import annotations

import copy
import difflib
import inspect
import math
from pathlib import Path
from typing import Any

import yaml

CONFIG_DIR = Path(__file__).resolve().parent / "configs"
ALGOS = ("sac", "td3", "ppo", "tqc", "crossq")
DEFAULT_ENV = "PreslidingAxis-v0"
RUN_KEYS = (
    "n_timesteps",
    "n_envs",
    "normalize",
    "max_episode_steps",
    "env_kwargs",
    "eval_freq",
    "eval_suites",
    "eval_at_start",
    "zero_init_action",
    "eval_at_minutes",
    "max_train_minutes",
    "checkpoint_freq",
    "keep_checkpoints",
)
PROJECT_SECTION = "agents_run_settings"
ZOO_NOISE_KEYS = ("noise_type", "noise_std")  # Zoo's action noise; becomes SB3's action_noise
MAX_STEPS = 10**12


class ConfigError(ValueError):
    """A config file, key or override that cannot be used (message names it)."""


def algo_class(algo: str) -> Any:
    """The SB3 (or sb3-contrib for TQC and CrossQ) algorithm class of ``algo``."""
    if algo not in ALGOS:
        raise ConfigError(f"--algo {algo!r} is unknown; choose one of {', '.join(ALGOS)}")
    if algo in ("tqc", "crossq"):
        import sb3_contrib

        return {"tqc": sb3_contrib.TQC, "crossq": sb3_contrib.CrossQ}[algo]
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
    project = copy.deepcopy(table.get(PROJECT_SECTION) or {})
    per_env = project.pop(key, None) or {}  # run settings for this env id only
    project = {k: v for k, v in project.items() if not isinstance(v, dict) or k in RUN_KEYS}
    entry = {**project, **per_env, **copy.deepcopy(table[key])}
    for text in overrides or []:
        k, v = parse_override(text)
        entry[k] = v
    run = {k: entry.pop(k) for k in RUN_KEYS if k in entry}
    run.setdefault("n_timesteps", 100_000)
    run.setdefault("n_envs", 1)
    run.setdefault("normalize", True)
    run.setdefault("eval_freq", 10_000)
    run.setdefault("eval_suites", ["settle"])
    run.setdefault("eval_at_start", False)
    if not isinstance(run["eval_at_start"], bool):
        raise ConfigError(f"eval_at_start={run['eval_at_start']!r} must be true or false")
    run.setdefault("zero_init_action", False)
    if not isinstance(run["zero_init_action"], bool):
        raise ConfigError(f"zero_init_action={run['zero_init_action']!r} must be true or false")
    run["eval_at_minutes"] = minutes_list(run.get("eval_at_minutes", []))
    run["max_train_minutes"] = max_minutes(run.get("max_train_minutes"))
    run.setdefault("checkpoint_freq", 10_000)
    run.setdefault("keep_checkpoints", 3)
    run.setdefault("max_episode_steps", None)
    if not isinstance(run["env_kwargs"] if "env_kwargs" in run else {}, (dict, type(None))):
        raise ConfigError(f"env_kwargs={run['env_kwargs']!r} must be a mapping of env keyword arguments")
    run["env_kwargs"] = dict(run.get("env_kwargs") or {})
    for text in env_overrides or []:
        k, v = parse_override(text)
        run["env_kwargs"][k] = v
    for k in ("n_timesteps", "n_envs", "eval_freq", "checkpoint_freq", "keep_checkpoints"):
        if isinstance(run[k], bool) or not isinstance(run[k], int) or not 1 <= run[k] <= MAX_STEPS:
            raise ConfigError(f"{k}={run[k]!r} must be a positive integer (at most {MAX_STEPS:.0e})")
    run["normalize"] = normalize_kwargs(run["normalize"])
    run["eval_suites"] = eval_suites(run["eval_suites"])
    mes = run["max_episode_steps"]
    if mes is not None and (isinstance(mes, bool) or not isinstance(mes, int) or mes < 1):
        raise ConfigError(f"max_episode_steps={mes!r} must be a positive integer or null")
    check_algo_kwargs(algo, entry)
    return run, entry


def eval_suites(value: Any) -> list[str]:
    """The training evaluation's suites (reduced size, seed 1000): a non-empty list of names."""
    from presliding_env.benchmark import SUITES

    names = [value] if isinstance(value, str) else value
    if not isinstance(names, list) or not names or any(n not in SUITES for n in names):
        raise ConfigError(f"eval_suites={value!r} must be a non-empty list of {', '.join(SUITES)}")
    return list(dict.fromkeys(names))


def _positive_minutes(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float)) and 0 < value <= 1e6


def minutes_list(value: Any) -> list[float]:
    """``eval_at_minutes``: training times [min] at which to evaluate as well (see callbacks)."""
    values = value if isinstance(value, list) else [value]
    if not all(_positive_minutes(v) for v in values):
        raise ConfigError(f"eval_at_minutes={value!r} must be a list of minutes in (0, 1e6], e.g. [5, 10, 20]")
    return sorted(float(v) for v in values)


def max_minutes(value: Any) -> float | None:
    """``max_train_minutes`` (``--minutes``): stop training after this much training time."""
    if value is None:
        return None
    if not _positive_minutes(value):
        raise ConfigError(f"max_train_minutes={value!r} must be minutes in (0, 1e6] or null")
    return float(value)


def normalize_kwargs(value: Any) -> dict[str, Any] | bool:
    """Zoo's ``normalize``: True (observations and rewards), False, or VecNormalize kwargs."""
    if isinstance(value, bool):
        return value
    if isinstance(value, dict):
        allowed = {"norm_obs", "norm_reward", "clip_obs", "clip_reward", "epsilon"}
        bad = sorted(set(value) - allowed)
        if bad or not all(isinstance(value.get(k, True), bool) for k in ("norm_obs", "norm_reward")):
            raise ConfigError(f"normalize={value!r}: keys {sorted(allowed)}, norm_obs/norm_reward true or false")
        return dict(value)
    raise ConfigError(f"normalize={value!r} must be true, false or a dict like {{norm_obs: true, norm_reward: false}}")


# set by the trainer itself: a hyperparameter may not override them
RESERVED = {
    "device": "training runs on the CPU",
    "seed": "use --seed",
    "verbose": "use --verbose",
    "tensorboard_log": "every run logs to its own tb/ folder",
    "action_noise": "use noise_type and noise_std",
}
# integer arguments: allowed range (others: [0, 1e9])
INT_RANGES = {
    "batch_size": (1, 10**6),
    "n_steps": (1, 10**8),
    "n_epochs": (1, 10**4),
    "buffer_size": (1, 10**8),
    "learning_starts": (0, 10**9),
    "gradient_steps": (-1, 10**6),
    "policy_delay": (1, 10**4),
    "target_update_interval": (1, 10**9),
    "sde_sample_freq": (-1, 10**9),
    "stats_window_size": (1, 10**6),
}
# float arguments: (low, high, low open)
FLOAT_RANGES = {
    "learning_rate": (0.0, 1.0, True),
    "gamma": (0.0, 1.0, True),
    "tau": (0.0, 1.0, True),
    "gae_lambda": (0.0, 1.0, False),
    "clip_range": (0.0, 10.0, True),
    "vf_coef": (0.0, 1e3, False),
    "max_grad_norm": (0.0, 1e6, True),
    "target_policy_noise": (0.0, 10.0, False),
    "target_noise_clip": (0.0, 10.0, False),
    "noise_std": (0.0, 10.0, False),
}
# policy_kwargs.activation_fn by name → the torch.nn class it stands for
ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU"}
MAX_LAYER_WIDTH = 4096


def _check_range(key: str, value: Any) -> None:
    if key in FLOAT_RANGES:
        lo, hi, open_lo = FLOAT_RANGES[key]
        if not (lo < value <= hi if open_lo else lo <= value <= hi):
            raise ConfigError(
                f"hyperparameter {key}={value!r} is out of range {'(' if open_lo else '['}{lo:g}, {hi:g}]"
            )


def _check_int(key: str, value: Any) -> None:
    lo, hi = INT_RANGES.get(key, (0, 10**9))
    bad_type = isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
    if bad_type or value != int(value) or not lo <= value <= hi:
        raise ConfigError(f"hyperparameter {key}={value!r} must be an integer in [{lo}, {hi:.0e}]")


def _check_train_freq(value: Any) -> None:
    if isinstance(value, (list, tuple)):
        ok = len(value) == 2 and value[1] in ("step", "episode")
        if ok:
            _check_int("train_freq", value[0])
    else:
        ok = True
        _check_int("train_freq", value)
    if not ok or (value[0] if isinstance(value, (list, tuple)) else value) < 1:
        raise ConfigError(f"hyperparameter train_freq={value!r} must be a positive integer or [n, 'step' | 'episode']")


def _check_policy_kwargs(value: Any) -> None:
    if not isinstance(value, dict):
        raise ConfigError(f"policy_kwargs={value!r} must be a mapping, e.g. {{net_arch: [64, 64]}}")

    def layers_ok(x: Any) -> bool:
        return isinstance(x, list) and all(
            not isinstance(w, bool) and isinstance(w, int) and 1 <= w <= MAX_LAYER_WIDTH for w in x
        )

    arch = value.get("net_arch", [])
    if not (layers_ok(arch) or (isinstance(arch, dict) and arch and all(layers_ok(v) for v in arch.values()))):
        raise ConfigError(
            f"policy_kwargs.net_arch={arch!r} must be a list of layer widths in [1, {MAX_LAYER_WIDTH}] "
            "or a dict of such lists (pi, vf or qf)"
        )
    act = value.get("activation_fn")
    if act is not None and (not isinstance(act, str) or act.lower() not in ACTIVATIONS):
        raise ConfigError(f"policy_kwargs.activation_fn={act!r} must be one of {', '.join(ACTIVATIONS)}")


def check_algo_kwargs(algo: str, kwargs: dict[str, Any]) -> None:
    """Every key is a run setting or an argument of the SB3 class; numbers are numbers in their
    range; the trainer's own arguments (seed, device, …) are refused.  :func:`check_buildable`
    then builds the model once, before any run folder exists."""
    cls = algo_class(algo)
    params = inspect.signature(cls.__init__).parameters
    allowed = (set(params) - {"self", "env", "_init_setup_model"}) | set(ZOO_NOISE_KEYS)
    for key, value in kwargs.items():
        if key in RESERVED:
            raise ConfigError(f"hyperparameter {key!r} is set by agents train: {RESERVED[key]}")
        if key == "policy":
            if value != "MlpPolicy":
                raise ConfigError(f"policy={value!r}: the envs' observations are vectors; use MlpPolicy")
            continue
        if key == "policy_kwargs":
            _check_policy_kwargs(value)
            continue
        if key == "train_freq":
            _check_train_freq(value)
            continue
        if key not in allowed:
            close = difflib.get_close_matches(key, sorted(allowed | set(RUN_KEYS)), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ConfigError(f"hyperparameter {key!r} is not a {cls.__name__} argument nor a run setting{hint}")
        if key in ZOO_NOISE_KEYS:
            ok = value in ("normal", "ornstein-uhlenbeck") if key == "noise_type" else isinstance(value, (int, float))
            if not ok:
                raise ConfigError(
                    f"{key}={value!r}: noise_type is 'normal' or 'ornstein-uhlenbeck', noise_std a number"
                )
            continue
        default = params[key].default
        numeric = isinstance(default, (int, float)) and not isinstance(default, bool)
        if numeric or key == "learning_rate" or key in FLOAT_RANGES:
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigError(f"hyperparameter {key}={value!r} must be a finite number")
            if isinstance(default, int) and key not in FLOAT_RANGES:
                _check_int(key, value)
            _check_range(key, value)
        if isinstance(default, bool) and not isinstance(value, bool):
            raise ConfigError(f"hyperparameter {key}={value!r} must be true or false")
        if key.endswith("_kwargs") and value is not None and not isinstance(value, dict):
            raise ConfigError(f"hyperparameter {key}={value!r} must be a mapping")


def check_buildable(algo: str, kwargs: dict[str, Any], make_kwargs: Any) -> None:
    """Build the model once on one env (with a small replay buffer): SB3's own refusals of a
    value (an unknown ``replay_buffer_kwargs`` key, a batch larger than a rollout, …) come
    here as a :class:`ConfigError`, before any run folder exists."""
    from presliding_env.envs.axis_env import PreslidingAxisEnv

    probe = make_kwargs(dict(kwargs))
    if "buffer_size" in probe:
        probe["buffer_size"] = min(int(probe["buffer_size"]), 1000)
    env = PreslidingAxisEnv()
    try:
        algo_class(algo)(env=env, device="cpu", **probe)
    except Exception as exc:  # SB3 raises TypeError, ValueError, AssertionError for bad values
        raise ConfigError(
            f"--hyperparams: {algo_class(algo).__name__} refuses them ({type(exc).__name__}: {exc})"
        ) from None
    finally:
        env.close()
