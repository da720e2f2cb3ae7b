"""The one numba decorator every scalar kernel uses, and the package-wide cache key.

``kernel`` = ``njit(cache=True, _nrt=False, error_model="numpy")`` (``cache`` as
:func:`choose_cache` finds a writable folder).  The kernels take flat float64 arrays and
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
import tempfile
import warnings
from pathlib import Path
from typing import Any

from numba import njit
from numba.core import caching
from numba.core import config as numba_config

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


def _writable(path: Path) -> bool:
    """Whether numba could keep cache files in ``path`` (made if missing)."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
        return True
    except OSError:
        return False


def choose_cache(package_dir: Path = PACKAGE_DIR) -> bool:
    """Where compiled kernels are cached; False if nowhere (then every process compiles).

    1. next to the sources (``__pycache__`` of each package folder), numba's default;
    2. else ``NUMBA_CACHE_DIR`` if set and writable;
    3. else ``<tempdir>/presliding-env-numba-<user>``, with one warning;
    4. else no cache, with one warning.
    """
    folders = [package_dir, *(p for p in package_dir.iterdir() if (p / "__init__.py").exists())]
    if all(_writable(p / "__pycache__") for p in folders):
        return True
    if numba_config.CACHE_DIR and _writable(Path(numba_config.CACHE_DIR)):  # type: ignore[attr-defined]
        return True
    user = str(os.getuid()) if hasattr(os, "getuid") else os.environ.get("USERNAME", "user")
    fallback = Path(tempfile.gettempdir()) / f"presliding-env-numba-{user}"
    if _writable(fallback):
        numba_config.CACHE_DIR = str(fallback)  # type: ignore[attr-defined]
        warnings.warn(
            f"presliding_env: the package folder is read-only and NUMBA_CACHE_DIR is unset or unwritable; "
            f"compiled kernels are cached in {fallback} (set NUMBA_CACHE_DIR to choose)",
            RuntimeWarning,
            stacklevel=2,
        )
        return True
    warnings.warn(
        "presliding_env: no writable folder for numba's cache (package folder, NUMBA_CACHE_DIR, temp dir); "
        "kernels are compiled anew in every process",
        RuntimeWarning,
        stacklevel=2,
    )
    return False


CACHE = choose_cache()
_OPTIONS: dict[str, Any] = {"cache": CACHE, "_nrt": False, "error_model": "numpy"}
kernel = njit(**_OPTIONS)
parallel_kernel = njit(cache=CACHE, parallel=True)  # kernels with prange (they allocate nothing either)
