"""Elasto-plastic single-state model (Dupont, Hayward, Armstrong, Altpeter, IEEE TAC 2002).

LuGre with a purely elastic region: below the breakaway displacement z_ba the bristle
deflection follows the motion exactly, so small oscillating forces cause no drift (LuGre
creeps under any oscillation, however small)::

    ż = v·(1 − α(z, v)·z/z_ss(v)),   z_ss = sgn(v)·g(v)/σ0,   g(v) = Fc + (Fs − Fc)·exp(−|v/vs|^δ)
    F = σ0·z + σ1·ż + σ2·v

    α = 0                                        if sgn(z) ≠ sgn(v) or |z| ≤ z_ba
    α = ½·sin(π·(|z| − (z_max + z_ba)/2)/(z_max − z_ba)) + ½    if z_ba < |z| < z_max
    α = 1                                        if |z| ≥ z_max,     z_max = g(v)/σ0

With α ≡ 1 (z_ba → 0 and the sine replaced by a step) it is LuGre.

The kernels integrate ż over the displacement Δx of a step with the velocity (so g) frozen,
in w = sgn(Δx)·z: exactly in the elastic region (w grows by the travel) and in saturation
(w relaxes to z_max like LuGre's z), and across the transition z_ba < w < z_max by
:data:`TRANSITION_STEPS` exponential-integrator steps of dw/dx = 1 − α(w)·w/z_max linearized
about each step's start (exact for a linear right-hand side; w never leaves [z_ba, ∞)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import detmath
from .._jit import kernel
from .._validate import check_range, checked, store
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
from .lugre import bristle_tangent
from .stribeck import sign, stribeck_abs

SIGMA1_MAX = 0.5  # the LuGre cap (its passivity argument holds here too: tests/test_energy.py)
TRANSITION_STEPS = 4


@documented
@dataclass(frozen=True)
class ElastoPlasticParams(StribeckParams):
    """Elasto-plastic parameters (motor-torque equivalent units).

    {fields}

    z_ba must lie below the smallest steady-state deflection Fc/σ0 (Dupont et al.'s
    condition 0 < z_ba < z_max(v) for every v); ``None`` (the default) takes half of it,
    0.00125 mm with the default Fc and σ0.  The presliding force is elastic, σ0·z, up to
    σ0·z_ba (by default half the Coulomb level).
    """

    name: ClassVar[str] = "elastoplastic"
    model_id: ClassVar[int] = 6
    packed: ClassVar[tuple[tuple[str, int], ...]] = (
        ("fc_nm", 1),
        ("fs_nm", 1),
        ("vs_mm_s", 1),
        ("delta", 1),
        ("sigma0_nm_mm", 1),
        ("sigma1_nm_s_mm", 1),
        ("sigma2_nm_s_mm", 1),
        ("zba_mm", 1),
    )
    state_fields: ClassVar[tuple[tuple[str, int], ...]] = (("z_mm", 1),)
    delta: float = 2.0
    sigma0_nm_mm: float = param(20.0, "bristle stiffness", "Nm/mm", low=0.0, high=1e5, low_open=True)
    sigma1_nm_s_mm: float = param(0.02, "micro-damping", "Nm·s/mm", low=0.0, high=SIGMA1_MAX)
    sigma2_nm_s_mm: float = param(0.0, "viscous term (the axis has its own)", "Nm·s/mm", low=0.0, high=1.0)
    zba_mm: float | None = param(
        None, "breakaway displacement z_ba", "mm", kind="custom",
        range_text="(0, fc_nm/sigma0_nm_mm)", default_text="Fc/(2σ0)",
    )  # fmt: skip

    def _check(self) -> None:
        z_min_ss = self.fc_nm / self.sigma0_nm_mm
        if self.zba_mm is None:
            store(self, "zba_mm", 0.5 * z_min_ss)
        checked(
            self, type(self).__name__, "zba_mm", check_range, 0.0, z_min_ss, low_open=True, high_open=True,
            unit="mm (below the steady-state deflection fc_nm/sigma0_nm_mm)",
        )  # fmt: skip

    def scaled(self, force_scale: float = 1.0, stiffness_scale: float = 1.0) -> ElastoPlasticParams:
        # z_ba keeps its fraction of Fc/σ0
        return self._force_scaled(
            force_scale,
            sigma0_nm_mm=self.sigma0_nm_mm * stiffness_scale,
            zba_mm=float(self.zba_mm) * force_scale / stiffness_scale,
        )

    @property
    def presliding_stiffness(self) -> float:
        return self.sigma0_nm_mm


PARAMS = ElastoPlasticParams
MODEL_ID = ElastoPlasticParams.model_id
_P = param_slots(ElastoPlasticParams)
P_FC, P_FS, P_VS, P_DELTA = stribeck_slots(ElastoPlasticParams)
P_SIGMA0, P_SIGMA1, P_SIGMA2 = _P["sigma0_nm_mm"], _P["sigma1_nm_s_mm"], _P["sigma2_nm_s_mm"]
P_ZBA = _P["zba_mm"]
S_Z = state_slots(ElastoPlasticParams)["z_mm"]  # bristle deflection [mm]


@kernel
def _rate(w: float, zba: float, zmax: float):
    """(dw/dx, d²w/dx·dw) of w = sgn(Δx)·z moving in its own direction, for w ≥ z_ba."""
    if w >= zmax:
        return 1.0 - w / zmax, -1.0 / zmax
    span = zmax - zba
    phase = math.pi * (w - 0.5 * (zmax + zba)) / span
    alpha = 0.5 * detmath.sin(phase) + 0.5
    dalpha = 0.5 * math.pi / span * detmath.sin(phase + 0.5 * math.pi)
    return 1.0 - alpha * w / zmax, -(alpha + dalpha * w) / zmax


@kernel
def _flow(w: float, travel: float, zba: float, zmax: float):
    """(w⁺, dw/dx at w⁺) after ``travel`` ≥ 0 of motion in the direction of w's sign."""
    if w < zba:  # elastic (this includes moving back toward and through zero)
        reach = zba - w
        if travel <= reach:
            return w + travel, 1.0
        w = zba
        travel -= reach
    if w < zmax and travel > 0.0:
        step = travel / TRANSITION_STEPS
        for _ in range(TRANSITION_STEPS):
            if w >= zmax:
                break
            f, df = _rate(w, zba, zmax)
            travel -= step
            if df * step > -1e-12:  # no curvature to speak of (at z_ba): a straight line
                w += f * step
            else:
                w += f * (detmath.exp(df * step) - 1.0) / df
    if w >= zmax and travel > 0.0:  # saturated: w relaxes to z_max exactly
        w = zmax + (w - zmax) * detmath.exp(-travel / zmax)
    if w < zba:
        return w, 1.0
    return w, _rate(w, zba, zmax)[0]


@kernel
def _update(z: float, dx: float, v: float, p):
    """(z⁺, ∂z⁺/∂Δx) over the displacement dx at velocity v."""
    if dx == 0.0:
        return z, 1.0
    d = 1.0 if dx > 0.0 else -1.0
    zmax = stribeck_abs(v, p[P_FC], p[P_FS], p[P_VS], p[P_DELTA]) / p[P_SIGMA0]
    w, slope = _flow(d * z, abs(dx), p[P_ZBA], zmax)
    return d * w, slope


@kernel
def tangent(s, p, v_pred: float, h: float):
    """Mean force over a sub-step of length 2h, F ≈ a + b·v̄, linearized about v_pred (the
    LuGre scheme: trapezoid on σ0·z, exact mean of ż; slope ∂z⁺/∂v = 2h·dw/dx at z⁺)."""
    sigma0, sigma1 = p[P_SIGMA0], p[P_SIGMA1]
    z = s[S_Z]
    step = 2.0 * h
    if sign(v_pred) == 0.0:
        z_new, slope_z = z, step
    else:
        z_new, rate = _update(z, v_pred * step, v_pred, p)
        slope_z = step * rate
    return bristle_tangent(z, z_new, slope_z, sigma0, sigma1, p[P_SIGMA2], v_pred, step)


@kernel
def advance(s, p, dx: float, h: float) -> float:
    v = dx / h
    z = s[S_Z]
    z_new = _update(z, dx, v, p)[0]
    f = p[P_SIGMA0] * z_new + p[P_SIGMA1] * (z_new - z) / h + p[P_SIGMA2] * v
    s[S_Z] = z_new
    s[FT0 + ST_FORCE], s[FT0 + ST_VEL] = f, v
    return f


@kernel
def presliding(s, p) -> float:
    """Elastic presliding force [Nm]: σ0·z."""
    return p[P_SIGMA0] * s[S_Z]


class Continuous(ContinuousForm):
    """ż = v·(1 − α(z, v)·z/z_ss(v)), F = σ0·z + σ1·ż + σ2·v (Dupont et al.'s equations)."""

    def n_states(self) -> int:
        return 1

    def _zdot(self, z: float, v: float) -> float:
        p = self.p
        if v == 0.0:
            return 0.0
        g = stribeck_abs_ode(p, (P_FC, P_FS, P_VS, P_DELTA), v)
        zmax, zba = g / p[P_SIGMA0], p[P_ZBA]
        if z * v <= 0.0 or abs(z) <= zba:
            alpha = 0.0
        elif abs(z) >= zmax:
            alpha = 1.0
        else:
            alpha = 0.5 * math.sin(math.pi * (abs(z) - 0.5 * (zmax + zba)) / (zmax - zba)) + 0.5
        return v * (1.0 - alpha * z * p[P_SIGMA0] * math.copysign(1.0, v) / g)

    def force(self, z: np.ndarray, v: float) -> float:
        p = self.p
        return float(p[P_SIGMA0] * z[0] + p[P_SIGMA1] * self._zdot(z[0], v) + p[P_SIGMA2] * v)

    def rhs(self, z: np.ndarray, v: float) -> np.ndarray:
        return np.array([self._zdot(z[0], v)])
