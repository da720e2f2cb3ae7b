"""Encoder model: quantization, difference velocity and its filter, noise, computation delay."""

import numpy as np
import pytest

import presliding_env as pe
from presliding_env import layout as L
from presliding_env.params import build_params
from presliding_env.sensors import lowpass, quantize, sensor_read


def _read_path(positions, sensors, noise=None):
    p = build_params(None, "none", sensors)
    s = np.zeros(L.N_STATE)
    xs, vs = [], []
    for i, x in enumerate(positions):
        s[L.X_M] = x
        sensor_read(s, p, 0.0 if noise is None else noise[i])
        xs.append(s[L.X_MEAS])
        vs.append(s[L.V_MEAS])
    return np.array(xs), np.array(vs)


def test_quantize_rounds_to_the_nearest_count():
    assert quantize(0.26, 0.1) == pytest.approx(0.3)
    assert quantize(-0.24, 0.1) == pytest.approx(-0.2)
    assert quantize(0.123456, 0.0) == 0.123456


def test_difference_velocity_and_first_read():
    ts = pe.AxisParams().control_period_s
    x = 1.0 + 0.5 * ts * np.arange(6)  # 0.5 mm/s ramp
    xs, vs = _read_path(x, pe.SensorParams(quantize=False))
    assert vs[0] == 0.0  # first read: no previous sample
    np.testing.assert_allclose(vs[1:], 0.5, rtol=1e-9)
    np.testing.assert_allclose(xs, x)


def test_velocity_filter_is_first_order_with_its_time_constant():
    ts = 5e-4
    tau = 5e-3
    x = 10.0 * ts * np.arange(400)  # 10 mm/s ramp from the second sample on
    _, vs = _read_path(x, pe.SensorParams(quantize=False, velocity_filter_s=tau))
    # discrete first-order lag: v_k = v_{k-1} + ts/(tau+ts)·(10 − v_{k-1}), v_0 = 0
    a = ts / (tau + ts)
    want = 10.0 * (1.0 - (1.0 - a) ** np.arange(400))
    np.testing.assert_allclose(vs, want, rtol=1e-9, atol=1e-9)
    assert lowpass(2.0, 4.0, ts, 0.0) == 4.0


def test_noise_is_scaled_before_quantization():
    res = pe.SensorParams().resolution_mm
    xs, _ = _read_path(np.full(3, 5.0), pe.SensorParams(noise_std_mm=2 * res), noise=np.array([0.0, 1.0, -1.0]))
    assert xs[0] == pytest.approx(quantize(5.0, res))
    assert xs[1] == pytest.approx(quantize(5.0 + 2 * res, res))
    assert xs[2] == pytest.approx(quantize(5.0 - 2 * res, res))


def test_encoder_noise_changes_the_trajectory_and_is_seeded():
    ref = pe.settling_move(0.1, hold_s=0.05)
    quiet = pe.simulate(ref, "p-pi", seed=0)
    noisy = [pe.simulate(ref, "p-pi", sensors=pe.SensorParams(noise_std_mm=1e-3), seed=s) for s in (1, 1, 2)]
    assert not np.array_equal(quiet.x_meas_mm, noisy[0].x_meas_mm)
    assert np.array_equal(noisy[0].data, noisy[1].data)
    assert not np.array_equal(noisy[0].data, noisy[2].data)


def test_computation_delay_holds_the_torque_one_period():
    ref = pe.settling_move(0.5, hold_s=0.05)
    prompt = pe.simulate(ref, "p-pi", friction="none")
    late = pe.simulate(ref, "p-pi", friction="none", sensors=pe.SensorParams(delay_steps=1))
    # the first torque is computed at step 0 but applied only over step 1
    assert late.torque_nm[0] == 0.0
    assert prompt.torque_nm[1] != 0.0 and late.torque_nm[1] == pytest.approx(prompt.torque_nm[0])
