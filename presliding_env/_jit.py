"""The one numba decorator every scalar kernel uses.

``kernel`` = ``njit(cache=True, _nrt=False, error_model="numpy")``.  The kernels take flat float64 arrays and
scalars and never allocate, so they need no reference counting; compiled with numba's
runtime (the default), every call between kernels in different modules atomically
increments and decrements the arrays' reference counts: with it the default closed-loop
step took 2.7× as long (4.8 µs instead of 1.8 µs, ``bench/bench_simulator.py``).
``error_model="numpy"`` drops the zero-divisor check on every float division (inputs are
validated before they reach a kernel).  Kernels that allocate or use ``prange`` keep plain
``njit``.
"""

from __future__ import annotations

from typing import Any

from numba import njit

_OPTIONS: dict[str, Any] = {"cache": True, "_nrt": False, "error_model": "numpy"}
kernel = njit(**_OPTIONS)
