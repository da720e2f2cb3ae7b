"""Dahl model: Ḟ = σ·(ẋ − |ẋ|·F/Fc), integrated exactly over each displacement.

Exact update for a step of displacement Δx (d = sgn Δx)::

    F⁺ = d·Fc + (F − d·Fc)·exp(−σ·|Δx|/Fc)

Rate independent: the force is a function of the path only. Also used for the small
bearing friction on the motor side of the two-mass axis.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from .. import detmath
from .._jit import kernel
from ..fields import documented, param
from ..layout import FT0
from .base import ST_FORCE, ST_VEL, ContinuousForm, FrictionParams, param_slots
from .stribeck import sign


@documented
@dataclass(frozen=True)
class DahlParams(FrictionParams):
    """Dahl parameters.

    {fields}
    """

    name: ClassVar[str] = "dahl"
    model_id: ClassVar[int] = 2
    fc_nm: float = param(0.05, "Coulomb level", "Nm", low=0.0, high=1.9, low_open=True)
    sigma_nm_mm: float = param(20.0, "rest stiffness ∂F/∂x at F = 0", "Nm/mm", low=0.0, high=1e5, low_open=True)

    def scaled(self, force_scale: float = 1.0, stiffness_scale: float = 1.0) -> DahlParams:
        return replace(self, fc_nm=self.fc_nm * force_scale, sigma_nm_mm=self.sigma_nm_mm * stiffness_scale)

    @property
    def coulomb_nm(self) -> float:
        return self.fc_nm

    @property
    def presliding_stiffness(self) -> float:
        return self.sigma_nm_mm


PARAMS = DahlParams
MODEL_ID = DahlParams.model_id
_P = param_slots(DahlParams)
P_FC, P_SIGMA = _P["fc_nm"], _P["sigma_nm_mm"]


@kernel
def dahl_update(f: float, dx: float, fc: float, sigma: float) -> float:
    """Exact Dahl update of force f over displacement dx."""
    if dx == 0.0:
        return f
    d = 1.0 if dx > 0.0 else -1.0
    return d * fc + (f - d * fc) * detmath.exp(-sigma * abs(dx) / fc)


@kernel
def dahl_slope(f: float, d: float, fc: float, sigma: float) -> float:
    """∂F/∂x for motion in direction d."""
    s = sigma * (1.0 - d * f / fc)
    return s if s > 0.0 else 0.0


@kernel
def tangent(s, p, v_pred: float, h: float):
    return s[FT0 + ST_FORCE], h * dahl_slope(s[FT0 + ST_FORCE], sign(v_pred), p[P_FC], p[P_SIGMA])


@kernel
def advance(s, p, dx: float, h: float) -> float:
    f = dahl_update(s[FT0 + ST_FORCE], dx, p[P_FC], p[P_SIGMA])
    s[FT0 + ST_FORCE], s[FT0 + ST_VEL] = f, dx / h
    return f


@kernel
def presliding(s, p) -> float:
    """Elastic presliding force [Nm]: the whole Dahl force."""
    return s[FT0 + ST_FORCE]


class Continuous(ContinuousForm):
    """Ḟ = σ·(v − |v|·F/Fc), with the force itself as the state."""

    def n_states(self) -> int:
        return 1

    def force(self, z: np.ndarray, v: float) -> float:
        return float(z[0])

    def rhs(self, z: np.ndarray, v: float) -> np.ndarray:
        return np.array([self.p[P_SIGMA] * (v - abs(v) * z[0] / self.p[P_FC])])
