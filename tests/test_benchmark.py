import math
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import presliding_env  # noqa: F401  (registers the envs)
from presliding_env import layout as L
from presliding_env import metrics as M
from presliding_env.benchmark import evaluate, make_suite, summarize


def test_metrics_on_synthetic_signals():
    dt = 1e-3
    t = np.arange(1000) * dt
    e = 0.1 * np.exp(-t / 0.05)  # leaves the 0.01 band at t = 0.05·ln(10)
    assert M.settling_time(e, dt) == pytest.approx(0.05 * math.log(10), abs=dt)
    assert M.settling_time(np.full(10, 0.02), dt) is None
    assert M.settling_time(np.zeros(10), dt) == 0.0
    assert M.overshoot(np.array([0.1, 0.0, -0.03, 0.0]), +1.0) == pytest.approx(0.03)
    assert M.overshoot(np.array([-0.1, 0.0, 0.02]), -1.0) == pytest.approx(0.02)
    assert M.iae(np.full(100, 0.01), dt) == pytest.approx(1e-3)
    assert M.zero_crossings(np.array([0.01, -0.01, 0.01, 0.0, -0.01])) == 3


def test_the_approach_gain_shortens_the_fffo_approach_on_single_moves_and_duty_cycles():
    """P-PI-FFFO-AG against P-PI-FFFO on the training evaluation's draw (seed 1000, one of the
    draws its gains were chosen on; docs/benchmark.md): measured 18.8 vs 28.5 ms (settle) and
    13.8 vs 26.0 ms (duty) median, overshoot 1.4 vs 2.7 and 1.1 vs 1.4 µm, every move and stop
    settled."""
    for suite in ("settle", "duty"):
        scenarios = make_suite(suite, 1000, "reduced")
        records = evaluate("p-pi-fffo", scenarios, seeds=[1000]) + evaluate("p-pi-fffo-ag", scenarios, seeds=[1000])
        s = {x["controller"]: x for x in summarize(records)}
        ag, fffo = s["p-pi-fffo-ag"], s["p-pi-fffo"]
        assert ag["fraction_settled"] == fffo["fraction_settled"] == 1.0, suite
        assert ag["median_settling_time_s"] <= 0.7 * fffo["median_settling_time_s"], suite
        assert ag["p90_settling_time_s"] <= fffo["p90_settling_time_s"], suite
        assert ag["median_overshoot_mm"] <= fffo["median_overshoot_mm"] + 0.001, suite


def test_orderings_on_reduced_suite():
    rec = []
    for c in ("p-pi", "pi-pi", "p-pi-fffo"):
        rec += evaluate(c, "settle", size="reduced")
    s = {x["controller"]: x for x in summarize(rec)}
    assert s["p-pi-fffo"]["median_settling_time_s"] * 3 <= s["p-pi"]["median_settling_time_s"]
    # over all moves the outer integral term gains little (measured 14 % on this reduced
    # suite, 1 % on the full one), far from the FFFO's
    assert s["pi-pi"]["median_settling_time_s"] >= 0.8 * s["p-pi"]["median_settling_time_s"]
    assert s["pi-pi"]["median_settling_time_s"] >= 3 * s["p-pi-fffo"]["median_settling_time_s"]
    # the paper's Sect. 2.3, in the presliding regime (short moves right after a motion reversal):
    # PI-PI no better than P-PI (measured 252.0 vs 253.2 ms), the FFFO ≥ 3× sooner
    short = [r for r in rec if abs(r["distance_mm"]) <= 1.0]
    g = {(x["controller"], x["group"]): x["median_settling_time_s"] for x in summarize(short, by="approach")}
    assert g["pi-pi", "reverse"] >= 0.97 * g["p-pi", "reverse"]
    assert g["p-pi-fffo", "reverse"] * 3 <= g["p-pi", "reverse"]
    for r in rec:
        for key in (
            "controller",
            "scenario",
            "seed",
            "distance_mm",
            "settling_time_s",
            "overshoot_mm",
            "iae_mm_s",
            "final_error_mm",
            "settled",
        ):
            assert key in r


def test_paper_suite_fffo_3x_sooner():
    paper = summarize(evaluate("p-pi", "paper") + evaluate("p-pi-fffo", "paper"))
    assert paper[1]["median_settling_time_s"] * 3 <= paper[0]["median_settling_time_s"]


def test_cli_help_bad_argument_and_run(tmp_path, capsys):
    from baselines.__main__ import main

    with pytest.raises(SystemExit) as exit_:  # in this process: a start-up each is a second
        main(["benchmark", "--help"])
    assert exit_.value.code == 0 and "--suite" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exit_:
        main(["benchmark", "--controllers", "pid"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "unknown" in err and "Traceback" not in err
    grouped = ["benchmark", "--size", "reduced", "--controllers", "pi-pi", "--by", "approach", "--max-distance", "1"]
    assert main(grouped) == 0
    assert "pi-pi / reverse" in capsys.readouterr().out
    run = [sys.executable, "-m", "baselines"]  # and once as the command a user types
    files = ["--json", str(tmp_path / "r.json"), "--plot", str(tmp_path / "p.png")]
    ok = subprocess.run(
        run + ["benchmark", "--size", "reduced", "--controllers", "p-pi,p-pi-fffo", *files],
        capture_output=True,
        text=True,
    )
    assert ok.returncode == 0, ok.stderr
    assert "p-pi-fffo" in ok.stdout and (tmp_path / "p.png").stat().st_size > 1000


def test_summarize_by_approach_partitions_the_moves():
    rec = evaluate("p-pi", "settle", size="reduced")
    groups = summarize(rec, by="approach")
    assert {x["group"] for x in groups} == {"same", "reverse", "rest"}
    assert sum(x["moves"] for x in groups) == summarize(rec)[0]["moves"]
    with pytest.raises(ValueError, match="by="):
        summarize(rec, by="speed")


def test_summarize_by_delay_splits_the_plants_by_their_drawn_computation_delay():
    scenarios = make_suite("robust", 0, "reduced")
    rec = evaluate("p-pi", scenarios)
    rows = summarize(rec, by="delay")
    assert [x["group"] for x in rows] == ["no delay", "1-period delay"]
    delayed = sum(sc.sensors.delay_steps == 1 for sc in scenarios)
    assert 0 < delayed < len(scenarios)
    assert [x["moves"] for x in rows] == [len(scenarios) - delayed, delayed]
    assert {x["group"] for x in summarize(evaluate("p-pi", "settle", size="reduced"), by="delay")} == {"no delay"}


def test_without_friction_all_three_settle_alike():
    """Seed Sect. 2: the creep is friction's doing — without it the loops behave alike."""
    from dataclasses import replace

    from presliding_env import make_friction

    suite = [replace(s, friction=make_friction("none")) for s in make_suite("settle", 0, "reduced")]
    rec = []
    for c in ("p-pi", "pi-pi", "p-pi-fffo"):
        rec += evaluate(c, suite)
    s = summarize(rec)
    medians = [x["median_settling_time_s"] for x in s]
    assert all(x["fraction_settled"] == 1.0 for x in s)
    assert max(medians) <= 1.2 * min(medians)


def test_calibration_scan_cli():
    run = [sys.executable, "-m", "baselines", "calibration"]
    ok = subprocess.run(run + ["--ratios", "1.0"], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    row = [line for line in ok.stdout.splitlines() if line.startswith("| 1 |")][0].split("|")
    assert abs(float(row[3])) < 0.1  # A ≈ 0 µm when c = m·Ki/Kp
    p_pi, fffo = (float(v) for v in row[6].split("/"))  # 250 mm without table friction: fast, alike
    assert p_pi < 60 and fffo < 60
    bad = subprocess.run(run + ["--ratios", "x"], capture_output=True, text=True)
    assert bad.returncode == 2 and "--ratios" in bad.stderr and "Traceback" not in bad.stderr


def test_headline_figure_is_16_to_9_with_one_panel_per_suite(tmp_path):
    pytest.importorskip("matplotlib")
    import matplotlib.image as mpimg

    from baselines.report import plot_settling_ecdf

    by_suite = {s: evaluate(c, s, size="reduced") for s in ("paper", "settle") for c in ("p-pi",)}
    by_suite["settle"] += evaluate("p-pi-fffo", "settle", size="reduced")
    out = tmp_path / "compare.png"
    assert plot_settling_ecdf(out, by_suite, "caption") == f"wrote {out}"
    h, w = mpimg.imread(out).shape[:2]
    assert (w, h) == (1920, 1080)


def test_rule_figures_of_one_move():
    """Motion toward the target before the reference starts counts for an axis inside the
    band; passing the target while the reference moves counts; both against the band.  A
    lead on the moving reference is recorded but breaks no rule (braking into the target
    leads a reference that moves at full speed to its last sample)."""
    from types import SimpleNamespace

    from presliding_env.benchmark import rule_figures
    from presliding_env.references import Move

    dt, n = 5e-4, 100
    move = Move(start_mm=0.0, target_mm=1.0, start_step=40, end_step=60, hold_end_step=n)
    x_ref = np.concatenate([np.zeros(40), np.linspace(0.0, 1.0, 21)[1:], np.ones(40)])
    still = SimpleNamespace(x_meas_mm=x_ref - 0.002, x_ref_mm=x_ref)  # lags 2 µm everywhere
    assert rule_figures(still, move, dt) == {
        "motion_before_start_mm": 0.0, "overrun_mm": 0.0, "peak_lead_mm": 0.0,
        "peak_tracking_error_mm": pytest.approx(0.002), "obeys_rules": True,
    }  # fmt: skip
    early = x_ref.copy()
    early[30:40] = np.linspace(0.0, 0.03, 10)  # 30 µm toward the target in the 5 ms before the start
    f = rule_figures(SimpleNamespace(x_meas_mm=early, x_ref_mm=x_ref), move, dt)
    assert f["motion_before_start_mm"] == pytest.approx(0.03) and not f["obeys_rules"]
    unsettled = early.copy()
    unsettled[:31] = 0.05  # 50 µm off at the window's start: still finishing the previous move
    assert rule_figures(SimpleNamespace(x_meas_mm=unsettled, x_ref_mm=x_ref), move, dt)["motion_before_start_mm"] == 0
    ahead = x_ref.copy()
    ahead[45:59] += 0.02  # pulls 20 µm ahead of the moving reference, short of the target
    f = rule_figures(SimpleNamespace(x_meas_mm=ahead, x_ref_mm=x_ref), move, dt)
    assert f["peak_lead_mm"] == pytest.approx(0.02) and f["overrun_mm"] == 0.0 and f["obeys_rules"]
    past = x_ref.copy()
    past[50:60] = 1.015  # at and 15 µm past the target while the reference still moves
    f = rule_figures(SimpleNamespace(x_meas_mm=past, x_ref_mm=x_ref), move, dt)
    assert f["overrun_mm"] == pytest.approx(0.015) and not f["obeys_rules"]


def test_the_summary_flags_a_controller_that_anticipates_the_reference():
    """ILC's learned feed-forward moves the axis toward the target before the reference starts;
    the FFFO does not.  The summary counts the moves and the CLI table says so."""
    from baselines.report import format_table

    suite = [sc for sc in make_suite("settle", 0, "reduced") if abs(sc.reference.moves[-1].distance_mm) < 1.0]
    assert len(suite) == 18  # the moves under 1 mm, where the anticipation shows (half the run time)
    fffo = summarize(evaluate("p-pi-fffo", suite))[0]
    ilc = summarize(evaluate("p-pi-fffo-ilc", suite, ilc_iterations=10))[0]
    assert fffo["rule_breaks"] == 0 and fffo["max_motion_before_start_mm"] < 0.002
    assert ilc["rule_breaks"] >= 5 and ilc["max_motion_before_start_mm"] > 0.05
    table = format_table([fffo, ilc])
    assert "rules: p-pi-fffo-ilc broke them on" in table and "rules: p-pi-fffo " not in table


def test_the_benchmark_cli_runs_the_two_dof_baselines():
    cmd = [sys.executable, "-m", "baselines", "benchmark", "--controllers", "p-pi-2dof,p-pi-fffo-ag-2dof",
           "--size", "reduced"]  # fmt: skip
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-1000:]
    assert "p-pi-2dof " in r.stdout and "p-pi-fffo-ag-2dof" in r.stdout


def test_one_period_of_delay_makes_the_approach_gain_rattle_the_motor_across_the_backlash():
    """The mechanism docs/agents.md ("Hunting on the delayed plants") reports: on a delayed
    `robust` plant of the training draw (seed 1000) P-PI-FFFO-AG keeps swinging its torque at
    500-700 Hz with the motor crossing the whole nut gap; the same plant without the delay
    settles quietly, and so does P-PI-FFFO with half the velocity gain on the delayed plant."""
    from dataclasses import replace

    from presliding_env.benchmark import simulate_scenarios

    sc = next(s for s in make_suite("robust", 1000, size="reduced") if s.sensors.delay_steps == 1)

    def tail(spec, sensors):
        tr = simulate_scenarios([replace(sc, sensors=sensors)], spec, 1000)[0]
        u, rel = tr.torque_nm[-400:], (tr.x_table_mm - tr.x_motor_mm)[-400:]
        freq = np.fft.rfftfreq(len(u), sc.axis.control_period_s)[np.abs(np.fft.rfft(u - u.mean())).argmax()]
        return u.std(), freq, np.ptp(rel)

    std, freq, span = tail("p-pi-fffo-ag", sc.sensors)
    assert std > 0.2 and 450.0 <= freq <= 700.0, (std, freq)  # measured 0.33 Nm at 565 Hz
    assert span > sc.axis.backlash_mm, (span, sc.axis.backlash_mm)  # 26.5 µm across an 11.6 µm gap
    assert tail("p-pi-fffo-ag", replace(sc.sensors, delay_steps=0))[0] < 0.05  # 0.019 Nm
    assert tail({"controller": "p-pi-fffo", "kp": 0.005}, sc.sensors)[0] < 0.05  # 0.009 Nm


def test_a_scenario_has_the_same_noise_in_any_batch_and_through_the_env():
    """Each scenario's encoder noise is its own stream (seed, name): a part of a noisy suite
    run alone scores as it does within the whole suite, and a policy that adds nothing,
    through the env, scores every noisy `robust` and `duty` stop exactly as its controller."""
    from presliding_env.simulate import batch_noise, episode_noise

    class Zero:
        env_kwargs = {"base_controller": "p-pi-fffo-ag"}

        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return np.zeros((obs.shape[0], 1), np.float32), state

    keys = ("scenario", "settling_time_s", "overshoot_mm", "final_error_mm", "peak_torque_nm")
    for suite in ("robust", "duty"):
        scenarios = make_suite(suite, 3, "reduced")
        noisy = [i for i, sc in enumerate(scenarios) if sc.sensors.noise_std_mm > 0]
        assert noisy
        whole = evaluate("p-pi-fffo-ag", scenarios, seeds=[3], name="x")
        part = [scenarios[i] for i in noisy[-2:]]  # other rows and another longest reference
        alone = evaluate("p-pi-fffo-ag", part, seeds=[3], name="x")
        names = {sc.name for sc in part}
        within = [r for r in whole if r["scenario"].split("/move")[0] in names]  # a duty stop: <cycle>/move<j>@...
        assert alone and [[r[k] for k in keys] for r in alone] == [[r[k] for k in keys] for r in within]
        env = evaluate(Zero(), scenarios, seeds=[3], name="x")
        assert [[r[k] for k in keys] for r in env] == [[r[k] for k in keys] for r in whole]
    # another seed or name is another stream; a longer draw starts with the shorter one
    a = episode_noise(3, "duty/cycle1", 500)
    assert np.array_equal(a[:200], episode_noise(3, "duty/cycle1", 200))
    assert not np.array_equal(a, episode_noise(4, "duty/cycle1", 500))
    assert not np.array_equal(a, episode_noise(3, "duty/cycle2", 500))
    with pytest.raises(ValueError, match="seed=-1 must be a whole number >= 0"):
        episode_noise(-1, "x", 10)
    with pytest.raises(ValueError, match="2 episodes, 1 lengths"):
        batch_noise(np.zeros((2, L.N_PARAMS)), [10], 0)


def test_the_noise_seed_reset_option_needs_a_scenario():
    env = gym.make("PreslidingAxis-v0")
    with pytest.raises(ValueError, match="noise_seed names a scenario's noise stream; it needs scenario"):
        env.reset(seed=0, options={"noise_seed": 0})
    sc = next(sc for sc in make_suite("robust", 0, "reduced") if sc.sensors.noise_std_mm > 0)
    env.reset(seed=0, options={"scenario": sc, "noise_seed": 7})
    from presliding_env.simulate import episode_noise

    assert np.array_equal(
        env.unwrapped.episode.noise[: sc.reference.n_steps], episode_noise(7, sc.name, sc.reference.n_steps)
    )


@pytest.mark.parametrize("base", ["p-pi-ag-2dof-id", "p-pi-ag-2dof-la", "p-pi-ag-2dof-id-dd"])
def test_a_zero_residual_on_the_previewing_2dof_through_the_env_scores_as_the_controller(base):
    """The env hands P-PI-AG-2DOF-ID (and -ID-DD) its 10-period and P-PI-AG-2DOF-LA its
    40-period reference preview as the simulator does: a policy that adds nothing scores every
    `settle` move exactly as the controller itself (noisy suites through the env:
    ``test_a_scenario_has_the_same_noise_in_any_batch_and_through_the_env``)."""

    class Zero:
        env_kwargs = {"base_controller": base}

        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return np.zeros((obs.shape[0], 1), np.float32), state

    a = evaluate(Zero(), "settle", size="reduced", name="x")
    b = evaluate(base, "settle", size="reduced", name="x")
    keys = ("settling_time_s", "overshoot_mm", "final_error_mm", "peak_torque_nm")
    assert len(a) == len(b) == 36
    assert [[r[k] for k in keys] for r in a] == [[r[k] for k in keys] for r in b]
