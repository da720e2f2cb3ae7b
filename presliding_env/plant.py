"""The axis: rigid body (seed eq. 1) or two masses coupled through the nut with backlash.

Rigid::

    m·ẍ = u − F_table − F_bearing − (σ_t + σ_m)·ẋ

Two-mass (encoder on the motor side, friction on the table, small bearing friction)::

    m_m·ẍ_m = u − F_nut − F_bearing − σ_m·ẋ_m
    m_t·ẍ_t = F_nut − F_table − σ_t·ẋ_t
    F_nut   = k·dz(x_m − x_t) + c·(ẋ_m − ẋ_t)·[in contact],   dz = dead zone of width b

Integration: the control period is split into ``substeps`` steps of length h.  Each step is
linearly implicit Euler in the velocities (friction linearized as a + b·v⁺ by its model,
nut spring and damper linearized about the step start), then positions advance by h·v⁺ and
every friction state is updated exactly for its displacement.  The scheme is unconditionally
stable for stiff presliding, stiff nut contact and regularized Coulomb friction.  A step in
which the nut is predicted to close or open its backlash gap is split at that instant.

End stops: the table is stopped inelastically at ``stroke_min_mm``/``stroke_max_mm`` (position
clamped, velocity into the stop zeroed) and ``state[END_STOP]`` is set.
"""

from __future__ import annotations

from . import layout as L
from ._jit import kernel
from .friction.dahl import dahl_slope, dahl_update
from .friction.dispatch import friction_advance, friction_tangent
from .friction.stribeck import sign


@kernel
def _bearing_tangent(s, p, v_pred: float, h: float):
    fc = p[L.FB_FC]
    if fc <= 0.0:
        return 0.0, 0.0
    return s[L.FB0], h * dahl_slope(s[L.FB0], sign(v_pred), fc, p[L.FB_SIGMA])


@kernel
def _bearing_advance(s, p, dx: float) -> float:
    fc = p[L.FB_FC]
    if fc <= 0.0:
        return 0.0
    f = dahl_update(s[L.FB0], dx, fc, p[L.FB_SIGMA])
    s[L.FB0] = f
    return f


@kernel
def _end_stops(s, p) -> None:
    if s[L.X_T] < p[L.X_MIN]:
        s[L.X_T] = p[L.X_MIN]
        if s[L.V_T] < 0.0:
            s[L.V_T] = 0.0
        s[L.END_STOP] = 1.0
    elif s[L.X_T] > p[L.X_MAX]:
        s[L.X_T] = p[L.X_MAX]
        if s[L.V_T] > 0.0:
            s[L.V_T] = 0.0
        s[L.END_STOP] = 1.0


@kernel
def _rigid_substep(s, p, u: float, h: float) -> None:
    m = p[L.M_MOTOR] + p[L.M_TABLE]
    c = p[L.VISC_T] + p[L.VISC_M]
    ft = s[L.FT0 + 0]
    v = s[L.V_M]
    v_pred = v + h / m * (u - ft - s[L.FB0] - c * v)
    a_t, b_t = friction_tangent(s, p, v_pred, h)
    a_b, b_b = _bearing_tangent(s, p, v_pred, h)
    v_new = (m * v + h * (u - a_t - a_b)) / (m + h * (b_t + b_b + c))
    dx = h * v_new
    s[L.X_M] += dx
    s[L.V_M] = v_new
    s[L.FRICTION_NM] = friction_advance(s, p, dx, h)
    _bearing_advance(s, p, dx)
    s[L.X_T] = s[L.X_M]
    s[L.V_T] = v_new
    _end_stops(s, p)
    s[L.X_M] = s[L.X_T]
    s[L.V_M] = s[L.V_T]


@kernel
def nut_force(delta: float, dv: float, k: float, c: float, half_gap: float) -> float:
    """Force through the nut for relative position delta = x_m − x_t and velocity dv."""
    if delta > half_gap:
        return k * (delta - half_gap) + c * dv
    if delta < -half_gap:
        return k * (delta + half_gap) + c * dv
    return 0.0


@kernel
def _two_mass_substep(s, p, u: float, h: float) -> None:
    mm, mt = p[L.M_MOTOR], p[L.M_TABLE]
    k, c, half = p[L.K_SCREW], p[L.C_SCREW], 0.5 * p[L.BACKLASH]
    cm, ct = p[L.VISC_M], p[L.VISC_T]
    vm, vt = s[L.V_M], s[L.V_T]
    delta = s[L.X_M] - s[L.X_T]
    if delta > half:
        spring = k * (delta - half)
        g = k * h + c
    elif delta < -half:
        spring = k * (delta + half)
        g = k * h + c
    else:
        spring = 0.0
        g = 0.0
    f_nut0 = spring + (c * (vm - vt) if g > 0.0 else 0.0)
    vt_pred = vt + h / mt * (f_nut0 - s[L.FT0] - ct * vt)
    vm_pred = vm + h / mm * (u - f_nut0 - s[L.FB0] - cm * vm)
    a_t, b_t = friction_tangent(s, p, vt_pred, h)
    a_b, b_b = _bearing_tangent(s, p, vm_pred, h)
    a11 = mm / h + b_b + cm + g
    a22 = mt / h + b_t + ct + g
    r1 = mm * vm / h + u - spring - a_b
    r2 = mt * vt / h + spring - a_t
    det = a11 * a22 - g * g
    vm_new = (r1 * a22 + g * r2) / det
    vt_new = (a11 * r2 + g * r1) / det
    dxm = h * vm_new
    dxt = h * vt_new
    s[L.X_M] += dxm
    s[L.X_T] += dxt
    s[L.V_M] = vm_new
    s[L.V_T] = vt_new
    s[L.FRICTION_NM] = friction_advance(s, p, dxt, h)
    _bearing_advance(s, p, dxm)
    _end_stops(s, p)
    s[L.COUPLING_NM] = nut_force(s[L.X_M] - s[L.X_T], s[L.V_M] - s[L.V_T], k, c, half)


@kernel
def _gap_crossing_fraction(s, p, h: float) -> float:
    """Fraction of the next step after which the nut is predicted to change contact state."""
    half = 0.5 * p[L.BACKLASH]
    delta = s[L.X_M] - s[L.X_T]
    w = s[L.V_M] - s[L.V_T]
    if w == 0.0:
        return 1.0
    delta_end = delta + h * w
    inside0 = -half <= delta <= half
    inside1 = -half <= delta_end <= half
    if inside0 == inside1:
        return 1.0
    if inside0:  # closing the gap: reaches +half (w > 0) or −half (w < 0)
        target = half if w > 0.0 else -half
    else:  # leaving contact on the side it was on
        target = half if delta > half else -half
    theta = (target - delta) / (h * w)
    if theta <= 1e-9 or theta >= 1.0:
        return 1.0
    return theta


@kernel
def plant_advance(s, p, u: float) -> None:
    """Advance the plant by one control period with torque u held constant (ZOH)."""
    n = int(p[L.N_SUB])
    h = p[L.TS] / n
    if p[L.AXIS_KIND] == L.AXIS_RIGID:
        for _ in range(n):
            _rigid_substep(s, p, u, h)
    else:
        for _ in range(n):
            theta = _gap_crossing_fraction(s, p, h)
            if theta < 1.0:
                _two_mass_substep(s, p, u, theta * h)
                _two_mass_substep(s, p, u, (1.0 - theta) * h)
            else:
                _two_mass_substep(s, p, u, h)
    s[L.TIME] += p[L.TS]
