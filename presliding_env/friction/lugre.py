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

from .._jit import kernel
from .._validate import check_range
from ..layout import FP0, FT0
from .base import ST_FORCE, ST_VEL, FrictionParams
from .stribeck import sign, stribeck_abs


@dataclass(frozen=True)
class LuGreParams(FrictionParams):
    """LuGre parameters (motor-torque equivalent units).

    ==================  ===========  =======  =================================================
    field               unit         default  meaning / allowed range
    ==================  ===========  =======  =================================================
    fc_nm               Nm           0.05     Coulomb level, (0, 1.9]
    fs_nm               Nm           0.065    static level, [fc_nm, 1.9]
    vs_mm_s             mm/s         2.0      Stribeck velocity, (0, 1e4]
    delta               –            2.0      Stribeck exponent, [0.5, 2]
    sigma0_nm_mm        Nm/mm        20.0     bristle stiffness, (0, 1e5]
    sigma1_nm_s_mm      Nm·s/mm      0.02     micro-damping, [0, 10]
    sigma2_nm_s_mm      Nm·s/mm      0.0      viscous term (the axis has its own), [0, 1]
    vd_mm_s             mm/s         inf      σ1 decay velocity (dissipative form), (0, inf]
    ==================  ===========  =======  =================================================
    """

    name: ClassVar[str] = "lugre"
    model_id: ClassVar[int] = 3
    fc_nm: float = 0.05
    fs_nm: float = 0.065
    vs_mm_s: float = 2.0
    delta: float = 2.0
    sigma0_nm_mm: float = 20.0
    sigma1_nm_s_mm: float = 0.02
    sigma2_nm_s_mm: float = 0.0
    vd_mm_s: float = math.inf

    def __post_init__(self) -> None:
        o = type(self).__name__
        s = object.__setattr__
        self._check_stribeck_fields()
        s(self, "sigma0_nm_mm", check_range(o, "sigma0_nm_mm", self.sigma0_nm_mm, 0.0, 1e5, low_open=True))
        s(self, "sigma1_nm_s_mm", check_range(o, "sigma1_nm_s_mm", self.sigma1_nm_s_mm, 0.0, 10.0))
        s(self, "sigma2_nm_s_mm", check_range(o, "sigma2_nm_s_mm", self.sigma2_nm_s_mm, 0.0, 1.0))
        vd = float(self.vd_mm_s)
        if not (vd > 0.0) or math.isnan(vd):
            raise ValueError(f"{o}.vd_mm_s={self.vd_mm_s!r} is out of range; allowed range (0, inf] mm/s")
        s(self, "vd_mm_s", vd)

    def _values(self) -> list[float]:
        vd = self.vd_mm_s if math.isfinite(self.vd_mm_s) else 0.0  # 0 encodes "constant σ1"
        return [
            self.fc_nm,
            self.fs_nm,
            self.vs_mm_s,
            self.delta,
            self.sigma0_nm_mm,
            self.sigma1_nm_s_mm,
            self.sigma2_nm_s_mm,
            vd,
        ]

    def scaled(self, force_scale: float = 1.0, stiffness_scale: float = 1.0) -> LuGreParams:
        return LuGreParams(
            self.fc_nm * force_scale,
            self.fs_nm * force_scale,
            self.vs_mm_s,
            self.delta,
            self.sigma0_nm_mm * stiffness_scale,
            self.sigma1_nm_s_mm,
            self.sigma2_nm_s_mm,
            self.vd_mm_s,
        )

    @property
    def coulomb_nm(self) -> float:
        return self.fc_nm


ST_Z = 2


@kernel
def _sigma1(p, v: float) -> float:
    vd = p[FP0 + 8]
    if vd > 0.0:
        return p[FP0 + 6] * math.exp(-((v / vd) ** 2))
    return p[FP0 + 6]


@kernel
def tangent(s, p, v_pred: float, h: float):
    """F(v) ≈ a + b·v over a step of length h, linearized about v_pred.

    The force of the step, σ0·z⁺ + σ1·(z⁺ − z)/h + σ2·v with z⁺ the exact bristle update, is
    evaluated at v_pred; its slope (g held fixed) is floored at 0 for a stable solve, but
    the value at v_pred is kept, so the σ1 term is right also while z relaxes from above
    z_ss (the table accelerating out of the Stribeck region).
    """
    sigma0 = p[FP0 + 5]
    sigma1 = _sigma1(p, v_pred)
    z = s[FT0 + ST_Z]
    g = stribeck_abs(v_pred, p[FP0 + 1], p[FP0 + 2], p[FP0 + 3], p[FP0 + 4])
    d = sign(v_pred)
    if d == 0.0:
        slope_z = h  # ∂z⁺/∂v at rest
        z_new = z
    else:
        z_ss = d * g / sigma0
        decay = math.exp(-sigma0 * abs(v_pred) * h / g)
        z_new = z_ss + (z - z_ss) * decay
        slope_z = (z_ss - z) * decay * sigma0 * h * d / g
    k_damp = sigma0 + sigma1 / h
    f_pred = sigma0 * z_new + sigma1 * (z_new - z) / h + p[FP0 + 7] * v_pred
    b = k_damp * slope_z + p[FP0 + 7]
    if b < 0.0:
        b = 0.0
    return f_pred - b * v_pred, b


@kernel
def advance(s, p, dx: float, h: float) -> float:
    sigma0 = p[FP0 + 5]
    v = dx / h
    z = s[FT0 + ST_Z]
    if dx != 0.0:
        g = stribeck_abs(v, p[FP0 + 1], p[FP0 + 2], p[FP0 + 3], p[FP0 + 4])
        z_ss = sign(v) * g / sigma0
        z_new = z_ss + (z - z_ss) * math.exp(-sigma0 * abs(dx) / g)
    else:
        z_new = z
    f = sigma0 * z_new + _sigma1(p, v) * (z_new - z) / h + p[FP0 + 7] * v
    s[FT0 + ST_Z] = z_new
    s[FT0 + ST_FORCE], s[FT0 + ST_VEL] = f, v
    return f
