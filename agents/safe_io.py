"""File formats that hold data, never code: observation statistics, replay buffers, SB3 models.

* **Observation normalization** (``vecnormalize.npz``): the running mean, variance and count
  of VecNormalize and its clip/epsilon settings, as plain arrays.  :class:`ObsNormalizer`
  applies them (evaluation); :func:`restore_vecnormalize` puts them into a fresh VecNormalize
  (resumed training).
* **Replay buffer** (``replay_buffer.npz``): only the filled part of SB3's ``ReplayBuffer``
  arrays plus its position, so a checkpoint grows with the steps taken, not with the
  preallocated ``buffer_size``.
* **SB3 model zips**: their tensors are read by ``torch.load(weights_only=True)``; the
  cloudpickled entries of their ``data`` JSON (spaces, policy class, schedules, buffers of the
  last episode) are never deserialized: :func:`load_model` supplies each one from the config
  and the env instead, and refuses a zip with a serialized entry it does not know.

Every writer writes to a temporary name, fsyncs and renames, so a killed process leaves
either the old file or the complete new one.
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

VECNORM_NPZ = "vecnormalize.npz"


class UnsafeFileError(ValueError):
    """A file that is damaged, of an unknown format, or would execute code when loaded."""


# -- atomic writes ----------------------------------------------------------------------------
def fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_write(path: Path, write: Any) -> None:
    """Call ``write(tmp_path)``, fsync the file, rename it to ``path`` and fsync the folder."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    fsync_dir(path.parent)


def _save_npz(path: Path, arrays: dict[str, Any]) -> None:
    def write(tmp: Path) -> None:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)

    atomic_write(path, write)


def _load_npz(path: Path, what: str) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except FileNotFoundError:
        raise
    except Exception as exc:  # zipfile/ValueError/OSError for truncated or foreign files
        raise UnsafeFileError(f"{path} is not a readable {what} file ({type(exc).__name__}: {exc})") from None


# -- line logs (evaluations.jsonl) --------------------------------------------------------------
def read_jsonl(path: Path, required: tuple[str, ...] = ()) -> list[dict[str, Any]]:
    """The rows of a JSON-lines log; a damaged line (torn by a kill, edited, not an object with
    the ``required`` keys) is skipped with a warning that names the file and the line."""
    import warnings

    rows = []
    for i, line in enumerate(Path(path).read_text(errors="replace").splitlines(), 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
            if not isinstance(row, dict) or any(k not in row for k in required):
                raise ValueError(f"not an object with {', '.join(required)}")
        except ValueError as exc:
            warnings.warn(f"{path}:{i}: skipping a damaged line ({exc})", RuntimeWarning, stacklevel=2)
            continue
        rows.append(row)
    return rows


def append_jsonl(path: Path, row: dict[str, Any]) -> None:
    """Append one JSON line and fsync; a torn last line left by a kill is closed off first."""
    path = Path(path)
    text = json.dumps(row, default=float) + "\n"
    if path.exists() and path.stat().st_size:
        with open(path, "rb") as fh:
            fh.seek(-1, os.SEEK_END)
            if fh.read(1) != b"\n":
                text = "\n" + text
    with open(path, "a") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())


def write_jsonl(path: Path, rows: list[dict[str, Any]]) -> None:
    """Replace a JSON-lines log atomically."""

    def write(tmp: Path) -> None:
        tmp.write_text("".join(json.dumps(r, default=float) + "\n" for r in rows))

    atomic_write(Path(path), write)


# -- observation normalization -----------------------------------------------------------------
def save_vecnormalize(vec_norm: Any, path: Path) -> None:
    """The statistics of an SB3 VecNormalize (array observations) as ``.npz``."""
    rms = vec_norm.obs_rms
    _save_npz(
        path,
        {
            "obs_mean": np.asarray(rms.mean, dtype=np.float64),
            "obs_var": np.asarray(rms.var, dtype=np.float64),
            "obs_count": np.float64(rms.count),
            "ret_mean": np.float64(vec_norm.ret_rms.mean),
            "ret_var": np.float64(vec_norm.ret_rms.var),
            "ret_count": np.float64(vec_norm.ret_rms.count),
            "clip_obs": np.float64(vec_norm.clip_obs),
            "clip_reward": np.float64(vec_norm.clip_reward),
            "gamma": np.float64(vec_norm.gamma),
            "epsilon": np.float64(vec_norm.epsilon),
            "norm_obs": np.bool_(vec_norm.norm_obs),
            "norm_reward": np.bool_(vec_norm.norm_reward),
        },
    )


REQUIRED_VECNORM = ("obs_mean", "obs_var", "obs_count", "clip_obs", "epsilon")


def load_vecnormalize_stats(path: Path) -> dict[str, np.ndarray]:
    stats = _load_npz(path, "observation-normalization")
    missing = [k for k in REQUIRED_VECNORM if k not in stats]
    if missing:
        raise UnsafeFileError(f"{path} lacks {missing}; it is not a presliding-env {VECNORM_NPZ}")
    mean, var = stats["obs_mean"], stats["obs_var"]
    if mean.shape != var.shape or mean.ndim != 1 or not (np.all(np.isfinite(mean)) and np.all(var >= 0)):
        raise UnsafeFileError(f"{path}: observation mean/variance are not finite vectors of one shape")
    return stats


class ObsNormalizer:
    """Frozen observation normalization: clip((obs − mean)/sqrt(var + ε), ±clip)."""

    def __init__(self, stats: dict[str, np.ndarray]) -> None:
        self.mean = stats["obs_mean"]
        self.std = np.sqrt(stats["obs_var"] + float(stats["epsilon"]))
        self.clip = float(stats["clip_obs"])

    @classmethod
    def load(cls, path: Path) -> ObsNormalizer:
        return cls(load_vecnormalize_stats(path))

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        return np.clip((np.asarray(obs) - self.mean) / self.std, -self.clip, self.clip).astype(np.float32)


def restore_vecnormalize(path: Path, venv: Any) -> Any:
    """A VecNormalize around ``venv`` with the statistics saved at ``path``."""
    from stable_baselines3.common.vec_env import VecNormalize

    s = load_vecnormalize_stats(path)
    vn: Any = VecNormalize(
        venv,
        norm_obs=bool(s.get("norm_obs", True)),
        norm_reward=bool(s.get("norm_reward", False)),
        clip_obs=float(s["clip_obs"]),
        clip_reward=float(s.get("clip_reward", 10.0)),
        gamma=float(s.get("gamma", 0.99)),
        epsilon=float(s["epsilon"]),
    )
    if vn.obs_rms.mean.shape != s["obs_mean"].shape:
        raise UnsafeFileError(
            f"{path}: statistics of {s['obs_mean'].shape} observations, env gives {vn.obs_rms.mean.shape}"
        )
    vn.obs_rms.mean, vn.obs_rms.var, vn.obs_rms.count = s["obs_mean"].copy(), s["obs_var"].copy(), float(s["obs_count"])
    if "ret_mean" in s:
        vn.ret_rms.mean, vn.ret_rms.var = float(s["ret_mean"]), float(s["ret_var"])
        vn.ret_rms.count = float(s["ret_count"])
    return vn


# -- replay buffer -----------------------------------------------------------------------------
BUFFER_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


def save_replay_buffer(buffer: Any, path: Path) -> None:
    """The filled rows of an SB3 ``ReplayBuffer`` (and its ring position) as ``.npz``."""
    from stable_baselines3.common.buffers import ReplayBuffer

    if type(buffer) is not ReplayBuffer:
        raise UnsafeFileError(f"replay buffer {type(buffer).__name__} is not supported (SB3 ReplayBuffer only)")
    n = buffer.buffer_size if buffer.full else buffer.pos
    arrays = {k: getattr(buffer, k)[:n] for k in BUFFER_ARRAYS if getattr(buffer, k, None) is not None}
    arrays.update(pos=np.int64(buffer.pos), full=np.bool_(buffer.full), buffer_size=np.int64(buffer.buffer_size))
    _save_npz(path, arrays)


def load_replay_buffer(model: Any, path: Path) -> None:
    """Fill ``model.replay_buffer`` (allocated by the model) from :func:`save_replay_buffer`'s file."""
    data = _load_npz(path, "replay-buffer")
    buf = model.replay_buffer
    if "buffer_size" not in data or int(data["buffer_size"]) != buf.buffer_size:
        raise UnsafeFileError(f"{path}: saved for another buffer_size than the model's {buf.buffer_size}")
    for k in BUFFER_ARRAYS:
        target = getattr(buf, k, None)
        if target is None:
            continue
        if k not in data:
            raise UnsafeFileError(f"{path} lacks {k!r}")
        rows = data[k]
        if rows.shape[1:] != target.shape[1:] or rows.shape[0] > target.shape[0]:
            raise UnsafeFileError(f"{path}: {k} has shape {rows.shape}, the model's buffer {target.shape}")
        target[: rows.shape[0]] = rows
    buf.pos, buf.full = int(data["pos"]), bool(data["full"])


# -- SB3 model zips ------------------------------------------------------------------------------
MAX_ZIP_MEMBER_BYTES = 1 << 30  # 1 GiB unpacked per member (a policy of this package is < 10 MB)
MAX_ZIP_DATA_BYTES = 64 << 20  # the ``data`` JSON: 64 MiB unpacked


def check_zip_sizes(model_file: Path) -> None:
    """Refuse a zip whose members would unpack past the limits (a zip bomb) before reading any."""
    try:
        with zipfile.ZipFile(model_file) as zf:
            infos = zf.infolist()
    except (zipfile.BadZipFile, OSError) as exc:
        raise UnsafeFileError(f"{model_file} is not an SB3 model zip ({type(exc).__name__}: {exc})") from None
    for info in infos:
        limit = MAX_ZIP_DATA_BYTES if info.filename == "data" else MAX_ZIP_MEMBER_BYTES
        if info.file_size > limit:
            raise UnsafeFileError(
                f"{model_file}: {info.filename} unpacks to {info.file_size:,} bytes; the limit is {limit:,}"
            )
    if sum(i.file_size for i in infos) > MAX_ZIP_MEMBER_BYTES:
        raise UnsafeFileError(f"{model_file} unpacks to more than {MAX_ZIP_MEMBER_BYTES:,} bytes in all")


def serialized_keys(model_file: Path) -> list[str]:
    """Keys of the zip's ``data`` JSON that SB3 would cloudpickle-load."""
    check_zip_sizes(model_file)
    try:
        with zipfile.ZipFile(model_file) as zf:
            data = json.loads(zf.read("data").decode())
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, UnicodeDecodeError, OSError) as exc:
        raise UnsafeFileError(f"{model_file} is not an SB3 model zip ({type(exc).__name__}: {exc})") from None
    return [k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v]


def custom_objects_for(
    cls: Any, hyperparams: dict[str, Any], observation_space: Any, action_space: Any
) -> dict[str, Any]:
    """Safe replacements for every entry SB3 serializes, rebuilt from the config and the env."""
    from stable_baselines3.common.buffers import ReplayBuffer, RolloutBuffer

    policy = hyperparams.get("policy", "MlpPolicy")
    if not isinstance(policy, str) or policy not in cls.policy_aliases:
        raise UnsafeFileError(f"policy {policy!r} is not one of {cls.__name__}'s {sorted(cls.policy_aliases)}")
    out: dict[str, Any] = {
        "policy_class": cls.policy_aliases[policy],
        "observation_space": observation_space,
        "action_space": action_space,
        "_last_obs": None,
        "_last_episode_starts": None,
        "_last_original_obs": None,
        "ep_info_buffer": None,
        "ep_success_buffer": None,
        "lr_schedule": None,  # rebuilt from learning_rate by _setup_model
        "replay_buffer_class": ReplayBuffer,
        "rollout_buffer_class": RolloutBuffer,
        "train_freq": hyperparams.get("train_freq", 1),  # converted to TrainFreq by _setup_model
        "clip_range": hyperparams.get("clip_range", 0.2),  # a float; PPO wraps it in a schedule
        "clip_range_vf": hyperparams.get("clip_range_vf"),
        "action_noise": None,
    }
    lr = hyperparams.get("learning_rate", 3e-4)
    if isinstance(lr, (int, float)):
        out["learning_rate"] = float(lr)
    return out


def load_model(
    cls: Any, model_file: Path, hyperparams: dict[str, Any], observation_space: Any, action_space: Any, **kw: Any
) -> Any:
    """``cls.load`` without deserializing any pickled object (see the module docstring)."""
    safe = custom_objects_for(cls, hyperparams, observation_space, action_space)
    unknown = sorted(set(serialized_keys(model_file)) - set(safe))
    if unknown:
        raise UnsafeFileError(
            f"{model_file} holds serialized objects {unknown} that would run code when loaded; refusing"
        )
    return cls.load(model_file, custom_objects=safe, **kw)
