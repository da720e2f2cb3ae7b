"""Energy balance at the corners of every allowed parameter range: the closed loop never ends
up with more mechanical energy than the motor put in (beyond what friction can store).

E = ½·m_m·v_m² + ½·m_t·v_t² + ½·k·(|x_m − x_t| − b/2)² (in contact), W = Σ u·Δx_m (the torque
is held over each period).  A passive plant satisfies E(t) − E(0) ≤ W(t) + E_friction, with
E_friction the most elastic energy the friction elements can hold; the integrator may add 0.2 %
of the energy the motor moved.  The failures this guards against were gross (1e9 Nm·mm).
"""

import math

import numpy as np
import pytest

import presliding_env as pe
from presliding_env import layout as L
from presliding_env.loop import closed_loop_step
from presliding_env.simulate import prepare


def _energy(s, p):
    if p[L.AXIS_KIND] == L.AXIS_RIGID:
        return 0.5 * (p[L.M_MOTOR] + p[L.M_TABLE]) * s[L.V_M] ** 2
    d = abs(s[L.X_M] - s[L.X_T]) - 0.5 * p[L.BACKLASH]
    spring = 0.5 * p[L.K_SCREW] * d * d if d > 0 else 0.0
    return 0.5 * p[L.M_MOTOR] * s[L.V_M] ** 2 + 0.5 * p[L.M_TABLE] * s[L.V_T] ** 2 + spring


def _storable(friction, axis):
    """Most elastic energy friction can hold [Nm·mm]: F_max²/(2·stiffness) per element."""
    f = friction
    bearing = axis.bearing_friction_nm**2 / (2 * axis.bearing_stiffness)
    if isinstance(f, pe.TwoSEPParams):
        return f.fs_nm**2 / f.k_nm_mm + f.fs_nm**2 / f.b_nm_mm + bearing
    if isinstance(f, (pe.LuGreParams, pe.ElastoPlasticParams)):
        return f.fs_nm**2 / (2 * f.sigma0_nm_mm) + bearing
    if isinstance(f, pe.DahlParams):
        return f.fc_nm**2 / (2 * f.sigma_nm_mm) + bearing
    if isinstance(f, pe.GMSParams):
        return sum(a * f.fs_nm * b / 2 for a, b in zip(f.alpha, f.breakaway_mm, strict=True)) + bearing
    return bearing


TOLERANCE = 2e-3  # discretization error allowed, as a fraction of the energy the motor moved


def _excess(axis, friction, controller, steps=400):
    """max over t of E(t) − E(0) − W(t) under ±limit switching torque (controller "none")
    or a 0.5 mm P-PI move and hold, less 0.2 % of Σ|u·Δx_m| for the integrator's own error."""
    chatter = controller == "none"
    ref = pe.settling_move(1e-3 if chatter else 0.5, start_mm=200.0, hold_s=steps * axis.control_period_s)
    s, p = prepare(ref, controller, axis, friction, pe.SensorParams())
    e0, work, throughput, worst = _energy(s, p), 0.0, 0.0, -math.inf
    for k in range(steps):
        x0 = s[L.X_M]
        residual = axis.torque_limit_nm * (1.0 if (k // 3) % 2 == 0 else -1.0) if chatter else 0.0
        u = closed_loop_step(s, p, ref.x_ref_mm[min(k, ref.n_steps - 1)], residual, 0.0)
        work += u * (s[L.X_M] - x0)
        throughput += abs(u * (s[L.X_M] - x0))
        worst = max(worst, _energy(s, p) - e0 - work)
    assert np.all(np.isfinite(s))
    return worst - TOLERANCE * throughput


AXIS_CORNERS = {
    "motor_inertia": (1e-9, 1.0),
    "table_inertia": (1e-9, 1.0),
    "screw_stiffness_nm_mm": (1e-6, 1e5),
    "screw_damping": (0.0, 1.0),
    "backlash_mm": (0.0, 1.0),
    "table_viscous": (0.0, 1.0),
    "motor_viscous": (0.0, 1.0),
    "bearing_friction_nm": (0.0, 1.9),
    "bearing_stiffness": (1e-6, 1e5),
    "torque_limit_nm": (1e-6, 100.0),
    "substeps": (1, 10000),
}


def _axis_cases():
    for field, ends in AXIS_CORNERS.items():
        for value in ends:
            for kind in ("two-mass", "rigid"):
                yield pytest.param(kind, {field: value}, id=f"{kind}-{field}={value:g}")
    light = {"motor_inertia": 1e-9, "table_inertia": 1e-9}
    yield pytest.param("two-mass", {**light, "screw_stiffness_nm_mm": 1e5, "substeps": 800}, id="lightest-stiffest")
    yield pytest.param("rigid", {**light, "torque_limit_nm": 100.0}, id="rigid-lightest-strongest")


@pytest.mark.parametrize("kind,fields", list(_axis_cases()))
@pytest.mark.parametrize("controller", ["none", "p-pi"])
def test_axis_corners_are_passive(kind, fields, controller):
    try:
        axis = pe.AxisParams(kind=kind, **fields)
    except ValueError as exc:  # a corner the validation refuses must say how to fix it
        assert "substeps ≥" in str(exc), exc
        return
    friction = pe.TwoSEPParams()
    assert _excess(axis, friction, controller) <= 1e-6 + _storable(friction, axis) * 1.01


FRICTION_CORNERS = [
    pe.TwoSEPParams(k_nm_mm=1e5),
    pe.TwoSEPParams(k_nm_mm=1e-3),
    pe.TwoSEPParams(b_nm_mm=1e5),
    pe.TwoSEPParams(fc_nm=1.9, fs_nm=1.9),
    pe.TwoSEPParams(vs_mm_s=1e4, delta=0.5),
    pe.LuGreParams(sigma0_nm_mm=1e5, sigma1_nm_s_mm=0.5),
    pe.LuGreParams(sigma1_nm_s_mm=0.5),
    pe.LuGreParams(sigma1_nm_s_mm=0.0, sigma2_nm_s_mm=1.0),
    pe.LuGreParams(sigma1_nm_s_mm=0.5, vd_mm_s=1e-3),
    pe.LuGreParams(fc_nm=1.9, fs_nm=1.9),
    pe.DahlParams(sigma_nm_mm=1e5),
    pe.DahlParams(fc_nm=1.9),
    pe.GMSParams(c_nm_s=1e6),
    pe.GMSParams(breakaway_mm=(1e-6, 1e-6, 1e-6, 1e-6)),
    pe.GMSParams(fc_nm=1.9, fs_nm=1.9, alpha=(0.25,) * 4),
    pe.ElastoPlasticParams(sigma0_nm_mm=1e5, sigma1_nm_s_mm=0.5),
    pe.ElastoPlasticParams(sigma1_nm_s_mm=0.5),
    pe.ElastoPlasticParams(fc_nm=1.9, fs_nm=1.9),
    pe.ElastoPlasticParams(zba_mm=1e-9),
    pe.ElastoPlasticParams(zba_mm=0.002499),
    pe.CoulombParams(v_eps_mm_s=1e-6),
    pe.CoulombParams(viscous_nm_s_mm=0.1, fc_nm=1.9, fs_nm=1.9),
    pe.CoulombParams(viscous_nm_s_mm=0.1, fc_nm=1.9, fs_nm=1.9, v_eps_mm_s=1e-6),
]


@pytest.mark.parametrize("friction", FRICTION_CORNERS, ids=[f"{f.name}-{i}" for i, f in enumerate(FRICTION_CORNERS)])
@pytest.mark.parametrize("kind", ["two-mass", "rigid"])
@pytest.mark.parametrize("controller", ["none", "p-pi"])
def test_friction_corners_are_passive(friction, kind, controller):
    axis = pe.AxisParams(kind=kind)
    assert _excess(axis, friction, controller) <= 1e-6 + _storable(friction, axis) * 1.01


def test_the_corner_that_gained_energy_is_refused_with_the_fix():
    with pytest.raises(ValueError, match=r"substeps=16 \(ω·h = 140.*substeps ≥ 23"):
        pe.AxisParams(motor_inertia=1e-8, table_inertia=1e-8, screw_stiffness_nm_mm=1e5)
    axis = pe.AxisParams(motor_inertia=1e-8, table_inertia=1e-8, screw_stiffness_nm_mm=1e5, substeps=23)
    assert _excess(axis, pe.TwoSEPParams(), "none") <= 1e-6 + _storable(pe.TwoSEPParams(), axis)
    with pytest.raises(ValueError, match="sigma1_nm_s_mm.*not passive"):
        pe.LuGreParams(sigma1_nm_s_mm=5.0)
    with pytest.raises(ValueError, match="viscous_nm_s_mm.*table_viscous"):
        pe.CoulombParams(viscous_nm_s_mm=1.0)
