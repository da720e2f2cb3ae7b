"""The limit (presliding_env.oracle): a privileged bang-bang planner tracked through the
simulator.  Its plans replay bit for bit, start no motion before the reference, match the
closed-form minimum time on a frictionless rigid axis, and the stored plans of the suites
still give the recorded figures (a physics change that moves them must re-plan)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from baselines.limit import figures_of, recorded_figures
from presliding_env import layout as L
from presliding_env.benchmark import (
    LIMIT,
    SUITE_VERSION,
    Scenario,
    _records_from_trajectory,
    add_normalised_scores,
    evaluate,
    make_suite,
    normalised_score,
    simulate_scenarios,
    summarize,
)
from presliding_env.friction import make_friction
from presliding_env.metrics import BAND_MM
from presliding_env.oracle import has_stored_plans, plan_scenario, rollout
from presliding_env.params import AxisParams, SensorParams
from presliding_env.references import settling_move
from presliding_env.simulate import prepare


def _replay(scenarios, plans, seed=0):
    return simulate_scenarios(scenarios, "none", seed, residuals_nm=plans)


def test_a_plan_replays_as_planned_with_and_without_a_computation_delay():
    """Planned as applied torque on a delay-free copy of the plant; the replay through the
    delayed plant (commands one period earlier) gives the same encoder readings, and no
    torque acts before the reference starts."""
    base = make_suite("robust", 0, "reduced")[0]
    for delay in (0, 1):
        sc = replace(base, sensors=replace(base.sensors, noise_std_mm=2e-4, delay_steps=delay))
        noise = np.random.default_rng(5).standard_normal(sc.reference.n_steps)
        cmd = plan_scenario(sc, noise, refine=False)
        s, p = prepare(sc.reference, "none", sc.axis, sc.friction, sc.sensors)
        p[L.DELAY] = 0.0
        applied = np.zeros_like(cmd)
        applied[delay:] = cmd[: cmd.size - delay]
        x_plan = np.empty(cmd.size)
        rollout(s, p, sc.reference.x_ref_mm, noise, applied, x_plan)
        s2, p2 = prepare(sc.reference, "none", sc.axis, sc.friction, sc.sensors)
        x_replay = np.empty(cmd.size)
        rollout(s2, p2, sc.reference.x_ref_mm, noise, cmd, x_replay)
        assert np.array_equal(x_plan, x_replay)
        first = sc.reference.moves[0].start_step
        assert not np.any(applied[:first]) and np.any(applied[first : first + 1 + delay])


@pytest.mark.parametrize("distance_mm", [0.05, 0.8, 6.0])
def test_on_a_frictionless_rigid_axis_the_limit_is_the_closed_form_minimum_time(distance_mm):
    """Bang-bang from rest: the encoder enters the band at T − √(2·band/a), T = 2√(d/a),
    a = U/m; the planner's settling time is that minus the ramp, to within one period."""
    axis = AxisParams(kind="rigid", backlash_mm=0.0, bearing_friction_nm=0.0, table_viscous=0.0, motor_viscous=0.0)
    ref = settling_move(distance_mm, start_mm=100.0, hold_s=0.1)
    sc = Scenario("rigid", ref, axis, make_friction("none"), SensorParams(quantize=False))
    cmd = plan_scenario(sc, np.zeros(ref.n_steps), refine=False)
    rec = _records_from_trajectory(LIMIT, sc, 0, _replay([sc], [cmd])[0])[0]
    a = axis.torque_limit_nm / (axis.motor_inertia + axis.table_inertia)
    t_band = 2 * math.sqrt(distance_mm / a) - math.sqrt(2 * BAND_MM / a)
    m = ref.moves[ref.measured[0]]
    expected = max(0.0, t_band - (m.end_step - m.start_step) * ref.dt)
    assert rec["settled"] and rec["obeys_rules"] and rec["overshoot_mm"] < 1e-3
    assert abs(rec["settling_time_s"] - expected) <= ref.dt + 1e-12


def test_normalised_scores():
    assert normalised_score(0.03, 0.03, 0.002) == 0.0
    assert normalised_score(0.002, 0.03, 0.002) == 1.0
    assert normalised_score(0.016, 0.03, 0.002) == pytest.approx(0.5)
    assert normalised_score(0.06, 0.03, 0.002) == pytest.approx(-30 / 28)
    assert normalised_score(math.inf, 0.03, 0.002) == -math.inf
    assert math.isnan(normalised_score(0.01, 0.002, 0.002)) and math.isnan(normalised_score(0.01, math.inf, 0.0))
    rows = [
        {"controller": "p-pi-fffo", "median_settling_time_s": 0.03, "p90_settling_time_s": 0.04},
        {"controller": LIMIT, "median_settling_time_s": 0.002, "p90_settling_time_s": 0.008},
        {"controller": "x", "median_settling_time_s": 0.016, "p90_settling_time_s": math.inf},
    ]
    assert add_normalised_scores(rows)
    assert rows[2]["score_median"] == pytest.approx(0.5) and rows[2]["score_p90"] == -math.inf
    assert rows[1]["score_median"] == 1.0 and rows[0]["score_p90"] == 0.0
    assert not add_normalised_scores(rows[:1])


@pytest.mark.parametrize("suite", ["paper", "settle", "robust", "duty"])
def test_the_stored_plans_still_give_the_recorded_limit(suite):
    """Replayed on today's simulator, the stored plans of every suite (seed 0) settle every
    stop within the rules and give exactly the figures recorded with them.  If a physics
    change moves them, re-plan: ``python -m baselines limit --write`` (docs/benchmark.md)."""
    assert has_stored_plans(suite, 0), f"no stored limit plans for suite {suite} (suite version {SUITE_VERSION})"
    recorded = recorded_figures(suite)
    assert recorded is not None, f"no recorded limit figures for suite {suite}"
    row = summarize(evaluate(LIMIT, suite))[0]
    assert row["privileged"] and row["fraction_settled"] == 1.0 and row["rule_breaks"] == 0
    got = figures_of(row)
    assert got == pytest.approx(recorded, rel=0, abs=1e-12), (
        f"the limit of {suite} moved: {got} vs recorded {recorded}; re-plan with python -m baselines limit --write"
    )


def test_the_clis_print_the_limit_row_and_the_scores(tmp_path):
    """baselines benchmark adds the limit row (‡) and the score columns where plans are stored,
    and says how to plan them where they are not; baselines limit prints a suite's table."""
    import subprocess
    import sys

    def run(*args):
        r = subprocess.run([sys.executable, "-m", "baselines", *args], capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr[-2000:]
        return r.stdout

    out = run("benchmark", "--suite", "paper", "--controllers", "p-pi,p-pi-fffo")
    assert "limit‡" in out and "score med" in out and "privileged, not a competitor" in out
    fffo = next(line for line in out.splitlines() if line.startswith("p-pi-fffo "))
    assert fffo.split()[-2:] == ["+0.00", "+0.00"]
    out = run("benchmark", "--suite", "paper", "--controllers", "p-pi", "--seeds", "3")
    assert "limit: not stored for suite paper seeds 3..3" in out and "--limit plan" in out
    out = run("limit", "--suites", "paper")
    assert "suite=paper seed=0 (stored plans)" in out and "limit‡" in out
