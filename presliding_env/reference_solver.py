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
from .friction import coulomb, dahl, gms, lugre, twosep
from .friction.dahl import DahlParams
from .friction.gms import MAX_ELEMENTS
from .friction_map import friction_scale
from .params import pack_friction_into
from .sensors import sensor_read

RESTART_S = 1e-12  # a segment restarts this long after the event that ended it


def _s_abs(v: float, fc: float, fs: float, vs: float, delta: float) -> float:
    return fc + (fs - fc) * math.exp(-(abs(v / vs) ** delta))


def _stribeck_of(p: np.ndarray, module: Any, v: float) -> float:
    """|S(v)| from a model module's packed Stribeck fields."""
    return _s_abs(v, p[module.P_FC], p[module.P_FS], p[module.P_VS], p[module.P_DELTA])


class _Friction:
    """Continuous-time friction ODE with direction-dependent memory, for one contact.

    Reads the same packed parameters (``params`` array, the models' ``P_*`` slots) as the
    kernels, but integrates each model's differential form.
    """

    def __init__(self, p: np.ndarray) -> None:
        self.p = p
        self.model = int(p[L.FP0])
        self.d = 0.0  # direction of the current segment
        self.memory = np.zeros(L.PRESLIDING_MEMORY_SLOTS)  # 2SEP: reversal points (twosep.M_*)
        self.mode = np.zeros(MAX_ELEMENTS)
        self.n_gms = int(p[gms.P_N]) if self.model == gms.MODEL_ID else 0
        n_states = {twosep.MODEL_ID: 3, lugre.MODEL_ID: 1, dahl.MODEL_ID: 1, gms.MODEL_ID: self.n_gms}
        self.z = np.zeros(n_states.get(self.model, 0))

    def force(self, z: np.ndarray, v: float) -> float:
        p, m = self.p, self.model
        if m == twosep.MODEL_ID:
            return float(z[1])
        if m == dahl.MODEL_ID:
            return float(z[0])
        if m == lugre.MODEL_ID:
            g = _stribeck_of(p, lugre, v)
            zdot = v - p[lugre.P_SIGMA0] * abs(v) * z[0] / g
            vd = p[lugre.P_VD]
            s1 = p[lugre.P_SIGMA1] * math.exp(-((v / vd) ** 2)) if vd > 0 else p[lugre.P_SIGMA1]
            return float(p[lugre.P_SIGMA0] * z[0] + s1 * zdot + p[lugre.P_SIGMA2] * v)
        if m == gms.MODEL_ID:
            return float(np.sum(z))
        if m == coulomb.MODEL_ID:
            return float(_stribeck_of(p, coulomb, v) * math.tanh(v / p[coulomb.P_V_EPS]) + p[coulomb.P_VISCOUS] * v)
        return 0.0

    def rhs(self, z: np.ndarray, v: float) -> np.ndarray:
        p, m, d = self.p, self.model, self.d
        if m == twosep.MODEL_ID:
            fc, k, b = p[twosep.P_FC], p[twosep.P_K], p[twosep.P_B]
            dv = math.copysign(1.0, v) if v != 0 else d
            # the branch belongs to the segment direction; a (numerical) excursion the other
            # way starts a new branch (slope K)
            mem = self.memory
            mem[twosep.M_Z1] = z[0]
            slope = twosep.memory_slope(mem, 0, dv, fc, k) if dv == d else k
            dz1 = slope * v
            sa = _stribeck_of(p, twosep, v)
            s = math.copysign(sa, v) if v != 0 else 0.0
            return np.array([dz1, dz1 + b * abs(v) / sa * (s - z[1]), v])
        if m == dahl.MODEL_ID:
            return np.array([p[dahl.P_SIGMA] * (v - abs(v) * z[0] / p[dahl.P_FC])])
        if m == lugre.MODEL_ID:
            g = _stribeck_of(p, lugre, v)
            return np.array([v - p[lugre.P_SIGMA0] * abs(v) * z[0] / g])
        if m == gms.MODEL_ID:
            sa = _stribeck_of(p, gms, v)
            s = math.copysign(sa, v) if v != 0 else 0.0
            out = np.empty(self.n_gms)
            for i in range(self.n_gms):
                if self.mode[i] != 0:
                    out[i] = p[gms.P_C] / sa * (p[gms.P_A0 + i] * s - z[i])
                else:
                    out[i] = p[gms.P_K0 + i] * v
            return out
        return np.zeros(0)

    def switch_functions(self, z: np.ndarray, v: float) -> list[float]:
        """Zero crossings that end a smooth segment (besides velocity reversal)."""
        if self.model == twosep.MODEL_ID:  # the branch reaches its closure point
            x_close, _ = twosep.memory_target(self.memory, 0)
            return [self.d * (z[2] - x_close) if math.isfinite(x_close) and self.d != 0 else -1.0]
        if self.model != gms.MODEL_ID:
            return []
        sa = _stribeck_of(self.p, gms, v)
        return [abs(z[i]) - self.p[gms.P_A0 + i] * sa if self.mode[i] == 0 else -1.0 for i in range(self.n_gms)]

    def on_segment_start(self, z: np.ndarray, v_sign: float, v: float = 0.0) -> None:
        """Update memory at a segment boundary for motion continuing in direction v_sign."""
        if self.model == twosep.MODEL_ID:
            mem = self.memory
            mem[twosep.M_X], mem[twosep.M_Z1] = z[2], z[0]
            x_close, z_close = twosep.memory_target(mem, 0)
            if self.d != 0 and math.isfinite(x_close) and self.d * (z[2] - x_close) >= -1e-15:
                twosep.memory_close(mem, 0)  # loop closed: continue on the outer branch
                z[0] = z_close
            if v_sign != 0:
                twosep.memory_reverse(mem, 0, v_sign)
        if v_sign != 0 and v_sign != self.d:
            if self.model == gms.MODEL_ID:
                self.mode[:] = np.where(self.mode == v_sign, self.mode, 0.0)
            self.d = v_sign
        if self.model == gms.MODEL_ID:
            sa = _stribeck_of(self.p, gms, v)
            for i in range(self.n_gms):
                if self.mode[i] == 0 and abs(z[i]) >= self.p[gms.P_A0 + i] * sa * (1 - 1e-9) and z[i] * v_sign > 0:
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
    table = _Friction(p.copy())
    nz = table.z.size
    bearing_p = np.zeros(L.N_PARAMS)
    pack_friction_into(bearing_p, DahlParams(fc_nm=fbc if fbc > 0 else 1.0, sigma_nm_mm=fbs))
    bearing = _Friction(bearing_p)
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
