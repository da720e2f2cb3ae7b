"""Reference controllers: P-PI (the paper's eqs. 3–4), PI-PI (eq. 11), P-PI-FFFO (eqs. 17–21).

All three share one numba kernel, :func:`controller_step`, that the episode simulator, the
environments and the thin Python wrappers below call.  Discrete forms (Ts = control period)::

    v_cmd = sat_vmax(P·e + x_int),  x_int += I·e·Ts          (PI-PI only, e = x_ref − x̂)
    u_PI  = Kp·(v_cmd − v̂) + v_int,  v_int += Ki·(v_cmd − v̂)·Ts
    u     = sat_umax(u_PI + F̂ + u_AG + Δu)                    (F̂ only with the FFFO)
    u_AG  = sat_ag(kv_ag·(c_ag·e − v̂))  while x_ref holds, else 0   (approach gain, off by default)

With the 2-DOF trajectory on, x_ref is the trajectory's position (:func:`trajectory_step`);
with its one-sided landing on, u_AG also acts while the trajectory's short target closes in.

Anti-windup (on by default): an integrator does not integrate while the torque (or, for the
outer one, the velocity reference) is saturated and its input pushes further into the limit.
The PI-PI outer integrator integrates only while the reference holds (x_ref unchanged from
the previous period), as positioning drives do: integrating the tracking lag of a 500 mm/s
ramp would wind it up and make PI-PI overshoot even without friction.

FFFO (driven by ẋin = v_cmd, the P-loop output)::

    f     = u_prev − m_n·â − c_n·v̂ − F_n(v̂)                 (18) nominal 2SEP copy on the encoder
    F̂⁺    = (S + f) + (F̂ + Δz1 − (S + f))·exp(−B·|Δx_in|/|S|)  (19)–(21), exact for L = B|ẋin|/|S|

with Δx_in = v_cmd·Ts and z1 the 2SEP presliding state driven by Δx_in.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, ClassVar

import numpy as np

from . import detmath
from . import layout as L
from ._jit import kernel
from ._validate import check_range
from .fields import documented, param, validate_fields
from .friction.twosep import M_Z1, TwoSEPParams, lag_update, memory_update
from .params import AxisParams
from .sensors import lowpass
from .slots import pack_block


@kernel
def fffo_step(s, p, v_in: float, residual_tau_s: float) -> float:
    """One FFFO sample; returns the friction estimate F̂ to add to the PI output
    (``residual_tau_s``: the residual's low-pass time constant)."""
    ts = p[L.TS]
    fc, fs, vs, delta, k, b = p[L.NOM_FC], p[L.NOM_FS], p[L.NOM_VS], p[L.NOM_DELTA], p[L.NOM_K], p[L.NOM_B]
    # nominal model driven by the measured motion (input to eq. 18)
    dx_meas = s[L.X_MEAS] - s[L.X_MEAS_PREV]
    z1_old = s[L.FN_MEM + M_Z1]
    z1 = memory_update(s, L.FN_MEM, dx_meas, fc, k)
    f_nom = lag_update(s[L.FN_F], z1 - z1_old, dx_meas, s[L.V_MEAS], fc, fs, vs, delta, b)
    s[L.FN_F] = f_nom
    accel = (s[L.V_MEAS] - s[L.V_MEAS_PREV]) / ts
    f_raw = s[L.U_APPLIED] - p[L.NOM_M] * accel - p[L.NOM_C] * s[L.V_MEAS] - f_nom  # eq. 18
    f_res = lowpass(s[L.FO_RESID], f_raw, ts, residual_tau_s)
    s[L.FO_RESID] = f_res
    # observer driven by the P-loop output (eqs. 19–21)
    dx_in = v_in * ts
    z1_old = s[L.FO_MEM + M_Z1]
    z1 = memory_update(s, L.FO_MEM, dx_in, fc, k)
    fhat = f_res + lag_update(s[L.FO_FHAT] - f_res, z1 - z1_old, dx_in, v_in, fc, fs, vs, delta, b)
    s[L.FO_FHAT] = fhat
    return fhat


ID_MIN_TORQUE_NM = 0.2  # identification: samples under at least this torque, of one sign
ID_SETTLE_PERIODS = 6.0  # ... held for this many periods (the nut has crossed its gap)
ID_MIN_SPEED = 1.0  # ... while moving faster than this [mm/s]
ID_ACCEL_SCALE = 3.0e4  # the prior's acceleration scale [mm/s^2]
ID_FILTER_S = 2e-3  # torque and acceleration pass the same low-pass: above the nut mode the motor moves alone


@kernel
def identify_step(s, p) -> None:
    """2-DOF with ``identify_inertia``: one sample of the online least-squares fit
    u = J·a + Fc·sign(v) + c_n·v on the motor encoder, with the nominal J and Fc as a prior
    worth ``identify_prior_samples`` samples at 30,000 mm/s².  a and v come from the last
    three readings, u is the mean torque applied over the last two periods, and all three
    pass the same 2 ms low-pass before they enter the sums: above the nut mode the motor moves
    without the table, and unfiltered samples put the estimate 17 % low.  Only samples under a
    torque of one sign for six periods, above 0.2 Nm and 1 mm/s, count (the nut is then in
    contact, not crossing its gap).  Updates ``ID_J`` and ``ID_FC``, clamped to 0.5–2× and 0–3×
    the nominal."""
    ts = p[L.TS]
    jn, fn = p[L.FF_M], p[L.FF_FC]
    x0, x1, x2 = s[L.X_MEAS], s[L.X_MEAS_PREV], s[L.ID_X2]
    u1, u0 = s[L.U_APPLIED], s[L.ID_U1]
    if s[L.ID_J] == 0.0:  # first sample: start from the nominal model, no history yet
        s[L.ID_J], s[L.ID_FC] = jn, fn
        s[L.ID_X2], s[L.ID_U1] = x0, u1
        return
    if u1 * u0 > 0.0:
        s[L.ID_RUN] += 1.0
    else:
        s[L.ID_RUN] = 0.0
    a = (x0 - 2.0 * x1 + x2) / (ts * ts)
    v = (x0 - x2) / (2.0 * ts)
    u = 0.5 * (u0 + u1) - p[L.FF_C] * v
    sg = 1.0 if v > 0.0 else -1.0
    s[L.ID_UF] = lowpass(s[L.ID_UF], u, ts, ID_FILTER_S)
    s[L.ID_AF] = lowpass(s[L.ID_AF], a, ts, ID_FILTER_S)
    s[L.ID_SF] = lowpass(s[L.ID_SF], sg, ts, ID_FILTER_S)
    if s[L.ID_RUN] >= ID_SETTLE_PERIODS:
        if abs(u) >= ID_MIN_TORQUE_NM and abs(v) >= ID_MIN_SPEED:
            a, u, sg = s[L.ID_AF], s[L.ID_UF], s[L.ID_SF]
            s[L.ID_SAA] += a * a
            s[L.ID_SAS] += a * sg
            s[L.ID_SAU] += a * u
            s[L.ID_SSU] += sg * u
            s[L.ID_N] += 1.0
            w = p[L.ID_PRIOR]
            a2 = w * ID_ACCEL_SCALE * ID_ACCEL_SCALE
            m11, m12, m22 = s[L.ID_SAA] + a2, s[L.ID_SAS], s[L.ID_N] + w
            b1, b2 = s[L.ID_SAU] + a2 * jn, s[L.ID_SSU] + w * fn
            det = m11 * m22 - m12 * m12
            if det > 0.0:
                j = (b1 * m22 - m12 * b2) / det
                f = (m11 * b2 - m12 * b1) / det
                s[L.ID_J] = min(2.0 * jn, max(0.5 * jn, j))
                s[L.ID_FC] = min(3.0 * fn, max(0.0, f))
    s[L.ID_X2] = x1
    s[L.ID_U1] = u1


@kernel
def set_reference_ahead(s, p, x_ref, k: int) -> None:
    """Give a 2-DOF controller with ``trajectory_preview_periods`` = H its preview: x_ref[k + H]
    (the last sample past the end).  Every loop that runs a controller over a reference array
    calls it before the period's controller step; it does nothing when H is 0."""
    h = int(p[L.TG_PREVIEW])
    if h > 0:
        s[L.PV_AHEAD] = x_ref[min(k + h, x_ref.size - 1)]


PREVIEW_BRAKE_SHARE = 0.8  # braking onto the look-ahead: stop within this share of its horizon


@kernel
def trajectory_step(s, p, x_ref: float):
    """2-DOF: advance the acceleration-limited trajectory that chases the reference; returns
    its (position, velocity, acceleration) for this period and whether the reference itself
    moved since the last period (False in a run's first period).

    The trajectory moves toward x_ref as fast as it can while still able to stop there at
    the acceleration limit A: in sampled form, from n decelerating periods, velocity
    A·Ts·n with A·Ts²·n(n + 1)/2 = the distance left, at most the distance left per period
    and the axis' speed limit.  It never passes a reference that moves away from it or
    holds (a step that would is shortened to land on it; that one step may exceed A by a few
    per cent), starts where the reference starts, and lands on a holding reference exactly.

    One-sided landing (``LD_MM`` > 0): the trajectory aims ``LD_MM`` short of the reference,
    on the side it comes from (the direction of the reference's last motion); once it has
    stopped there, the offset decays with time constant ``LD_TAU``, so the axis enters the
    band before reaching the target and closes the last microns slowly instead of braking
    onto the target at full deceleration.

    Braking onto the look-ahead (``TG_PREVIEW_ACCEL`` > 0): while the reference moves, the
    trajectory brakes toward the look-ahead point at v_ref / (PREVIEW_BRAKE_SHARE·H·Ts), the
    gentlest deceleration that still stops within that share of the horizon, but at least
    ``TG_PREVIEW_ACCEL`` and at most A; it speeds up at A as before.

    Braking plan (``TG_PLAN`` on, with ``TG_PREVIEW_ACCEL``): once the look-ahead point has
    stopped, the braking rate is decided once for the move (:func:`brake_plan`): the full A if
    the trajectory cannot reach the point before the reference does even at A (short, fast
    moves: time-optimal), else the gentle rate above (it would arrive early).  Until the
    look-ahead point stops, and at the start of a run (no history: taken as late), as above.

    Sampled-exact (``TG_ZOH`` on): the same target, advanced by :func:`zoh_advance`, and the
    velocity returned is the trajectory's mean velocity over the last period.
    """
    a_max, ts = p[L.TG_ACCEL], p[L.TS]
    if s[L.TG_READY] == 0.0:
        s[L.TG_R], s[L.TG_W], s[L.TG_READY] = x_ref, 0.0, 1.0
        s[L.LD_XREF], s[L.LD_OFFSET], s[L.LD_CREEP] = x_ref, 0.0, 1.0
        s[L.PV_PREV] = x_ref
        s[L.PV_AHEAD_PREV], s[L.PV_STILL], s[L.PV_PLAN] = s[L.PV_AHEAD], p[L.TG_PREVIEW], 0.0  # no history: late
    r, w = s[L.TG_R], s[L.TG_W]
    a_brake = a_max
    x_prev = s[L.PV_PREV]
    moving = x_ref != x_prev  # the reference itself moved since the last period
    s[L.PV_PREV] = x_ref
    if p[L.TG_PLAN] != 0.0:
        if s[L.PV_AHEAD] != s[L.PV_AHEAD_PREV]:  # the look-ahead point moves: no plan yet
            s[L.PV_STILL], s[L.PV_PLAN] = 0.0, 0.0
        else:
            s[L.PV_STILL] += 1.0
        s[L.PV_AHEAD_PREV] = s[L.PV_AHEAD]
    if p[L.TG_PREVIEW] > 0.0 and moving:  # chase where the reference will be H periods on
        if p[L.TG_PREVIEW_ACCEL] > 0.0:  # brake as gently as stops within PREVIEW_BRAKE_SHARE of the horizon
            v_ref = abs(x_ref - x_prev) / ts
            a_brake = min(a_max, max(p[L.TG_PREVIEW_ACCEL], v_ref / (PREVIEW_BRAKE_SHARE * p[L.TG_PREVIEW] * ts)))
            if p[L.TG_PLAN] != 0.0 and s[L.PV_STILL] > 0.0:  # the look-ahead point has stopped: decide once
                if s[L.PV_PLAN] == 0.0:
                    t_left = max(p[L.TG_PREVIEW] - s[L.PV_STILL], 0.0) * ts  # until the reference gets there
                    s[L.PV_PLAN] = brake_plan(s[L.PV_AHEAD] - r, w, t_left, a_max, a_brake, p[L.V_MAX])
                a_brake = s[L.PV_PLAN]
        x_ref = s[L.PV_AHEAD]
    if p[L.LD_MM] > 0.0:
        if x_ref != s[L.LD_XREF]:  # the reference moves: aim short again, on the side it comes from
            s[L.LD_DIR] = 1.0 if x_ref > s[L.LD_XREF] else -1.0
            s[L.LD_OFFSET] = p[L.LD_MM]
            s[L.LD_CREEP] = 0.0
        s[L.LD_XREF] = x_ref
        aim = x_ref - s[L.LD_DIR] * s[L.LD_OFFSET]
        if s[L.LD_CREEP] == 0.0 and w == 0.0 and abs(aim - r) < 1e-9:
            s[L.LD_CREEP] = 1.0
        if s[L.LD_CREEP] != 0.0 and not moving:  # close in only once the reference itself holds
            tau = p[L.LD_TAU]
            s[L.LD_OFFSET] *= tau / (tau + ts)
            aim = x_ref - s[L.LD_DIR] * s[L.LD_OFFSET]
        x_ref = aim
    d = x_ref - r
    if p[L.TG_ZOH] != 0.0:
        r_new, w_new, a = zoh_advance(r, w, d, a_max, a_brake, p[L.V_MAX], ts)
        w_fb = w - 0.5 * s[L.TG_A] * ts  # its mean velocity over the last period: what the encoder's difference sees
        s[L.TG_R], s[L.TG_W], s[L.TG_A] = r_new, w_new, a
        return r, w_fb, a, moving
    n = math.sqrt(0.25 + 2.0 * abs(d) / (a_brake * ts * ts)) - 0.5
    speed = min(a_brake * ts * n, abs(d) / ts, p[L.V_MAX])
    w_des = speed if d > 0.0 else -speed
    lim = a_max if (w_des - w) * w > 0.0 or w == 0.0 else a_brake  # speeding up, or braking
    a = min(lim, max(-lim, (w_des - w) / ts))
    w_new = w + a * ts
    if (d > 0.0 and w_new * ts > d) or (d < 0.0 and w_new * ts < d):  # would pass it: land on it
        w_new = d / ts
        a = (w_new - w) / ts
    s[L.TG_R], s[L.TG_W], s[L.TG_A] = r + w_new * ts, w_new, a
    return r, w, a, moving  # where the trajectory is now (the encoder's instant) and its next acceleration


@kernel
def arrival_time(d: float, w: float, a_up: float, a_down: float, v_max: float) -> float:
    """Time for the trajectory to stop d (> 0) ahead from speed w (≥ 0, toward it): speed up at
    a_up to the braking curve of a_down, then brake (cruising at v_max if it gets there);
    infinite if it cannot stop within d."""
    if w * w > 2.0 * a_down * d:
        return math.inf
    vp = math.sqrt((d + w * w / (2.0 * a_up)) / (0.5 / a_up + 0.5 / a_down))
    if vp <= v_max:
        return (vp - w) / a_up + vp / a_down
    cruise = d - (v_max * v_max - w * w) / (2.0 * a_up) - v_max * v_max / (2.0 * a_down)
    return (v_max - w) / a_up + v_max / a_down + cruise / v_max


@kernel
def brake_plan(d: float, w: float, t_left: float, a_max: float, a_gentle: float, v_max: float) -> float:
    """The braking onto a look-ahead point that has just stopped d ahead of the trajectory
    (velocity w), decided once: a_max if even so the trajectory cannot get there before the
    reference does (t_left from now), or if it moves away; a_gentle if it would arrive early."""
    if d * w < 0.0 or d == 0.0:
        return a_max
    if arrival_time(abs(d), abs(w), a_max, a_max, v_max) >= t_left:
        return a_max
    return a_gentle


@kernel
def zoh_advance(r: float, w: float, d: float, a_max: float, a_brake: float, v_max: float, ts: float):
    """One period of the sampled-exact trajectory (``trajectory_zoh``): from position r and
    velocity w with d still to go, returns the next (position, velocity) and the acceleration
    a over the period, with the position advancing by the mean of the two velocities, as a
    rigid body does under the held torque J·a.  The nominal plant driven by the feed-forward
    therefore follows it exactly at every sample.

    The new velocity is the largest (speeding up at most at a_max, braking at most at
    a_brake) from which the rest can still be braked at a_brake without passing: braking m
    whole periods at a_brake and one last period from the remainder to rest covers
    Ts·((m + ½)·w' − a_brake·Ts·m(m + 1)/2), linear in w' between multiples of a_brake·Ts,
    so the velocity that lands exactly is found in closed form.  It lands on a holding
    target with zero velocity and never passes it; a target it cannot stop for within this
    period (a reference that steps back) is landed on with the velocity set to zero."""
    if d == 0.0 and w == 0.0:
        return r, 0.0, 0.0
    sgn = 1.0 if d > 0.0 else -1.0
    dd = abs(d)
    v = w * sgn  # speed toward the target (negative: moving away from it)
    c = dd - 0.5 * v * ts  # what is left after this period's half of the current speed
    if c <= 0.0:  # even stopping within this period reaches the target: land on it
        return r + d, 0.0, -w / ts
    q = c / (a_brake * ts * ts)
    m = math.floor(0.5 * (math.sqrt(1.0 + 8.0 * q) - 1.0))
    speed = min(a_brake * ts * (q + 0.5 * m * (m + 1.0)) / (m + 1.0), v_max)
    v_new = min(max(speed, v - a_brake * ts), v + a_max * ts)
    if 0.5 * (v + v_new) * ts > dd:  # rounding: never pass it
        return r + d, 0.0, -w / ts
    return r + 0.5 * (v + v_new) * ts * sgn, v_new * sgn, (v_new - v) / ts * sgn


@kernel
def controller_step(s, p, x_ref: float, u_residual: float) -> float:
    """Reference controller + residual → saturated torque command [Nm]. Updates s.

    With the 2-DOF feed-forward on (``TG_ACCEL`` > 0) the loop tracks the trajectory of
    :func:`trajectory_step` instead of the reference itself, with its velocity added to the
    velocity command and the nominal model's torque for it added to the torque."""
    ts = p[L.TS]
    ctrl = p[L.CTRL]
    u_max = p[L.U_MAX]
    x_raw_prev = s[L.X_RAW_PREV]  # the reference itself, one period ago (X_REF_PREV: the trajectory's)
    s[L.X_RAW_PREV] = x_ref
    fallback = p[L.DD_ON] != 0.0
    mode = 0.0  # delay fallback: 0 not known yet, 1 no delay, 2 delayed
    if fallback:
        mode = delay_read(s, p)
    safe = mode == 2.0  # the delay-safe loop: FFFO, its own gains, no trajectory, no approach gain
    two_dof = ctrl != L.CTRL_NONE and p[L.TG_ACCEL] > 0.0 and not safe
    w_ff = 0.0
    u_ff = 0.0
    jm = p[L.FF_M]
    ref_moving = False
    if two_dof:
        fc = p[L.FF_FC]
        if p[L.ID_ON] != 0.0:
            identify_step(s, p)
            jm = s[L.ID_J]
            if p[L.ID_FC_ON] != 0.0:
                fc = s[L.ID_FC]
        x_ref, w_ff, a_ff, ref_moving = trajectory_step(s, p, x_ref)  # ref_moving: rule 2 applies
        u_ff = jm * a_ff + p[L.FF_C] * w_ff + fc * detmath.tanh(w_ff)
    gain = 1.0  # the velocity loop's gain scale
    if safe and p[L.DD_SCHED] != 0.0:  # the feed-forward's inertia (jm: FF_M so far) over the FFFO's nominal one
        if p[L.ID_ON] != 0.0:  # the identification goes on
            identify_step(s, p)
            jm = s[L.ID_J]
        gain = max(1.0, jm / p[L.NOM_M])
    e = x_ref - s[L.X_MEAS]
    holding = x_ref == s[L.X_REF_PREV]  # the (trajectory's) reference did not move since the last period
    u_base = 0.0
    ev = 0.0
    v_clipped = False
    if ctrl != L.CTRL_NONE:
        v_cmd = (p[L.DD_P] if safe else p[L.PGAIN]) * e + s[L.INT_X]
        if two_dof:
            v_cmd += w_ff
        elif safe and p[L.DD_VFF] > 0.0:  # a share of the reference's own velocity: less lag behind it
            v_cmd += p[L.DD_VFF] * (x_ref - x_raw_prev) / ts  # x_ref is the reference itself here
        v_max = p[L.V_MAX]
        if v_cmd > v_max:
            v_cmd = v_max
            v_clipped = True
        elif v_cmd < -v_max:
            v_cmd = -v_max
            v_clipped = True
        s[L.V_CMD] = v_cmd
        ev = v_cmd - s[L.V_MEAS]
        u_base = gain * (p[L.DD_KP] if safe else p[L.KP]) * ev + s[L.INT_V]
        if ctrl == L.CTRL_FFFO and (safe or not fallback):
            fhat = fffo_step(s, p, v_cmd, p[L.DD_TAU] if safe else p[L.NOM_F_TAU])
            if not (safe and holding and abs(e) < p[L.DD_DEADBAND]):  # outside the deadband
                u_base += fhat
        if two_dof:
            u_base += u_ff
        kv_ag = p[L.AG_KV]
        landing = two_dof and p[L.LD_MM] > 0.0 and s[L.LD_CREEP] != 0.0  # the short target creeps in
        if kv_ag > 0.0 and (mode == 1.0 or not fallback) and (holding or landing):
            lim = p[L.AG_LIMIT]
            u_base += min(lim, max(-lim, kv_ag * (p[L.AG_C] * e - s[L.V_MEAS])))
    s[L.U_BASE] = u_base
    u = u_base + u_residual
    if two_dof and p[L.BG_SHARE] > 0.0 and ref_moving and s[L.PV_STILL] > 0.0:  # rule 2 applies; the goal is known
        u = brake_guard(u, s[L.PV_AHEAD] - s[L.X_MEAS], s[L.V_MEAS], jm, p[L.BG_SHARE] * u_max, p[L.BG_MM])
    saturated = False
    if u > u_max:
        u = u_max
        saturated = True
    elif u < -u_max:
        u = -u_max
        saturated = True
    s[L.SATURATED] = 1.0 if saturated else 0.0
    if ctrl != L.CTRL_NONE:
        aw = p[L.ANTIWINDUP] != 0.0
        if not (aw and saturated and ev * u > 0.0):
            s[L.INT_V] += gain * p[L.KI] * ev * ts
        if ctrl == L.CTRL_PIPI and holding and not (aw and (v_clipped or saturated) and e * u > 0.0):
            s[L.INT_X] += p[L.IGAIN] * e * ts
    if fallback:
        delay_arm(s, p, u, mode)
    s[L.X_REF_PREV] = x_ref
    return u


@kernel
def brake_guard(u: float, d: float, v: float, jm: float, u_trip: float, margin: float) -> float:
    """Braking guard: an axis at velocity v toward a goal d ahead that needs more than u_trip of
    braking torque (inertia jm, no help from friction counted) to stop within ``margin`` past
    it gets at least the torque that does; otherwise u unchanged."""
    if d * v <= 0.0 or abs(d) <= margin:
        return u
    u_need = jm * v * v / (2.0 * (abs(d) + margin))
    if u_need <= u_trip:
        return u
    return min(u, -u_need) if v > 0.0 else max(u, u_need)


@kernel
def delay_read(s, p) -> float:
    """Delay fallback, before the period's command: read the response to last period's
    torque step, if one was armed (its displacement change over the undelayed ½·Δu/J·Ts²:
    about 1 and more without delay, about 0 with it, as the step has not reached the plant),
    and count the periods at rest.  Returns the mode (0 not known, 1 no delay, 2 delayed)."""
    mode = s[L.DD_MODE]
    if mode != 0.0:
        return mode
    dx = s[L.X_MEAS] - s[L.X_MEAS_PREV]
    if s[L.DD_WAIT] != 0.0:
        mode = 1.0 if (dx - s[L.DD_DX0]) / s[L.DD_EXPECT] >= p[L.DD_RATIO] else 2.0
        s[L.DD_MODE] = mode
        s[L.DD_WAIT] = 0.0
    if abs(dx) > p[L.DD_REST_MM]:
        s[L.DD_BUSY] = p[L.DD_REST_PERIODS]
    elif s[L.DD_BUSY] > 0.0:
        s[L.DD_BUSY] -= 1.0
    return mode


@kernel
def delay_arm(s, p, u: float, mode: float) -> None:
    """Delay fallback, after the period's command: arm the test on a torque step of at least
    ``delay_step_nm`` from rest while the delay is not known yet."""
    du = u - s[L.DD_UPREV]
    if mode == 0.0 and s[L.DD_WAIT] == 0.0 and s[L.DD_BUSY] == 0.0 and abs(du) >= p[L.DD_STEP]:
        s[L.DD_WAIT] = 1.0
        s[L.DD_EXPECT] = 0.5 * du / p[L.FF_M] * p[L.TS] * p[L.TS]
        s[L.DD_DX0] = s[L.X_MEAS] - s[L.X_MEAS_PREV]
    s[L.DD_UPREV] = u


# ---------------------------------------------------------------------------------------
# Thin Python objects: gains + nominal model, packing, reset(), step() and predict()


@documented
@dataclass(frozen=True)
class Controller:
    """Base of the reference controllers (paper gains by default).

    {fields}

    The approach gain adds ``u_AG = sat(approach_kv·(approach_c·e − v̂))`` to the torque while
    the reference holds (x_ref equal to the previous period's): after a stop, a velocity
    command steeper than the position loop's P·e, tracked with its own velocity gain.  The
    velocity loop's integrator absorbs a torque offset only at Ki/Kp = 10 1/s, so for the last
    tens of milliseconds of an approach ``u_AG`` shifts the velocity by up to
    ``approach_limit_nm/kp`` (20 mm/s), where the linear approach P·e has become slow.  It is
    what :class:`PPIFFFOAG` ("p-pi-fffo-ag") adds to the FFFO.
    """

    name: ClassVar[str] = ""
    kind: ClassVar[int] = L.CTRL_NONE
    kp: float = param(0.01, "velocity-loop proportional", "Nm/(mm/s)", low=0, high=100)
    ki: float = param(0.1, "velocity-loop integral", "Nm/mm", low=0, high=1e4)
    p: float = param(100.0, "position-loop gain", "1/s", low=0, high=1e5)
    antiwindup: bool = param(True, "conditional integration at saturation")
    approach_kv: float = param(0.0, "approach gain while the reference holds (0: off)", "Nm/(mm/s)", low=0, high=1)
    approach_c: float = param(300.0, "its velocity command per mm of error", "1/s", low=0, high=1e5)
    approach_limit_nm: float = param(0.2, "its torque limit", "Nm", low=0, high=100, low_open=True)
    trajectory_accel_mm_s2: float = param(
        0.0, "2-DOF: acceleration limit of the trajectory the loop tracks (0: off)", "mm/s²", low=0, high=1e8
    )
    ff_inertia: float = param(0.0, "2-DOF torque feed-forward: inertia × trajectory acceleration", "Nm·s²/mm",
                              low=0, high=1)  # fmt: skip
    ff_viscous: float = param(0.0, "... + viscous × trajectory velocity", "Nm·s/mm", low=0, high=1)
    ff_coulomb_nm: float = param(0.0, "... + Coulomb level × tanh(velocity / 1 mm/s)", "Nm", low=0, high=1.9)
    landing_offset_mm: float = param(
        0.0, "2-DOF: the trajectory stops this far short of a holding reference (0: on it)", "mm", low=0, high=1
    )
    landing_tau_s: float = param(0.01, "... then closes that offset with this time constant", "s", low=0, high=1,
                                 low_open=True)  # fmt: skip
    identify_inertia: bool = param(
        False, "2-DOF: feed-forward inertia and Coulomb level identified online (least squares on the encoder)"
    )
    identify_prior_samples: float = param(1.0, "... the nominal model's weight, in samples", low=0, high=1e6)
    identify_coulomb: bool = param(True, "... the Coulomb level from the estimate too (off: the nominal one)")
    brake_guard_share: float = param(
        0.0, "2-DOF braking guard (needs trajectory_brake_plan): while the reference still moves and the look-ahead "
        "point has stopped, an axis that needs more than this share of the torque limit (at the feed-forward's "
        "inertia, no help from friction counted) to stop there brakes with at least what it needs (0: off)",
        low=0, high=1,
    )  # fmt: skip
    brake_guard_margin_mm: float = param(
        0.005, "... what it needs to stop within this past the look-ahead point; it lets go inside it", "mm",
        low=0, high=1,
    )  # fmt: skip
    trajectory_preview_periods: int = param(
        0, "2-DOF: while the reference moves, the trajectory chases it this many periods ahead (0: off)",
        low=0, high=1000,
    )  # fmt: skip
    trajectory_preview_accel_mm_s2: float = param(
        0.0, f"... braking onto it while the reference moves: as gently as stops within {PREVIEW_BRAKE_SHARE:.0%} of "
        "the horizon at the reference's speed, at least this (0: off, trajectory_accel_mm_s2)", "mm/s²",
        low=0, high=1e8,
    )  # fmt: skip
    trajectory_brake_plan: bool = param(
        False,
        "... and decided once per move, when the look-ahead point stops: at the full rate if the "
        "trajectory cannot get there before the reference even so, else the gentle one (needs "
        "trajectory_preview_accel_mm_s2)",
    )
    trajectory_zoh: bool = param(
        False, "2-DOF: the trajectory advances by the mean of its velocities, as the plant does under the held "
        "feed-forward torque, so the nominal plant follows it exactly; the velocity feed-forward is its mean "
        "velocity over the last period, what the encoder's difference measures (off: by the new velocity)",
    )  # fmt: skip
    delay_fallback: bool = param(
        False, "read a one-period computation delay off the first torque step from rest; on a delay run the "
        "delay-safe FFFO loop (no trajectory, no approach gain), else the loop as configured without the FFFO; "
        "no approach gain until then",
    )  # fmt: skip
    delay_step_nm: float = param(0.5, "... a commanded torque step of at least this qualifies", "Nm", low=0,
                                 high=100, low_open=True)  # fmt: skip
    delay_ratio: float = param(0.7, "... no delay if the next period's displacement change is at least this "
                               "share of ½·Δu/J·Ts²", low=0, high=100, low_open=True)  # fmt: skip
    delay_rest_mm: float = param(1.25e-3, "... at rest: the encoder moved at most this per period (4 counts)",
                                 "mm", low=0, high=1)  # fmt: skip
    delay_rest_periods: int = param(4, "... for this many periods before the step", low=1, high=10000)
    delay_safe_kp: float = param(0.006, "... the delay-safe loop's velocity-loop kp", "Nm/(mm/s)", low=0, high=100)
    delay_safe_p: float = param(50.0, "... its position gain", "1/s", low=0, high=1e5)
    delay_safe_residual_filter_s: float = param(0.05, "... its FFFO residual filter", "s", low=0, high=1)
    delay_safe_fffo_deadband_mm: float = param(
        0.0, "... it adds no FFFO torque while the reference holds and |error| is below this (0: off): inside "
        "the nut's gap the motor feels no table friction, and the observer's friction then drives it across the "
        "gap and back", "mm", low=0, high=1,
    )  # fmt: skip

    delay_safe_inertia_schedule: bool = param(
        False, "... its velocity loop's kp and ki scale with the feed-forward's inertia (identified, with "
        "identify_inertia on, which then goes on in it; else ff_inertia) over the FFFO's nominal_inertia, where "
        "that is above 1",
    )  # fmt: skip

    delay_safe_velocity_ff: float = param(
        0.0, "... this share of the reference's own velocity (its change over the last period) is added to its "
        "velocity command (0: off): its lag behind a reference moving at v is (1 - share)·v/P instead of v/P, so "
        "less of it is left to close when the reference stops", low=0, high=1,
    )  # fmt: skip

    def __post_init__(self) -> None:
        validate_fields(self)
        if self.delay_fallback and (self.kind != L.CTRL_FFFO or self.ff_inertia <= 0.0):
            raise ValueError(
                f"{type(self).__name__}.delay_fallback=True needs the FFFO (its delay-safe loop; a p-pi-fffo "
                f"controller) and ff_inertia > 0 (the undelayed response it compares with); got "
                f"controller {self.name!r} and ff_inertia={self.ff_inertia!r}"
            )
        if self.delay_safe_velocity_ff > 0.0 and not self.delay_fallback:
            raise ValueError(
                f"{type(self).__name__}.delay_safe_velocity_ff={self.delay_safe_velocity_ff!r} needs "
                "delay_fallback=True (the delay-safe loop it feeds)"
            )
        if self.delay_safe_inertia_schedule and not self.delay_fallback:
            raise ValueError(
                f"{type(self).__name__}.delay_safe_inertia_schedule=True needs delay_fallback=True (the delay-safe "
                "loop it schedules)"
            )
        if self.identify_inertia and (self.trajectory_accel_mm_s2 <= 0.0 or self.ff_inertia <= 0.0):
            raise ValueError(
                f"{type(self).__name__}.identify_inertia=True needs the 2-DOF trajectory and feed-forward "
                f"(trajectory_accel_mm_s2 > 0 and ff_inertia > 0, the prior); got {self.trajectory_accel_mm_s2!r} "
                f"and {self.ff_inertia!r}"
            )
        if self.trajectory_preview_accel_mm_s2 > 0.0 and (
            self.trajectory_preview_periods <= 0 or self.trajectory_accel_mm_s2 <= 0.0
        ):
            raise ValueError(
                f"{type(self).__name__}.trajectory_preview_accel_mm_s2={self.trajectory_preview_accel_mm_s2!r} "
                "needs the look-ahead (trajectory_preview_periods > 0) on a 2-DOF trajectory "
                "(trajectory_accel_mm_s2 > 0); it limits braking onto the look-ahead"
            )
        if self.trajectory_brake_plan and self.trajectory_preview_accel_mm_s2 <= 0.0:
            raise ValueError(
                f"{type(self).__name__}.trajectory_brake_plan=True needs the gentle braking onto the look-ahead "
                f"it chooses between (trajectory_preview_accel_mm_s2 > 0); got "
                f"trajectory_preview_accel_mm_s2={self.trajectory_preview_accel_mm_s2!r}"
            )
        if self.brake_guard_share > 0.0 and not self.trajectory_brake_plan:
            raise ValueError(
                f"{type(self).__name__}.brake_guard_share={self.brake_guard_share!r} needs trajectory_brake_plan=True "
                "(the guard acts once the look-ahead point has stopped, which the plan tracks)"
            )
        if self.trajectory_zoh and self.trajectory_accel_mm_s2 <= 0.0:
            raise ValueError(
                f"{type(self).__name__}.trajectory_zoh=True needs the 2-DOF trajectory (trajectory_accel_mm_s2 > 0); "
                f"got trajectory_accel_mm_s2={self.trajectory_accel_mm_s2!r}"
            )
        if self.landing_offset_mm > 0.0 and self.trajectory_accel_mm_s2 <= 0.0:
            raise ValueError(
                f"{type(self).__name__}.landing_offset_mm={self.landing_offset_mm!r} needs the 2-DOF trajectory "
                "(trajectory_accel_mm_s2 > 0); it shortens the trajectory's target"
            )

    @property
    def outer_integral_gain(self) -> float:
        """Position-loop integral gain packed for the kernel [1/s²]; 0 unless PI-PI."""
        return 0.0

    def pack_into(self, params: np.ndarray) -> None:
        pack_block(L.PARAMS, "controller", self, params)
        pack_block(L.PARAMS, "two_dof", self, params)
        pack_block(L.PARAMS, "delay_fallback", self, params)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        for key, value in d.items():
            if isinstance(value, dict):
                d[key] = {"model": "2sep", **value}
        return {"controller": self.name, **d}

    # -- use in a hand-written loop -------------------------------------------------
    def bind(self, axis: Any = None, sensors: Any = None) -> BoundController:
        """A stateful controller for the given axis (sample period, torque and speed limits).

        ``sensors`` is accepted for symmetry with :func:`presliding_env.simulate`; the
        controller reads no sensor parameter (the caller passes the measurements)."""
        params = np.zeros(L.PARAMS.end("fffo"))
        pack_block(L.PARAMS, "limits", axis or AxisParams(), params)
        self.pack_into(params)
        return BoundController(self, params)


class BoundController:
    """A controller with its own state for user-written loops.

    ``step(x_ref, x_meas, v_meas, u_residual=0)`` returns the saturated torque [Nm];
    ``reset()`` clears integrators and observer state.  Holds only the controller-side
    blocks of the layout (sensor, actuator, controller, FFFO).  A non-finite input raises
    ValueError and leaves the state untouched.
    """

    def __init__(self, controller: Controller, params: np.ndarray) -> None:
        self.controller = controller
        self.params = params
        self.state = np.zeros(L.STATE.end("fffo"))

    def reset(self) -> None:
        self.state[:] = 0.0

    def step(
        self,
        x_ref_mm: float,
        x_meas_mm: float,
        v_meas_mm_s: float,
        u_residual_nm: float = 0.0,
        x_ref_ahead_mm: float | None = None,
    ) -> float:
        """``x_ref_ahead_mm``: the reference ``trajectory_preview_periods`` periods ahead (needed
        only with that preview on; the reference itself when omitted)."""
        if x_ref_ahead_mm is None:
            x_ref_ahead_mm = x_ref_mm
        values = (("x_ref_mm", x_ref_mm), ("x_meas_mm", x_meas_mm), ("v_meas_mm_s", v_meas_mm_s),
                  ("x_ref_ahead_mm", x_ref_ahead_mm))  # fmt: skip
        for key, value in (*values, ("u_residual_nm", u_residual_nm)):
            try:
                finite = math.isfinite(value)
            except TypeError:
                finite = False
            if not finite:
                raise ValueError(f"BoundController.step: {key}={value!r} must be a finite number")
        s = self.state
        if s[L.SENSOR_READY] == 0.0:
            s[L.X_MEAS] = x_meas_mm
            s[L.SENSOR_READY] = 1.0
        s[L.X_MEAS_PREV], s[L.V_MEAS_PREV] = s[L.X_MEAS], s[L.V_MEAS]
        s[L.X_MEAS], s[L.V_MEAS] = x_meas_mm, v_meas_mm_s
        s[L.PV_AHEAD] = float(x_ref_ahead_mm)
        u = controller_step(s, self.params, float(x_ref_mm), float(u_residual_nm))
        s[L.U_APPLIED] = u
        return float(u)


@dataclass(frozen=True)
class NoController(Controller):
    """No base controller: the residual is the whole torque."""

    name: ClassVar[str] = "none"
    kind: ClassVar[int] = L.CTRL_NONE


@dataclass(frozen=True)
class PPI(Controller):
    """P position loop around a PI velocity loop (the paper's eqs. 3–4)."""

    name: ClassVar[str] = "p-pi"
    kind: ClassVar[int] = L.CTRL_PPI


@dataclass(frozen=True)
class PIPI(Controller):
    """PI position loop around a PI velocity loop (the paper's eq. 11); ``i`` in 1/s², [0, 1e6]."""

    name: ClassVar[str] = "pi-pi"
    kind: ClassVar[int] = L.CTRL_PIPI
    i: float = 10.0

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "i", check_range("PIPI", "i", self.i, 0, 1e6, unit="1/s^2"))

    @property
    def outer_integral_gain(self) -> float:
        return self.i


def _default_nominal() -> TwoSEPParams:
    # The identified model: plant defaults with Coulomb level and stiffness 20 % low,
    # the mismatch a one-off identification typically leaves (docs/default-axis.md).
    return TwoSEPParams(fc_nm=0.04, fs_nm=0.052, vs_mm_s=2.0, delta=1.0, k_nm_mm=16.0, b_nm_mm=1.0)


TAU_DEFAULT = 2e-3  # the paper's eq. 18 is unfiltered (0); see the PPIFFFO docstring


@dataclass(frozen=True)
class PPIFFFO(Controller):
    """P-PI with the feed-forward friction observer (the paper's eqs. 17–21).

    ``nominal`` is the *identified* 2SEP model (default: the plant's 2SEP defaults with Fc,
    Fs and K 20 % low), ``nominal_inertia`` the identified inertia [Nm·s²/mm] (default
    3.1e-5, the default axis' total), ``nominal_viscous`` the identified viscous damping
    [Nm·s/mm] (default 3.75e-4, the default axis' total; 0 is the paper's eq. 18 taken
    literally, whose F excludes the viscous term, so the observer then cancels the axis'
    damping and brings back the P-PI loop's slow mode — docs/default-axis.md).
    None of them is taken from the plant automatically: ``PPIFFFO.identified(axis)`` copies
    the inertia and damping of another axis.
    ``residual_filter_s`` [s], in [0, 1], low-passes the residual f of eq. 18 (first order,
    default 2 ms; 0 is the paper's unfiltered observer). Unfiltered, f = u − m̂·â − F_n feeds
    the motor-side acceleration back with the *total* inertia, which on the two-mass axis
    exceeds the inertia the encoder sees above the nut resonance: at 500 mm/s, where the
    2SEP lag no longer smooths f, the observer chatters at the torque limit. 1.5–3 ms
    stops it (1 ms still ripples ±0.3 Nm) with the same settling times (docs/known-limits.md).
    """

    name: ClassVar[str] = "p-pi-fffo"
    kind: ClassVar[int] = L.CTRL_FFFO
    nominal: TwoSEPParams = field(default_factory=_default_nominal)
    nominal_inertia: float = field(default_factory=lambda: AxisParams().total_inertia)
    nominal_viscous: float = field(default_factory=lambda: AxisParams().total_viscous)
    residual_filter_s: float = TAU_DEFAULT

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(
            self,
            "residual_filter_s",
            check_range("PPIFFFO", "residual_filter_s", self.residual_filter_s, 0, 1, unit="s"),
        )
        if isinstance(self.nominal, dict):
            object.__setattr__(self, "nominal", TwoSEPParams(**{k: v for k, v in self.nominal.items() if k != "model"}))
        if not isinstance(self.nominal, TwoSEPParams):
            raise ValueError(f"PPIFFFO.nominal must be TwoSEPParams, got {type(self.nominal).__name__}")
        object.__setattr__(
            self,
            "nominal_inertia",
            check_range("PPIFFFO", "nominal_inertia", self.nominal_inertia, 0, 1, unit="Nm s^2/mm"),
        )
        object.__setattr__(
            self,
            "nominal_viscous",
            check_range("PPIFFFO", "nominal_viscous", self.nominal_viscous, 0, 1, unit="Nm s/mm"),
        )

    @classmethod
    def identified(cls, axis: AxisParams, **changes: Any) -> PPIFFFO:
        """FFFO whose linear plant model (inertia, viscous damping) is ``axis``'s own."""
        linear = {"nominal_inertia": axis.total_inertia, "nominal_viscous": axis.total_viscous}
        return cls(**{**linear, **changes})

    def pack_into(self, params: np.ndarray) -> None:
        super().pack_into(params)
        pack_block(L.PARAMS, "fffo", self, params)


@dataclass(frozen=True)
class PPIFFFOAG(PPIFFFO):
    """P-PI-FFFO with the approach gain on (``approach_kv`` 0.0175 Nm/(mm/s), ``approach_c``
    400 1/s, ``approach_limit_nm`` 0.2 Nm; see :class:`Controller`).  The values were chosen on
    training-evaluation draws (reduced suites, seeds 1000–1004), never on the benchmark's, from
    a scan of kv ∈ {0.0125 … 0.025} × c ∈ {350 … 500} (docs/benchmark.md): of the settings that
    settle ``settle`` in ≤ 0.67× the FFFO's median, the one whose worst suite (settle, duty,
    robust) overshoots least above the FFFO's.  It is the base of the shipped ``ppo-duty-ag``
    agent."""

    name: ClassVar[str] = "p-pi-fffo-ag"
    approach_kv: float = 0.0175
    approach_c: float = 400.0


# 2-DOF: the reference controllers with a trajectory and feed-forward from the nominal model
# The trajectory accelerates with this share of the torque left after the nominal Coulomb
# level; the rest is for feedback.  Chosen on training-evaluation draws (reduced settle, duty
# and robust suites, seed 1000) from 0.2-0.8: 0.4 had the shortest median of the shares
# whose median overshoot stayed below the band (docs/benchmark.md), never on seed 0.
TWO_DOF_TORQUE_SHARE = 0.4


def two_dof_accel(
    axis: AxisParams | None = None, coulomb_nm: float = 0.05, share: float = TWO_DOF_TORQUE_SHARE
) -> float:
    """The trajectory's acceleration limit from the nominal model [mm/s²]:
    share·(torque limit − Fc)/inertia (share 0.4: 23,900 mm/s² on the default axis)."""
    axis = axis or AxisParams()
    return share * (axis.torque_limit_nm - coulomb_nm) / axis.total_inertia


@dataclass(frozen=True)
class PPI2DOF(PPI):
    """P-PI tracking an acceleration-limited trajectory toward the reference, with velocity
    feed-forward and torque feed-forward from the nominal model (inertia, viscous, Coulomb):
    the 2-DOF baseline a practitioner adds first.  Defaults from the nominal (default) axis,
    set a priori, not tuned on any benchmark draw."""

    name: ClassVar[str] = "p-pi-2dof"
    trajectory_accel_mm_s2: float = field(default_factory=two_dof_accel)
    ff_inertia: float = field(default_factory=lambda: AxisParams().total_inertia)
    ff_viscous: float = field(default_factory=lambda: AxisParams().total_viscous)
    ff_coulomb_nm: float = field(default_factory=lambda: _default_nominal().fc_nm)


# P-PI-AG-2DOF: of the shares 0.5-0.6 × landing offsets 6-9 µm × time constants 10-20 ms
# (docs/experiments/landing_scan.py, reduced suites of seeds 1000-1002, never seed 0), the
# fastest `settle` (median + p90) whose median overshoot on `settle`, `duty` and `paper` stays
# within the P-PI-FFFO's + 1 µm.
PPI_AG_2DOF_SHARE = 0.5
# Its trajectory sees the reference 10 periods (5 ms) ahead, as a drive's interpolator has it and
# as the envs' observation shows it (`ref_ahead`); not scanned.
TWO_DOF_PREVIEW = 10


@dataclass(frozen=True)
class PPIAG2DOF(PPI2DOF):
    """P-PI-2DOF with the reference preview, the approach gain of :class:`PPIFFFOAG` and a
    one-sided landing: while the reference moves, the trajectory chases where it will be
    ``trajectory_preview_periods`` (10) periods on, so it brakes toward a stop 5 ms before the
    reference gets there; it stops ``landing_offset_mm`` short of a holding reference, on the
    side it comes from, then closes the offset with time constant ``landing_tau_s`` while the
    approach gain pulls the axis the last microns.  Without the FFFO (on the 2-DOF
    trajectory its residual chatters at high torque; the Coulomb feed-forward carries the
    sliding friction).  Share and landing chosen on training draws (docs/benchmark.md,
    "Preview and one-sided landing")."""

    name: ClassVar[str] = "p-pi-ag-2dof"
    approach_kv: float = 0.0175
    approach_c: float = 400.0
    trajectory_preview_periods: int = TWO_DOF_PREVIEW
    trajectory_accel_mm_s2: float = field(default_factory=lambda: two_dof_accel(share=PPI_AG_2DOF_SHARE))
    landing_offset_mm: float = 0.009
    landing_tau_s: float = 0.01


@dataclass(frozen=True)
class PPIAG2DOFID(PPIAG2DOF):
    """P-PI-AG-2DOF whose feed-forward uses the inertia and Coulomb level it identifies online
    from the encoder and its own torque (``identify_inertia``; :func:`identify_step`), starting
    from the nominal model with the weight of one sample (chosen on training draws,
    docs/benchmark.md "Online inertia identification")."""

    name: ClassVar[str] = "p-pi-ag-2dof-id"
    identify_inertia: bool = True


# P-PI-AG-2DOF-LA's look-ahead [periods] and trajectory share, chosen by
# docs/experiments/preview_scan.py on training draws by the same rule as the share above (and no
# rule break on `settle` and `paper`).
LOOK_AHEAD_PERIODS = 40
PPI_AG_2DOF_LA_SHARE = 0.6


@dataclass(frozen=True)
class PPIAG2DOFLA(PPIAG2DOF):
    """P-PI-AG-2DOF with a 20 ms reference look-ahead (``trajectory_preview_periods`` = 40, a
    CNC interpolator's look-ahead rather than the envs' 5 ms) and share 0.6 of the torque, so
    the trajectory brakes into a stop it sees coming and ends a long move with the reference
    (docs/benchmark.md, "Look-ahead: P-PI-AG-2DOF-LA")."""

    name: ClassVar[str] = "p-pi-ag-2dof-la"
    trajectory_preview_periods: int = LOOK_AHEAD_PERIODS
    trajectory_accel_mm_s2: float = field(default_factory=lambda: two_dof_accel(share=PPI_AG_2DOF_LA_SHARE))


# P-PI-AG-2DOF-ID-DD's FFFO deadband in the delay-safe loop [mm]: of 3-20 µm, the middle of the
# 3-8 µm that leave no delayed stop of the training draws hunting in the nut's gap
# (docs/experiments/delay_safe_deadband.py, seeds 1100-1105 and 1400-1419, never seed 0).
DELAY_SAFE_DEADBAND_MM = 0.006


@dataclass(frozen=True)
class PPIAG2DOFIDDD(PPIAG2DOFID, PPIFFFO):
    """P-PI-AG-2DOF-ID that tells whether its drive computes one period late and, if so, runs
    the delay-safe loop instead (``delay_fallback``): until the first commanded torque step of
    0.5 Nm or more from rest, P-PI-AG-2DOF-ID without the approach gain; then, from the next
    period's encoder response, either P-PI-AG-2DOF-ID (no delay) or, for the rest of the run,
    P-PI-FFFO with kp 0.006, P 50 and a 50 ms residual filter, the setting that settled most
    delayed stops of the training draws (docs/benchmark.md, "Delay fallback: P-PI-AG-2DOF-ID-DD"),
    and no FFFO torque while the reference holds within 6 µm (``delay_safe_fffo_deadband_mm``;
    docs/benchmark.md, "The delay-safe loop's FFFO deadband")."""

    name: ClassVar[str] = "p-pi-ag-2dof-id-dd"
    kind: ClassVar[int] = L.CTRL_FFFO
    delay_fallback: bool = True
    delay_safe_fffo_deadband_mm: float = DELAY_SAFE_DEADBAND_MM


@dataclass(frozen=True)
class PPIFFFO2DOF(PPIFFFO):
    """P-PI-FFFO with the 2-DOF trajectory and feed-forward of :class:`PPI2DOF`, without its
    Coulomb term (the observer carries the friction)."""

    name: ClassVar[str] = "p-pi-fffo-2dof"
    trajectory_accel_mm_s2: float = field(default_factory=two_dof_accel)
    ff_inertia: float = field(default_factory=lambda: AxisParams().total_inertia)
    ff_viscous: float = field(default_factory=lambda: AxisParams().total_viscous)


@dataclass(frozen=True)
class PPIFFFOAG2DOF(PPIFFFOAG):
    """P-PI-FFFO-AG with the 2-DOF trajectory and feed-forward of :class:`PPIFFFO2DOF`."""

    name: ClassVar[str] = "p-pi-fffo-ag-2dof"
    trajectory_accel_mm_s2: float = field(default_factory=two_dof_accel)
    ff_inertia: float = field(default_factory=lambda: AxisParams().total_inertia)
    ff_viscous: float = field(default_factory=lambda: AxisParams().total_viscous)


CONTROLLERS: dict[str, type[Controller]] = {
    c.name: c
    for c in (
        PPI,
        PIPI,
        PPIFFFO,
        PPIFFFOAG,
        PPI2DOF,
        PPIAG2DOF,
        PPIAG2DOFID,
        PPIAG2DOFLA,
        PPIAG2DOFIDDD,
        PPIFFFO2DOF,
        PPIFFFOAG2DOF,
        NoController,
    )
}


def make_controller(spec: str | Controller | dict[str, Any] | None) -> Controller:
    """Controller from a name ("p-pi", "pi-pi", "p-pi-fffo", "p-pi-fffo-ag", their 2-DOF
    variants "p-pi-2dof", "p-pi-fffo-2dof", "p-pi-fffo-ag-2dof", "p-pi-ag-2dof", "p-pi-ag-2dof-id",
    "p-pi-ag-2dof-la", "p-pi-ag-2dof-id-dd", "none"), an
    instance, or a dict ``{"controller": name, **fields}`` (what ``Controller.to_dict`` gives,
    e.g. ``{"controller": "p-pi-fffo-ag", "approach_c": 300}``)."""
    if spec is None:
        return NoController()
    if isinstance(spec, Controller):
        return spec
    fields: dict[str, Any] = {}
    if isinstance(spec, dict):
        fields = {k: v for k, v in spec.items() if k != "controller"}
        spec = spec.get("controller", "")
    key = str(spec).lower()
    if key not in CONTROLLERS:
        raise ValueError(f"controller={spec!r} is unknown; choose one of {', '.join(map(repr, CONTROLLERS))}")
    cls = CONTROLLERS[key]
    known = {f for f in cls.__dataclass_fields__}
    unknown = sorted(set(fields) - known)
    if unknown:
        raise ValueError(f"controller {key!r} has no field {unknown}; fields: {', '.join(sorted(known))}")
    return cls(**fields)
