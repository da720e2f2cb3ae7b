"""CMA-ES (the ``cmaes`` package) whose candidates are the same on any CPU.

``cmaes.CMA`` draws a candidate as m + σ·B·D·z, with B and D from ``numpy.linalg.eigh`` of the
covariance C.  Where eigenvalues repeat (after the first generation 3 of 15 do: the update has
rank 12, one per candidate) any rotation of that eigenspace is an eigenbasis, and which one
``eigh`` returns differs between OpenBLAS's CPU kernels by O(1), so the same search takes
another path on another CPU.  :func:`portable_cma_class` draws m + σ·B·D·Bᵀ·z instead: the same
N(m, σ²C), but B·D·Bᵀ = C^½ is the same whichever eigenbasis is returned.  What is left between
kernels is last-bit rounding (at most 9e-15 measured), which :func:`snap` rounds away.
Used by the policy search (``agents.policy_search``); the limit's refinement
(:mod:`presliding_env.oracle`) keeps the library's own sampling, with which its stored plans were
made (docs/reproducibility.md, "What can still differ").  Needs the ``limit`` extra (cmaes).
"""

from __future__ import annotations

from typing import Any

import numpy as np

GRID = 2.0**-24  # candidates are rounded to this absolute grid (about 6e-8)


def cma_class() -> Any:
    """``cmaes.CMA``, or an ImportError naming the extra that installs it."""
    try:
        from cmaes import CMA
    except ImportError as exc:
        raise ImportError(f"CMA-ES needs cmaes: pip install -e '.[limit]' ({exc})") from None
    return CMA


def portable_cma_class() -> Any:
    """``cmaes.CMA`` drawing each candidate through the symmetric square root of its
    covariance (the module's docstring says why).  Overrides the library's ``_sample_solution``
    (cmaes 0.11 to 0.13 keep its names; another version without them is refused)."""
    CMA = cma_class()
    needed = ("_sample_solution", "_eigen_decomposition")
    if not all(hasattr(CMA, name) for name in needed):
        raise ImportError(f"this cmaes has no {' or '.join(needed)}: the portable CMA-ES needs cmaes>=0.11,<1")

    class PortableCMA(CMA):  # type: ignore[misc, valid-type]
        def _sample_solution(self) -> np.ndarray:
            B, D = self._eigen_decomposition()
            z = self._rng.randn(self._n_dim)
            return self._mean + self._sigma * (B @ (D * (B.T @ z)))

    return PortableCMA


def snap(x: np.ndarray, grid: float = GRID) -> np.ndarray:
    """``x`` rounded to ``grid``: two machines whose arithmetic differs in the last bits land on
    the same point unless one sits within that much of a rounding boundary (odds about 1e-7 per
    coordinate at the measured 9e-15)."""
    return np.round(np.asarray(x, dtype=np.float64) / grid) * grid
