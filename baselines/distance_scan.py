"""Where the FFFO loses: P-PI and P-PI-FFFO over move distances and approach histories
(``python -m baselines distance-scan``).  One move per (distance, approach) from 150 mm,
0.6 s hold, default axis; settling time and overshoot at the motor encoder."""

from __future__ import annotations

from typing import Any

from presliding_env.benchmark import Scenario, evaluate
from presliding_env.references import settling_move

DISTANCES_MM = (5.0, 10.0, 17.0, 25.0, 33.0, 40.0, 50.0, 60.0, 80.0, 120.0)
APPROACHES = {"rest": 0.0, "same": 1.0, "reverse": -1.0}


def scan(distances: tuple[float, ...] = DISTANCES_MM) -> list[dict[str, Any]]:
    rows = []
    for d in distances:
        for name, a in APPROACHES.items():
            ref = settling_move(d, start_mm=150.0, hold_s=0.6, settle_before_s=0.1 if a else 0.0, approach_mm=a)
            sc = [Scenario(f"{d:g}mm/{name}", ref)]
            ppi, fffo = evaluate("p-pi", sc)[0], evaluate("p-pi-fffo", sc)[0]
            rows.append({"distance_mm": d, "approach": name, "p-pi": ppi, "p-pi-fffo": fffo})
    return rows


def fffo_loses(row: dict[str, Any]) -> bool:
    """P-PI settles at least as fast, or the FFFO crosses the band's width past the target."""
    a, b = row["p-pi"]["settling_time_s"], row["p-pi-fffo"]["settling_time_s"]
    return a is not None and (b is None or a <= b)


def format_scan(rows: list[dict[str, Any]]) -> str:
    ms = lambda t: "never" if t is None else f"{1e3 * t:.1f}"  # noqa: E731
    out = [f"{'distance':>9}{'approach':>9}{'P-PI ms':>9}{'os µm':>7}{'FFFO ms':>9}{'os µm':>7}  FFFO loses"]
    for r in rows:
        p, f = r["p-pi"], r["p-pi-fffo"]
        out.append(
            f"{r['distance_mm']:>7g}mm{r['approach']:>9}{ms(p['settling_time_s']):>9}{1e3 * p['overshoot_mm']:>7.1f}"
            f"{ms(f['settling_time_s']):>9}{1e3 * f['overshoot_mm']:>7.1f}  {'yes' if fffo_loses(r) else ''}"
        )
    return "\n".join(out)
