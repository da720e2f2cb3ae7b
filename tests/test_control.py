"""Reference controllers on their own: the discrete laws of the module docstring, saturation
and anti-windup, the PI-PI hold-only integrator, the FFFO's pieces, and bad input."""

import numpy as np
import pytest

import presliding_env as pe
from presliding_env import layout as L
from presliding_env.record import REC_V_CMD
from presliding_env.references import ProfileBuilder


def test_ppi_step_is_the_cascade_law():
    c = pe.PPI().bind()
    ts = 5e-4
    u = c.step(0.01, 0.0, 0.0)
    v_cmd = 100.0 * 0.01
    assert u == pytest.approx(0.01 * v_cmd)  # Kp·(v_cmd − v̂) + integrator (0 before the first update)
    assert c.state[L.INT_V] == pytest.approx(0.1 * v_cmd * ts)
    u2 = c.step(0.01, 0.0, 0.0)
    assert u2 == pytest.approx(0.01 * v_cmd + 0.1 * v_cmd * ts)


def test_velocity_reference_and_torque_saturate_and_the_integrator_holds():
    c = pe.PPI().bind()
    u = c.step(100.0, 0.0, 0.0)  # P·e = 1e4 mm/s, clipped to 1480
    assert u == 1.9 and c.state[L.SATURATED] == 1.0
    assert c.state[L.V_CMD] == 1480.0
    assert c.state[L.INT_V] == 0.0  # anti-windup: no integration into the limit
    free = pe.PPI(antiwindup=False).bind()
    free.step(100.0, 0.0, 0.0)
    assert free.state[L.INT_V] > 0.0


def test_pipi_integrates_only_while_the_reference_holds():
    c = pe.PIPI(i=10.0).bind()
    c.step(1e-3, 0.0, 0.0)
    c.step(2e-3, 0.0, 0.0)  # reference moving
    assert c.state[L.INT_X] == 0.0
    c.step(2e-3, 0.0, 0.0)  # holding
    assert c.state[L.INT_X] == pytest.approx(10.0 * 2e-3 * 5e-4)


def test_fffo_adds_its_friction_estimate():
    ppi, fffo = pe.PPI().bind(), pe.PPIFFFO().bind()
    for k in range(20):
        x_ref = 0.001 * k
        up, uf = ppi.step(x_ref, 0.0, 0.0), fffo.step(x_ref, 0.0, 0.0)
    fhat = fffo.state[L.FO_FHAT]
    assert fhat > 0.0  # pushing toward the reference, the observer predicts positive friction
    assert uf == pytest.approx(min(1.9, up + fhat), rel=1e-9, abs=1e-12) or uf != up


def test_approach_gain_acts_only_while_the_reference_holds_and_saturates():
    base, ag = pe.PPI().bind(), pe.PPI(approach_kv=0.01, approach_c=300.0, approach_limit_nm=0.2).bind()
    # the first period has no previous reference (x_ref_prev = 0 ≠ 0.02): no approach term
    assert ag.step(0.02, 0.0, 0.0) == base.step(0.02, 0.0, 0.0)
    # holding: + sat(kv·(c·e − v̂)) = 0.01·(300·0.02 − 2) = 0.04 Nm on top of the P-PI law
    u_base, u_ag = base.step(0.02, 0.0, 2.0), ag.step(0.02, 0.0, 2.0)
    assert u_ag - u_base == pytest.approx(0.04)
    assert ag.state[L.U_BASE] == pytest.approx(u_ag)  # part of the base controller's output
    u_base, u_ag = base.step(0.02, -0.2, 2.0), ag.step(0.02, -0.2, 2.0)  # e = 0.22 mm: saturated
    assert u_ag - u_base == pytest.approx(0.2)  # the integrators agree: they integrate v_cmd − v̂ only
    u_base, u_ag = base.step(0.5, 0.0, 0.0), ag.step(0.5, 0.0, 0.0)  # the reference moved: off again
    assert u_ag == pytest.approx(u_base)
    preset = pe.make_controller("p-pi-fffo-ag")
    assert isinstance(preset, pe.PPIFFFO) and (preset.approach_kv, preset.approach_c) == (0.0175, 400.0)
    assert pe.PPIFFFO().approach_kv == 0.0  # off unless asked for
    tuned = pe.make_controller({"controller": "p-pi-fffo-ag", "approach_c": 300.0})
    assert tuned == pe.PPIFFFOAG(approach_c=300.0)
    assert pe.make_controller(tuned.to_dict()) == tuned  # round trip through the dict form


def test_bound_controller_equals_the_closed_loop_kernel():
    ref = pe.settling_move(0.2, hold_s=0.05)
    tr = pe.simulate(ref, "p-pi-fffo", sensors=pe.SensorParams(), friction="2sep")
    c = pe.PPIFFFO().bind()
    u = [c.step(xr, xm, vm) for xr, xm, vm in zip(tr.x_ref_mm, tr.x_meas_mm, tr.data[:, 3], strict=True)]
    np.testing.assert_allclose(u, tr.torque_nm, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), "x", None])
def test_non_finite_input_raises_and_leaves_the_state(bad):
    c = pe.PPIFFFO().bind()
    c.step(0.01, 0.0, 0.0)
    before = c.state.copy()
    for args in ((bad, 0.0, 0.0), (0.0, bad, 0.0), (0.0, 0.0, bad), (0.0, 0.0, 0.0, bad)):
        with pytest.raises(ValueError, match="must be a finite number"):
            c.step(*args)
    assert np.array_equal(c.state, before)
    assert np.isfinite(c.step(0.01, 0.0, 0.0))


@pytest.mark.parametrize(
    "make,match",
    [
        (lambda: pe.PPI(kp=-1), "kp"),
        (lambda: pe.PIPI(i=-1), "i"),
        (lambda: pe.PPIFFFO(residual_filter_s=2.0), "residual_filter_s"),
        (lambda: pe.make_controller("pid"), "unknown"),
        (lambda: pe.make_controller({"controller": "p-pi", "gain": 1.0}), "no field"),
        (lambda: pe.PPI(approach_kv=2.0), "approach_kv"),
        (lambda: pe.PPIFFFOAG(approach_c=-1.0), "approach_c"),
        (lambda: pe.PPIFFFOAG(approach_limit_nm=0.0), "approach_limit_nm"),
        (lambda: pe.PPI(landing_offset_mm=0.005), "landing_offset_mm.*trajectory"),
        (lambda: pe.make_controller({"controller": "p-pi-ag-2dof", "landing_offset_mm": 2.0}), "landing_offset_mm"),
        (lambda: pe.make_controller({"controller": "p-pi-ag-2dof", "landing_tau_s": 0.0}), "landing_tau_s"),
    ],
)
def test_bad_controller_parameters(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_two_dof_trajectory_chases_the_reference_without_passing_it():
    """The 2-DOF trajectory starts at the reference, accelerates at most A (the landing step
    excepted), never passes a reference that moves away or holds, and lands on it exactly."""
    ctrl = pe.make_controller("p-pi-2dof")
    assert ctrl.trajectory_accel_mm_s2 == pytest.approx(0.4 * (1.9 - 0.05) / 3.1e-5)
    ref = pe.settling_move(5.0, start_mm=100.0, hold_s=0.05)
    b = ctrl.bind()
    rs, ws = [], []
    for x in ref.x_ref_mm:
        b.step(x, 100.0, 0.0)  # the trajectory does not depend on the measurement
        rs.append(b.state[L.TG_R])
        ws.append(b.state[L.TG_W])
    rs, ws = np.array(rs), np.array(ws)
    acc = np.diff(ws) / ref.dt
    over = np.abs(acc) > ctrl.trajectory_accel_mm_s2 * (1 + 1e-9)
    assert over.sum() <= 1  # at most A, but for the step that lands on the reference (+5 % here)
    assert np.all(np.abs(acc) <= 1.1 * ctrl.trajectory_accel_mm_s2)
    assert np.all(rs <= ref.x_ref_mm + 1e-12)  # behind or on the reference, never past it
    assert rs[-1] == ref.x_ref_mm[-1] and ws[-1] == 0.0


def test_two_dof_off_is_the_plain_controller_and_on_settles_faster():
    from presliding_env.benchmark import evaluate, make_suite, summarize

    ref = pe.settling_move(3.0, hold_s=0.2)
    plain = pe.simulate(ref, "p-pi")
    off = pe.simulate(ref, pe.PPI(trajectory_accel_mm_s2=0.0))
    np.testing.assert_array_equal(plain.data, off.data)
    suite = make_suite("settle", 0, "reduced")
    fast = summarize(evaluate("p-pi-2dof", suite))[0]
    slow = summarize(evaluate("p-pi", suite))[0]
    assert fast["fraction_settled"] == 1.0 and fast["median_settling_time_s"] < 0.2 * slow["median_settling_time_s"]
    assert fast["rule_breaks"] == 0


@pytest.mark.parametrize("distance", [5.0, -0.3])
def test_one_sided_landing_stops_short_on_the_side_it_comes_from_then_closes_in(distance):
    """P-PI-AG-2DOF's trajectory never passes the reference, stops landing_offset_mm short of
    it with zero velocity, and from there the offset shrinks by τ/(τ + Ts) per period."""
    ctrl = pe.make_controller("p-pi-ag-2dof")
    off, tau, ts = ctrl.landing_offset_mm, ctrl.landing_tau_s, 5e-4
    assert off == 0.009 and tau == 0.01
    ref = pe.settling_move(distance, start_mm=100.0, hold_s=0.1)
    target, side = ref.x_ref_mm[-1], np.sign(distance)
    b = ctrl.bind()
    rs, ws = [], []
    for x in ref.x_ref_mm:
        b.step(float(x), 100.0, 0.0)
        rs.append(b.state[L.TG_R])
        ws.append(b.state[L.TG_W])
    gap = side * (target - np.array(rs))  # how far short of the target, on the approach side
    assert np.all(gap >= -1e-12)
    landed = int(np.argmax(np.isclose(gap, off, rtol=0, atol=1e-9) & (np.array(ws) == 0.0)))
    assert landed > 0
    k = np.arange(landed, len(rs))[20:60]  # well into the close-in: the trajectory follows the decaying aim
    ratio = gap[k[1:]] / gap[k[:-1]]
    np.testing.assert_allclose(ratio, tau / (tau + ts), rtol=1e-6)
    assert gap[-1] < 0.01 * off


def test_one_sided_landing_on_the_training_draw_settles_sooner_than_the_2dof_with_less_overshoot():
    """P-PI-AG-2DOF against P-PI-FFFO-AG-2DOF and the FFFO on the reduced `settle` suite of the
    training seed 1000 (one of the draws its share and landing were chosen on;
    docs/benchmark.md "Preview and one-sided landing"): measured 8.5 / 13.5 ms median / p90 at 0.9 µm median
    overshoot, against 14.0 / 20.0 ms at 6.3 µm and the FFFO's 28.5 / 43.5 ms at 2.7 µm."""
    from presliding_env.benchmark import evaluate, summarize

    names = ("p-pi-ag-2dof", "p-pi-fffo-ag-2dof", "p-pi-fffo")
    records = [r for c in names for r in evaluate(c, "settle", seeds=[1000], size="reduced")]
    rows = {r["controller"]: r for r in summarize(records)}
    new, old, fffo = rows["p-pi-ag-2dof"], rows["p-pi-fffo-ag-2dof"], rows["p-pi-fffo"]
    assert new["fraction_settled"] == 1.0 and new["rule_breaks"] == 0
    assert new["median_settling_time_s"] <= 0.75 * old["median_settling_time_s"]
    assert new["p90_settling_time_s"] <= old["p90_settling_time_s"]
    assert new["median_overshoot_mm"] <= fffo["median_overshoot_mm"] + 1e-3


def test_a_20_ms_look_ahead_ends_the_paper_profiles_stops_with_the_reference():
    """P-PI-AG-2DOF-LA sees the reference 40 periods ahead, long enough to brake from 500 mm/s
    at 0.6 of the torque: on `paper` (the Fig. 8 profile, nominal plant) every stop is in the
    band when its reference stops, where P-PI-AG-2DOF's 5 ms preview leaves 11 ms (measured,
    seed 0: 0.0 / 0.0 ms at 1.2 µm against 11.0 / 11.0 ms), without moving before a reference
    starts or passing a target while it moves."""
    from presliding_env.benchmark import evaluate, summarize

    ctrl = pe.make_controller("p-pi-ag-2dof-la")
    assert (ctrl.trajectory_preview_periods, ctrl.landing_offset_mm) == (40, 0.009)
    records = [r for c in (ctrl, "p-pi-ag-2dof", "p-pi-fffo") for r in evaluate(c, "paper")]
    rows = {r["controller"]: r for r in summarize(records)}
    la, short, fffo = rows["p-pi-ag-2dof-la"], rows["p-pi-ag-2dof"], rows["p-pi-fffo"]
    assert la["fraction_settled"] == 1.0 and la["rule_breaks"] == 0
    assert la["p90_settling_time_s"] <= 0.0005 < 0.01 <= short["median_settling_time_s"]
    assert la["max_overshoot_mm"] <= fffo["median_overshoot_mm"] + 1e-3


def test_the_delay_test_reads_every_robust_plant_it_tests_right_and_the_fallback_settles_them():
    """P-PI-AG-2DOF-ID-DD on the `robust` plants of the training seed 1000 (one of the draws
    its test and delay-safe loop were chosen on): every verdict is right (no delay or one
    period late, against the drawn delay), only tiny moves from rest get none, and with the
    fallback every stop settles where P-PI-AG-2DOF-ID leaves the delayed ones hunting
    (measured: 34 of 36 verdicts, all right; 100 % settled against 67 %)."""
    from presliding_env.benchmark import evaluate, make_suite, simulate_scenarios, summarize

    ctrl = pe.make_controller("p-pi-ag-2dof-id-dd")
    scs = make_suite("robust", seed=1000)
    trs = simulate_scenarios(scs, ctrl, 1000)
    verdicts = [(sc.sensors.delay_steps, int(tr.final_state[L.DD_MODE])) for sc, tr in zip(scs, trs, strict=True)]
    known = [(d, m) for d, m in verdicts if m != 0]
    assert len(known) >= 0.9 * len(verdicts) and all(m == d + 1 for d, m in known), verdicts
    assert {d for d, _ in known} == {0, 1}
    rows = {r["controller"]: r for c in (ctrl, "p-pi-ag-2dof-id") for r in summarize(evaluate(c, scs, seeds=[1000]))}
    assert rows["p-pi-ag-2dof-id-dd"]["fraction_settled"] == 1.0
    assert rows["p-pi-ag-2dof-id"]["fraction_settled"] < 0.8


def test_without_a_delay_the_fallback_runs_the_loop_it_wraps():
    """On the nominal plant the test reads "no delay" at the move's first torque step and the
    controller then is P-PI-AG-2DOF-ID: on a 3.8 mm move from rest the torques match from the
    period after the verdict on, once the approach gain (held back until then) has had
    nothing to do yet (it acts only while the reference holds)."""
    ref = pe.settling_move(3.807, start_mm=100.0, hold_s=0.05)
    dd = pe.simulate(ref, "p-pi-ag-2dof-id-dd", friction="2sep")
    plain = pe.simulate(ref, "p-pi-ag-2dof-id", friction="2sep")
    assert dd.final_state[L.DD_MODE] == 1.0
    np.testing.assert_array_equal(dd.torque_nm, plain.torque_nm)


def _gap_hunting_plant():
    """A delayed plant of the kind the `duty` and `robust` draws hold that the delay-safe loop
    hunts on: inertia ×1.2, friction ×0.7, 34 µm of backlash, one period of delay."""
    from presliding_env.friction import make_friction

    axis = pe.AxisParams(motor_inertia=1.5e-5 * 1.2, table_inertia=1.6e-5 * 1.2, backlash_mm=0.034)
    return axis, make_friction("2sep").scaled(force_scale=0.7, stiffness_scale=0.7), pe.SensorParams(delay_steps=1)


@pytest.mark.parametrize(("distance", "approach"), [(0.012, -0.45), (-0.03, 0.45)])
def test_the_delay_safe_fffo_deadband_stops_the_motor_hunting_in_the_gap(distance, approach):
    """With one period of delay the delay-safe loop (P-PI-FFFO) can park the motor inside the
    nut's gap, where it feels no table friction; the observer's friction estimate then drives
    it across the gap and back, out of the band, for the whole 0.5 s hold (measured: 41-42
    zero crossings, still out of the band 4 ms before the end).  With
    ``delay_safe_fffo_deadband_mm`` (no FFFO torque while the reference holds within 6 µm) the
    same stop settles within 10 ms and stays (measured 6.5-7.5 ms); P-PI-AG-2DOF-ID-DD has it
    at 6 µm by default."""
    axis, friction, sensors = _gap_hunting_plant()
    ref = pe.settling_move(distance, start_mm=216.0, hold_s=0.5, approach_mm=approach, settle_before_s=0.5)
    last_out = {}
    assert pe.make_controller("p-pi-ag-2dof-id-dd").delay_safe_fffo_deadband_mm == 0.006
    for deadband in (0.0, None):  # off, and P-PI-AG-2DOF-ID-DD as it ships
        extra = {} if deadband is None else {"delay_safe_fffo_deadband_mm": deadband}
        ctrl = pe.make_controller({"controller": "p-pi-ag-2dof-id-dd", **extra})
        tr = pe.simulate(ref, ctrl, axis=axis, friction=friction, sensors=sensors)
        assert tr.final_state[L.DD_MODE] == 2.0  # the delay was read: the delay-safe loop ran
        tail = tr.error_mm[ref.moves[-1].end_step :]
        last_out[deadband] = float(np.flatnonzero(np.abs(tail) > 0.01)[-1]) * ref.dt
    assert last_out[0.0] > 0.45 and last_out[None] < 0.01, last_out


def test_the_delay_safe_fffo_deadband_leaves_an_undelayed_run_unchanged():
    """The deadband acts in the delay-safe loop only: without a delay the torques match bit for bit."""
    axis, friction, _ = _gap_hunting_plant()
    ref = pe.settling_move(0.03, start_mm=216.0, hold_s=0.2, approach_mm=-0.45, settle_before_s=0.2)
    runs = [
        pe.simulate(ref, {"controller": "p-pi-ag-2dof-id-dd", "delay_safe_fffo_deadband_mm": db}, axis=axis,
                    friction=friction).torque_nm
        for db in (0.0, 0.006)
    ]  # fmt: skip
    np.testing.assert_array_equal(*runs)


@pytest.mark.parametrize(("scale", "acts"), [(1.2, True), (0.8, False)])
def test_the_delay_safe_inertia_schedule_raises_the_gains_only_on_a_heavier_delayed_axis(scale, acts):
    """``delay_safe_inertia_schedule``: the delay-safe loop goes on identifying the inertia and
    scales its velocity loop's kp and ki by identified / nominal where that is above 1.  On a
    25.7 mm move of a delayed two-mass axis the estimate lands within 7 % of the axis' own
    inertia (measured: 1.17× on the ×1.2 axis, 0.79× on the ×0.8 one); the torques then
    differ from the unscheduled loop's on the heavier axis and match bit for bit on the
    lighter one (no gain below 1)."""
    axis = pe.AxisParams(motor_inertia=1.5e-5 * scale, table_inertia=1.6e-5 * scale)
    ref = pe.settling_move(25.7, start_mm=100.0, hold_s=0.3)
    runs = {}
    for schedule in (False, True):
        ctrl = {"controller": "p-pi-ag-2dof-id-dd", "delay_safe_inertia_schedule": schedule}
        runs[schedule] = pe.simulate(ref, ctrl, axis=axis, friction="2sep", sensors=pe.SensorParams(delay_steps=1))
    on = runs[True]
    assert on.final_state[L.DD_MODE] == 2.0  # the delay was read: the delay-safe loop ran
    assert on.final_state[L.ID_J] == pytest.approx(axis.total_inertia, rel=0.07)
    assert np.array_equal(runs[False].torque_nm, on.torque_nm) is not acts


def test_the_delay_safe_inertia_schedule_leaves_an_undelayed_run_unchanged():
    """The schedule acts in the delay-safe loop only: without a delay, on the heavier axis, the
    torques match bit for bit."""
    axis = pe.AxisParams(motor_inertia=1.5e-5 * 1.2, table_inertia=1.6e-5 * 1.2)
    ref = pe.settling_move(25.7, start_mm=100.0, hold_s=0.1)
    runs = [
        pe.simulate(ref, {"controller": "p-pi-ag-2dof-id-dd", "delay_safe_inertia_schedule": s}, axis=axis,
                    friction="2sep").torque_nm
        for s in (False, True)
    ]  # fmt: skip
    np.testing.assert_array_equal(*runs)


def test_the_delay_safe_inertia_schedule_needs_the_delay_fallback():
    spec = {"controller": "p-pi-ag-2dof-id-dd", "delay_safe_inertia_schedule": True, "delay_fallback": False}
    with pytest.raises(ValueError, match="delay_safe_inertia_schedule"):
        pe.make_controller(spec)


def test_without_identification_the_delay_safe_schedule_scales_by_the_feed_forward_inertia():
    """With ``identify_inertia`` off the schedule takes ``ff_inertia`` over the FFFO's nominal
    inertia: set to a delayed ×1.2 axis' own inertia (what a drive told its load would use),
    the torques differ from the unscheduled loop's; left at the nominal, they match."""
    axis = pe.AxisParams(motor_inertia=1.5e-5 * 1.2, table_inertia=1.6e-5 * 1.2)
    ref = pe.settling_move(25.7, start_mm=100.0, hold_s=0.2)
    base = {"controller": "p-pi-ag-2dof-id-dd", "identify_inertia": False}

    def torque(**extra):
        tr = pe.simulate(ref, {**base, **extra}, axis=axis, friction="2sep", sensors=pe.SensorParams(delay_steps=1))
        assert tr.final_state[L.DD_MODE] == 2.0
        return tr.torque_nm

    off = torque()
    np.testing.assert_array_equal(off, torque(delay_safe_inertia_schedule=True))
    told = {"ff_inertia": axis.total_inertia}
    assert not np.array_equal(torque(**told), torque(**told, delay_safe_inertia_schedule=True))


@pytest.mark.parametrize("share", [0.0, 0.2, 0.5])
def test_the_delay_safe_velocity_ff_shortens_the_lag_to_its_closed_form(share):
    """``delay_safe_velocity_ff`` β adds β times the reference's own velocity to the delay-safe
    loop's velocity command.  With the PI velocity loop's integral taking up friction and
    viscous drag, the position loop's lag behind a reference moving at v settles at
    (1 − β)·v/P: checked at the last period of a 150 mm move at 500 mm/s on a delayed axis
    (P = 50/s: 10, 8 and 5 mm), within 1 %."""
    ref = pe.settling_move(150.0, start_mm=100.0, hold_s=0.05)
    ctrl = pe.make_controller({"controller": "p-pi-ag-2dof-id-dd", "delay_safe_velocity_ff": share})
    tr = pe.simulate(ref, ctrl, friction="2sep", sensors=pe.SensorParams(delay_steps=1))
    assert tr.final_state[L.DD_MODE] == 2.0  # the delay was read: the delay-safe loop ran
    k = ref.moves[-1].end_step - 1  # the last period the reference moves
    v = (ref.x_ref_mm[k] - ref.x_ref_mm[k - 1]) / ref.dt
    lag = ref.x_ref_mm[k] - tr.x_meas_mm[k]
    assert v == pytest.approx(500.0)
    assert lag == pytest.approx((1.0 - share) * v / ctrl.delay_safe_p, rel=0.01)


def test_the_delay_safe_velocity_ff_feeds_the_reference_velocity_not_the_trajectory_change():
    """The share multiplies the reference's own velocity even in the period the loop switches
    to the delay-safe one, while the 2-DOF trajectory it leaves is still far behind the
    reference (it starts at the trajectory's acceleration; the reference steps to 500 mm/s):
    there the velocity commands with and without the share differ by exactly share·Δx_ref/Ts."""
    ref = pe.settling_move(25.7, start_mm=100.0, hold_s=0.05)
    runs = [
        pe.simulate(ref, {"controller": "p-pi-ag-2dof-id-dd", "delay_safe_velocity_ff": b}, friction="2sep",
                    sensors=pe.SensorParams(delay_steps=1))
        for b in (0.0, 0.1)
    ]  # fmt: skip
    v_cmd = [tr.column(REC_V_CMD) for tr in runs]
    k = int(np.flatnonzero(v_cmd[1] != v_cmd[0])[0])  # the first delay-safe period
    move = ref.moves[-1]
    assert move.start_step < k < move.start_step + 10  # right after the move's first torque step
    w_ref = (ref.x_ref_mm[k] - ref.x_ref_mm[k - 1]) / ref.dt
    assert w_ref == pytest.approx(500.0)
    assert v_cmd[1][k] - v_cmd[0][k] == pytest.approx(0.1 * w_ref, rel=1e-9)


def test_the_delay_safe_velocity_ff_leaves_an_undelayed_run_unchanged():
    """It acts in the delay-safe loop only: without a delay the torques match bit for bit."""
    ref = pe.settling_move(25.7, start_mm=100.0, hold_s=0.1)
    runs = [
        pe.simulate(ref, {"controller": "p-pi-ag-2dof-id-dd", "delay_safe_velocity_ff": b}, friction="2sep").torque_nm
        for b in (0.0, 0.3)
    ]
    np.testing.assert_array_equal(*runs)


@pytest.mark.parametrize(
    ("extra", "match"),
    [({"delay_safe_velocity_ff": 0.2, "delay_fallback": False}, "needs delay_fallback"),
     ({"delay_safe_velocity_ff": 1.5}, "delay_safe_velocity_ff"),
     ({"delay_safe_velocity_ff": -0.1}, "delay_safe_velocity_ff")],
)  # fmt: skip
def test_the_delay_safe_velocity_ff_refuses_bad_values(extra, match):
    with pytest.raises(ValueError, match=match):
        pe.make_controller({"controller": "p-pi-ag-2dof-id-dd", **extra})


def test_the_delay_fallback_needs_the_fffo_and_a_feed_forward_inertia():
    with pytest.raises(ValueError, match="delay_fallback"):
        pe.make_controller({"controller": "p-pi-ag-2dof-id", "delay_fallback": True})


@pytest.mark.parametrize("scale", [1.0, 1.2, 0.8])
def test_online_identification_finds_the_inertia_of_a_two_mass_axis(scale):
    """identify_inertia's least squares on the encoder, over one 3.8 mm move of P-PI-AG-2DOF on
    the two-mass axis with backlash: within 3 % of the axis' total inertia with the nominal
    prior 20 % off (measured: 0.4 % low on the nominal axis, 1.7 % low at ×1.2, 2.7 % high at
    ×0.8 — the prior's pull over 33 samples)."""
    ax = pe.AxisParams(motor_inertia=1.5e-5 * scale, table_inertia=1.6e-5 * scale)
    ctrl = pe.make_controller({"controller": "p-pi-ag-2dof", "identify_inertia": True})
    tr = pe.simulate(pe.settling_move(3.807, start_mm=100.0, hold_s=0.05), ctrl, axis=ax, friction="2sep")
    est = tr.final_state[L.ID_J]
    assert est == pytest.approx(ax.total_inertia, rel=0.03)
    assert tr.final_state[L.ID_N] >= 20
    assert 0.03 <= tr.final_state[L.ID_FC] <= 0.07  # the 2SEP Coulomb level 0.05 plus the bearings' 0.005


def test_without_identify_coulomb_the_feed_forward_keeps_the_nominal_coulomb_level():
    """identify_coulomb=False: the identified inertia still feeds forward, the Coulomb term is
    the nominal one.  Along a 3.8 mm move on a plant with 1.3× friction, one period from the
    same state differs from the identifying controller's by exactly (Fc_id − Fc_nom)·tanh(w)."""
    spec = {"controller": "p-pi-ag-2dof", "identify_inertia": True}
    ctrl = pe.make_controller(spec)
    fr = pe.make_friction("2sep").scaled(force_scale=1.3, stiffness_scale=1.3)
    tr = pe.simulate(pe.settling_move(3.807, start_mm=100.0, hold_s=0.05), ctrl, friction=fr)
    both, inertia_only = ctrl.bind(), pe.make_controller({**spec, "identify_coulomb": False}).bind()
    xr = tr.x_ref_mm
    ahead = xr[np.minimum(np.arange(xr.size) + ctrl.trajectory_preview_periods, xr.size - 1)]
    checked = 0
    for k, (a, xm, vm, b) in enumerate(zip(xr, tr.x_meas_mm, tr.data[:, 3], ahead, strict=True)):
        inertia_only.state[:] = both.state
        w = both.state[L.TG_W]  # the trajectory's velocity this period (trajectory_step advances it after)
        u_both = both.step(a, xm, vm, 0.0, b)
        u_inertia = inertia_only.step(a, xm, vm, 0.0, b)
        assert inertia_only.state[L.ID_J] == both.state[L.ID_J]  # the same estimate; only its use differs
        fc_id = both.state[L.ID_FC]
        if k > 0 and abs(u_both) < 1.8 and abs(u_inertia) < 1.8:
            expected = (fc_id - ctrl.ff_coulomb_nm) * np.tanh(w)
            assert u_both - u_inertia == pytest.approx(expected, abs=1e-12)
            checked += abs(expected) > 1e-3
    assert checked > 20  # periods where the identified Coulomb level made a difference
    assert ctrl.identify_coulomb  # on by default: the controllers as they were


@pytest.mark.parametrize(
    "spec",
    [
        {"controller": "p-pi", "identify_inertia": True},
        {"controller": "p-pi-ag-2dof", "identify_inertia": True, "ff_inertia": 0.0},
    ],
)
def test_online_identification_needs_the_2dof_feed_forward(spec):
    with pytest.raises(ValueError, match="identify_inertia"):
        pe.make_controller(spec)


def test_bound_controller_with_the_preview_equals_the_closed_loop_kernel():
    """P-PI-AG-2DOF's trajectory reads the reference 10 periods ahead: fed x_ref[k + 10] (the
    last sample past the end) a hand-written loop gives the episode kernel's torques."""
    ctrl = pe.make_controller("p-pi-ag-2dof")
    assert ctrl.trajectory_preview_periods == 10
    ref = pe.settling_move(3.0, hold_s=0.05)
    tr = pe.simulate(ref, ctrl, friction="2sep")
    c = ctrl.bind()
    xr = tr.x_ref_mm
    ahead = xr[np.minimum(np.arange(xr.size) + 10, xr.size - 1)]
    u = [c.step(a, xm, vm, 0.0, b) for a, xm, vm, b in zip(xr, tr.x_meas_mm, tr.data[:, 3], ahead, strict=True)]
    np.testing.assert_allclose(u, tr.torque_nm, rtol=1e-12, atol=1e-15)


def test_the_preview_brakes_toward_the_stop_before_the_reference_gets_there_never_past_it():
    """With the preview the trajectory never moves before the reference does, never passes
    the target, and on a 27.6 mm move it reaches its short target 8 periods sooner (4 ms of the
    preview's 5)."""
    ref = pe.settling_move(27.59, start_mm=100.0, hold_s=0.05)
    target, start = ref.x_ref_mm[-1], ref.x_ref_mm[0]
    xr = ref.x_ref_mm
    ahead = xr[np.minimum(np.arange(xr.size) + 10, xr.size - 1)]
    stops = {}
    for h in (0, 10):
        b = pe.make_controller({"controller": "p-pi-ag-2dof", "trajectory_preview_periods": h}).bind()
        rs = []
        for x, a in zip(xr, ahead, strict=True):
            b.step(float(x), 100.0, 0.0, 0.0, float(a))
            rs.append(b.state[L.TG_R])
        rs = np.array(rs)
        first_ref_move = int(np.argmax(xr != start))
        assert np.all(rs[:first_ref_move] == start)  # nothing before the reference starts
        assert np.all(rs <= target + 1e-12)  # never past the target
        stops[h] = int(np.argmax(rs >= target - 0.0090001))  # the short target, landing_offset_mm
    assert 8 <= stops[0] - stops[10] <= 12, stops


@pytest.mark.parametrize(("speed", "distance"), [(100.0, 20.0), (500.0, 50.0)])
def test_braking_onto_the_look_ahead_is_as_gentle_as_its_horizon_allows_and_still_lands_short(speed, distance):
    """trajectory_preview_accel_mm_s2: while the reference moves, the look-ahead trajectory
    brakes at the reference speed over 80 % of the look-ahead horizon (20 ms here), but at
    least at that floor (half P-PI-AG-2DOF-LA's share here) and at most at
    trajectory_accel_mm_s2 (the step that lands excepted); it still speeds up at the full
    limit, and it stops at its short target before the reference does, never past it."""
    la = pe.make_controller("p-pi-ag-2dof-la")
    a_full = la.trajectory_accel_mm_s2
    ctrl = pe.make_controller({**la.to_dict(), "trajectory_preview_accel_mm_s2": 0.5 * a_full})
    h = ctrl.trajectory_preview_periods
    expect = min(a_full, max(0.5 * a_full, speed / (0.8 * h * 5e-4)))  # 17,900 and 31,250 mm/s²
    ref = ProfileBuilder(100.0).hold(0.01).move_to(100.0 + distance, speed).hold(0.05).build()
    xr = ref.x_ref_mm
    ahead = xr[np.minimum(np.arange(xr.size) + h, xr.size - 1)]
    b = ctrl.bind()
    rs, ws = [], []
    for x, a in zip(xr, ahead, strict=True):
        b.step(float(x), 100.0, 0.0, 0.0, float(a))
        rs.append(b.state[L.TG_R])
        ws.append(b.state[L.TG_W])
    rs, ws = np.array(rs), np.array(ws)
    acc = np.diff(ws) / ref.dt
    ref_moving = np.diff(xr) != 0.0  # the reference moved into period k + 1
    braking = (acc < 0.0) & ref_moving
    assert np.max(acc) == pytest.approx(a_full)  # speeding up at the full limit
    assert (-acc[braking] > expect * (1 + 1e-9)).sum() <= 1  # braking at the expected limit, but the landing step
    assert np.isclose(-acc[braking], expect, rtol=1e-9).sum() >= 5  # ... and at it, not just below
    assert np.all(rs <= xr[-1] + 1e-12)
    short = np.isclose(rs, xr[-1] - ctrl.landing_offset_mm, atol=1e-9) & (ws == 0.0)
    assert short.any() and int(np.argmax(short)) < int(np.flatnonzero(ref_moving)[-1])


def test_the_look_ahead_braking_limit_needs_the_look_ahead():
    with pytest.raises(ValueError, match="trajectory_preview_accel_mm_s2.*trajectory_preview_periods"):
        pe.make_controller({"controller": "p-pi-ag-2dof", "trajectory_preview_periods": 0,
                            "trajectory_preview_accel_mm_s2": 1e4})  # fmt: skip


def test_arrival_time_and_the_braking_plan_in_closed_form():
    """arrival_time: from rest over d at ±a, 2·sqrt(d/a); at a speed cap, the cruise added;
    unable to stop within d, never.  brake_plan: the full rate when even that arrives after the
    reference, or when the trajectory moves away; the gentle one when it would arrive early."""
    from presliding_env.control import arrival_time, brake_plan

    a, v_max = 35_000.0, 1480.0
    assert arrival_time(1.0, 0.0, a, a, v_max) == pytest.approx(2.0 * np.sqrt(1.0 / a))
    d, v = 200.0, 500.0  # capped: speed up, cruise, brake
    assert arrival_time(d, 0.0, a, a, v) == pytest.approx(2.0 * v / a + (d - v * v / a) / v)
    assert arrival_time(1.0, 0.0, a, a / 2, v_max) > arrival_time(1.0, 0.0, a, a, v_max)  # gentler is later
    assert arrival_time(0.1, 500.0, a, a, v_max) == np.inf  # 500²/(2a) = 3.6 mm > 0.1 mm
    fast = arrival_time(3.0, 0.0, a, a, v_max)  # 18.5 ms
    assert brake_plan(3.0, 0.0, fast + 1e-3, a, 10_000.0, v_max) == 10_000.0  # it would arrive early
    assert brake_plan(3.0, 0.0, fast - 1e-3, a, 10_000.0, v_max) == a  # late even at the full rate
    assert brake_plan(-3.0, 100.0, 1.0, a, 10_000.0, v_max) == a  # moving away from it
    assert brake_plan(0.0, 0.0, 1.0, a, 10_000.0, v_max) == a


def test_the_braking_plan_is_time_optimal_on_short_moves_and_gentle_where_the_look_ahead_arrives_early():
    """trajectory_brake_plan on P-PI-AG-2DOF-LA with a gentle braking rate onto the look-ahead
    (training draws, seed 1100): on every `settle` move up to 4 mm, which the trajectory cannot
    finish before the reference, it brakes at the full rate, so the run is P-PI-AG-2DOF-LA's
    bit for bit (the gentle rate alone changes the reverse approaches); on 200 mm moves it
    brakes gently, as the gentle rate alone does; and on a `duty` cycle of slow long moves,
    where P-PI-AG-2DOF-LA passes its targets while the reference still moves, it keeps the rules."""
    import dataclasses

    from presliding_env.benchmark import evaluate, make_suite, simulate_scenarios

    la = pe.make_controller("p-pi-ag-2dof-la")
    gentle = dataclasses.replace(la, trajectory_preview_accel_mm_s2=0.5 * la.trajectory_accel_mm_s2)
    plan = dataclasses.replace(gentle, trajectory_brake_plan=True)

    def distance(sc):
        return abs(sc.reference.moves[sc.reference.measured[0]].distance_mm)

    suite = [sc for sc in make_suite("settle", 1100, "reduced") if 3.0 < distance(sc) < 5.0 or distance(sc) > 100.0]
    runs = {name: simulate_scenarios(suite, c, 1100) for name, c in (("la", la), ("gentle", gentle), ("plan", plan))}
    assert len(suite) == 12
    for i, sc in enumerate(suite):
        same = {k: np.array_equal(runs["plan"][i].data, runs[k][i].data) for k in ("la", "gentle")}
        if distance(sc) < 5.0:
            assert same["la"], sc.name
            assert not same["gentle"] or sc.approach != "reverse", sc.name
        else:
            assert not same["la"], sc.name
    assert sum(np.array_equal(runs["plan"][i].data, runs["gentle"][i].data) for i in range(len(suite))) >= 4
    cycle = [sc for sc in make_suite("duty", 1100, "reduced") if sc.name == "duty/cycle6"]
    assert sum(not r["obeys_rules"] for r in evaluate(la, cycle)) == 2
    assert all(r["obeys_rules"] for r in evaluate(plan, cycle))


def test_the_braking_plan_needs_the_gentle_rate():
    with pytest.raises(ValueError, match="trajectory_brake_plan.*trajectory_preview_accel_mm_s2"):
        pe.make_controller({"controller": "p-pi-ag-2dof-la", "trajectory_brake_plan": True})


def _exact_rigid_axis():
    inertia = 3.1e-5
    axis = pe.AxisParams(kind="rigid", motor_inertia=inertia / 2, table_inertia=inertia / 2, table_viscous=0.0,
                         motor_viscous=0.0, bearing_friction_nm=0.0)  # fmt: skip
    return inertia, axis


@pytest.mark.parametrize("distance", [0.004, 0.07, 3.8, -25.0])
def test_the_sampled_exact_trajectory_is_what_the_nominal_plant_does(distance):
    """trajectory_zoh: on a rigid frictionless axis whose inertia the feed-forward knows, with
    an unquantized encoder, the axis is on the trajectory at every sample (to rounding), so
    the loops see no error; the trajectory accelerates at most A and lands on the target with
    zero velocity, never past it.  The default trajectory (position by the new velocity) is
    a·Ts²/2 per period ahead of that plant: microns."""
    inertia, axis = _exact_rigid_axis()
    ref = pe.settling_move(distance, start_mm=100.0, hold_s=0.05)
    lags = {}
    for zoh in (True, False):
        ctrl = pe.make_controller({"controller": "p-pi-2dof", "trajectory_zoh": zoh, "ff_inertia": inertia,
                                   "ff_viscous": 0.0, "ff_coulomb_nm": 0.0})  # fmt: skip
        tr = pe.simulate(ref, ctrl, axis=axis, friction="none", sensors=pe.SensorParams(quantize=False))
        b = ctrl.bind(axis)
        rs, ws = [], []
        for x in ref.x_ref_mm:
            rs.append(b.state[L.TG_R] if b.state[L.TG_READY] else x)  # where the trajectory is at this sample
            b.step(float(x), 100.0, 0.0)  # the trajectory does not depend on the measurement
            ws.append(b.state[L.TG_W])
        rs, ws = np.array(rs), np.array(ws)
        lags[zoh] = float(np.max(np.abs(tr.x_meas_mm - rs)))
        if zoh:
            acc = np.diff(ws) / ref.dt
            assert np.all(np.abs(acc) <= ctrl.trajectory_accel_mm_s2 * (1 + 1e-9))
            assert np.all(np.sign(distance) * (rs - ref.x_ref_mm[-1]) <= 1e-12)  # never past the target
            assert rs[-1] == ref.x_ref_mm[-1] and ws[-1] == 0.0
    assert lags[True] < 1e-9, lags
    assert lags[False] > 1e-4, lags


def test_the_sampled_exact_trajectory_needs_the_2dof_trajectory():
    with pytest.raises(ValueError, match="trajectory_zoh=True needs the 2-DOF trajectory"):
        pe.make_controller({"controller": "p-pi", "trajectory_zoh": True})


def test_the_braking_guard_in_closed_form():
    """brake_guard: toward a goal d ahead at speed v, the braking torque to stop within the
    margin past it is J·v²/(2(|d| + margin)); above the trip the command is at least that
    braking, below it (or moving away, or inside the margin) it is left alone."""
    from presliding_env.control import brake_guard

    jm, margin = 3.1e-5, 0.005
    need = jm * 200.0**2 / (2.0 * (1.0 + margin))  # 0.617 Nm
    assert brake_guard(0.3, 1.0, 200.0, jm, 0.5, margin) == pytest.approx(-need, rel=1e-12)
    assert brake_guard(-1.0, 1.0, 200.0, jm, 0.5, margin) == -1.0  # already braking harder
    assert brake_guard(-0.3, -1.0, -200.0, jm, 0.5, margin) == pytest.approx(need, rel=1e-12)  # mirrored
    assert brake_guard(0.3, 1.0, 200.0, jm, 0.7, margin) == 0.3  # below the trip
    assert brake_guard(0.3, -1.0, 200.0, jm, 0.1, margin) == 0.3  # moving away from the goal (past it)
    assert brake_guard(0.3, 0.004, 200.0, jm, 0.1, margin) == 0.3  # inside the margin: let go


def test_the_braking_guard_keeps_rule_2_where_the_searched_controller_passes_its_target():
    """On a training draw's `duty` cycle (seed 1502, a 2SEP plant with 0.7× friction, 1.2×
    inertia, 32 µm backlash) the searched controller the guard was measured on (`search-la-dd` as
    shipped before the portable search, kept in tests/data) passes its target by more than the
    band on two stops while the reference still moves; with the braking guard tripping at 0.7 of
    the torque limit it keeps rule 2 there and settles every stop.  On `settle` moves, whose
    axis arrives after the reference has stopped, the guard changes no settling time."""
    import dataclasses
    import json
    from pathlib import Path

    from presliding_env.benchmark import evaluate, make_suite

    spec = json.loads((Path(__file__).parent / "data" / "search_la_dd_library.json").read_text())
    shipped = pe.make_controller(spec["controller"])
    guarded = dataclasses.replace(shipped, brake_guard_share=0.7)
    cycle = [sc for sc in make_suite("duty", 1502) if sc.name.startswith("duty/cycle23/")]
    before, after = evaluate(shipped, cycle, [1502]), evaluate(guarded, cycle, [1502])
    assert sum(not r["obeys_rules"] for r in before) == 2
    assert all(r["obeys_rules"] and r["settled"] for r in after)
    settle = make_suite("settle", 1502, "reduced")
    assert [r["settling_time_s"] for r in evaluate(guarded, settle, [1502])] == [
        r["settling_time_s"] for r in evaluate(shipped, settle, [1502])
    ]


def test_the_braking_guard_needs_the_braking_plan():
    with pytest.raises(ValueError, match="brake_guard_share=0.7 needs trajectory_brake_plan=True"):
        pe.make_controller({"controller": "p-pi-ag-2dof-la", "brake_guard_share": 0.7})
