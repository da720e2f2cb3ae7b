"""Independent reference integration of the closed loop with scipy ``solve_ivp``.

Used by the tests (and available to users) to check the numba plant's sub-stepping: the
controller and sensor kernels run at each sample exactly as in :func:`simulate`, and the
plant is integrated between samples by Radau at tight tolerances with events at every
velocity reversal (friction memory), nut contact change and GMS element stick→slip switch.
Friction here is written as the continuous ODEs of each model, not the exact step updates
of the kernels, so the comparison is independent of the kernels' discretization.
Requires scipy (``pip install presliding-env[analysis]``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import layout as L
from .control import controller_step
from .friction.gms import MAX_ELEMENTS, P_A0, P_K0
from .sensors import sensor_read

RESTART_S = 1e-12  # a segment restarts this long after the event that ended it


def _s_abs(v: float, fc: float, fs: float, vs: float, delta: float) -> float:
    return fc + (fs - fc) * math.exp(-(abs(v / vs) ** delta))


class _Friction:
    """Continuous-time friction ODE with direction-dependent memory, for one contact."""

    def __init__(self, fp: np.ndarray) -> None:
        self.fp = fp
        self.model = int(fp[0])
        self.d = 0.0  # direction of the current segment
        self.z1r = 0.0
        self.mode = np.zeros(MAX_ELEMENTS)
        n = {4: 2, 3: 1, 2: 1, 5: int(fp[1]) if self.model == 5 else 0}.get(self.model, 0)
        self.z = np.zeros(n)

    def force(self, z: np.ndarray, v: float) -> float:
        fp, m = self.fp, self.model
        if m == 4:
            return float(z[1])
        if m == 2:
            return float(z[0])
        if m == 3:
            g = _s_abs(v, *fp[1:5])
            zdot = v - fp[5] * abs(v) * z[0] / g
            s1 = fp[6] * math.exp(-((v / fp[8]) ** 2)) if fp[8] > 0 else fp[6]
            return float(fp[5] * z[0] + s1 * zdot + fp[7] * v)
        if m == 5:
            return float(np.sum(z))
        if m == 1:
            return float(_s_abs(v, *fp[1:5]) * math.tanh(v / fp[6]) + fp[5] * v)
        return 0.0

    def rhs(self, z: np.ndarray, v: float) -> np.ndarray:
        fp, m, d = self.fp, self.model, self.d
        if m == 4:
            fc, k, b = fp[1], fp[5], fp[6]
            dv = math.copysign(1.0, v) if v != 0 else d
            # the memory z1r belongs to the segment direction; a (numerical) excursion the
            # other way sees the virgin-like stable form
            z1r = self.z1r if dv == d else float(z[0])
            span = max(fc - dv * z1r, 1e-12 * fc)
            dz1 = k * v * (fc - dv * z[0]) / span
            sa = _s_abs(v, *fp[1:5])
            s = math.copysign(sa, v) if v != 0 else 0.0
            return np.array([dz1, dz1 + b * abs(v) / sa * (s - z[1])])
        if m == 2:
            return np.array([fp[2] * (v - abs(v) * z[0] / fp[1])])
        if m == 3:
            g = _s_abs(v, *fp[1:5])
            return np.array([v - fp[5] * abs(v) * z[0] / g])
        if m == 5:
            n = int(fp[1])
            sa = _s_abs(v, *fp[2:6])
            s = math.copysign(sa, v) if v != 0 else 0.0
            out = np.empty(n)
            for i in range(n):
                if self.mode[i] != 0:
                    out[i] = fp[6] / sa * (fp[P_A0 + i] * s - z[i])
                else:
                    out[i] = fp[P_K0 + i] * v
            return out
        return np.zeros(0)

    def switch_functions(self, z: np.ndarray, v: float) -> list[float]:
        """Zero crossings that end a smooth segment (besides velocity reversal)."""
        if self.model != 5:
            return []
        n = int(self.fp[1])
        sa = _s_abs(v, *self.fp[2:6])
        return [abs(z[i]) - self.fp[P_A0 + i] * sa if self.mode[i] == 0 else -1.0 for i in range(n)]

    def on_segment_start(self, z: np.ndarray, v_sign: float, v: float = 0.0) -> None:
        """Update memory at a segment boundary for motion continuing in direction v_sign."""
        if v_sign != 0 and v_sign != self.d:
            if self.model == 4:
                self.z1r = float(z[0]) if self.d != 0 else 0.0
            if self.model == 5:
                self.mode[:] = np.where(self.mode == v_sign, self.mode, 0.0)
            self.d = v_sign
        if self.model == 5:
            n = int(self.fp[1])
            sa = _s_abs(v, *self.fp[2:6])
            for i in range(n):
                if self.mode[i] == 0 and abs(z[i]) >= self.fp[P_A0 + i] * sa * (1 - 1e-9) and z[i] * v_sign > 0:
                    self.mode[i] = v_sign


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
    table = _Friction(p[L.FP0 : L.FP0 + L.N_FRICTION_PARAMS].copy())
    nz = table.z.size
    bearing = _Friction(np.array([2.0, fbc if fbc > 0 else 1.0, fbs]))
    use_bearing = fbc > 0
    # continuous state y = [x_m, v_m, x_t, v_t, table friction states..., bearing force]
    y = np.concatenate([[s[L.X_M], s[L.V_M], s[L.X_T], s[L.V_T]], table.z, [0.0]])
    out = np.empty(x_ref.size)
    u = 0.0

    def nut(delta: float, dv: float) -> float:
        if delta > half:
            return k * (delta - half) + c * dv
        if delta < -half:
            return k * (delta + half) + c * dv
        return 0.0

    def rhs(t: float, yy: np.ndarray) -> np.ndarray:
        vm, vt = yy[1], yy[3]
        z = yy[4 : 4 + nz]
        fb = yy[4 + nz] if use_bearing else 0.0
        dy = np.zeros_like(yy)
        if rigid:
            f_t = table.force(z, vm)
            dy[0] = vm
            dy[1] = (u - f_t - fb - (cm + ct) * vm) / (mm + mt)
            dy[2] = vm
            dy[3] = dy[1]
            v_tab = vm
        else:
            f_t = table.force(z, vt)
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
        return [e for e in ev if e.__name__ not in muted]

    for kk in range(x_ref.size):
        s[L.X_M] = y[0]
        out[kk] = y[0]
        sensor_read(s, p, 0.0)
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
