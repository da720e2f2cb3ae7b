"""Learning curves from runs' ``evaluations.jsonl``: mean and spread over seeds per algorithm."""

from __future__ import annotations

import json
import math
import warnings
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from presliding_env.benchmark import evaluate, make_suite, summarize

from .callbacks import EVAL_FILE, EVAL_SEED
from .safe_io import read_jsonl


def read_evaluations(run_dir: Path) -> tuple[str, list[dict]]:
    cfg = json.loads((run_dir / "config.json").read_text())
    log = run_dir / EVAL_FILE
    if not log.exists():
        raise FileNotFoundError(f"{run_dir} has no {EVAL_FILE} (was it evaluated during training?)")
    return cfg["algo"], read_jsonl(log, ("timesteps", "summary"))


def curves_by_algo(runs: list[Path]) -> dict[str, dict[str, Any]]:
    """Per algo: steps (common grid), median settling ms and train return, each (seeds, steps)."""
    grouped: dict[str, list[list[dict]]] = defaultdict(list)
    for r in runs:
        algo, rows = read_evaluations(Path(r))
        grouped[algo].append(rows)
    out = {}
    for algo, per_seed in grouped.items():
        n = min(len(rows) for rows in per_seed)
        steps = np.array([per_seed[0][i]["timesteps"] for i in range(n)])
        settle = np.array([[_ms(rows[i]["summary"]["median_settling_time_s"]) for i in range(n)] for rows in per_seed])
        settled = np.array([[rows[i]["summary"]["fraction_settled"] for i in range(n)] for rows in per_seed])
        key = (
            "train_return_per_step"
            if all("train_return_per_step" in r for rows in per_seed for r in rows)
            else "train_return_mean"
        )
        ret = np.array([[rows[i][key] or np.nan for i in range(n)] for rows in per_seed], float)
        out[algo] = {"steps": steps, "median_settling_ms": settle, "fraction_settled": settled, "return": ret,
                     "return_label": "mean training reward per step" if key == "train_return_per_step"
                     else "mean training episode return"}  # fmt: skip
    return out


def band(y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per step (column): IQM over seeds (rows) and its 95 % bootstrap interval; with fewer than
    3 seeds the mean and min..max."""
    from .seeds import iqm_interval

    with warnings.catch_warnings():  # steps without any finished episode yet are NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        if y.shape[0] < 3:
            return np.nanmean(y, axis=0), np.nanmin(y, axis=0), np.nanmax(y, axis=0)
    cols = [iqm_interval(list(y[:, j]), n_resamples=500) for j in range(y.shape[1])]
    c, lo, hi = (np.array(v) for v in zip(*cols, strict=True))
    return c, lo, hi


def _ms(t: float) -> float:
    return 1e3 * t if math.isfinite(t) else np.nan


def plot_learning_curves(runs: list[Path], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = curves_by_algo(runs)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    panels = [
        ("median_settling_ms", "median settling time, training evaluation suites [ms]"),
        ("fraction_settled", "fraction of moves settled"),
        ("return", next(iter(data.values()))["return_label"] if data else "mean training episode return"),
    ]
    for ax, (key, label) in zip(axes, panels, strict=True):
        for algo, d in data.items():
            y = d[key]
            centre, lo, hi = band(y)
            ax.plot(d["steps"], centre, label=f"{algo.upper()} (n={y.shape[0]} seeds)")
            ax.fill_between(d["steps"], lo, hi, alpha=0.2)
        ax.set_xlabel("environment steps")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    suites = json.loads((Path(runs[0]) / "config.json").read_text())["run"].get("eval_suites", ["settle"])
    scenarios = [sc for name in suites for sc in make_suite(name, EVAL_SEED, "reduced")]
    for c, style in (("p-pi", ":"), ("p-pi-fffo", "--"), ("p-pi-fffo-ag", "-.")):  # the runs' evaluation suites
        ref = summarize(evaluate(c, scenarios, seeds=[EVAL_SEED]))[0]
        axes[0].axhline(1e3 * ref["median_settling_time_s"], color="0.3", ls=style, lw=1, label=c.upper())
    axes[0].legend(fontsize=8)
    axes[0].set_yscale("log")
    fig.suptitle("learning curves: IQM over seeds, band = 95 % bootstrap interval (min..max below 3 seeds)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
