"""Benchmark trained agents next to P-PI, P-PI-FFFO and P-PI-FFFO-AG (``evaluate`` and ``compare`` commands)."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from baselines.report import check_output, format_table, plot_settling_ecdf, write_json
from presliding_env.benchmark import LIMIT, add_normalised_scores, evaluate, summarize
from presliding_env.oracle import has_stored_plans

from .model_io import Agent, load_agent

ZOO_DIR = Path(__file__).resolve().parent / "zoo"
REFERENCE_CONTROLLERS = ("p-pi", "p-pi-fffo", "p-pi-fffo-ag", "p-pi-ag-2dof", "p-pi-ag-2dof-la", "p-pi-ag-2dof-id-dd")


def zoo_models() -> list[Path]:
    """Shipped agent directories (each has a config.json)."""
    return sorted(p for p in ZOO_DIR.iterdir() if (p / "config.json").exists()) if ZOO_DIR.exists() else []


def load_agents(paths: Sequence[str | Path], numerics: str = "exact") -> list[Agent]:
    agents = [load_agent(p, numerics=numerics) for p in paths]
    names = [a.name for a in agents]
    for i, a in enumerate(agents):  # two runs with one directory name: qualify by parent
        if names.count(a.name) > 1:
            a.name = f"{Path(paths[i]).resolve().parent.name}/{a.name}"
    return agents


def benchmark_records(
    agents: Sequence[Agent], suite: str, seeds: Sequence[int], size: str = "full", with_references: bool = True
) -> list[dict[str, Any]]:
    records: list[dict[str, Any]] = []
    if with_references:
        for c in REFERENCE_CONTROLLERS:
            records += evaluate(c, suite, seeds, size=size)
        if all(has_stored_plans(suite, s, size) for s in seeds):
            records += evaluate(LIMIT, suite, seeds, size=size)
    for a in agents:
        records += evaluate(a, suite, seeds, name=a.name, size=size)
    return records


def ratio_lines(summary: list[dict[str, Any]], reference: str = "p-pi-fffo") -> str:
    """Each agent's median / p90 settling time and overshoot relative to the reference."""
    ref = next((x for x in summary if x["controller"] == reference), None)
    if ref is None:
        return ""

    def ratio(a: float, b: float) -> str:
        if not (math.isfinite(a) and math.isfinite(b)) or b == 0:
            return "n/a"
        return f"{a / b:.2f}"

    lines = []
    for x in summary:
        if x["controller"] in ("p-pi", reference) or x.get("privileged"):
            continue
        med = ratio(x["median_settling_time_s"], ref["median_settling_time_s"])
        lines.append(
            f"{x['controller']} / {reference}: median x{med}"
            f", p90 x{ratio(x['p90_settling_time_s'], ref['p90_settling_time_s'])}"
            f", settled {100 * x['fraction_settled']:.0f}% vs {100 * ref['fraction_settled']:.0f}%"
            f", overshoot x{ratio(x['median_overshoot_mm'], ref['median_overshoot_mm'])}"
        )
    return "\n".join(lines)


def run_compare(
    agents: Sequence[Agent],
    suites: Sequence[str],
    seeds: Sequence[int],
    size: str = "full",
    json_path: Path | None = None,
    plot_path: Path | None = None,
    echo: Any = print,
) -> dict[str, list[dict[str, Any]]]:
    """Tables (printed through ``echo``), JSON and plot for every suite; returns the records."""
    check_output(json_path, "--json")  # before the run, not after it
    check_output(plot_path, "--plot")
    by_suite = {}
    for suite in suites:
        t0 = time.perf_counter()
        records = benchmark_records(agents, suite, seeds, size)
        by_suite[suite] = records
        title = f"suite={suite} seeds={seeds[0]}..{seeds[-1]} ({time.perf_counter() - t0:.1f} s)"
        summary = summarize(records)
        add_normalised_scores(summary)
        echo(format_table(summary, title))
        echo(ratio_lines(summary) + "\n")
    if json_path is not None:
        allrec = [dict(r, suite=s) for s, rs in by_suite.items() for r in rs]
        summary = []
        for s, rs in by_suite.items():
            rows = summarize(rs)
            add_normalised_scores(rows)
            summary += [dict(x, suite=s) for x in rows]
        echo(write_json(json_path, allrec, summary))
    if plot_path is not None:
        seeds_text = f"seed {seeds[0]}" if len(seeds) == 1 else f"seeds {seeds[0]}–{seeds[-1]}"
        caption = (
            f"Benchmark {seeds_text}, {size} suites. Each curve: the share of a controller's stops "
            "settled into ±0.01 mm within t after the reference stopped; marker at its median; a curve ending "
            "below 100 % has stops that never settled; limit ‡: a privileged planner (exact plant, whole reference). "
            "paper: the Fig. 8 profile; settle: single moves 0.01–200 mm "
            "after three approach histories; robust: the same on mismatched plants; duty: cycles of 1–6 moves."
        )
        echo(plot_settling_ecdf(plot_path, by_suite, caption))
    return by_suite
