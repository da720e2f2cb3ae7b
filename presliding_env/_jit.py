"""The one numba decorator every scalar kernel uses, and the package-wide cache key.

``kernel`` = ``njit(cache=True, _nrt=False, error_model="numpy")``.  The kernels take flat float64 arrays and
scalars and never allocate, so they need no reference counting; compiled with numba's
runtime (the default), every call between kernels in different modules atomically
increments and decrements the arrays' reference counts: with it the default closed-loop
step took 2.7× as long (4.8 µs instead of 1.8 µs, ``bench/bench_simulator.py``).
``error_model="numpy"`` drops the zero-divisor check on every float division (inputs are
validated before they reach a kernel).  Kernels that allocate or use ``prange`` keep plain
``njit``.

**Cache key.**  numba keys a cached kernel on its own source file only, but a kernel inlines
the slot constants of ``layout.py`` and the kernels it calls from other modules: after a
``git pull`` or branch switch that edits only those, numba would keep running the old
machine code.  Every kernel of this package is therefore keyed on one hash of the source of
all the package's modules (:data:`SOURCE_STAMP`): any edit anywhere recompiles every
kernel once, and nothing stale is ever loaded.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Any

from numba import njit
from numba.core import caching

PACKAGE_DIR = Path(__file__).resolve().parent


def source_stamp(package_dir: Path = PACKAGE_DIR) -> str:
    """SHA-256 over the relative path and bytes of every ``.py`` file of the package."""
    digest = hashlib.sha256()
    for path in sorted(package_dir.rglob("*.py")):
        digest.update(str(path.relative_to(package_dir)).encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


SOURCE_STAMP = source_stamp()


def _package_locator(base: type) -> type:
    """``base`` restricted to this package's files, stamped with :data:`SOURCE_STAMP`."""

    class PackageLocator(base):  # type: ignore[misc, valid-type]
        def get_source_stamp(self) -> Any:
            return SOURCE_STAMP

        @classmethod
        def from_function(cls, py_func: Any, py_file: str) -> Any:
            if not os.path.abspath(py_file).startswith(str(PACKAGE_DIR) + os.sep):
                return None
            return super().from_function(py_func, py_file)

    PackageLocator.__name__ = PackageLocator.__qualname__ = f"Package{base.__name__.lstrip('_')}"
    return PackageLocator


def _install_locators() -> None:
    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl  # type: ignore[attr-defined]
    classes = impl._locator_classes
    if any(getattr(c, "_presliding_env", False) for c in classes):
        return
    ours = []
    for base in list(classes):
        if "IPython" in base.__name__ or "Zip" in base.__name__:
            continue
        loc = _package_locator(base)
        loc._presliding_env = True  # type: ignore[attr-defined]
        ours.append(loc)
    classes[:0] = ours


_install_locators()

_OPTIONS: dict[str, Any] = {"cache": True, "_nrt": False, "error_model": "numpy"}
kernel = njit(**_OPTIONS)
