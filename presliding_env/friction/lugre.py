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
    sigma0 = p[FP0 + 5]
    z = s[FT0 + ST_Z]
    g = stribeck_abs(v_pred, p[FP0 + 1], p[FP0 + 2], p[FP0 + 3], p[FP0 + 4])
    slope = 1.0 - sign(v_pred) * sigma0 * z / g  # ∂ż/∂v
    if slope < 0.0:
        slope = 0.0
    return sigma0 * z, (sigma0 * h + _sigma1(p, v_pred)) * slope + p[FP0 + 7]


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
