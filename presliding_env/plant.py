"""The axis: rigid body (the paper's eq. 1) or two masses coupled through the nut with backlash.

Rigid::

    m·ẍ = u − F_table − F_bearing − (σ_t + σ_m)·ẋ

Two-mass (encoder on the motor side, friction on the table, small bearing friction)::

    m_m·ẍ_m = u − F_nut − F_bearing − σ_m·ẋ_m
    m_t·ẍ_t = F_nut − F_table − σ_t·ẋ_t
    F_nut   = side·max(0, side·(k·dz(x_m − x_t) + c·(ẋ_m − ẋ_t)))   in an overlap, else 0
    (dz = dead zone of width b, side = ±1 the edge): a Kelvin–Voigt contact that cannot pull

Integration: the control period is split into ``substeps`` steps of length h, each a
linearly implicit midpoint step.  One 2×2 linear solve gives the mean velocities
v̄ = (v + v⁺)/2 with the nut spring and damper taken at the step's midpoint and the friction
linearized by its model as F ≈ a + b·v̄ half way through the step (``tangent(…, h/2)``);
both masses then move by h·v̄, v⁺ = 2v̄ − v, and every friction state is updated exactly for
its displacement.  In contact, the relative coordinate δ = x_m − x_t takes a stretched step
ρ·h, ρ = tan(ω·h/2)/(ω·h/2) (:func:`nut_mode_stretch`), which maps the undamped nut mode
exactly from step end to step end: the plain midpoint rule rings it 0.2 % slow at the
default step, and that phase error, built up through every torque switch of the loop, was
the largest error left on approaches out of a reversal.  Second order on the nut and masses
(no numerical damping of the nut mode), A-stable for stiff presliding, stiff contact and
regularized Coulomb friction.  A step whose own path δ(τ) = δ + τ·(v̄m − v̄t) crosses a gap
edge is split there and the remainder is solved with the new contact state; so is a step
inside an overlap whose contact force crosses zero (the screw and nut separating faster than
the spring relaxes: the contact lets go before the geometric overlap closes).

Nut impacts: a sub-step that would cross a gap edge, and every sub-step for
``REFINE_WINDOW_S`` (20 ms) after a contact change, is run as ``contact_refine`` shorter
steps.  The bounces that follow an impact ring the 809 Hz nut mode in short contacts;
resolving them at h/8 takes the error on 3–120 mm closed-loop moves from 0.1–0.2 µm to
≤ 0.01 µm with friction (``docs/physics.md``) while cruise and holds keep the coarse step.

End stops: the table is stopped inelastically at ``stroke_min_mm``/``stroke_max_mm`` (position
clamped, velocity into the stop zeroed) and ``state[END_STOP]`` is set.
"""

from __future__ import annotations

import math

from . import detmath
from . import layout as L
from ._jit import kernel
from .friction.dahl import dahl_slope, dahl_update
from .friction.dispatch import friction_advance, friction_tangent
from .friction.stribeck import sign
from .friction_map import friction_scale

NUT_STRETCH_MAX_THETA = 0.25 * math.pi  # beyond ω·h = π/2 the nut mode is not resolved; ρ stays at 4/π
REFINE_WINDOW_S = 20e-3  # refine while the nut rings after a contact change (5 decay times 1/(ζω)) [s]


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
    v = s[L.V_M]
    v_pred = v + 0.5 * h / m * (u - s[L.FRICTION_NM] - s[L.FB0] - c * v)
    a_t, b_t = friction_tangent(s, p, v_pred, 0.5 * h)
    sigma = friction_scale(p, s[L.X_T] + 0.5 * h * v_pred)  # at the step's (predicted) midpoint
    a_t, b_t = sigma * a_t, sigma * b_t
    a_b, b_b = _bearing_tangent(s, p, v_pred, 0.5 * h)
    two_m = 2.0 * m / h
    v_mid = (two_m * v + u - a_t - a_b) / (two_m + b_t + b_b + c)
    dx = h * v_mid
    s[L.X_M] += dx
    s[L.V_M] = 2.0 * v_mid - v
    s[L.FRICTION_NM] = friction_advance(s, p, dx, h) * friction_scale(p, s[L.X_M])
    _bearing_advance(s, p, dx)
    s[L.X_T] = s[L.X_M]
    s[L.V_T] = s[L.V_M]
    _end_stops(s, p)
    s[L.X_M] = s[L.X_T]
    s[L.V_M] = s[L.V_T]


@kernel
def _contact_side(delta: float, half: float) -> float:
    """+1 / −1 when the nut overlaps the upper / lower edge of the gap, 0 inside it."""
    if delta > half:
        return 1.0
    if delta < -half:
        return -1.0
    return 0.0


@kernel
def _push(side: float, delta: float, dv: float, k: float, c: float, half: float) -> float:
    """Compressive Kelvin–Voigt force side·(k·(δ − side·b/2) + c·δ̇) on the edge ``side``:
    ≥ 0 while the contact pushes, < 0 where it would pull."""
    return side * (k * (delta - side * half) + c * dv)


@kernel
def contact_mode(delta: float, dv: float, k: float, c: float, half: float) -> float:
    """+1 / −1 while the nut presses on the upper / lower gap edge, 0 when free.

    Free also inside an overlap while the screw and nut separate fast enough that the
    Kelvin–Voigt force k·overlap + c·δ̇ would pull: a contact cannot pull.  Without
    backlash (a preloaded nut, both flanks in contact) the coupling is bilateral.
    """
    side = _contact_side(delta, half)
    if side != 0.0 and half > 0.0 and _push(side, delta, dv, k, c, half) < 0.0:
        return 0.0
    return side


@kernel
def nut_force(delta: float, dv: float, k: float, c: float, half_gap: float) -> float:
    """Force through the nut for relative position delta = x_m − x_t and velocity dv: the
    Kelvin–Voigt force in an overlap, clipped at 0 where it would pull (unilateral contact)."""
    side = _contact_side(delta, half_gap)
    if side == 0.0:
        return 0.0
    if half_gap == 0.0:  # no backlash: a preloaded nut, both flanks in contact
        return k * delta + c * dv
    return side * max(0.0, _push(side, delta, dv, k, c, half_gap))


@kernel
def nut_mode_stretch(p, h: float) -> float:
    """ρ = tan(θ)/θ, θ = ω·h/2, with ω = √(k/μ) the nut mode of the masses in contact.

    The implicit midpoint rule turns an oscillator of frequency ω into one of frequency
    (2/h)·atan(ω·h/2): 0.2 % slow at the default 16 sub-steps, a phase error that grows through
    every ringing of the nut.  Stepping the relative coordinate by ρ·h (and the centre of
    mass by h) maps the undamped nut mode exactly from step end to step end, while the slow
    dynamics and statics keep their values (ρ → 1 as ω·h → 0).  A nut too stiff for the
    sub-step (ω·h > π/2, fewer than four steps per oscillation) keeps ρ = 4/π: any ρ > 0 is
    A-stable, but an unresolved mode has no frequency to match.
    """
    mm, mt, k = p[L.M_MOTOR], p[L.M_TABLE], p[L.K_SCREW]
    theta = min(0.5 * h * math.sqrt(k * (mm + mt) / (mm * mt)), NUT_STRETCH_MAX_THETA)
    if theta < 1e-4:
        return 1.0
    return detmath.tan_reduced(theta) / theta


@kernel
def _two_mass_midpoint(s, p, u: float, h: float, side: float):
    """Solve one implicit-midpoint step of length h for the mean velocities (vm̄, vt̄).

    ``side`` is the nut contact during the step (+1 / −1 on the upper / lower gap edge,
    0 free in the gap).  In contact the relative coordinate δ = x_m − x_t is stepped by ρ·h
    (:func:`nut_mode_stretch`): its inertia μ = m_m·m_t/(m_m + m_t) enters as μ/ρ and the
    spring's midpoint increment as k·ρ·h/2.  Returns the mean velocities (vm̄, vt̄) and the
    mean velocities that move the positions (they differ by (ρ − 1)·w̄ split by the mass
    ratio, w̄ = vm̄ − vt̄).
    """
    mm, mt = p[L.M_MOTOR], p[L.M_TABLE]
    k, c, half = p[L.K_SCREW], p[L.C_SCREW], 0.5 * p[L.BACKLASH]
    cm, ct = p[L.VISC_M], p[L.VISC_T]
    vm, vt = s[L.V_M], s[L.V_T]
    inv_h = 1.0 / h
    if side != 0.0:
        rho = nut_mode_stretch(p, h)
        spring = k * (s[L.X_M] - s[L.X_T] - side * half)
        f_nut0 = spring + c * (vm - vt)
        g = 0.5 * k * rho * h + c
        extra = 2.0 * inv_h * (1.0 / rho - 1.0) * mm * mt / (mm + mt)  # μ/ρ − μ on the relative mode
    else:
        rho = 1.0
        spring = f_nut0 = g = extra = 0.0
    two_mm, two_mt = 2.0 * mm * inv_h, 2.0 * mt * inv_h
    vt_pred = vt + (f_nut0 - s[L.FRICTION_NM] - ct * vt) / two_mt
    vm_pred = vm + (u - f_nut0 - s[L.FB0] - cm * vm) / two_mm
    a_t, b_t = friction_tangent(s, p, vt_pred, 0.5 * h)
    sigma = friction_scale(p, s[L.X_T] + 0.5 * h * vt_pred)  # at the step's (predicted) midpoint
    a_t, b_t = sigma * a_t, sigma * b_t
    a_b, b_b = _bearing_tangent(s, p, vm_pred, 0.5 * h)
    g_all = g + extra
    a11 = two_mm + b_b + cm + g_all
    a22 = two_mt + b_t + ct + g_all
    w0 = extra * (vm - vt)
    r1 = two_mm * vm + u - spring - a_b + w0
    r2 = two_mt * vt + spring - a_t - w0
    inv_det = 1.0 / (a11 * a22 - g_all * g_all)
    vm_mid = (r1 * a22 + g_all * r2) * inv_det
    vt_mid = (a11 * r2 + g_all * r1) * inv_det
    shift = (rho - 1.0) * (vm_mid - vt_mid) / (mm + mt)
    return vm_mid, vt_mid, vm_mid + shift * mt, vt_mid - shift * mm


@kernel
def _two_mass_apply(s, p, mids, h: float) -> None:
    """Move both masses by h times their position velocities, set v⁺ = 2v̄ − v and advance
    the friction states."""
    vm_mid, vt_mid, vm_pos, vt_pos = mids
    dxm = h * vm_pos
    dxt = h * vt_pos
    s[L.X_M] += dxm
    s[L.X_T] += dxt
    s[L.V_M] = 2.0 * vm_mid - s[L.V_M]
    s[L.V_T] = 2.0 * vt_mid - s[L.V_T]
    s[L.FRICTION_NM] = friction_advance(s, p, dxt, h) * friction_scale(p, s[L.X_T])
    _bearing_advance(s, p, dxm)
    _end_stops(s, p)


@kernel
def _two_mass_substep(s, p, u: float, h: float, coarse: bool) -> bool:
    """One sub-step; split where the contact mode changes along the step (≤ 4 splits).

    The mode changes where the step's own δ path δ(τ) = δ + τ·(v̄m − v̄t) crosses a gap edge,
    or, inside an overlap, where the contact force side·(k·overlap + c·δ̇) crosses zero (the
    contact lets go, or takes hold again); that crossing is interpolated linearly between the
    step's ends.  A ``coarse`` step that would change the mode is not taken: returns False,
    state unchanged.
    """
    k, c, half = p[L.K_SCREW], p[L.C_SCREW], 0.5 * p[L.BACKLASH]
    left = h
    side = contact_mode(s[L.X_M] - s[L.X_T], s[L.V_M] - s[L.V_T], k, c, half)
    mids = _two_mass_midpoint(s, p, u, left, side)
    for _ in range(4):
        delta0, w0 = s[L.X_M] - s[L.X_T], s[L.V_M] - s[L.V_T]
        delta1, w1 = delta0 + left * (mids[2] - mids[3]), 2.0 * (mids[0] - mids[1]) - w0
        side1 = contact_mode(delta1, w1, k, c, half)
        if side1 == side:
            break
        if coarse:
            return False
        geo0, geo1 = _contact_side(delta0, half), _contact_side(delta1, half)
        if geo0 != geo1:  # a gap edge: leaving the overlap, or closing the gap
            edge = geo0 * half if geo0 != 0.0 else geo1 * half
            theta = (edge - delta0) / (delta1 - delta0)
            new_side = 0.0 if geo0 != 0.0 else geo1  # into the gap, or onto the edge reached
        else:  # inside one overlap: the contact force crosses zero
            f0, f1 = _push(geo0, delta0, w0, k, c, half), _push(geo0, delta1, w1, k, c, half)
            theta = f0 / (f0 - f1)
            new_side = 0.0 if side != 0.0 else geo0
        if theta >= 1.0 - 1e-9:
            break
        if theta > 1e-9:
            tau = theta * left
            _two_mass_apply(s, p, _two_mass_midpoint(s, p, u, tau, side), tau)
            left -= tau
        side = new_side
        s[L.REFINE] = math.ceil(REFINE_WINDOW_S * p[L.SUBSTEPS] / p[L.TS])  # coarse sub-steps in the window
        mids = _two_mass_midpoint(s, p, u, left, side)
    _two_mass_apply(s, p, mids, left)
    return True


@kernel
def plant_advance(s, p, u: float) -> None:
    """Advance the plant by one control period with torque u held constant (ZOH)."""
    n = int(p[L.SUBSTEPS])
    h = p[L.TS] / n
    if p[L.AXIS_KIND] == L.AXIS_RIGID:
        for _ in range(n):
            _rigid_substep(s, p, u, h)
    else:
        m = int(p[L.CONTACT_REFINE])
        coarse = m > 1
        for _ in range(n):
            if s[L.REFINE] > 0.0 or not _two_mass_substep(s, p, u, h, coarse):
                s[L.REFINE] = max(s[L.REFINE] - 1.0, 0.0)
                for _ in range(m):
                    _two_mass_substep(s, p, u, h / m, False)
        half = 0.5 * p[L.BACKLASH]
        s[L.COUPLING_NM] = nut_force(s[L.X_M] - s[L.X_T], s[L.V_M] - s[L.V_T], p[L.K_SCREW], p[L.C_SCREW], half)
    s[L.TIME] += p[L.TS]
