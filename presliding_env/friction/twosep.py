"""2SEP: two-state friction model with elasto-plasticity (Ruderman & Bertram 2013), the default.

Implemented equations ([rec] = reconstructed, see ``docs/physics.md``):

* presliding state z1 of the travel x, Masing-type with return-point memory [rec].  The
  virgin curve from the relaxed state is φ(x) = sgn(x)·Fc·(1 − exp(−K·|x|/Fc)); after a
  reversal at (x_r, z_r) the branch is Masing's doubled virgin curve::

      z1 = z_r + d·2Fc·(1 − exp(−K·|x − x_r|/(2Fc))),   d = sgn(ẋ)

  so ż1 = K·ẋ right after every reversal.  The reversal points form a stack: a branch that
  reaches the reversal point before its own start closes that inner loop, both points are
  wiped out, and z1 continues on the branch it left (Madelung's rules).  A branch off the
  virgin curve closes at the mirror point (−x_r, −z_r) and continues on the virgin curve.
  After a reversal from saturation this is the branch of the earlier release
  (ż1 = K·ẋ·(Fc − d·z1)/(Fc − d·z1r) with z1r = −d·Fc).

* total force, Dahl-type lag over travelled distance toward the Stribeck curve S (the paper's eq. 19
  with f = 0)::

      Ḟ = ż1 + (B·|ẋ|/|S(ẋ)|)·(S(ẋ) − F)

Both are integrated exactly for the displacement Δx of a step (velocity frozen), so the
update is stable for any step size::

      F⁺  = S + (F − S)·e^(−r) + Δz1·(1 − e^(−r))/r,   r = B·|Δx|/|S|

The memory holds :data:`~presliding_env.layout.PRESLIDING_MEMORY_DEPTH` reversal points; a
deeper nesting forgets the innermost loop held (its two points), so the branch from the new
point closes on the loop around it, with a force step no larger than the forgotten loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import detmath
from .._jit import kernel
from ..fields import documented, param
from ..layout import FT0, PRESLIDING_MEMORY_DEPTH, PRESLIDING_MEMORY_SLOTS
from .base import (
    ST_FORCE,
    ST_VEL,
    ContinuousForm,
    StribeckParams,
    param_slots,
    state_slots,
    stribeck_abs_ode,
    stribeck_slots,
)
from .stribeck import sign, stribeck_abs


@documented
@dataclass(frozen=True)
class TwoSEPParams(StribeckParams):
    """2SEP parameters (motor-torque equivalent units).

    {fields}
    """

    name: ClassVar[str] = "2sep"
    model_id: ClassVar[int] = 4
    state_fields: ClassVar[tuple[tuple[str, int], ...]] = (("memory", PRESLIDING_MEMORY_SLOTS),)
    k_nm_mm: float = param(20.0, "initial presliding stiffness ∂F/∂z", "Nm/mm", low=0.0, high=1e5, low_open=True)
    b_nm_mm: float = param(1.0, "weighting of the force lag time constant", "Nm/mm", low=0.0, high=1e5, low_open=True)

    def scaled(self, force_scale: float = 1.0, stiffness_scale: float = 1.0) -> TwoSEPParams:
        return self._force_scaled(force_scale, k_nm_mm=self.k_nm_mm * stiffness_scale)

    @property
    def presliding_stiffness(self) -> float:
        return self.k_nm_mm


PARAMS = TwoSEPParams
MODEL_ID = TwoSEPParams.model_id
_P = param_slots(TwoSEPParams)
P_FC, P_FS, P_VS, P_DELTA = stribeck_slots(TwoSEPParams)
P_K, P_B = _P["k_nm_mm"], _P["b_nm_mm"]
S_MEM = state_slots(TwoSEPParams)["memory"]

# presliding memory, relative to its first slot (the table's in the friction state, and the
# FFFO's two copies in the controller state)
M_Z1, M_DIR, M_X, M_N, M_STACK = 0, 1, 2, 3, 4  # z1 [Nm], branch direction, travel [mm], points
S_Z1 = S_MEM + M_Z1


@kernel
def _branch(x: float, xr: float, zr: float, d: float, fc: float, k: float) -> float:
    """Masing branch from the reversal point (xr, zr) in direction d, at travel x."""
    span = 2.0 * fc
    return zr + d * span * (1.0 - detmath.exp(-k * abs(x - xr) / span))


@kernel
def _virgin(x: float, fc: float, k: float) -> float:
    return math.copysign(fc * (1.0 - detmath.exp(-k * abs(x) / fc)), x)


@kernel
def _target(m, o: int, n: int):
    """Closure point of the current branch: the reversal point below the top, or the mirror
    of the first point for a branch off the virgin curve."""
    if n >= 2:
        j = o + M_STACK + 2 * (n - 2)
        return m[j], m[j + 1]
    return -m[o + M_STACK], -m[o + M_STACK + 1]


@kernel
def memory_reverse(m, o: int, d: float) -> None:
    """Motion continues in direction d: at a reversal push the point the new branch starts at."""
    if m[o + M_DIR] == d:
        return
    if m[o + M_DIR] != 0.0:
        n = int(m[o + M_N])
        if n == PRESLIDING_MEMORY_DEPTH:  # full: forget the innermost loop (the top two points)
            n -= 2
        j = o + M_STACK + 2 * n
        m[j], m[j + 1] = m[o + M_X], m[o + M_Z1]
        m[o + M_N] = n + 1.0
    m[o + M_DIR] = d


@kernel
def memory_target(m, o: int):
    """(travel, z1) where the current branch closes its loop; (nan, nan) on the virgin curve."""
    n = int(m[o + M_N])
    if n == 0:
        return math.nan, math.nan
    return _target(m, o, n)


@kernel
def memory_close(m, o: int) -> None:
    """The current branch reached its closure point: wipe the loop out (Madelung)."""
    n = int(m[o + M_N])
    xt, zt = _target(m, o, n)
    m[o + M_X], m[o + M_Z1] = xt, zt
    m[o + M_N] = n - 2.0 if n >= 2 else 0.0


@kernel
def memory_update(m, o: int, dx: float, fc: float, k: float) -> float:
    """Advance the presliding memory at m[o:] by the displacement dx; returns the new z1."""
    if dx == 0.0:
        return m[o + M_Z1]
    d = 1.0 if dx > 0.0 else -1.0
    memory_reverse(m, o, d)
    n = int(m[o + M_N])
    x = m[o + M_X]
    left = abs(dx)
    z = m[o + M_Z1]
    while True:
        if n == 0:  # on the virgin curve, moving away from the origin
            x += d * left
            z = _virgin(x, fc, k)
            break
        xt, zt = _target(m, o, n)
        reach = d * (xt - x)
        if left < reach:
            x += d * left
            j = o + M_STACK + 2 * (n - 1)
            z = _branch(x, m[j], m[j + 1], d, fc, k)
            break
        # the branch closes its loop: wipe both points out and continue on the outer branch
        if reach > 0.0:
            left -= reach
        x, z = xt, zt
        n = n - 2 if n >= 2 else 0
    m[o + M_X], m[o + M_Z1], m[o + M_N] = x, z, float(n)
    return z


@kernel
def memory_slope(m, o: int, d: float, fc: float, k: float) -> float:
    """∂z1/∂x for motion in direction d from the current memory (K right after a reversal)."""
    if d == 0.0 or d != m[o + M_DIR]:
        return k
    z = m[o + M_Z1]
    n = int(m[o + M_N])
    if n == 0:
        return k * max(fc - d * z, 0.0) / fc
    j = o + M_STACK + 2 * (n - 1)
    span = 2.0 * fc
    return k * max(span - d * (z - m[j + 1]), 0.0) / span


@kernel
def _lag_terms(dx: float, v: float, fc, fs, vs, delta, b):
    """(S(v), e^(−r), (1 − e^(−r))/r) of the lag over the distance |dx|, r = B·|dx|/|S|."""
    s_abs = stribeck_abs(v, fc, fs, vs, delta)
    s = s_abs if v > 0.0 else (-s_abs if v < 0.0 else 0.0)
    r = b * abs(dx) / s_abs
    decay = detmath.exp(-r)
    gain = (1.0 - decay) / r if r > 1e-8 else 1.0 - 0.5 * r
    return s, decay, gain


@kernel
def lag_update(f: float, dz1: float, dx: float, v: float, fc, fs, vs, delta, b) -> float:
    """Exact update of dF/dx = dz1/dx + (B/|S|)·(S − F)·sgn(dx) over the distance |dx|,
    with z1 changing by dz1 at a constant rate along the step (second order; adding dz1
    before the relaxation would be a first-order splitting)."""
    s, decay, gain = _lag_terms(dx, v, fc, fs, vs, delta, b)
    return s + (f - s) * decay + dz1 * gain


@kernel
def tangent(s, p, v_pred: float, h: float):
    """Mean force over a sub-step of length 2h as F ≈ a + b·v̄.

    Mean = F + ΔF/2 (trapezoid; second order) with the change of the exact update
    ΔF = Δz1·(1 − e^(−r))/r + (S − F)·(1 − e^(−r)): the presliding part is linear in v̄ from
    the current stiffness (Δz1 = 2h·v̄·∂z1/∂x, so the solve stays A-stable for any K and
    mass), the bounded lag part is taken at the predicted velocity v_pred.
    """
    fc, k = p[P_FC], p[P_K]
    step = 2.0 * h
    f = s[FT0 + ST_FORCE]
    target, decay, gain = _lag_terms(step * v_pred, v_pred, fc, p[P_FS], p[P_VS], p[P_DELTA], p[P_B])
    b = 0.5 * step * memory_slope(s, S_MEM, sign(v_pred), fc, k) * gain
    return f + 0.5 * (target - f) * (1.0 - decay), b


@kernel
def advance(s, p, dx: float, h: float) -> float:
    """Advance the state by displacement dx over time h; return the new force."""
    fc, fs, vs, delta, k, b = p[P_FC], p[P_FS], p[P_VS], p[P_DELTA], p[P_K], p[P_B]
    v = dx / h
    z1_old = s[S_Z1]
    z1 = memory_update(s, S_MEM, dx, fc, k)
    f = lag_update(s[FT0 + ST_FORCE], z1 - z1_old, dx, v, fc, fs, vs, delta, b)
    s[FT0 + ST_FORCE], s[FT0 + ST_VEL] = f, v
    return f


@kernel
def presliding(s, p) -> float:
    """Elastic presliding force [Nm]: z1."""
    return s[S_Z1]


class Continuous(ContinuousForm):
    """ż1 = ∂z1/∂x(memory)·ẋ, Ḟ = ż1 + (B·|ẋ|/|S|)·(S − F), with states (z1, F, x); the
    reversal points are pushed and wiped out at segment boundaries, and a branch reaching its
    closure point ends the segment."""

    def __init__(self, p: np.ndarray) -> None:
        super().__init__(p)
        self.memory = np.zeros(PRESLIDING_MEMORY_SLOTS)  # reversal points (M_* slots)

    def n_states(self) -> int:
        return 3

    def force(self, z: np.ndarray, v: float) -> float:
        return float(z[1])

    def rhs(self, z: np.ndarray, v: float) -> np.ndarray:
        p, d = self.p, self.d
        fc, k, b = p[P_FC], p[P_K], p[P_B]
        dv = math.copysign(1.0, v) if v != 0 else d
        # the branch belongs to the segment direction; a (numerical) excursion the other
        # way starts a new branch (slope K)
        self.memory[M_Z1] = z[0]
        slope = memory_slope(self.memory, 0, dv, fc, k) if dv == d else k
        dz1 = slope * v
        sa = stribeck_abs_ode(p, (P_FC, P_FS, P_VS, P_DELTA), v)
        target = math.copysign(sa, v) if v != 0 else 0.0
        return np.array([dz1, dz1 + b * abs(v) / sa * (target - z[1]), v])

    def switch_functions(self, z: np.ndarray, v: float) -> list[float]:
        x_close, _ = memory_target(self.memory, 0)
        return [self.d * (z[2] - x_close) if math.isfinite(x_close) and self.d != 0 else -1.0]

    def on_segment_start(self, z: np.ndarray, v_sign: float, v: float = 0.0) -> None:
        mem = self.memory
        mem[M_X], mem[M_Z1] = z[2], z[0]
        x_close, z_close = memory_target(mem, 0)
        if self.d != 0 and math.isfinite(x_close) and self.d * (z[2] - x_close) >= -1e-15:
            memory_close(mem, 0)  # loop closed: continue on the outer branch
            z[0] = z_close
        if v_sign != 0:
            memory_reverse(mem, 0, v_sign)
        self.turn(v_sign)
