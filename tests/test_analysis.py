import numpy as np
import pytest

from presliding_env import analysis as A


def test_default_axis_poles():
    poles = A.closed_loop_poles(3.1e-5, 0.01, 0.1, 100.0)
    assert poles[0].real == pytest.approx(-9.97, abs=0.05)
    assert poles[1].real == pytest.approx(-156.3, abs=0.5)
    assert abs(poles[1].imag) == pytest.approx(89.1, abs=0.5)


def test_routh_matches_poles_and_eq9():
    rng = np.random.default_rng(0)
    for _ in range(200):
        m, kp, ki, p = (
            10 ** rng.uniform(-6, 0),
            10 ** rng.uniform(-4, 0),
            10 ** rng.uniform(-3, 1),
            10 ** rng.uniform(0, 3),
        )
        k = float(rng.choice([0.0, 10 ** rng.uniform(-2, 3)]))
        stable_poles = bool(np.all(A.closed_loop_poles(m, kp, ki, p, k).real < 0))
        assert A.routh_stable(m, kp, ki, p, k) == stable_poles
        if k == 0.0:
            assert A.routh_condition(m, kp, ki, p) == stable_poles


def test_fig2_root_locus():
    k, poles = A.root_locus_from_poles((-10.0, -20.0, -30.0))
    np.testing.assert_allclose(np.sort(poles[0].real), [-30, -20, -10], atol=1e-9)
    dominant = poles[:, 0]
    assert np.all(np.abs(dominant.imag) < 1e-9)
    assert np.all(np.diff(dominant.real) > 0)  # moves toward 0 as K grows
    assert dominant.real[-1] > -1e-2
    imag = np.abs(poles[:, 1].imag)
    assert imag[-1] > 1000 and imag[-1] > imag[len(k) // 2]  # grows without bound


@pytest.mark.parametrize("x0", [0.1, 0.01])
def test_reduced_model_figs_3_4(x0):
    t, y_lin = A.reduced_pipi(x0, k0=0.0, t_end=3.0)
    t2, y_pre = A.reduced_pipi(x0, k0=50.0, z0=1e-3, t_end=3.0)

    def settle(tt, yy):
        idx = np.nonzero(np.abs(yy[0]) > 0.02 * x0)[0]
        return tt[idx[-1]] if idx.size else 0.0

    # linear case: fast, essentially no overshoot; presliding: overshoot and much slower
    assert -y_lin[0].min() < 1e-3 * x0
    assert -y_pre[0].min() > 0.01 * x0
    assert settle(t2, y_pre) > 1.2 * settle(t, y_lin)


def test_relative_overshoot_grows_as_distance_shrinks():
    _, big = A.reduced_pipi(0.1, k0=50.0, z0=1e-3)
    _, small = A.reduced_pipi(0.01, k0=50.0, z0=1e-3)
    assert -small[0].min() / 0.01 > -big[0].min() / 0.1


def test_bad_analysis_input():
    with pytest.raises(ValueError, match="analysis.m"):
        A.closed_loop_poles(-1.0, 0.01, 0.1, 100.0)


@pytest.mark.parametrize("inertia", [3.1e-5, 1.5e-5])
def test_linear_tail_matches_simulated_long_move(inertia):
    """The closed-form slow mode predicts the simulated frictionless P-PI settling after a
    250 mm move at 500 mm/s: amplitude within 3 %, settling time within 2 ms."""
    import presliding_env as pe
    from presliding_env.metrics import settling_time

    axis = pe.AxisParams(
        kind="rigid",
        motor_inertia=inertia / 2,
        table_inertia=inertia / 2,
        table_viscous=0.0,
        motor_viscous=0.0,
        bearing_friction_nm=0.0,
    )
    ref = pe.settling_move(250.0, start_mm=50.0, hold_s=1.0)
    tr = pe.simulate(ref, "p-pi", axis=axis, friction="none", sensors=pe.SensorParams(quantize=False))
    move = ref.moves[ref.measured[0]]
    e = tr.error_mm[move.end_step : move.hold_end_step]
    tail = A.linear_tail(inertia, 0.01, 0.1, 100.0, 500.0)
    t = 0.15  # the fast modes (−156 ± 89j 1/s) have died out
    assert e[int(round(t / ref.dt))] / np.exp(tail["pole"] * t) == pytest.approx(tail["amplitude_mm"], rel=0.03)
    simulated = settling_time(e, ref.dt)
    assert simulated == pytest.approx(tail["settling_time_s"], abs=2e-3)


def test_linear_tail_vanishes_when_viscous_matches_pi_zero():
    m = 3.1e-5
    assert abs(A.linear_tail(m, 0.01, 0.1, 100.0, 500.0, viscous=m * 0.1 / 0.01)["amplitude_mm"]) < 1e-9
    assert A.linear_tail(m, 0.01, 0.1, 100.0, 500.0, viscous=1.2 * m * 10)["amplitude_mm"] < 0  # overshoot
    with pytest.raises(ValueError, match="speed_mm_s"):
        A.linear_tail(m, 0.01, 0.1, 100.0, -1.0)
