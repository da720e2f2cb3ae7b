"""Iterative learning control: the update law, its filter and window, convergence on the
paper profile against the FFFO, the benchmark integration, and its measured limits."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import presliding_env as pe
from presliding_env.benchmark import evaluate, summarize
from presliding_env.ilc import ILC, learn, zero_phase_lowpass

ROOT = Path(__file__).resolve().parents[1]


def test_q_filter_is_zero_phase():
    x = np.zeros(401)
    x[200] = 1.0
    y = np.empty_like(x)
    zero_phase_lowpass(x, 0.3, y)
    np.testing.assert_allclose(y[200 - 50 : 200], y[201:251][::-1], rtol=1e-9, atol=1e-15)  # symmetric: no lag
    assert np.argmax(y) == 200 and 0.0 < y[200] < 1.0
    step = np.r_[np.zeros(100), np.ones(100)]
    out = np.empty_like(step)
    zero_phase_lowpass(step, 0.5, out)
    assert abs(out[99] + out[100] - 1.0) < 0.05  # centred on the edge


def test_update_law_lead_window_and_limit():
    ref = pe.settling_move(0.1, start_mm=100.0, hold_s=0.05)
    ilc = ILC(gain_nm_mm=2.0, lead_steps=3, q_cutoff_hz=math.inf, window_before_stop_s=0.0, limit_nm=0.05)
    e = np.zeros(ref.n_steps)
    m = ref.moves[ref.measured[0]]
    e[m.end_step + 10] = 0.01
    u = ilc.update(np.zeros(ref.n_steps), e, ref)
    assert u[m.end_step + 7] == pytest.approx(2.0 * 0.01)  # u(k) += L·e(k + δ)
    assert np.count_nonzero(u) == 1
    e[: m.end_step] = 1.0  # errors outside the window are not learned
    e[m.end_step + 10] = 1.0  # and the update is clipped
    u = ilc.update(np.zeros(ref.n_steps), e, ref)
    assert np.all(u[: m.end_step] == 0.0) and u.max() == 0.05


def test_the_end_of_a_hold_does_not_learn_from_the_next_ramp():
    b = pe.references.ProfileBuilder(100.0).hold(0.01)
    ref = b.move_to(101.0).hold(0.05).move_to(80.0).hold(0.05).build()  # the second ramp is 42 steps long
    ilc = ILC(lead_steps=10, q_cutoff_hz=math.inf)
    e = np.zeros(ref.n_steps)
    first = ref.moves[0]
    e[first.hold_end_step : first.hold_end_step + 10] = 1.0  # the next ramp's lag
    u = ilc.update(np.zeros(ref.n_steps), e, ref)
    assert np.all(u[first.hold_end_step - 10 : first.hold_end_step] == 0.0)


def test_bad_parameters():
    for kwargs, match in (
        ({"base": "pi-pi"}, "base"),
        ({"gain_nm_mm": -1.0}, "gain_nm_mm"),
        ({"lead_steps": 2.5}, "lead_steps"),
        ({"q_cutoff_hz": 0.0}, "q_cutoff_hz"),
        ({"limit_nm": 5.0}, "limit_nm"),
        ({"window_before_stop_s": -1.0}, "window_before_stop_s"),
    ):
        with pytest.raises(ValueError, match=match):
            ILC(**kwargs)


def test_paper_after_40_repetitions_beats_the_fffo_by_the_target():
    """The issue's target: every stop settles, median ≤ 0.6× the FFFO's."""
    fffo = summarize(evaluate("p-pi-fffo", "paper"))[0]
    records = evaluate("p-pi-ilc", "paper", ilc_iterations=40)
    assert {r["ilc_iterations"] for r in records} == {40}
    ours = summarize(records)[0]
    assert ours["fraction_settled"] == 1.0
    assert ours["median_settling_time_s"] <= 0.6 * fffo["median_settling_time_s"]
    assert ours["median_overshoot_mm"] <= fffo["median_overshoot_mm"]


def test_learning_converges_and_records_every_repetition():
    ref = pe.paper_profile()
    _, hist = learn(ILC(), [ref], iterations=15)
    h = hist[0]
    assert len(h.error_rms_mm) == len(h.tail_rms_mm) == len(h.settling_times_s) == 16
    assert h.tail_rms_mm[-1] < 0.2 * h.tail_rms_mm[0]
    assert h.feedforward_nm.shape == (ref.n_steps,) and np.abs(h.feedforward_nm).max() <= ILC().limit_nm


def test_zero_iterations_is_the_base_controller():
    a = summarize(evaluate("p-pi-fffo-ilc", "paper", ilc_iterations=0))[0]
    b = summarize(evaluate("p-pi-fffo", "paper"))[0]
    assert a["median_settling_time_s"] == b["median_settling_time_s"]


def test_limits_study_measures_what_the_readme_states():
    from baselines.ilc_study import limits

    rows = {r["case"].split(":")[0]: r for r in limits(ILC(), iterations=20)}
    learned = rows["learned (20 repetitions), same profile and plant"]
    faster = [r for k, r in rows.items() if k.startswith("same targets at")]
    assert learned["settled"] == 1.0
    # a replay at another speed is worse than no feed-forward at all
    assert faster[0]["median_s"] > 400e-3 or faster[0]["settled"] < 1.0


def test_cli_ilc_and_benchmark(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "baselines", "ilc", "--iterations", "5", "--bases", "p-pi",
         "--plot", str(tmp_path / "c.png")],
        cwd=ROOT, capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "beats the P-PI-FFFO" in r.stdout and (tmp_path / "c.png").stat().st_size > 10_000
    r = subprocess.run(
        [sys.executable, "-m", "baselines", "benchmark", "--suite", "paper", "--controllers", "p-pi-ilc",
         "--ilc-iterations", "3"],
        cwd=ROOT, capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 0 and "p-pi-ilc" in r.stdout
    r = subprocess.run(
        [sys.executable, "-m", "baselines", "ilc", "--iterations", "-1"], cwd=ROOT, capture_output=True, text=True
    )
    assert r.returncode == 2 and "iterations" in r.stderr
