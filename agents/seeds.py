"""Reproducibility across training seeds: per-seed benchmark rows and the interquartile mean
(IQM) across seeds with a 95 % bootstrap interval (``scipy.stats.bootstrap``).

The IQM (mean of the middle half, ``scipy.stats.trim_mean(x, 0.25)``) is the aggregate
Agarwal et al. (NeurIPS 2021) recommend for few-seed RL results: less noisy than the mean,
less wasteful than the median.  ``python -m agents sweep`` prints :func:`seed_table` for the
runs it trained.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

METRICS = (
    ("median_settling_time_s", "median", 1e3, "ms"),
    ("p90_settling_time_s", "p90", 1e3, "ms"),
    ("fraction_settled", "settled", 100.0, "%"),
    ("median_overshoot_mm", "overshoot", 1e3, "µm"),
)


def iqm(values: Sequence[float] | np.ndarray, axis: int = -1) -> float | np.ndarray:
    """Interquartile mean: the mean of the middle 50 % (a 25 % trimmed mean)."""
    from scipy.stats import trim_mean

    return trim_mean(np.asarray(values, dtype=float), 0.25, axis=axis)


def iqm_interval(
    values: Sequence[float], confidence: float = 0.95, n_resamples: int = 2000, seed: int = 0
) -> tuple[float, float, float]:
    """(IQM, low, high): the IQM over seeds and its percentile-bootstrap interval.

    Fewer than 3 finite values give the IQM with an undefined (nan) interval; identical values
    give a zero-width one.
    """
    from scipy.stats import bootstrap

    x = np.asarray([v for v in values if math.isfinite(v)], dtype=float)
    if x.size == 0:
        return math.nan, math.nan, math.nan
    centre = float(iqm(x))
    if x.size < 3:
        return centre, math.nan, math.nan
    if np.all(x == x[0]):
        return centre, centre, centre
    res = bootstrap(
        (x,), iqm, confidence_level=confidence, n_resamples=n_resamples, method="percentile",
        vectorized=True, rng=np.random.default_rng(seed),
    )  # fmt: skip
    return centre, float(res.confidence_interval.low), float(res.confidence_interval.high)


def seed_rows(
    runs: Sequence[Path], suites: Sequence[str] = ("settle", "duty"), size: str = "full", bench_seed: int = 0
) -> list[dict[str, Any]]:
    """One row per (run, suite): the run's final model on the benchmark (seed ``bench_seed``)."""
    from presliding_env.benchmark import evaluate, summarize

    from .model_io import load_agent

    rows = []
    for run in runs:
        agent = load_agent(run, prefer_best=False)
        for suite in suites:
            s = summarize(evaluate(agent, suite, [bench_seed], name=agent.name, size=size))[0]
            rows.append({"run": Path(run).name, "suite": suite, **{k: s[k] for k, *_ in METRICS}})
    return rows


def aggregate(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per suite and metric: IQM across the runs and its 95 % bootstrap interval."""
    out = []
    for suite in dict.fromkeys(r["suite"] for r in rows):
        sel = [r for r in rows if r["suite"] == suite]
        for key, label, scale, unit in METRICS:
            centre, lo, hi = iqm_interval([scale * r[key] for r in sel])
            out.append({"suite": suite, "metric": label, "unit": unit, "iqm": centre, "low": lo, "high": hi,
                        "n": len(sel)})  # fmt: skip
    return out


def _cell(v: float) -> str:
    return f"{v:.1f}" if math.isfinite(v) else "—"


def seed_table(rows: Sequence[dict[str, Any]]) -> str:
    """Markdown: every run's row, then the IQM [95 % interval] across runs per suite."""
    head = "| run | suite | " + " | ".join(f"{label} [{unit}]" for _, label, _, unit in METRICS) + " |"
    lines = [head, "|" + "---|" * (2 + len(METRICS))]
    for r in rows:
        cells = [_cell(scale * r[key]) for key, _, scale, _ in METRICS]
        lines.append(f"| {r['run']} | {r['suite']} | " + " | ".join(cells) + " |")
    agg = aggregate(rows)
    for suite in dict.fromkeys(r["suite"] for r in rows):
        cells = []
        for _, label, _, _ in METRICS:
            a = next(x for x in agg if x["suite"] == suite and x["metric"] == label)
            cells.append(f"{_cell(a['iqm'])} [{_cell(a['low'])}, {_cell(a['high'])}]")
        lines.append(f"| IQM of {agg[0]['n']} [95 % CI] | {suite} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
