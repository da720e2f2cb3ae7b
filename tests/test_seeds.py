"""Across-seed aggregation (IQM, bootstrap interval), per-env run settings and eval suites."""

import math

import numpy as np
import pytest

from agents.config import ConfigError, load_config
from agents.seeds import aggregate, iqm, iqm_interval, seed_table


def test_iqm_is_the_mean_of_the_middle_half():
    assert iqm([1.0, 2.0, 3.0, 4.0, 100.0, 5.0, 6.0, 7.0]) == pytest.approx(np.mean([3.0, 4.0, 5.0, 6.0]))
    centre, lo, hi = iqm_interval([20.0, 21.0, 22.0, 24.0, 90.0])
    assert lo <= centre <= hi and centre == pytest.approx(iqm([20.0, 21.0, 22.0, 24.0, 90.0]))
    assert hi < 90.0  # one bad seed does not drag the aggregate to its value
    assert iqm_interval([5.0, 5.0, 5.0]) == (5.0, 5.0, 5.0)
    c, lo, hi = iqm_interval([1.0, 2.0])
    assert c == 1.5 and math.isnan(lo) and math.isnan(hi)
    assert all(math.isnan(v) for v in iqm_interval([math.inf, math.nan]))
    # the interval is the seeded bootstrap's: the same call gives the same interval
    assert iqm_interval([1.0, 3.0, 2.0, 8.0, 4.0]) == iqm_interval([1.0, 3.0, 2.0, 8.0, 4.0])


def test_seed_table_lists_every_run_and_the_iqm():
    rows = [
        {"run": f"ppo-seed{i}", "suite": suite, "median_settling_time_s": 0.02 + 0.001 * i,
         "p90_settling_time_s": 0.04, "fraction_settled": 1.0, "median_overshoot_mm": 0.002}
        for i in range(5) for suite in ("settle", "duty")
    ]  # fmt: skip
    table = seed_table(rows)
    assert table.count("ppo-seed") == 10 and "IQM of 5" in table
    agg = {(a["suite"], a["metric"]): a for a in aggregate(rows)}
    assert agg["settle", "median"]["iqm"] == pytest.approx(22.0)
    assert agg["duty", "settled"]["low"] == agg["duty", "settled"]["high"] == 100.0


def test_per_env_run_settings_and_eval_suites():
    run, _ = load_config("ppo", "PreslidingAxisDuty-v0")
    assert run["n_envs"] == 1024 and run["eval_suites"] == ["settle", "duty"] and run["eval_freq"] == 1_000_000
    run, _ = load_config("ppo", "PreslidingAxis-v0")
    assert run["eval_suites"] == ["settle"] and run["eval_freq"] == 20000  # the file-wide setting
    with pytest.raises(ConfigError, match="eval_suites"):
        load_config("ppo", "PreslidingAxis-v0", ["eval_suites=[settle, nope]"])
