"""The limit of each suite: plan it (``presliding_env.oracle``), store the plans and the
figures they give, and print its table (``python -m baselines limit``)."""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from typing import Any

from presliding_env import oracle
from presliding_env.benchmark import LIMIT, SUITE_VERSION, evaluate, make_suite, summarize

FIGURES_FILE = oracle.PLANS_FILE.with_name("limit_figures.json")
FIGURE_KEYS = ("moves", "fraction_settled", "median_settling_time_s", "p90_settling_time_s", "median_overshoot_mm",
               "rule_breaks")  # fmt: skip


def figures_of(row: dict[str, Any]) -> dict[str, Any]:
    """The figures of a limit summary row that the store records."""
    return {k: row[k] for k in FIGURE_KEYS}


def plan_and_store(
    suites: Sequence[str], seed: int = 0, size: str = "full", n_workers: int = 2, echo: Callable[[str], Any] = print
) -> dict[str, dict[str, Any]]:
    """Plan ``suites`` at ``seed``, store the plans (``presliding_env/data/limit_plans.npz``)
    and the figures their replay gives (``limit_figures.json``); returns those figures."""
    figures = json.loads(FIGURES_FILE.read_text()) if FIGURES_FILE.exists() else {}
    for suite in suites:
        t0 = time.perf_counter()
        scenarios = make_suite(suite, seed, size)
        plans = oracle.limit_torques(scenarios, seed, n_workers=n_workers)
        key = oracle.plans_key(suite, seed, size, SUITE_VERSION)
        oracle.write_plans({key: ([sc.name for sc in scenarios], plans)})
        row = summarize(evaluate(LIMIT, suite, [seed], size=size))[0]
        figures[f"v{SUITE_VERSION}/{suite}" if (seed, size) == (0, "full") else key] = figures_of(row)
        med, p90 = 1e3 * row["median_settling_time_s"], 1e3 * row["p90_settling_time_s"]
        took = time.perf_counter() - t0
        echo(f"{suite}: planned {len(scenarios)} scenarios in {took:.0f} s; median {med:.1f} ms, p90 {p90:.1f} ms")
    FIGURES_FILE.write_text(json.dumps(figures, indent=1, sort_keys=True) + "\n")
    echo(f"wrote {oracle.PLANS_FILE} and {FIGURES_FILE}")
    return figures


def recorded_figures(suite: str) -> dict[str, Any] | None:
    """The figures recorded with the stored plans of ``suite`` (seed 0, full), or None."""
    if not FIGURES_FILE.exists():
        return None
    return json.loads(FIGURES_FILE.read_text()).get(f"v{SUITE_VERSION}/{suite}")
