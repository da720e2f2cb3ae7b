"""The default axis reproduces the paper's experimental signature (Sect. 5, Fig. 8)."""

import numpy as np
import pytest

import presliding_env as pe
from presliding_env.friction import TwoSEPParams


def settling_time(tr, ref, band=0.01):
    m = ref.moves[ref.measured[0]]
    e = tr.error_mm[m.end_step : m.hold_end_step]
    out = np.nonzero(np.abs(e) > band)[0]
    if out.size and out[-1] == e.size - 1:
        return np.inf
    return (out[-1] + 1) * ref.dt if out.size else 0.0


def overshoot(tr, ref):
    m = ref.moves[ref.measured[0]]
    e = tr.error_mm[m.end_step : m.hold_end_step] * np.sign(m.distance_mm)
    return max(0.0, -e.min())


@pytest.mark.parametrize("mismatch", [0.8, 1.2])
@pytest.mark.parametrize("distance", [250.0, -75.0, 0.5])
def test_fffo_settles_3x_sooner_than_ppi(distance, mismatch):
    plant = TwoSEPParams()
    nominal = TwoSEPParams(
        fc_nm=plant.fc_nm * mismatch,
        fs_nm=plant.fs_nm * mismatch,
        vs_mm_s=plant.vs_mm_s,
        k_nm_mm=plant.k_nm_mm * mismatch,
    )
    start = 50.0 if distance > 0 else 300.0
    ref = pe.settling_move(distance, start_mm=start, hold_s=1.0)
    ppi = pe.simulate(ref, "p-pi", friction=plant)
    fffo = pe.simulate(ref, pe.PPIFFFO(nominal=nominal), friction=plant)
    t_ppi, t_fffo = settling_time(ppi, ref), settling_time(fffo, ref)
    assert t_fffo * 3 <= t_ppi
    # "at most slightly more overshoot": within the band's width of P-PI's (measured ≤ +6.7 µm)
    assert overshoot(fffo, ref) <= overshoot(ppi, ref) + 0.01


def test_short_move_creep_is_friction():
    """P-PI creeps on short moves because of friction: without it, it settles ≥ 5× faster."""
    ref = pe.settling_move(0.5, hold_s=1.0)
    t_fric = settling_time(pe.simulate(ref, "p-pi"), ref)
    t_none = settling_time(pe.simulate(ref, "p-pi", friction="none"), ref)
    assert t_none * 5 <= t_fric


LINEAR_TAIL_XFAIL = pytest.mark.xfail(
    strict=True,
    reason="the default damping (1.2·m·Ki/Kp) leaves P-PI a linear overshoot tail of A = −40 µm "
    "after a 500 mm/s ramp (analysis.linear_tail); the FFFO brakes it with S(v_cmd): 179 vs 37 ms",
)


@pytest.mark.parametrize("distance", [0.5, pytest.param(250.0, marks=LINEAR_TAIL_XFAIL)])
def test_without_friction_ppi_and_fffo_alike(distance):
    ref = pe.settling_move(distance, start_mm=50.0, hold_s=1.0)
    t_ppi = settling_time(pe.simulate(ref, "p-pi", friction="none"), ref)
    t_fffo = settling_time(pe.simulate(ref, "p-pi-fffo", friction="none"), ref)
    assert 1 / 1.5 <= t_fffo / t_ppi <= 1.5


def test_pipi_no_better_than_ppi_in_presliding():
    ref = pe.settling_move(0.05, hold_s=1.0, approach_mm=-0.5, settle_before_s=0.1)
    assert settling_time(pe.simulate(ref, "pi-pi"), ref) >= 0.9 * settling_time(pe.simulate(ref, "p-pi"), ref)


def test_fffo_residual_filter_validated_and_removes_cruise_chatter():
    """Unfiltered (the paper's eq. 18), the FFFO saturates the torque while cruising at
    500 mm/s on the two-mass axis; the default 1 ms residual filter stops it."""
    with pytest.raises(ValueError, match="residual_filter_s"):
        pe.PPIFFFO(residual_filter_s=-1e-3)
    ref = pe.settling_move(250.0, start_mm=50.0, hold_s=0.05)
    m = ref.moves[ref.measured[0]]
    cruise = slice(m.end_step - 300, m.end_step - 50)
    raw = pe.simulate(ref, pe.PPIFFFO(residual_filter_s=0.0)).data[cruise, 8]
    default = pe.simulate(ref, "p-pi-fffo").data[cruise, 8]
    assert np.abs(raw).max() >= 1.89
    assert np.abs(default).max() < 0.5


def test_fffo_nominal_viscous_keeps_the_loop_linear_dynamics():
    """On an axis whose viscous damping matches the PI zero (c = m·Ki/Kp, the cancellation
    design on a first-order plant) the frictionless long move settles fast. The paper's
    eq. 18 taken literally (nominal_viscous=0) makes the observer cancel that damping and brings
    the P-PI slow mode back; with nominal_viscous = c the FFFO leaves it alone."""
    with pytest.raises(ValueError, match="nominal_viscous"):
        pe.PPIFFFO(nominal_viscous=-1.0)
    axis = pe.AxisParams(table_viscous=2.6e-4, motor_viscous=5e-5)  # c = 3.1e-4 = 10·m
    ref = pe.settling_move(250.0, start_mm=50.0, hold_s=1.0)
    t_ppi = settling_time(pe.simulate(ref, "p-pi", axis=axis, friction="none"), ref)
    t_fffo = settling_time(pe.simulate(ref, pe.PPIFFFO(nominal_viscous=3.1e-4), axis=axis, friction="none"), ref)
    t_eq18 = settling_time(pe.simulate(ref, pe.PPIFFFO(nominal_viscous=0.0), axis=axis, friction="none"), ref)
    assert t_ppi < 0.06 and 1 / 1.5 <= t_fffo / t_ppi <= 1.5
    assert t_eq18 > 4 * t_ppi


def test_fffo_identified_copies_the_linear_plant_of_an_axis():
    axis = pe.AxisParams(motor_inertia=2e-5, table_viscous=1e-4, motor_viscous=2e-5)
    fffo = pe.PPIFFFO.identified(axis, residual_filter_s=3e-3)
    assert fffo.nominal_inertia == pytest.approx(axis.total_inertia)
    assert fffo.nominal_viscous == pytest.approx(1.2e-4)
    assert fffo.residual_filter_s == 3e-3
    default = pe.PPIFFFO.identified(pe.AxisParams())
    assert (default.nominal_inertia, default.nominal_viscous) == pytest.approx((3.1e-5, 3.75e-4))
