"""Identification of the rigid-body part of the axis from a drive's logs (presliding_env.identify)."""

import numpy as np
import pytest

import presliding_env as pe

pytest.importorskip("scipy")
from presliding_env.identify import AxisLog, identify_rigid, load_log, tracking_experiment, write_log  # noqa: E402

PLANTS = [
    ({}, "2sep"),
    (
        {"motor_inertia": 1.2e-5, "table_inertia": 1.28e-5, "backlash_mm": 0.005},
        pe.TwoSEPParams(fc_nm=0.035, fs_nm=0.045),
    ),
    (
        {"motor_inertia": 1.8e-5, "table_inertia": 1.92e-5, "backlash_mm": 0.04},
        pe.TwoSEPParams(fc_nm=0.065, fs_nm=0.085),
    ),
    ({}, "lugre"),
    ({}, "gms"),
    ({}, "elastoplastic"),
]


@pytest.mark.parametrize(("axis_fields", "friction"), PLANTS)
def test_the_tracking_experiment_recovers_inertia_viscous_and_coulomb(axis_fields, friction):
    """Inertia ±20 %, friction ±30 %, backlash 5–40 µm, each friction model, encoder quantized
    and noisy: m within 3 %, c within 5 %, Fc (table + motor bearing) within 5 % (measured on
    the default plant: m 1.0 %, c 2.2 %, Fc 1 % off)."""
    axis = pe.AxisParams(**axis_fields)
    fr = pe.make_friction(friction)
    log = tracking_experiment(axis, fr, pe.SensorParams(noise_std_mm=2e-4), seed=1)
    fit = identify_rigid(log)
    assert fit.inertia == pytest.approx(axis.total_inertia, rel=0.03)
    assert fit.viscous == pytest.approx(axis.total_viscous, rel=0.05)
    assert fit.coulomb_nm == pytest.approx(fr.coulomb_nm + axis.bearing_friction_nm, rel=0.05)
    assert fit.inertia_se < 0.01 * fit.inertia and fit.residual_rms_nm < 0.02
    nominal = fit.fffo_nominal()
    ctrl = pe.PPIFFFO(**nominal)  # the identified model plugs into the FFFO as it is
    assert ctrl.nominal.fc_nm == pytest.approx(fit.coulomb_nm)


def test_logs_round_trip_and_bad_logs_are_refused(tmp_path):
    log = tracking_experiment()
    for name in ("log.csv", "log.npz"):
        back = load_log(write_log(log, tmp_path / name))
        np.testing.assert_allclose(back.position_mm, log.position_mm)
    t = np.arange(300) * 5e-4
    with pytest.raises(ValueError, match="uniformly sampled"):
        AxisLog(np.r_[t[:100], t[101:], t[-1] + 1e-3], np.zeros(300), np.zeros(300))
    with pytest.raises(ValueError, match=r"AxisLog.torque_nm contains NaN .*row 5"):
        AxisLog(t, np.where(np.arange(300) == 5, np.nan, 0.0), np.zeros(300))
    with pytest.raises(ValueError, match="at least 200"):
        AxisLog(t[:50], np.zeros(50), np.zeros(50))
    (tmp_path / "bad.csv").write_text("time,torque_nm,position_mm\n0,0,0\n")
    with pytest.raises(ValueError, match=r"missing columns \['t_s'\]"):
        load_log(tmp_path / "bad.csv")
    with pytest.raises(ValueError, match="sliding motion in both directions"):
        identify_rigid(AxisLog(t, np.zeros(300), np.zeros(300)))


def test_the_identify_cli_fits_a_log_and_writes_the_fffo_model(tmp_path):
    import json
    import subprocess
    import sys

    log, out = tmp_path / "log.csv", tmp_path / "fit.json"
    cmd = [sys.executable, "-m", "baselines", "identify", str(log), "--simulate", "--out", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-1000:]
    assert "inertia  3.13" in r.stdout and "coulomb  0.055" in r.stdout
    ctrl = pe.PPIFFFO(**json.loads(out.read_text())["fffo"])
    assert ctrl.nominal_inertia == pytest.approx(3.1e-5, rel=0.03)
    bad = tmp_path / "bad.csv"
    bad.write_text("t,u,x\n0,0,0\n")
    r = subprocess.run([sys.executable, "-m", "baselines", "identify", str(bad)], capture_output=True, text=True)
    assert r.returncode == 2 and "missing columns" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize("f_scale,m_scale,backlash_mm", [(1.3, 0.8, 0.04), (0.7, 1.2, 0.04)])
def test_the_fffo_on_the_identified_model_settles_like_the_one_on_the_true_model(f_scale, m_scale, backlash_mm):
    """On a plant drawn away from the default: identify the rigid part from the tracking
    experiment, build the FFFO on it, and compare its median settling time on the reduced
    settle suite (on that plant) with the FFFO built on the plant's true nominal model."""
    from dataclasses import replace

    from presliding_env.benchmark import evaluate, make_suite, summarize
    from presliding_env.control import PPIFFFO
    from presliding_env.friction import make_friction
    from presliding_env.params import AxisParams, SensorParams

    fr = make_friction("2sep").scaled(force_scale=f_scale, stiffness_scale=f_scale)
    ax = AxisParams(motor_inertia=1.5e-5 * m_scale, table_inertia=1.6e-5 * m_scale, backlash_mm=backlash_mm)
    se = SensorParams(noise_std_mm=1e-4)
    fit = identify_rigid(tracking_experiment(ax, fr, se, seed=1))
    identified = PPIFFFO(**fit.fffo_nominal())
    true = PPIFFFO(nominal_inertia=ax.total_inertia, nominal_viscous=ax.total_viscous, nominal=fr)
    plant = [replace(s, axis=replace(ax, friction_map=s.axis.friction_map), friction=fr, sensors=se)
             for s in make_suite("settle", 0, "reduced")]  # fmt: skip
    t_id = summarize(evaluate(identified, plant, name="identified"))[0]["median_settling_time_s"]
    t_true = summarize(evaluate(true, plant, name="true"))[0]["median_settling_time_s"]
    assert abs(t_id / t_true - 1.0) <= 0.10, (t_id, t_true)


@pytest.mark.parametrize(
    "model,f_scale,m_scale,backlash_mm",
    [("2sep", 1.08, 1.16, 0.0321), ("lugre", 0.7, 1.13, 0.0329)],
)
def test_backlash_and_presliding_stiffness_from_the_staircase_and_a_held_out_move(model, f_scale, m_scale, backlash_mm):
    """The whole pipeline on a drawn plant (quantized encoder with 0.1 µm noise): rigid fit from
    the tracking experiment, backlash and k from the torque staircase, then a held-out P-PI-FFFO
    sequence (a reversal and moves of 0.02–4 mm) re-simulated on the identified plant stays
    within 6 µm of the true plant's encoder."""
    from presliding_env.friction import make_friction
    from presliding_env.identify import backlash_experiment, identified_plant, identify_contact
    from presliding_env.params import AxisParams, SensorParams
    from presliding_env.references import ProfileBuilder
    from presliding_env.simulate import simulate

    fr = make_friction(model).scaled(force_scale=f_scale, stiffness_scale=f_scale)
    ax = AxisParams(motor_inertia=1.5e-5 * m_scale, table_inertia=1.6e-5 * m_scale, backlash_mm=backlash_mm)
    se = SensorParams(noise_std_mm=1e-4)
    rigid = identify_rigid(tracking_experiment(ax, fr, se, seed=1))
    contact = identify_contact(backlash_experiment(ax, fr, se, seed=2, coulomb_nm=rigid.coulomb_nm), rigid, model)
    assert abs(contact.backlash_mm - backlash_mm) < 0.5e-3
    assert abs(contact.k_nm_mm / fr.presliding_stiffness - 1.0) < 0.10
    # their shape parameter (force lag b, bristle damping σ1) is fitted too
    assert contact.shape_field and abs(contact.shape / getattr(fr, contact.shape_field) - 1.0) < 0.10
    held_out = (ProfileBuilder(150.0).hold(0.02).move_to(151.0, 250).hold(0.1).move_to(150.7, 500).hold(0.15)
                .move_to(155.0, 500).hold(0.2).move_to(154.98, 500).hold(0.15).build())  # fmt: skip
    true = simulate(held_out, "p-pi-fffo", ax, fr, se, seed=3)
    model_run = simulate(held_out, "p-pi-fffo", *identified_plant(rigid, contact, model), se, seed=3)
    assert np.max(np.abs(true.x_meas_mm - model_run.x_meas_mm)) < 0.006


def test_the_contact_fit_refuses_a_model_without_presliding():
    from presliding_env.identify import ContactFit, RigidFit, identified_plant

    rigid = RigidFit(3.1e-5, 3.7e-4, 0.055, 0.0, 0.0, 0.0, 0.0, 100)
    with pytest.raises(ValueError, match="model='coulomb' has no presliding regime"):
        identified_plant(rigid, ContactFit(0.02, 20.0, 0, 0, 0), "coulomb")
    with pytest.raises(ValueError, match="leaves no table friction"):
        identified_plant(RigidFit(3.1e-5, 3.7e-4, 0.004, 0, 0, 0, 0, 100), ContactFit(0.02, 20.0, 0, 0, 0))


def test_the_nut_from_a_multisine_excitation_and_the_frequency_response():
    """A drawn plant with its own screw stiffness and damping: the open-loop replay of the
    excitation log finds the stiffness within 8 % (the damping, weakly visible, within 40 %) and
    the motor's share of the inertia within 0.08,
    and the frequency response's rigid-body line at 15–60 Hz gives the inertia within 3 %."""
    from presliding_env.friction import make_friction
    from presliding_env.identify import (
        backlash_experiment,
        excitation_experiment,
        frequency_response,
        identify_contact,
        identify_nut,
    )  # fmt: skip
    from presliding_env.params import AxisParams, SensorParams

    fr = make_friction("gms").scaled(force_scale=0.9, stiffness_scale=0.9)
    ax = AxisParams(motor_inertia=1.4e-5, table_inertia=1.5e-5, backlash_mm=0.03, screw_stiffness_nm_mm=170.0,
                    screw_damping=2.8e-3)  # fmt: skip
    se = SensorParams(noise_std_mm=1e-4)
    rigid = identify_rigid(tracking_experiment(ax, fr, se, seed=1))
    contact = identify_contact(backlash_experiment(ax, fr, se, seed=2, coulomb_nm=rigid.coulomb_nm), rigid, "gms")
    log = excitation_experiment(ax, fr, se, seed=3)
    nut = identify_nut(log, rigid, contact, "gms")
    assert abs(nut.screw_stiffness_nm_mm / 170.0 - 1.0) < 0.08
    assert abs(nut.motor_share - ax.motor_inertia / ax.total_inertia) < 0.08
    assert abs(nut.screw_damping / 2.8e-3 - 1.0) < 0.4
    f, g = frequency_response(log)
    low = (f > 15) & (f < 60)
    inertia = np.median(1.0 / (np.abs(g[low]) * 2 * np.pi * f[low]))
    assert abs(inertia / ax.total_inertia - 1.0) < 0.03


def test_the_stribeck_curve_from_constant_speed_moves():
    """Slow constant-speed moves under the paper's P-PI, fitted through the model: Fs within
    5 % and Vs within 15 % on a drawn 2SEP plant (the mean torques alone would be biased: the
    friction under closed-loop ripple is not the static curve)."""
    from presliding_env.friction import make_friction
    from presliding_env.identify import backlash_experiment, identify_contact, identify_stribeck, stribeck_experiment
    from presliding_env.params import AxisParams, SensorParams

    fr = make_friction("2sep").scaled(force_scale=1.1, stiffness_scale=1.1)
    fr = fr.replace(fs_nm=1.4 * fr.fc_nm, vs_mm_s=1.5)
    ax = AxisParams(motor_inertia=1.35e-5, table_inertia=1.44e-5, backlash_mm=0.025)
    se = SensorParams(noise_std_mm=1e-4)
    rigid = identify_rigid(tracking_experiment(ax, fr, se, seed=1))
    contact = identify_contact(backlash_experiment(ax, fr, se, seed=2, coulomb_nm=rigid.coulomb_nm), rigid)
    fit = identify_stribeck(stribeck_experiment(ax, fr, se, seed=4), rigid, contact)
    assert abs(fit.fs_nm / fr.fs_nm - 1.0) < 0.05, fit
    assert abs(fit.vs_mm_s / 1.5 - 1.0) < 0.15, fit


def test_any_simulated_run_gives_a_drive_log():
    """log_of: a simulated run with quantization and noise as the log a drive records."""
    from presliding_env.identify import log_of

    ref = pe.settling_move(0.5, start_mm=100.0, hold_s=0.1)
    tr = pe.simulate(ref, "p-pi", sensors=pe.SensorParams(noise_std_mm=2e-4), seed=1)
    log = log_of(tr)
    np.testing.assert_array_equal(log.position_mm, tr.x_meas_mm)
    np.testing.assert_array_equal(log.torque_nm, tr.torque_nm)
    counts = log.position_mm / pe.SensorParams().resolution_mm
    assert np.allclose(counts, np.round(counts), atol=1e-6)
