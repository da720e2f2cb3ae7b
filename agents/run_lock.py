"""One writer per run folder: an exclusive ``flock`` on ``<run>/.lock`` while a training runs.

The operating system releases the lock when the process ends, however it ends (an
exception, Ctrl-C, ``kill -9``), so a lock is never stale: a ``.lock`` file left behind is
free to take.  The file names the holder (pid, host, start time) for the message a second
writer gets.  Where ``fcntl`` does not exist (Windows) runs are not locked.
"""

from __future__ import annotations

import os
import socket
import time
from pathlib import Path
from typing import IO, Any

from .config import ConfigError

LOCK_FILE = ".lock"

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]


class RunFolderBusy(ConfigError):
    """Another process is training into the same run folder."""


class RunLock:
    """``with RunLock(folder):`` holds the folder's lock or raises :class:`RunFolderBusy`."""

    def __init__(self, folder: Path) -> None:
        self.path = Path(folder) / LOCK_FILE
        self._fh: IO[str] | None = None

    def acquire(self) -> RunLock:
        if fcntl is None:
            return self
        fh = open(self.path, "a+")
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.seek(0)
            holder = fh.read().strip() or "another process"
            fh.close()
            raise RunFolderBusy(
                f"{self.path.parent} is being written by a running training ({holder}); "
                "wait for it to end, or use another --out"
            ) from None
        fh.seek(0)
        fh.truncate()
        fh.write(f"pid {os.getpid()} on {socket.gethostname()} since {time.strftime('%Y-%m-%d %H:%M:%S')}\n")
        fh.flush()
        self._fh = fh
        return self

    def release(self) -> None:
        if self._fh is not None:
            fcntl.flock(self._fh.fileno(), fcntl.LOCK_UN)
            self._fh.close()
            self._fh = None

    def __enter__(self) -> RunLock:
        return self.acquire()

    def __exit__(self, *exc: Any) -> None:
        self.release()
