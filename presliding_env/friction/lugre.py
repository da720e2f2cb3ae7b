"""LuGre (Canudas de Wit, Olsson, Åström, Lischinsky, IEEE TAC 1995).

::

    ż = v − σ0·|v|·z/g(v),   g(v) = Fc + (Fs − Fc)·exp(−|v/vs|^δ)
    F = σ0·z + σ1(v)·ż + σ2·v,   σ1(v) = σ1·exp(−(v/vd)²)   (vd = inf: constant σ1)

The bristle state is integrated exactly for velocity frozen over a step::

    z⁺ = z_ss + (z − z_ss)·exp(−σ0·|Δx|/g),   z_ss = sgn(v)·g/σ0

and ż is taken as (z⁺ − z)/h, so σ1 damps consistently with the step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import detmath
from .._jit import kernel
from .._validate import store
from ..fields import documented, param
from ..layout import FT0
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

SIGMA1_MAX = 0.5


@documented
@dataclass(frozen=True)
class LuGreParams(StribeckParams):
    """LuGre parameters (motor-torque equivalent units).

    {fields}

    σ1 is capped at 0.5 Nm·s/mm, 10× the critical bristle damping 2·sqrt(σ0·m) of the default
    axis: LuGre with a constant (or velocity-decaying) σ1 is not passive for large σ1 (Barabanov &
    Ortega 2000), and on this axis the P-PI loop then drifts at 20–1000 mm/s while holding
    position, at 8 and 32 sub-steps alike (measured for σ1 = 1–10; ``tests/test_energy.py``).
    """

    name: ClassVar[str] = "lugre"
    model_id: ClassVar[int] = 3
    packed: ClassVar[tuple[tuple[str, int], ...]] = (
        ("fc_nm", 1),
        ("fs_nm", 1),
        ("vs_mm_s", 1),
        ("delta", 1),
        ("sigma0_nm_mm", 1),
        ("sigma1_nm_s_mm", 1),
        ("sigma2_nm_s_mm", 1),
        ("packed_vd_mm_s", 1),
    )
    state_fields: ClassVar[tuple[tuple[str, int], ...]] = (("z_mm", 1),)
    delta: float = 2.0  # LuGre's usual Gaussian Stribeck shape (the base default is 1)
    sigma0_nm_mm: float = param(20.0, "bristle stiffness", "Nm/mm", low=0.0, high=1e5, low_open=True)
    sigma1_nm_s_mm: float = param(
        0.02, "micro-damping (see below)", "Nm·s/mm", low=0.0, high=SIGMA1_MAX,
        hint="LuGre with a larger σ1 is not passive: the closed loop gains energy",
    )  # fmt: skip
    sigma2_nm_s_mm: float = param(0.0, "viscous term (the axis has its own)", "Nm·s/mm", low=0.0, high=1.0)
    vd_mm_s: float = param(
        math.inf, "σ1 decay velocity (dissipative form)", "mm/s", kind="custom", range_text="(0, inf]"
    )

    def _check(self) -> None:
        vd = float(self.vd_mm_s)
        if not (vd > 0.0) or math.isnan(vd):
            raise ValueError(
                f"{type(self).__name__}.vd_mm_s={self.vd_mm_s!r} is out of range; allowed range (0, inf] mm/s"
            )
        store(self, "vd_mm_s", vd)

    @property
    def packed_vd_mm_s(self) -> float:
        """σ1 decay velocity for the kernels: 0 encodes "constant σ1" (vd = inf)."""
        return self.vd_mm_s if math.isfinite(self.vd_mm_s) else 0.0

    def scaled(self, force_scale: float = 1.0, stiffness_scale: float = 1.0) -> LuGreParams:
        return self._force_scaled(force_scale, sigma0_nm_mm=self.sigma0_nm_mm * stiffness_scale)

    @property
    def presliding_stiffness(self) -> float:
        return self.sigma0_nm_mm


PARAMS = LuGreParams
MODEL_ID = LuGreParams.model_id
_P = param_slots(LuGreParams)
P_FC, P_FS, P_VS, P_DELTA = stribeck_slots(LuGreParams)
P_SIGMA0, P_SIGMA1, P_SIGMA2 = _P["sigma0_nm_mm"], _P["sigma1_nm_s_mm"], _P["sigma2_nm_s_mm"]
P_VD = _P["packed_vd_mm_s"]
S_Z = state_slots(LuGreParams)["z_mm"]  # bristle deflection [mm]


@kernel
def _sigma1(p, v: float) -> float:
    vd = p[P_VD]
    if vd > 0.0:
        q = v / vd
        return p[P_SIGMA1] * detmath.exp(-(q * q))
    return p[P_SIGMA1]


@kernel
def tangent(s, p, v_pred: float, h: float):
    """Mean force over a sub-step of length 2h, F ≈ a + b·v̄, linearized about v_pred.

    The step's mean force is σ0·(z + z⁺)/2 + σ1·(z⁺ − z)/(2h) + σ2·v with z⁺ the exact
    bristle update over the whole step (second order: the trapezoid on σ0·z, the exact mean
    of ż).  Its slope (g held fixed) is floored at 0 for a stable solve, but the value at
    v_pred is kept, so the σ1 term is right also while z relaxes from above z_ss (the table
    accelerating out of the Stribeck region).
    """
    sigma0 = p[P_SIGMA0]
    sigma1 = _sigma1(p, v_pred)
    z = s[S_Z]
    step = 2.0 * h
    g = stribeck_abs(v_pred, p[P_FC], p[P_FS], p[P_VS], p[P_DELTA])
    d = sign(v_pred)
    if d == 0.0:
        slope_z = step  # ∂z⁺/∂v at rest
        z_new = z
    else:
        z_ss = d * g / sigma0
        decay = detmath.exp(-sigma0 * abs(v_pred) * step / g)
        z_new = z_ss + (z - z_ss) * decay
        slope_z = (z_ss - z) * decay * sigma0 * step * d / g
    return bristle_tangent(z, z_new, slope_z, sigma0, sigma1, p[P_SIGMA2], v_pred, step)


@kernel
def bristle_tangent(z, z_new, slope_z, sigma0, sigma1, sigma2, v_pred, step):
    """(a, b) of a bristle model's mean force over a step of length ``step``: σ0 on the
    trapezoid of z, σ1 on the exact mean ż = (z⁺ − z)/step, σ2·v; slope floored at 0.
    Shared with the elasto-plastic model."""
    k_damp = 0.5 * sigma0 + sigma1 / step
    f_pred = 0.5 * sigma0 * (z + z_new) + sigma1 * (z_new - z) / step + sigma2 * v_pred
    b = k_damp * slope_z + sigma2
    if b < 0.0:
        b = 0.0
    return f_pred - b * v_pred, b


@kernel
def advance(s, p, dx: float, h: float) -> float:
    sigma0 = p[P_SIGMA0]
    v = dx / h
    z = s[S_Z]
    if dx != 0.0:
        g = stribeck_abs(v, p[P_FC], p[P_FS], p[P_VS], p[P_DELTA])
        z_ss = sign(v) * g / sigma0
        z_new = z_ss + (z - z_ss) * detmath.exp(-sigma0 * abs(dx) / g)
    else:
        z_new = z
    f = sigma0 * z_new + _sigma1(p, v) * (z_new - z) / h + p[P_SIGMA2] * v
    s[S_Z] = z_new
    s[FT0 + ST_FORCE], s[FT0 + ST_VEL] = f, v
    return f


@kernel
def presliding(s, p) -> float:
    """Elastic presliding force [Nm]: σ0·z."""
    return p[P_SIGMA0] * s[S_Z]


class Continuous(ContinuousForm):
    """ż = v − σ0·|v|·z/g(v), F = σ0·z + σ1(v)·ż + σ2·v."""

    def n_states(self) -> int:
        return 1

    def _zdot(self, z: np.ndarray, v: float) -> float:
        g = stribeck_abs_ode(self.p, (P_FC, P_FS, P_VS, P_DELTA), v)
        return float(v - self.p[P_SIGMA0] * abs(v) * z[0] / g)

    def force(self, z: np.ndarray, v: float) -> float:
        p = self.p
        vd = p[P_VD]
        s1 = p[P_SIGMA1] * math.exp(-((v / vd) ** 2)) if vd > 0 else p[P_SIGMA1]
        return float(p[P_SIGMA0] * z[0] + s1 * self._zdot(z, v) + p[P_SIGMA2] * v)

    def rhs(self, z: np.ndarray, v: float) -> np.ndarray:
        return np.array([self._zdot(z, v)])
