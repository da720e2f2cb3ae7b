"""Plant accuracy against scipy solve_ivp, backlash, end stops, sub-stepping."""

import numpy as np
import pytest

import presliding_env as pe
from presliding_env import layout as L
from presliding_env.plant import plant_advance
from presliding_env.references import ProfileBuilder
from presliding_env.simulate import prepare


def reversal_profile(n_steps):
    b = ProfileBuilder(100.0).hold(0.005).move_to(100.5).hold(0.05).move_to(100.3).hold(0.05).move_to(100.32)
    ref = b.hold(0.1).build()
    return pe.Reference(ref.x_ref_mm[:n_steps], ref.dt)


@pytest.mark.parametrize("friction", list(pe.FRICTION_MODELS))
def test_default_substeps_match_solve_ivp_rigid(friction):
    """Default sub-stepping vs Radau (rtol 1e-9, events): measured position error < 0.5 µm."""
    scipy = pytest.importorskip("scipy")
    assert scipy
    from presliding_env.reference_solver import reference_simulate

    ref = reversal_profile(420)
    axis = pe.AxisParams(kind="rigid")
    sensors = pe.SensorParams(quantize=False)  # a count flip would dominate a 0.5 µm check
    tr = pe.simulate(ref, "p-pi", axis=axis, friction=friction, sensors=sensors)
    s, p = prepare(ref, "p-pi", axis, friction, sensors)
    x_ref = reference_simulate(s, p, ref.x_ref_mm, rtol=1e-9, atol=1e-11)
    assert np.max(np.abs(tr.x_motor_mm - x_ref)) < 0.5e-3


def reversal_profile_five():
    """0.53 s with five reversals (0.5, 0.2, 0.02, 0.32 and 0.01 mm moves at 500 mm/s), 80 ms
    after each.  Its largest errors are 1.4-2.0 nm; a 1 s version with 150 ms holds had 1.6-12
    nm at 1.6x the CPU time."""
    b = ProfileBuilder(100.0).hold(0.005).move_to(100.5).hold(0.08).move_to(100.3).hold(0.08)
    b = b.move_to(100.32).hold(0.08).move_to(100.0).hold(0.08).move_to(100.01).hold(0.2)
    return b.build()


@pytest.mark.parametrize("friction", list(pe.FRICTION_MODELS))
def test_two_mass_default_matches_solve_ivp(friction):
    """Default two-mass axis with 20 µm backlash vs LSODA (rtol 1e-9, events at velocity
    reversals, nut contact changes and GMS stick→slip): measured position within 0.5 µm."""
    pytest.importorskip("scipy")
    from presliding_env.reference_solver import reference_simulate

    ref = reversal_profile_five()
    sensors = pe.SensorParams(quantize=False)  # a count flip would dominate a 0.5 µm check
    tr = pe.simulate(ref, "p-pi", friction=friction, sensors=sensors)
    s, p = prepare(ref, "p-pi", pe.AxisParams(), friction, sensors)
    x_ref = reference_simulate(s, p, ref.x_ref_mm, rtol=1e-9, atol=1e-11, method="LSODA")
    assert p[L.BACKLASH] == pytest.approx(0.02)
    assert np.max(np.abs(tr.x_motor_mm - x_ref)) < 0.5e-3


def test_two_mass_scheme_is_second_order_without_friction():
    """Implicit midpoint on the nut and masses: halving h divides the error by about 4."""
    ref = reversal_profile(200)
    sensors = pe.SensorParams(quantize=False)

    def run(n):
        axis = pe.AxisParams(substeps=n, backlash_mm=0.0, bearing_friction_nm=0.0)
        return pe.simulate(ref, "p-pi", axis=axis, friction="none", sensors=sensors).x_motor_mm

    fine = run(1280)
    e10, e20 = (np.max(np.abs(run(n) - fine)) for n in (10, 20))
    assert 3.0 < e10 / e20 < 5.0


def test_backlash_motor_moves_freely_inside_dead_zone():
    axis = pe.AxisParams(backlash_mm=0.02, bearing_friction_nm=0.0)
    ref = pe.settling_move(0.001, start_mm=100.0, hold_s=0.01)
    s, p = prepare(ref, "none", axis, "2sep", None)
    plant_advance(s, p, 1e-4)  # tiny torque: motor moves inside the gap, table stays
    assert s[L.X_M] > 100.0
    assert s[L.X_T] == 100.0
    assert s[L.COUPLING_NM] == 0.0


def test_end_stop_stops_table_and_flags():
    axis = pe.AxisParams()
    ref = pe.settling_move(-1.0, start_mm=0.5, hold_s=0.2)
    tr = pe.simulate(ref, "none", axis=axis, residual_nm=np.full(ref.n_steps, -1.0))
    assert tr.end_stop_hit
    assert tr.x_table_mm.min() >= 0.0
    assert np.all(np.isfinite(tr.data))


def test_nan_residual_rejected():
    ref = pe.settling_move(1.0, hold_s=0.05)
    r = np.zeros(ref.n_steps)
    r[3] = np.nan
    with pytest.raises(ValueError, match="residual_nm"):
        pe.simulate(ref, residual_nm=r)


def test_batch_equals_single():
    refs = [pe.settling_move(d, hold_s=0.2) for d in (0.05, -2.0, 30.0)]
    batch = pe.simulate_batch(refs, controllers=["p-pi", "p-pi-fffo", "pi-pi"], frictions=["2sep", "gms", "lugre"])
    for ref, c, f, tb in zip(refs, ["p-pi", "p-pi-fffo", "pi-pi"], ["2sep", "gms", "lugre"], batch, strict=True):
        single = pe.simulate(ref, c, friction=f)
        np.testing.assert_array_equal(single.data, tb.data)


def test_same_seed_same_noisy_trajectory():
    ref = pe.settling_move(0.5, hold_s=0.1)
    sens = pe.SensorParams(noise_std_mm=2e-4)
    a = pe.simulate(ref, "p-pi-fffo", sensors=sens, seed=3)
    b = pe.simulate(ref, "p-pi-fffo", sensors=sens, seed=3)
    c = pe.simulate(ref, "p-pi-fffo", sensors=sens, seed=4)
    np.testing.assert_array_equal(a.data, b.data)
    assert not np.array_equal(a.data, c.data)


def test_kernel_matches_python_function():
    """The compiled loop step equals its plain-Python version (no fastmath)."""
    from presliding_env.loop import closed_loop_step

    ref = pe.settling_move(0.2, hold_s=0.01)
    s1, p = prepare(ref, "p-pi-fffo", None, "2sep", None)
    s2 = s1.copy()
    for k in range(5):
        closed_loop_step(s1, p, ref.x_ref_mm[k], 0.0, 0.0)
        closed_loop_step.py_func(s2, p, ref.x_ref_mm[k], 0.0, 0.0)
    np.testing.assert_allclose(s1, s2, rtol=1e-12, atol=1e-15)


def test_encoder_quantization_resolution():
    ref = pe.settling_move(0.3, hold_s=0.05)
    tr = pe.simulate(ref, "p-pi")
    res = 20.0 / 65536
    counts = tr.x_meas_mm / res
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)


@pytest.mark.parametrize("substeps", [1, 10])
@pytest.mark.parametrize(
    "friction",
    [
        pe.TwoSEPParams(k_nm_mm=1e5),
        pe.LuGreParams(sigma0_nm_mm=1e5, sigma1_nm_s_mm=0.5),
        pe.DahlParams(sigma_nm_mm=1e5),
        pe.CoulombParams(v_eps_mm_s=1e-6),
        pe.ElastoPlasticParams(sigma0_nm_mm=1e5, sigma1_nm_s_mm=0.5),
    ],
    ids=["2sep", "lugre", "dahl", "coulomb", "elastoplastic"],
)
def test_stiffest_allowed_friction_stays_stable(friction, substeps):
    """Midpoint is A-stable: the stiffest allowed friction at one sub-step per period still
    gives a finite, bounded closed loop that ends near the target."""
    ref = pe.settling_move(0.3, hold_s=0.2)
    tr = pe.simulate(ref, "p-pi", axis=pe.AxisParams(substeps=substeps), friction=friction)
    assert np.all(np.isfinite(tr.data))
    assert np.abs(tr.error_mm).max() <= 0.301
    assert abs(tr.error_mm[-1]) < 0.02
