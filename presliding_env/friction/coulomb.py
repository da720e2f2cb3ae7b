"""Static friction: regularized Stribeck curve plus optional viscous term.

::

    F(v) = |S(v)|·tanh(v/v_eps) + σ2·v

``v_eps`` regularizes the sign at zero velocity; the plant solves this velocity-stiff law
implicitly (linearized about the predicted velocity), so small ``v_eps`` stays stable.
No presliding: the force is zero at rest, which is what makes it the "no memory" control.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from .. import detmath
from .._jit import kernel
from ..fields import documented, param
from ..layout import FT0
from .base import ST_FORCE, ST_VEL, ContinuousForm, StribeckParams, param_slots, stribeck_abs_ode, stribeck_slots
from .stribeck import stribeck_abs


@documented
@dataclass(frozen=True)
class CoulombParams(StribeckParams):
    """Regularized Stribeck + viscous parameters.

    {fields}

    The viscous term is capped at 0.1 Nm·s/mm: with Coulomb levels near the torque limit and a
    viscous term of 0.3–1 the regularized curve (slope Fs/v_eps at rest) plus that damping is too
    stiff for the sub-step's linearization, and the default axis gained up to 0.17 Nm·mm of
    energy under P-PI (``tests/test_energy.py``).  Viscous friction of any size belongs in
    ``AxisParams.table_viscous`` / ``motor_viscous``, which the integrator treats exactly.
    """

    name: ClassVar[str] = "coulomb"
    model_id: ClassVar[int] = 1
    viscous_nm_s_mm: float = param(
        0.0, "viscous coefficient (see below)", "Nm·s/mm", low=0.0, high=0.1,
        hint="more gains energy at 8 sub-steps; AxisParams.table_viscous takes up to 1",
    )  # fmt: skip
    # from 1e-9: at 2.2e-308 the plant's finite-difference tangent overflowed (NaN; found by hypothesis)
    v_eps_mm_s: float = param(0.05, "sign regularization", "mm/s", low=1e-9, high=100.0)

    def scaled(self, force_scale: float = 1.0, stiffness_scale: float = 1.0) -> CoulombParams:
        return self._force_scaled(force_scale)


PARAMS = CoulombParams
MODEL_ID = CoulombParams.model_id
_P = param_slots(CoulombParams)
P_FC, P_FS, P_VS, P_DELTA = stribeck_slots(CoulombParams)
P_VISCOUS, P_V_EPS = _P["viscous_nm_s_mm"], _P["v_eps_mm_s"]


@kernel
def static_force(p, v: float) -> float:
    return stribeck_abs(v, p[P_FC], p[P_FS], p[P_VS], p[P_DELTA]) * detmath.tanh(v / p[P_V_EPS]) + p[P_VISCOUS] * v


@kernel
def tangent(s, p, v_pred: float, h: float):
    dv = 1e-6 * (abs(v_pred) + p[P_V_EPS])
    slope = (static_force(p, v_pred + dv) - static_force(p, v_pred - dv)) / (2.0 * dv)
    if slope < 0.0:
        slope = 0.0
    return static_force(p, v_pred) - slope * v_pred, slope


@kernel
def advance(s, p, dx: float, h: float) -> float:
    v = dx / h
    f = static_force(p, v)
    s[FT0 + ST_FORCE], s[FT0 + ST_VEL] = f, v
    return f


@kernel
def presliding(s, p) -> float:
    """No presliding: 0."""
    return 0.0


class Continuous(ContinuousForm):
    """The static law itself, F = |S(v)|·tanh(v/v_eps) + σ2·v (no state)."""

    def force(self, z, v: float) -> float:
        p = self.p
        sa = stribeck_abs_ode(p, (P_FC, P_FS, P_VS, P_DELTA), v)
        return float(sa * math.tanh(v / p[P_V_EPS]) + p[P_VISCOUS] * v)
