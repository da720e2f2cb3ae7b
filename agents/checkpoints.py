"""Crash-safe training checkpoints.

A checkpoint is a folder ``checkpoints/<steps>/`` holding ``model.zip``, ``vecnormalize.npz``
(with observation normalization) and ``replay_buffer.npz`` (off-policy algorithms), and
``COMPLETE``: a JSON list of those files with their sizes and SHA-256, written last.  The
folder is written as ``checkpoints/.partial-<steps>/``, every file fsynced, and renamed into
place only when complete, so a process killed mid-save leaves the earlier checkpoints
intact.  :func:`find_checkpoints` lists the complete ones, newest first; a resume takes the
newest that verifies *and* loads, and says which it took and why it skipped any other.
Only the newest ``keep`` checkpoints are kept.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from .safe_io import VECNORM_NPZ, fsync_dir, save_replay_buffer, save_vecnormalize

MARKER = "COMPLETE"
MODEL = "model.zip"
REPLAY = "replay_buffer.npz"


@dataclass
class Checkpoint:
    steps: int
    folder: Path

    @property
    def model(self) -> Path:
        return self.folder / MODEL

    @property
    def vecnormalize(self) -> Path | None:
        path = self.folder / VECNORM_NPZ
        return path if path.exists() else None

    @property
    def replay_buffer(self) -> Path | None:
        path = self.folder / REPLAY
        return path if path.exists() else None


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def write_checkpoint(model: Any, ck_dir: Path, steps: int, with_replay_buffer: bool) -> Checkpoint:
    """Save model, VecNormalize statistics and (optionally) the replay buffer atomically."""
    ck_dir.mkdir(parents=True, exist_ok=True)
    final = ck_dir / str(steps)
    partial = ck_dir / f".partial-{steps}"
    shutil.rmtree(partial, ignore_errors=True)
    partial.mkdir()
    model.save(partial / MODEL)
    vec_norm = model.get_vec_normalize_env()
    if vec_norm is not None:
        save_vecnormalize(vec_norm, partial / VECNORM_NPZ)
    if with_replay_buffer and getattr(model, "replay_buffer", None) is not None:
        save_replay_buffer(model.replay_buffer, partial / REPLAY)
    files = {}
    for f in sorted(partial.iterdir()):
        with f.open("rb+") as fh:
            os.fsync(fh.fileno())
        files[f.name] = {"bytes": f.stat().st_size, "sha256": _sha256(f)}
    marker = partial / MARKER
    marker.write_text(json.dumps({"steps": steps, "files": files}, indent=1))
    with marker.open("rb+") as fh:
        os.fsync(fh.fileno())
    fsync_dir(partial)
    if final.exists():
        shutil.rmtree(final)
    os.replace(partial, final)
    fsync_dir(ck_dir)
    return Checkpoint(steps, final)


def verify(folder: Path) -> str | None:
    """None if the checkpoint's files match its COMPLETE list, else why not."""
    marker = folder / MARKER
    if not marker.exists():
        return "no COMPLETE marker (killed while saving)"
    try:
        listed = json.loads(marker.read_text())["files"]
        if not isinstance(listed, dict) or not all(
            isinstance(name, str) and isinstance(meta, dict) and isinstance(meta.get("bytes"), int)
            and isinstance(meta.get("sha256"), str)
            for name, meta in listed.items()
        ):  # fmt: skip
            raise TypeError("files must map names to {bytes, sha256}")
    except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError):
        return "damaged COMPLETE marker"
    for name, meta in listed.items():
        f = folder / name
        if Path(name).name != name:
            return f"COMPLETE lists {name!r}, which is not a file of the checkpoint"
        if not f.is_file():
            return f"{name} is missing"
        if f.stat().st_size != meta["bytes"] or _sha256(f) != meta["sha256"]:
            return f"{name} does not match its checksum (damaged or truncated)"
    if MODEL not in listed:
        return f"{MODEL} is not listed"
    return None


def find_checkpoints(run_dir: Path) -> list[Checkpoint]:
    """Checkpoint folders of a run, newest first (not yet verified)."""
    ck_dir = Path(run_dir) / "checkpoints"
    if not ck_dir.exists():
        return []
    found = [Checkpoint(int(f.name), f) for f in ck_dir.iterdir() if f.is_dir() and f.name.isdigit()]
    return sorted(found, key=lambda c: c.steps, reverse=True)


def prune(ck_dir: Path, keep: int) -> None:
    """Delete all but the newest ``keep`` checkpoints and any partial one."""
    for ck in find_checkpoints(ck_dir.parent)[keep:]:
        shutil.rmtree(ck.folder, ignore_errors=True)
    for f in ck_dir.glob(".partial-*"):
        shutil.rmtree(f, ignore_errors=True)


class AtomicCheckpointCallback(BaseCallback):
    """Every ``save_freq`` env steps: :func:`write_checkpoint`, then keep the newest ``keep``."""

    def __init__(self, run_dir: Path, save_freq: int, keep: int, with_replay_buffer: bool) -> None:
        super().__init__()
        self.ck_dir = Path(run_dir) / "checkpoints"
        self.save_freq = save_freq
        self.keep = keep
        self.with_replay_buffer = with_replay_buffer
        self._next = 0

    def _on_training_start(self) -> None:
        self._next = (self.num_timesteps // self.save_freq + 1) * self.save_freq

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next += self.save_freq
            self.save_now()
        return True

    def save_now(self) -> Checkpoint:
        ck = write_checkpoint(self.model, self.ck_dir, int(self.model.num_timesteps), self.with_replay_buffer)
        prune(self.ck_dir, self.keep)
        return ck


class StopOnSignal(BaseCallback):
    """Turns SIGINT / SIGTERM into a clean stop at the next env step (``signal_received``).

    A second Ctrl-C while stopping raises KeyboardInterrupt as usual.
    """

    def __init__(self) -> None:
        super().__init__()
        self.signal_received: int | None = None
        self._previous: dict[int, Any] = {}

    def _handler(self, signum: int, frame: Any) -> None:
        self.signal_received = signum
        signal.signal(signal.SIGINT, signal.default_int_handler)

    def install(self) -> None:
        """Take over SIGINT/SIGTERM (main thread only: a Ray Tune trial runs in a worker
        thread, and Tune itself stops it)."""
        if threading.current_thread() is not threading.main_thread():
            return
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._previous[sig] = signal.signal(sig, self._handler)

    def restore(self) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    def _on_step(self) -> bool:
        return self.signal_received is None
