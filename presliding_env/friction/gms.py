"""Generalized Maxwell-slip (Al-Bender, Lampaert, Swevers, IEEE TAC 2005).

N elastoplastic elements in parallel, F = Σ Fi:

* stick:  Ḟi = ki·v, until |Fi| reaches αi·|S(v)|;
* slip:   Ḟi = (C/|S(v)|)·(αi·S(v) − Fi), i.e. Fi relaxes toward αi·S(v) (the attractor
  carries sgn(v)); an element returns to stick when the velocity reverses.

Virgin curve F(x) = Σ min(ki·x, αi·Fs) (piecewise linear): the elements give the model its
nonlocal (nested-loop, wiping-out) memory.  Slip relaxation is integrated exactly over each
step; the stick-to-slip switch clips the element at its threshold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import detmath
from .._jit import kernel
from .._validate import check_range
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
from .stribeck import sign, stribeck, stribeck_abs

MAX_ELEMENTS = 16


@documented
@dataclass(frozen=True)
class GMSParams(StribeckParams):
    """GMS parameters.

    {fields}

    Element stiffness ki = αi·Fs/breakaway_i [Nm/mm]; total presliding stiffness Σ ki.
    """

    name: ClassVar[str] = "gms"
    model_id: ClassVar[int] = 5
    packed: ClassVar[tuple[tuple[str, int], ...]] = (
        ("n_elements", 1),
        ("fc_nm", 1),
        ("fs_nm", 1),
        ("vs_mm_s", 1),
        ("delta", 1),
        ("c_nm_s", 1),
        ("stiffness_nm_mm", MAX_ELEMENTS),
        ("alpha", MAX_ELEMENTS),
    )
    state_fields: ClassVar[tuple[tuple[str, int], ...]] = (
        ("element_force", MAX_ELEMENTS),
        ("element_mode", MAX_ELEMENTS),
    )
    c_nm_s: float = param(50.0, "slip attraction rate C", "Nm/s", low=0.0, high=1e6, low_open=True)
    alpha: tuple[float, ...] = param(
        (0.4, 0.3, 0.2, 0.1), "element weights", kind="custom", range_text=f"each > 0, sum 1, 4–{MAX_ELEMENTS} of them"
    )
    breakaway_mm: tuple[float, ...] = param(
        (0.001, 0.003, 0.008, 0.02), "element breakaway displacement αi·Fs/ki", "mm", kind="custom",
        range_text="each in (0, 10], one per element",
    )  # fmt: skip

    def _check(self) -> None:
        o = type(self).__name__
        s = object.__setattr__
        for name in ("alpha", "breakaway_mm"):
            value = getattr(self, name)
            if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
                raise ValueError(f"{o}.{name} must be a sequence of 4..{MAX_ELEMENTS} numbers, got {value!r}")
        alpha = tuple(check_range(o, f"alpha[{i}]", a, 0.0, 1.0, low_open=True) for i, a in enumerate(self.alpha))
        brk = tuple(
            check_range(o, f"breakaway_mm[{i}]", b, 0.0, 10.0, low_open=True, unit="mm")
            for i, b in enumerate(self.breakaway_mm)
        )
        if not 4 <= len(alpha) <= MAX_ELEMENTS:
            raise ValueError(f"{o}.alpha has {len(alpha)} elements; allowed 4..{MAX_ELEMENTS}")
        if len(brk) != len(alpha):
            raise ValueError(f"{o}.breakaway_mm has {len(brk)} entries; it must match alpha ({len(alpha)})")
        if abs(sum(alpha) - 1.0) > 1e-9:
            raise ValueError(f"{o}.alpha sums to {sum(alpha):.6g}; the weights must sum to 1")
        s(self, "alpha", alpha)
        s(self, "breakaway_mm", brk)

    @property
    def stiffness_nm_mm(self) -> tuple[float, ...]:
        """Element stiffnesses ki = αi·Fs/breakaway_i [Nm/mm]."""
        return tuple(a * self.fs_nm / b for a, b in zip(self.alpha, self.breakaway_mm, strict=True))

    @property
    def n_elements(self) -> int:
        return len(self.alpha)

    def scaled(self, force_scale: float = 1.0, stiffness_scale: float = 1.0) -> GMSParams:
        # stiffer elements break away sooner at the same force
        return self._force_scaled(
            force_scale,
            c_nm_s=self.c_nm_s * force_scale,
            breakaway_mm=tuple(b * force_scale / stiffness_scale for b in self.breakaway_mm),
        )

    @property
    def presliding_stiffness(self) -> float:
        """Σ α_i·Fc / breakaway_i: the elements' stiffnesses in parallel at a reversal."""
        return float(sum(a * self.fc_nm / b for a, b in zip(self.alpha, self.breakaway_mm, strict=True)))


PARAMS = GMSParams
MODEL_ID = GMSParams.model_id
_P = param_slots(GMSParams)
P_FC, P_FS, P_VS, P_DELTA = stribeck_slots(GMSParams)
P_N, P_C = _P["n_elements"], _P["c_nm_s"]
P_K0, P_A0 = _P["stiffness_nm_mm"], _P["alpha"]  # first of MAX_ELEMENTS slots each
_S = state_slots(GMSParams)
S_F0, S_M0 = _S["element_force"], _S["element_mode"]  # mode 0 = stick, ±1 = slipping that way


@kernel
def tangent(s, p, v_pred: float, h: float):
    """Mean force over a sub-step of length 2h as F ≈ a + b·v̄, linearized about v_pred.

    Per element, the exact mean of its path at v_pred: a sticking element Fi + ki·v̄·h
    (slope ki·h); one that reaches its threshold αi·|S| after a fraction θ of the step, the
    mean of the ramp and the plateau, limit − reach²/(2·ki·|Δx|) (slope ki·h·θ²); a slipping
    element the trapezoid of its relaxation toward αi·S (no slope).  At rest: the current force
    and every element's stiffness.
    """
    n = int(p[P_N])
    d = sign(v_pred)
    if d == 0.0:
        k_all = 0.0
        for i in range(n):
            k_all += p[P_K0 + i]
        return s[FT0 + ST_FORCE], h * k_all
    step = 2.0 * h
    travel = abs(v_pred) * step
    s_v = stribeck(v_pred, p[P_FC], p[P_FS], p[P_VS], p[P_DELTA])
    s_abs = stribeck_abs(v_pred, p[P_FC], p[P_FS], p[P_VS], p[P_DELTA])
    decay = detmath.exp(-p[P_C] * step / s_abs)
    mean = 0.0
    slope = 0.0
    for i in range(n):
        fi = s[S_F0 + i]
        alpha = p[P_A0 + i]
        k = p[P_K0 + i]
        if s[S_M0 + i] == d:  # slipping the same way: relaxes toward αi·S
            mean += fi + 0.5 * (alpha * s_v - fi) * (1.0 - decay)
            continue
        reach = alpha * s_abs - d * fi  # force left to the threshold, in the direction of motion
        if reach >= k * travel:  # sticks for the whole step
            mean += fi + 0.5 * d * k * travel
            slope += k * h
        elif reach > 0.0:  # reaches the threshold after θ of the step, then holds it
            theta = reach / (k * travel)
            mean += d * (alpha * s_abs - reach * reach / (2.0 * k * travel))
            slope += k * h * theta * theta
        else:  # already at (or past) its threshold: clipped there at once
            mean += d * alpha * s_abs
    return mean - slope * v_pred, slope


@kernel
def advance(s, p, dx: float, h: float) -> float:
    n = int(p[P_N])
    v = dx / h
    if dx == 0.0:
        s[FT0 + ST_VEL] = 0.0
        return s[FT0 + ST_FORCE]
    d = 1.0 if dx > 0.0 else -1.0
    s_v = stribeck(v, p[P_FC], p[P_FS], p[P_VS], p[P_DELTA])
    s_abs = stribeck_abs(v, p[P_FC], p[P_FS], p[P_VS], p[P_DELTA])
    decay = detmath.exp(-p[P_C] * h / s_abs)
    total = 0.0
    for i in range(n):
        fi = s[S_F0 + i]
        mode = s[S_M0 + i]
        alpha = p[P_A0 + i]
        if mode == d:  # keeps slipping the same way
            fi = alpha * s_v + (fi - alpha * s_v) * decay
        else:  # sticking, or reversed out of slip
            fi = fi + p[P_K0 + i] * dx
            limit = alpha * s_abs
            if abs(fi) >= limit and fi * d > 0.0:  # stretched to its threshold in the motion direction
                fi = d * limit
                mode = d
            else:
                mode = 0.0
        s[S_F0 + i] = fi
        s[S_M0 + i] = mode
        total += fi
    s[FT0 + ST_FORCE], s[FT0 + ST_VEL] = total, v
    return total


@kernel
def presliding(s, p) -> float:
    """Elastic presliding force [Nm]: Σ of the sticking elements' forces."""
    total = 0.0
    for i in range(int(p[P_N])):
        if s[S_M0 + i] == 0.0:
            total += s[S_F0 + i]
    return total


class Continuous(ContinuousForm):
    """Element i sticks (Ḟi = ki·v) until |Fi| reaches αi·|S(v)| (an event), then slips
    (Ḟi = (C/|S|)·(αi·S − Fi)); every element sticks again at a reversal."""

    def __init__(self, p: np.ndarray) -> None:
        self.n = int(p[P_N])
        super().__init__(p)
        self.mode = np.zeros(MAX_ELEMENTS)  # 0 stick, ±1 slipping that way

    def n_states(self) -> int:
        return self.n

    def _s_abs(self, v: float) -> float:
        return stribeck_abs_ode(self.p, (P_FC, P_FS, P_VS, P_DELTA), v)

    def force(self, z: np.ndarray, v: float) -> float:
        return float(np.sum(z))

    def rhs(self, z: np.ndarray, v: float) -> np.ndarray:
        p = self.p
        sa = self._s_abs(v)
        target = math.copysign(sa, v) if v != 0 else 0.0
        out = np.empty(self.n)
        for i in range(self.n):
            if self.mode[i] != 0:
                out[i] = p[P_C] / sa * (p[P_A0 + i] * target - z[i])
            else:
                out[i] = p[P_K0 + i] * v
        return out

    def switch_functions(self, z: np.ndarray, v: float) -> list[float]:
        sa = self._s_abs(v)
        return [abs(z[i]) - self.p[P_A0 + i] * sa if self.mode[i] == 0 else -1.0 for i in range(self.n)]

    def on_segment_start(self, z: np.ndarray, v_sign: float, v: float = 0.0) -> None:
        if v_sign != 0 and v_sign != self.d:
            self.mode[:] = np.where(self.mode == v_sign, self.mode, 0.0)
        self.turn(v_sign)
        sa = self._s_abs(v)
        for i in range(self.n):
            if self.mode[i] == 0 and abs(z[i]) >= self.p[P_A0 + i] * sa * (1 - 1e-9) and z[i] * v_sign > 0:
                self.mode[i] = v_sign
