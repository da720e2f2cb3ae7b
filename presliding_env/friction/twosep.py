"""2SEP: two-state friction model with elasto-plasticity (Ruderman & Bertram 2013), the default.

Implemented equations ([rec] = reconstructed, see ``docs/physics.md``):

* presliding state, Masing-type with reversal memory z1r [rec]::

      ż1 = K·ẋ·(Fc − d·z1)/(Fc − d·z1r),  d = sgn(ẋ)

* total force, Dahl-type lag over travelled distance toward the Stribeck curve S (seed eq. 19
  with f = 0)::

      Ḟ = ż1 + (B·|ẋ|/|S(ẋ)|)·(S(ẋ) − F)

Both are integrated exactly for the displacement Δx of a step (velocity frozen), so the
update is stable for any step size::

      z1⁺ = d·Fc + (z1 − d·Fc)·exp(−K·|Δx|/(Fc − d·z1r))
      F⁺  = S + (F + Δz1 − S)·exp(−B·|Δx|/|S|)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from .._jit import kernel
from .._validate import check_range
from ..layout import FT0
from .base import ST_FORCE, ST_VEL, StribeckParams, param_slots, state_slots, stribeck_slots
from .stribeck import sign, stribeck_abs


@dataclass(frozen=True)
class TwoSEPParams(StribeckParams):
    """2SEP parameters (motor-torque equivalent units).

    =========  ==========  =======  ===================================================
    field      unit        default  meaning / allowed range
    =========  ==========  =======  ===================================================
    fc_nm      Nm          0.05     Coulomb level, (0, 1.9]
    fs_nm      Nm          0.065    static (stiction) level, [fc_nm, 1.9]
    vs_mm_s    mm/s        2.0      Stribeck velocity, (0, 1e4]
    delta      –           1.0      Stribeck shape exponent, [0.5, 2]
    k_nm_mm    Nm/mm       20.0     initial presliding stiffness ∂F/∂z, (0, 1e5]
    b_nm_mm    Nm/mm       1.0      weighting of the force lag time constant, (0, 1e5]
    =========  ==========  =======  ===================================================
    """

    name: ClassVar[str] = "2sep"
    model_id: ClassVar[int] = 4
    state_fields: ClassVar[tuple[tuple[str, int], ...]] = (("z1", 1), ("z1r", 1), ("direction", 1))
    k_nm_mm: float = 20.0
    b_nm_mm: float = 1.0

    def __post_init__(self) -> None:
        o = type(self).__name__
        set_ = object.__setattr__
        super().__post_init__()
        set_(self, "k_nm_mm", check_range(o, "k_nm_mm", self.k_nm_mm, 0.0, 1e5, low_open=True, unit="Nm/mm"))
        set_(self, "b_nm_mm", check_range(o, "b_nm_mm", self.b_nm_mm, 0.0, 1e5, low_open=True, unit="Nm/mm"))

    def scaled(self, force_scale: float = 1.0, stiffness_scale: float = 1.0) -> TwoSEPParams:
        return self._force_scaled(force_scale, k_nm_mm=self.k_nm_mm * stiffness_scale)


MODEL_ID = TwoSEPParams.model_id
_P = param_slots(TwoSEPParams)
P_FC, P_FS, P_VS, P_DELTA = stribeck_slots(TwoSEPParams)
P_K, P_B = _P["k_nm_mm"], _P["b_nm_mm"]
_S = state_slots(TwoSEPParams)
S_Z1, S_Z1R, S_DIR = _S["z1"], _S["z1r"], _S["direction"]


@kernel
def presliding_update(z1: float, z1r: float, direction: float, dx: float, fc: float, k: float):
    """Exact Masing-type presliding update for a displacement dx. Returns (z1, z1r, dir)."""
    if dx == 0.0:
        return z1, z1r, direction
    d = 1.0 if dx > 0.0 else -1.0
    if d != direction:  # motion reversal: remember where the branch starts
        z1r = z1 if direction != 0.0 else 0.0
        direction = d
    span = fc - d * z1r
    if span < 1e-12 * fc:
        span = 1e-12 * fc
    z1 = d * fc + (z1 - d * fc) * math.exp(-k * abs(dx) / span)
    return z1, z1r, direction


@kernel
def presliding_slope(z1: float, z1r: float, direction: float, d: float, fc: float, k: float) -> float:
    """∂z1/∂x for motion in direction d from the current state (K right after a reversal)."""
    if d == 0.0 or d != direction:
        return k
    span = fc - d * z1r
    if span < 1e-12 * fc:
        return 0.0
    return k * (fc - d * z1) / span


@kernel
def lag_update(f: float, dz1: float, dx: float, v: float, fc, fs, vs, delta, b) -> float:
    """Exact update of the 2SEP force lag toward S(v) over the distance |dx|."""
    s_abs = stribeck_abs(v, fc, fs, vs, delta)
    s = s_abs if v > 0.0 else (-s_abs if v < 0.0 else 0.0)
    return s + (f + dz1 - s) * math.exp(-b * abs(dx) / s_abs)


@kernel
def tangent(s, p, v_pred: float, h: float):
    """Linearization F(v⁺) ≈ a + b·v⁺ for a sub-step of length h."""
    d = sign(v_pred)
    slope = presliding_slope(s[S_Z1], s[S_Z1R], s[S_DIR], d, p[P_FC], p[P_K])
    return s[FT0 + ST_FORCE], h * slope


@kernel
def advance(s, p, dx: float, h: float) -> float:
    """Advance the state by displacement dx over time h; return the new force."""
    fc, fs, vs, delta, k, b = p[P_FC], p[P_FS], p[P_VS], p[P_DELTA], p[P_K], p[P_B]
    v = dx / h
    z1_old = s[S_Z1]
    z1, z1r, direction = presliding_update(z1_old, s[S_Z1R], s[S_DIR], dx, fc, k)
    f = lag_update(s[FT0 + ST_FORCE], z1 - z1_old, dx, v, fc, fs, vs, delta, b)
    s[S_Z1], s[S_Z1R], s[S_DIR] = z1, z1r, direction
    s[FT0 + ST_FORCE], s[FT0 + ST_VEL] = f, v
    return f
