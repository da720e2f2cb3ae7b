"""Bad input gives a ValueError naming the parameter and its range."""

import numpy as np
import pytest

import presliding_env as pe


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(motor_inertia=-1e-5), r"motor_inertia=-1e-05 is out of range; allowed range \(0, 1\]"),
        (dict(backlash_mm=-0.01), "backlash_mm"),
        (dict(substeps=0), r"substeps=0 is out of range; allowed range \[1, 10000\]"),
        (dict(table_inertia=float("inf")), "table_inertia must be finite"),
        (dict(kind="three-mass"), "kind='three-mass' is unknown"),
        (dict(torque_limit_nm=float("nan")), "torque_limit_nm"),
    ],
)
def test_axis_params_rejected(kwargs, match):
    with pytest.raises(ValueError, match=match):
        pe.AxisParams(**kwargs)


def test_sensor_and_controller_params_rejected():
    with pytest.raises(ValueError, match="delay_steps"):
        pe.SensorParams(delay_steps=2)
    with pytest.raises(ValueError, match="noise_std_mm"):
        pe.SensorParams(noise_std_mm=-1.0)
    with pytest.raises(ValueError, match="kp"):
        pe.PPI(kp=float("nan"))
    with pytest.raises(ValueError, match="unknown; choose one of"):
        pe.make_controller("pid")


def test_reference_checks():
    ref = pe.settling_move(1.0, hold_s=0.01)
    with pytest.raises(ValueError, match="control_period_s"):
        pe.simulate(ref, axis=pe.AxisParams(control_period_s=1e-3))
    with pytest.raises(ValueError, match="NaN"):
        pe.Reference(np.array([1.0, np.nan]), 5e-4)  # refused where it is built
    with pytest.raises(ValueError, match="simulate.initial_position_mm"):
        pe.simulate(ref, initial_position_mm=500.0)


def test_paper_gains_are_defaults():
    c = pe.PPI()
    assert (c.kp, c.ki, c.p) == (0.01, 0.1, 100.0)


def test_bound_controller_step_and_reset():
    ctrl = pe.PPIFFFO().bind()
    u1 = ctrl.step(1.0, 0.0, 0.0)
    assert u1 == pytest.approx(1.0, abs=1e-9) or abs(u1) <= 1.9
    ctrl.reset()
    assert np.all(ctrl.state == 0.0)
    u = pe.PPI().bind().step(0.001, 0.0, 0.0)
    assert u == pytest.approx(0.01 * 100 * 0.001)
