"""Tables, JSON/CSV files and plots of benchmark records (shared by the baselines and agents CLIs)."""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from presliding_env.benchmark import MAX_MOTION_BEFORE_START_MM, MAX_OVERRUN_MM


def _row_label(s: dict[str, Any]) -> str:
    name = f"{s['controller']}‡" if s.get("privileged") else str(s["controller"])
    return f"{name} / {s['group']}" if "group" in s else name


def _score(x: float) -> str:
    if math.isnan(x):
        return "–"
    return "−∞" if x == -math.inf else f"{x:+.2f}"


def format_table(summary: list[dict[str, Any]], title: str = "", table_side: bool = False) -> str:
    """Plain-text table of a benchmark summary (settling times in ms); ``table_side`` adds the
    same figures measured at the table (true table position) and its median |final error|."""

    def ms(x: float) -> str:
        return "never" if not math.isfinite(x) else f"{1e3 * x:.1f}"

    grouped = any("group" in s for s in summary)
    width = max([26 if grouped else 14] + [len(_row_label(s)) + 2 for s in summary])
    label = "controller / group" if grouped else "controller"
    head = f"{label:<{width}}{'moves':>7}{'settled':>9}{'median ms':>11}{'p90 ms':>9}{'overshoot µm':>14}"
    scored = any("score_median" in r for r in summary)
    if scored:
        head += f"{'score med':>11}{'score p90':>11}"
    if table_side:
        head += f"{'table settled':>15}{'table median':>14}{'table p90':>11}{'table |e| µm':>14}"
    lines = ([title] if title else []) + [head, "-" * len(head)]
    for s in summary:
        lines.append(
            f"{_row_label(s):<{width}}{s['moves']:>7}{100 * s['fraction_settled']:>8.0f}%"
            f"{ms(s['median_settling_time_s']):>11}{ms(s['p90_settling_time_s']):>9}"
            f"{1e3 * s['median_overshoot_mm']:>14.1f}"
            + (
                f"{_score(s.get('score_median', math.nan)):>11}{_score(s.get('score_p90', math.nan)):>11}"
                if scored
                else ""
            )
            + (
                f"{100 * s['table_fraction_settled']:>14.0f}%{ms(s['table_median_settling_time_s']):>14}"
                f"{ms(s['table_p90_settling_time_s']):>11}{1e3 * s['table_median_abs_final_error_mm']:>14.1f}"
                if table_side and "table_fraction_settled" in s
                else ""
            )
        )
    notes = [_rules_note(r) for r in summary if r.get("rule_breaks")]
    if any(r.get("privileged") for r in summary):
        notes.append("‡ privileged, not a competitor: the limit knows the exact plant and the whole reference")
    if scored:
        notes.append("score: (T_FFFO − T) / (T_FFFO − T_limit) of the median and the p90; 0 = P-PI-FFFO, 1 = the limit")
    return "\n".join(lines + [n for n in notes if n])


def _rules_note(row: dict[str, Any]) -> str:
    """One line for a controller that broke the benchmark rules on some moves (naming the figures that did)."""
    broke = []
    if row.get("max_motion_before_start_mm", 0.0) > MAX_MOTION_BEFORE_START_MM:
        broke.append(f"moved up to {1e3 * row['max_motion_before_start_mm']:.1f} µm toward the target before the "
                     "reference started")  # fmt: skip
    if row.get("max_overrun_mm", 0.0) > MAX_OVERRUN_MM:
        broke.append(f"passed the target by up to {1e3 * row['max_overrun_mm']:.1f} µm while the reference moved")
    return f"rules: {_row_label(row)} broke them on {row['rule_breaks']} of {row['moves']} moves ({'; '.join(broke)})"


NAME_MAX = 255  # bytes in one file or folder name on every common file system


def check_output(path: Path | None, option: str) -> None:
    """Raise the OSError that writing ``path`` (given as ``option``) would raise later, before
    a run whose result it is meant to keep: an existing folder at the path, a file where a folder
    goes, a folder without write permission, a name longer than the file system allows.  Makes
    nothing; ``None`` passes."""
    if path is None:
        return
    path = Path(path)
    for part in path.parts:  # before any call on the path: those raise on a name too long themselves
        if len(os.fsencode(part)) > NAME_MAX:
            raise OSError(f"{option} {path}: the name {part[:20]}… is longer than {NAME_MAX} bytes")
    existing = path.parent
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if path.is_dir():
        raise IsADirectoryError(f"{option} {path} is a folder; give a file name")
    if not existing.is_dir():
        raise NotADirectoryError(f"{option} {path}: {existing} is a file, not a folder")
    target = path if path.exists() else existing
    if not os.access(target, os.W_OK | (0 if path.exists() else os.X_OK)):
        raise PermissionError(f"{option} {path}: {target} is not writable")


def output_note(path: Path) -> str:
    """Make ``path``'s folder if needed; returns the line a CLI prints about writing ``path``:
    "wrote P", "overwrote P" or "wrote P (created folder D)"."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"output {path} is a folder; give a file name")
    if path.exists():
        return f"overwrote {path}"
    missing = path.parent if not path.parent.exists() else None
    path.parent.mkdir(parents=True, exist_ok=True)
    return f"wrote {path}" + (f" (created folder {missing})" if missing else "")


def write_json(path: Path, records: list[dict[str, Any]], summary: list[dict[str, Any]]) -> str:
    note = output_note(path)
    path.write_text(json.dumps({"records": records, "summary": summary}, indent=1, default=float))
    return note


def write_csv(path: Path, records: list[dict[str, Any]]) -> str:
    note = output_note(path)
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(records[0]))
        w.writeheader()
        w.writerows(records)
    return note


def _scatter_settling(ax: Any, records: list[dict[str, Any]], title: str) -> None:
    tmax = max([r["settling_time_s"] or 0 for r in records] + [0.01]) * 1.3
    for c in dict.fromkeys(r["controller"] for r in records):
        rs = [r for r in records if r["controller"] == c]
        d = [abs(r["distance_mm"]) for r in rs]
        t = [r["settling_time_s"] if r["settling_time_s"] is not None else tmax for r in rs]
        ax.scatter(d, [1e3 * x for x in t], s=14, alpha=0.7, label=c)
    ax.axhline(1e3 * tmax, color="0.6", lw=0.8, ls=":")
    ax.text(
        0.01, 1e3 * tmax * 0.97, "never settled", va="top", fontsize=8, color="0.4", transform=ax.get_yaxis_transform()
    )
    ax.set_xscale("log")
    ax.set_xlabel("|move distance| [mm]")
    ax.set_ylabel("settling time into ±0.01 mm [ms]")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)


def plot_settling_vs_distance(path: Path, records: list[dict[str, Any]], title: str = "") -> str:
    """Settling time against |move distance| per controller (never-settled drawn at the top)."""
    return plot_settling_panels(path, {title or "settling time vs move distance": records})


def plot_settling_panels(path: Path, panels: dict[str, list[dict[str, Any]]]) -> str:
    """One settling-time-vs-distance panel per entry (title → records), side by side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(panels)
    fig, axes = plt.subplots(1, n, figsize=(6.2 * n, 4.2), squeeze=False)
    for ax, (title, records) in zip(axes[0], panels.items(), strict=True):
        _scatter_settling(ax, records, title)
    fig.tight_layout()
    note = output_note(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return note


# one colour, line style and marker per controller, in the order the benchmark lists them
_STYLES = [
    ("#000000", "-", "o"),
    ("#0072B2", "-", "s"),
    ("#D55E00", "-", "^"),
    ("#009E73", "--", "D"),
    ("#CC79A7", "--", "v"),
    ("#E69F00", ":", "P"),
    ("#56B4E9", ":", "X"),
    ("#999999", "-.", "*"),
    ("#882255", "-.", "h"),
    ("#117733", (0, (5, 1, 1, 1, 1, 1)), "p"),
]
ECDF_FLOOR_S = 5e-4  # one sample: a stop settled at once is drawn here on the log axis
ECDF_CEIL_S = 1.0


def plot_settling_ecdf(
    path: Path, by_suite: dict[str, list[dict[str, Any]]], caption: str, emphasize: str = "p-pi-fffo"
) -> str:
    """The headline figure: per suite, the share of stops settled within t (an ECDF over all
    scored stops, log t); a curve that ends below 100 % has stops that never settled.  16:9,
    one legend, ``caption`` under the panels; ``emphasize`` (the FFFO) drawn thick, the limit
    (records marked ``privileged``) purple and dotted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator

    controllers = list(dict.fromkeys(r["controller"] for rs in by_suite.values() for r in rs))
    limit_names = {r["controller"] for rs in by_suite.values() for r in rs if r.get("privileged")}
    competitors = [c for c in controllers if c not in limit_names]
    style = {c: _STYLES[i % len(_STYLES)] for i, c in enumerate(competitors)}
    style.update({c: ("#6A3D9A", (0, (1, 1.2)), "D") for c in limit_names})  # the limit: purple, dotted
    n = len(by_suite)
    cols = 2 if n > 1 else 1
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(12.8, 7.2), squeeze=False, sharex=True, sharey=True)
    ticks = [5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2, 0.1, 0.2, 0.5, 1.0]
    for ax, (suite, records) in zip(axes.ravel(), by_suite.items(), strict=False):
        stops = 0
        for c in controllers:
            times = [r["settling_time_s"] for r in records if r["controller"] == c]
            if not times:
                continue
            stops = len(times)
            settled = np.sort([min(max(t, ECDF_FLOOR_S), ECDF_CEIL_S) for t in times if t is not None])
            share = np.arange(1, settled.size + 1) / len(times)
            x = np.concatenate([[ECDF_FLOOR_S], settled, [ECDF_CEIL_S]])
            y = np.concatenate([[0.0], share, [share[-1] if share.size else 0.0]])
            colour, ls, marker = style[c]
            thick = c == emphasize or c in limit_names
            ax.step(
                x,
                100 * y,
                where="post",
                color=colour,
                ls=ls,
                lw=2.6 if thick else 1.5,
                label=f"{c} ‡ (privileged)" if c in limit_names else c,
                zorder=3 if thick else 2,
            )
            if share.size:
                med = float(np.median([t if t is not None else np.inf for t in times]))
                if np.isfinite(med):
                    ax.plot([max(med, ECDF_FLOOR_S)], [50.0], marker=marker, color=colour, ms=7, ls="none", zorder=4)
        ax.set_xscale("log")
        ax.set_xlim(ECDF_FLOOR_S, ECDF_CEIL_S)
        ax.xaxis.set_major_locator(FixedLocator(ticks))
        ax.xaxis.set_minor_locator(NullLocator())
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{1e3 * v:g}"))
        ax.set_ylim(0, 102)
        ax.axhline(50, color="0.75", lw=0.8, zorder=1)
        ax.axhline(90, color="0.75", lw=0.8, ls="--", zorder=1)
        ax.grid(True, which="major", alpha=0.3)
        ax.set_title(f"{suite} ({stops} stops)", fontsize=12)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("settling time into ±0.01 mm [ms]")
    for ax in axes[:, 0]:
        ax.set_ylabel("stops settled [%]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    fig.legend(handles, labels, loc="center", bbox_to_anchor=(0.5, 0.085), ncol=min(len(labels), 6), frameon=False,
               fontsize=11)  # fmt: skip
    fig.text(0.5, 0.03, caption, ha="center", va="center", fontsize=9.5, color="0.25", wrap=True)
    note = output_note(path)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return note
