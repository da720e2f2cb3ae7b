"""Tables, JSON/CSV files and plots of benchmark records (shared by the baselines and agents CLIs)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any


def _row_label(s: dict[str, Any]) -> str:
    return f"{s['controller']} / {s['group']}" if "group" in s else str(s["controller"])


def format_table(summary: list[dict[str, Any]], title: str = "", table_side: bool = False) -> str:
    """Plain-text table of a benchmark summary (settling times in ms); ``table_side`` adds the
    same figures measured at the table (true table position) and its median |final error|."""

    def ms(x: float) -> str:
        return "never" if not math.isfinite(x) else f"{1e3 * x:.1f}"

    grouped = any("group" in s for s in summary)
    width = 26 if grouped else 14
    label = "controller / group" if grouped else "controller"
    head = f"{label:<{width}}{'moves':>7}{'settled':>9}{'median ms':>11}{'p90 ms':>9}{'overshoot µm':>14}"
    if table_side:
        head += f"{'table settled':>15}{'table median':>14}{'table p90':>11}{'table |e| µm':>14}"
    lines = ([title] if title else []) + [head, "-" * len(head)]
    for s in summary:
        lines.append(
            f"{_row_label(s):<{width}}{s['moves']:>7}{100 * s['fraction_settled']:>8.0f}%"
            f"{ms(s['median_settling_time_s']):>11}{ms(s['p90_settling_time_s']):>9}"
            f"{1e3 * s['median_overshoot_mm']:>14.1f}"
            + (
                f"{100 * s['table_fraction_settled']:>14.0f}%{ms(s['table_median_settling_time_s']):>14}"
                f"{ms(s['table_p90_settling_time_s']):>11}{1e3 * s['table_median_abs_final_error_mm']:>14.1f}"
                if table_side and "table_fraction_settled" in s
                else ""
            )
        )
    return "\n".join(lines)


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
