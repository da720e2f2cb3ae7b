"""Saving and loading trained agents: model zip + VecNormalize statistics + config.json.

A run or zoo directory holds ``model.zip`` (or ``best_model.zip``), ``vecnormalize.npz``
(if observations were normalized) and ``config.json`` (algo, env id, env kwargs, the exact
hyperparameters, package versions, the command).  :func:`load_agent` turns it into an object
with SB3's ``predict`` that :func:`presliding_env.benchmark.evaluate` accepts.  Loading runs
no code from the files (:mod:`agents.safe_io`); a pickled ``vecnormalize.pkl`` of an older
release is refused, and ``python -m agents convert RUN`` converts it once you trust it.
"""

from __future__ import annotations

import json
import platform
import sys
from pathlib import Path
from typing import Any

import numpy as np

from .config import ALGOS, algo_class

CONFIG_FILE = "config.json"
VECNORM_FILE = "vecnormalize.npz"
LEGACY_VECNORM = "vecnormalize.pkl"
MODEL_FILES = ("model.zip", "best_model.zip")
# env kwargs that shape what the policy sees and does; randomization and episode length do not
POLICY_ENV_KEYS = (
    "base_controller",
    "max_residual_nm",
    "privileged",
    "symlog_obs",
    "preview_steps",
    "friction",
    "axis",
    "backlash_mm",
    "noise_std_mm",
    "quantize",
)


CONTROLLER_KIND = "controller"  # config.json "kind" of a searched controller (agents.policy_search)


class AgentLoadError(ValueError):
    """A model path that is missing, incomplete or incompatible (message says which)."""


def package_versions() -> dict[str, str]:
    """What a run was made with: Python, the packages that shape a run (cmaes: a policy search's
    CMA-ES, whose numpy linear algebra rounds by CPU) and the CPU model."""
    from presliding_env.fingerprint import cpu_model
    from presliding_env.fingerprint import package_versions as installed

    names = ("presliding-env", "numpy", "numba", "gymnasium", "stable-baselines3", "sb3-contrib", "torch", "cmaes")
    return {"python": platform.python_version(), **installed(names), "cpu": cpu_model()}


def write_config(run_dir: Path, info: dict[str, Any]) -> None:
    data = {**info, "versions": package_versions(), "command": " ".join(sys.argv)}
    (run_dir / CONFIG_FILE).write_text(json.dumps(data, indent=2, default=str))


NUMERICS = ("exact", "torch")


class FrozenPolicy:
    """A model's deterministic policy with frozen observation normalization: what
    :func:`presliding_env.benchmark.evaluate` runs (``predict``, ``normalize_obs``, ``env_kwargs``).

    ``numerics="exact"`` (default) computes actions with :class:`agents.exact_policy.ExactPolicy`
    (float64, the same bits on every CPU; weights copied now); a network it cannot express
    falls back to SB3's float32 ``predict`` with a warning.  ``numerics="torch"`` always runs
    SB3's ``predict`` (results may differ in the last bits between CPUs).  :attr:`numerics`
    says which one runs: ``"float64-exact"`` or ``"torch-float32"``.  When torch runs the policy,
    ``torch_threads`` (default 1; None leaves torch's setting) sets torch's thread count: for these
    small networks one thread is much faster than torch's default pool.
    """

    def __init__(
        self,
        model: Any,
        normalizer: Any,
        env_kwargs: dict[str, Any],
        name: str,
        numerics: str = "exact",
        torch_threads: int | None = 1,
    ) -> None:
        if numerics not in NUMERICS:
            raise ValueError(f"numerics={numerics!r} is unknown; choose one of {', '.join(map(repr, NUMERICS))}")
        self.model = model
        self.normalizer = normalizer
        self.env_kwargs = env_kwargs
        self.name = name
        self._exact: Any = None
        self.numerics = "torch-float32"
        if numerics == "exact":
            from .exact_policy import ExactPolicy, UnsupportedPolicy

            try:
                self._exact = ExactPolicy(model.policy)
                self.numerics = ExactPolicy.numerics
            except UnsupportedPolicy as exc:
                import warnings

                warnings.warn(
                    f"{name}: {exc}; running SB3's float32 predict, whose results may differ between CPUs",
                    stacklevel=2,
                )
        if self._exact is None and torch_threads is not None:
            import torch

            torch.set_num_threads(torch_threads)  # small nets: one thread was 23x faster to evaluate on 2 cores

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        if self.normalizer is None:
            return obs
        return np.asarray(self.normalizer.normalize_obs(obs))

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        if self._exact is not None and deterministic:
            return self._exact.predict(obs, state)
        return self.model.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)


class Agent(FrozenPolicy):
    """A trained residual policy loaded from a run or zoo directory, with its config."""

    model_file: Path | None = None  # the zip it was loaded from (load_agent sets it)

    def __init__(
        self,
        model: Any,
        normalizer: Any,
        config: dict[str, Any],
        name: str,
        numerics: str = "exact",
        torch_threads: int | None = 1,
    ) -> None:
        self.config = config
        self.env_id = config["env_id"]
        kwargs = policy_env_kwargs(self.env_id, config.get("env_kwargs", {}))
        super().__init__(model, normalizer, kwargs, name, numerics, torch_threads)


class ControllerAgent:
    """A controller found by policy search (``agents search``), loaded from its run or zoo folder:
    what :func:`presliding_env.benchmark.evaluate` runs is :attr:`controller`, in the same numba
    batch as the reference controllers (float64 kernels: the same bits on every CPU)."""

    numerics = "float64-exact"

    def __init__(self, controller: Any, config: dict[str, Any], name: str, model_file: Path) -> None:
        self.controller = controller
        self.config = config
        self.name = name
        self.model_file = model_file  # the config.json it was loaded from


def _load_controller_agent(cfg_file: Path, config: dict[str, Any], name: str | None, env_id: str | None):
    from presliding_env.control import make_controller

    if env_id is not None:
        raise AgentLoadError(f"{cfg_file.parent} is a searched controller, not a model trained on {env_id}")
    try:
        controller = make_controller(config["controller"])
    except (KeyError, TypeError, ValueError) as exc:
        raise AgentLoadError(f"{cfg_file}: not a valid controller ({type(exc).__name__}: {exc})") from None
    return ControllerAgent(controller, config, name or cfg_file.parent.name, cfg_file)


def policy_env_kwargs(env_id: str, env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """The env settings a policy's observation and action depend on (:data:`POLICY_ENV_KEYS`),
    from the id's registered defaults and the run's ``env_kwargs`` over them."""
    merged = {**_registered_kwargs(env_id), **env_kwargs}
    return {k: v for k, v in merged.items() if k in POLICY_ENV_KEYS}


def _registered_kwargs(env_id: str) -> dict[str, Any]:
    import gymnasium as gym

    import presliding_env  # noqa: F401

    key = env_id.split(":", 1)[-1]
    if key not in gym.registry:
        raise AgentLoadError(f"env id {env_id!r} in the model's config is not registered by presliding_env")
    return dict(gym.spec(key).kwargs)


def _is_checkpoint(folder: Path) -> bool:
    return folder.parent.name == "checkpoints" and folder.name.isdigit()


def find_model_file(path: Path, prefer_best: bool = True) -> Path:
    """The model a path names: a zip; a run or zoo folder's best_model.zip / model.zip (or, for a
    run stopped before either was written, its newest checkpoint that verifies); a checkpoint folder's
    model.zip."""
    from .checkpoints import find_checkpoints, verify

    if path.is_file():
        return path
    if not path.exists():
        raise AgentLoadError(f"model path {path} does not exist")
    if _is_checkpoint(path):
        why = verify(path)
        if why is not None:
            raise AgentLoadError(f"checkpoint {path} cannot be used: {why}")
        return path / "model.zip"
    names = MODEL_FILES[::-1] if prefer_best else MODEL_FILES
    for name in names:
        if (path / name).exists():
            return path / name
    skipped = []
    for ck in find_checkpoints(path):
        why = verify(ck.folder)
        if why is None:
            return ck.model
        skipped.append(f"{ck.folder.name}: {why}")
    found = f"; checkpoints skipped: {'; '.join(skipped)}" if skipped else ""
    raise AgentLoadError(f"{path} holds no model yet (no model.zip, best_model.zip or usable checkpoint{found})")


def load_agent(
    path: str | Path,
    name: str | None = None,
    env_id: str | None = None,
    prefer_best: bool = True,
    numerics: str = "exact",
    torch_threads: int | None = 1,
) -> Agent | ControllerAgent:
    """Load a run or zoo directory (or a model zip next to its config.json) as an :class:`Agent`,
    or a searched controller's folder (config.json of kind "controller") as a :class:`ControllerAgent`.

    ``env_id``, if given, must match the env the model was trained on.  ``numerics``: how
    actions are computed (:class:`FrozenPolicy`): ``"exact"`` (float64, the same on every
    CPU) or ``"torch"`` (SB3's float32 ``predict``, run with ``torch_threads`` threads).
    """
    if numerics not in NUMERICS:
        raise AgentLoadError(f"numerics={numerics!r} is unknown; choose one of {', '.join(map(repr, NUMERICS))}")
    path = Path(path)
    if path.is_dir() and (path / CONFIG_FILE).exists():
        config = _read_config(path / CONFIG_FILE)
        if config.get("kind") == CONTROLLER_KIND:
            return _load_controller_agent(path / CONFIG_FILE, config, name, env_id)
    model_file = find_model_file(path, prefer_best)
    in_checkpoint = _is_checkpoint(model_file.parent)
    run_dir = model_file.parent.parent.parent if in_checkpoint else model_file.parent
    cfg_file = run_dir / CONFIG_FILE
    if not cfg_file.exists():
        raise AgentLoadError(f"{run_dir} has no {CONFIG_FILE}; it is not a presliding-env agent directory")
    config = _read_config(cfg_file)
    try:
        algo = config["algo"]
        trained_on = config["env_id"]
        if not isinstance(algo, str) or not isinstance(trained_on, str):
            raise TypeError("algo and env_id must be strings")
    except (KeyError, TypeError) as exc:
        raise AgentLoadError(f"{cfg_file} is not a valid agent config ({type(exc).__name__}: {exc})") from None
    if algo not in ALGOS:
        raise AgentLoadError(f"{cfg_file}: algo {algo!r} is not one of {', '.join(ALGOS)}")
    if env_id is not None and env_id.split(":", 1)[-1] != trained_on.split(":", 1)[-1]:
        raise AgentLoadError(f"model {model_file} was trained on {trained_on}, not on {env_id}")
    from presliding_env.envs.axis_env import PreslidingAxisEnv

    from .safe_io import ObsNormalizer, UnsafeFileError, load_model, serialized_keys

    env_kwargs = {**_registered_kwargs(trained_on), **(config.get("env_kwargs") or {})}
    env = PreslidingAxisEnv(**{k: v for k, v in env_kwargs.items() if k in POLICY_ENV_KEYS})
    hyperparams = config.get("hyperparams") or {}
    try:
        serialized_keys(model_file)  # a readable SB3 zip at all?
        model = load_model(
            algo_class(algo), model_file, hyperparams, env.observation_space, env.action_space, device="cpu"
        )
    except UnsafeFileError as exc:
        raise AgentLoadError(f"cannot load {model_file} as a {algo.upper()} model: {exc}") from None
    except Exception as exc:  # SB3 raises many kinds for a broken zip or mismatched spaces
        raise AgentLoadError(
            f"cannot load {model_file} as a {algo.upper()} model: {type(exc).__name__}: {exc}"
        ) from None
    _check_spaces(model, env, model_file)
    normalizer = None
    prefix = "best_" if model_file.name.startswith("best_") and (run_dir / ("best_" + VECNORM_FILE)).exists() else ""
    vn_file = model_file.parent / VECNORM_FILE if in_checkpoint else run_dir / (prefix + VECNORM_FILE)
    if config.get("normalize", False):
        if not vn_file.exists():
            if (run_dir / (prefix + LEGACY_VECNORM)).exists():
                raise AgentLoadError(
                    f"{run_dir / (prefix + LEGACY_VECNORM)} is a pickle, which runs code when loaded; this "
                    f"version reads {VECNORM_FILE} only. If you trust the file: python -m agents convert {run_dir}"
                )
            raise AgentLoadError(f"{vn_file.parent} lacks {VECNORM_FILE}, which this model was trained with")
        try:
            normalizer = ObsNormalizer.load(vn_file)
        except UnsafeFileError as exc:
            raise AgentLoadError(str(exc)) from None
        if normalizer.mean.shape != env.observation_space.shape:
            raise AgentLoadError(
                f"{vn_file}: statistics of {normalizer.mean.shape} observations, "
                f"the env gives {env.observation_space.shape}"
            )
    label = name or (f"{run_dir.name}@{model_file.parent.name}" if in_checkpoint else run_dir.name)
    agent = Agent(model, normalizer, config, label, numerics, torch_threads)
    agent.model_file = model_file
    return agent


def _read_config(cfg_file: Path) -> dict[str, Any]:
    try:
        config = json.loads(cfg_file.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise AgentLoadError(f"{cfg_file} is not a valid agent config ({type(exc).__name__}: {exc})") from None
    if not isinstance(config, dict):
        raise AgentLoadError(f"{cfg_file} is not a valid agent config (a JSON object is expected)")
    return config


def _check_spaces(model: Any, env: Any, model_file: Path) -> None:
    if model.policy.observation_space.shape != env.observation_space.shape:
        raise AgentLoadError(
            f"{model_file}: model observations have shape {model.policy.observation_space.shape}, "
            f"the env gives {env.observation_space.shape} (different observation options or package version)"
        )


def convert_legacy_vecnormalize(run_dir: Path) -> list[Path]:
    """Unpickle a run's ``*vecnormalize.pkl`` (trusted by the caller) into ``*vecnormalize.npz``."""
    import pickle

    from .safe_io import save_vecnormalize

    written = []
    for pkl in sorted(Path(run_dir).glob("*" + LEGACY_VECNORM)):
        try:
            with pkl.open("rb") as fh:
                vec_norm = pickle.load(fh)  # the one deliberate unpickling: the user vouched for the file
        except (pickle.UnpicklingError, EOFError, AttributeError, ImportError, IndexError, TypeError) as exc:
            raise AgentLoadError(f"{pkl} is not a readable VecNormalize pickle ({type(exc).__name__}: {exc})") from None
        dest = pkl.with_name(pkl.name.replace(LEGACY_VECNORM, VECNORM_FILE))
        save_vecnormalize(vec_norm, dest)
        written.append(dest)
    if not written:
        raise AgentLoadError(f"{run_dir} holds no {LEGACY_VECNORM} to convert")
    return written
