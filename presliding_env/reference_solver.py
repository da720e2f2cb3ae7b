"""Independent reference integration of the closed loop with scipy ``solve_ivp``.

Used by the tests (and available to users) to check the numba plant's sub-stepping: the
controller and sensor kernels run at each sample exactly as in :func:`simulate`, and the
plant is integrated between samples by Radau at tight tolerances with events at every
velocity reversal (friction memory), nut contact change and GMS element stick→slip switch.
Friction here is each model's continuous ODE (its module's ``Continuous``, a
:class:`~presliding_env.friction.base.ContinuousForm`), not the exact step updates of the
kernels, so the comparison is independent of the kernels' discretization.
Requires scipy (``pip install presliding-env[analysis]``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import layout as L
from .control import controller_step, set_reference_ahead
from .friction.base import ContinuousForm
from .friction.dahl import DahlParams
from .friction.registry import module_for
from .friction_map import friction_scale
from .params import pack_friction_into
from .sensors import sensor_read

RESTART_S = 1e-12  # a segment restarts this long after the event that ended it


def _continuous_form(p: np.ndarray) -> ContinuousForm:
    """The continuous-time form of the friction model packed in ``p`` (its module's ``Continuous``)."""
    return module_for(p[L.FP0]).Continuous(p)


def reference_simulate(
    s0: np.ndarray,
    p: np.ndarray,
    x_ref: np.ndarray,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: str = "Radau",
) -> np.ndarray:
    """Measured (unquantized) motor position at each sample, integrated by ``solve_ivp``.

    ``method`` is any of scipy's ("Radau", the default, suits every model; "LSODA" switches
    to Adams where the problem is not stiff and is much faster on the two-mass axis).

    ``s0``/``p`` are the arrays of :func:`presliding_env.simulate.prepare`; the encoder
    should be unquantized and noise-free (``SensorParams(quantize=False)``) for a tight
    comparison.  Supports every friction model and both axis kinds.
    """
    from scipy.integrate import solve_ivp

    s = s0.copy()
    ts = p[L.TS]
    rigid = p[L.AXIS_KIND] == L.AXIS_RIGID
    mm, mt = p[L.M_MOTOR], p[L.M_TABLE]
    k, c, half = p[L.K_SCREW], p[L.C_SCREW], 0.5 * p[L.BACKLASH]
    cm, ct = p[L.VISC_M], p[L.VISC_T]
    fbc, fbs = p[L.FB_FC], p[L.FB_SIGMA]
    table = _continuous_form(p.copy())
    nz = table.z.size
    bearing_p = np.zeros(L.N_PARAMS)
    pack_friction_into(bearing_p, DahlParams(fc_nm=fbc if fbc > 0 else 1.0, sigma_nm_mm=fbs))
    bearing = _continuous_form(bearing_p)
    use_bearing = fbc > 0
    # continuous state y = [x_m, v_m, x_t, v_t, table friction states..., bearing force]
    y = np.concatenate([[s[L.X_M], s[L.V_M], s[L.X_T], s[L.V_T]], table.z, [0.0]])
    out = np.empty(x_ref.size)
    u = 0.0

    def nut(delta: float, dv: float) -> float:
        """Kelvin–Voigt contact in an overlap that cannot pull (bilateral without backlash)."""
        if half == 0.0:
            return k * delta + c * dv
        if delta > half:
            return max(0.0, k * (delta - half) + c * dv)
        if delta < -half:
            return min(0.0, k * (delta + half) + c * dv)
        return 0.0

    def rhs(t: float, yy: np.ndarray) -> np.ndarray:
        vm, vt = yy[1], yy[3]
        z = yy[4 : 4 + nz]
        fb = yy[4 + nz] if use_bearing else 0.0
        dy = np.zeros_like(yy)
        if rigid:
            f_t = table.force(z, vm) * friction_scale(p, yy[0])
            dy[0] = vm
            dy[1] = (u - f_t - fb - (cm + ct) * vm) / (mm + mt)
            dy[2] = vm
            dy[3] = dy[1]
            v_tab = vm
        else:
            f_t = table.force(z, vt) * friction_scale(p, yy[2])
            f_n = nut(yy[0] - yy[2], vm - vt)
            dy[0] = vm
            dy[1] = (u - f_n - fb - cm * vm) / mm
            dy[2] = vt
            dy[3] = (f_n - f_t - ct * vt) / mt
            v_tab = vt
        dy[4 : 4 + nz] = table.rhs(z, v_tab)
        if use_bearing:
            dy[4 + nz] = bearing.rhs(np.array([fb]), vm)[0]
        return dy

    def direction(vel: float, acc: float) -> float:
        if vel != 0.0:
            return math.copysign(1.0, vel)
        return math.copysign(1.0, acc) if acc != 0.0 else 0.0

    def make_events(side: float, muted: set[str]) -> list[Any]:
        ev: list[Any] = []
        vt_index = 1 if rigid else 3

        def rev_table(t: float, yy: np.ndarray) -> float:
            return yy[vt_index] * table.d if table.d != 0 else 1.0

        ev.append(rev_table)
        if use_bearing and not rigid:

            def rev_motor(t: float, yy: np.ndarray) -> float:
                return yy[1] * bearing.d if bearing.d != 0 else 1.0

            ev.append(rev_motor)
        if not rigid and half > 0:

            def contact(t: float, yy: np.ndarray) -> float:
                delta = yy[0] - yy[2]
                return (half - abs(delta)) if side == 0 else (side * delta - half)

            ev.append(contact)
        for i in range(len(table.switch_functions(y[4 : 4 + nz], 0.0))):

            def slip(t: float, yy: np.ndarray, i: int = i) -> float:
                v = yy[vt_index]
                return -table.switch_functions(yy[4 : 4 + nz], v)[i]

            ev.append(slip)
        for e in ev:
            e.terminal = True
            e.direction = -1.0
        if not rigid and half > 0 and side != 0:

            def release(t: float, yy: np.ndarray) -> float:
                """Kelvin–Voigt force on the segment's edge (> 0 pushing): the contact lets go
                or takes hold where it crosses zero."""
                return side * (k * (yy[0] - yy[2] - side * half) + c * (yy[1] - yy[3]))

            release.terminal = True
            release.direction = 0.0
            ev.append(release)
        return [e for e in ev if e.__name__ not in muted]

    for kk in range(x_ref.size):
        s[L.X_M] = y[0]
        out[kk] = y[0]
        sensor_read(s, p, 0.0)
        set_reference_ahead(s, p, x_ref, kk)
        u = controller_step(s, p, x_ref[kk], 0.0)
        s[L.U_APPLIED] = u
        t, t_end = 0.0, ts
        n_seg = 0
        muted: set[str] = set()  # events that re-fired at one instant (grazing) this period
        last_event, repeats = ("", -1.0), 0
        while t < t_end * (1 - 1e-12) and n_seg < 10000:
            n_seg += 1
            dy = rhs(t, y)
            v_tab, a_tab = (y[1], dy[1]) if rigid else (y[3], dy[3])
            table.on_segment_start(y[4 : 4 + nz], direction(v_tab, a_tab), v_tab)
            if use_bearing:
                bearing.on_segment_start(np.array([y[4 + nz]]), direction(y[1], dy[1]))
            side = 0.0 if rigid else _segment_contact_side(y[0] - y[2], y[1] - y[3], dy[1] - dy[3], half)
            events = make_events(side, muted)
            try:
                sol = solve_ivp(rhs, (t, t_end), y, method=method, rtol=rtol, atol=atol, events=events)
            except ValueError:  # event root bracketing lost on LSODA's interpolant: redo with Radau
                sol = solve_ivp(rhs, (t, t_end), y, method="Radau", rtol=rtol, atol=atol, events=events)
            y = sol.y[:, -1].copy()
            if sol.status == 1:  # stopped at an event: restart just past it with updated memory
                t_ev = sol.t[-1]
                name = next(e.__name__ for e, te in zip(events, sol.t_events, strict=True) if len(te))
                repeats = repeats + 1 if name == last_event[0] and t_ev - last_event[1] < 10 * RESTART_S else 0
                last_event = (name, t_ev)
                if repeats >= 20:  # a zero crossing that never leaves zero: integrate through it
                    muted.add(name)
                t_next = min(t_ev + RESTART_S, t_end)
                y = y + (t_next - t_ev) * rhs(t_ev, y)
                t = t_next
            else:
                t = t_end
        if t < t_end * (1 - 1e-12):
            raise RuntimeError(f"reference_simulate: more than 10000 events in period {kk}")
        s[L.TIME] += ts
    return out


def _segment_contact_side(delta: float, w: float, a_rel: float, half: float) -> float:
    """Nut contact for the next smooth segment: +1 / −1 pressing on an edge, 0 in the gap.

    On an edge (within 1e-9 of it) the side follows the relative motion, so a grazing
    contact does not re-trigger its own event at the restart point.
    """
    if abs(delta) > half * (1 + 1e-9):
        return math.copysign(1.0, delta)
    if abs(delta) < half * (1 - 1e-9):
        return 0.0
    outward = math.copysign(1.0, delta) * (w if w != 0.0 else a_rel)
    return math.copysign(1.0, delta) if outward > 0.0 else 0.0
