"""Long-move calibration scan: how the axis' viscous damping sets the P-PI slow tail.

For each damping c = ratio·m·Ki/Kp (ratio 1 puts the closed-loop pole on the PI zero;
the default axis is ratio 1.21), split between motor and table as on the default axis,
the scan runs the 250 mm and −75 mm moves at 500 mm/s with P-PI and P-PI-FFFO (nominal
model −20 %, ``nominal_viscous = c``) on the 2SEP table, and the 250 mm move without table
friction, next to the closed-form tail amplitude of :func:`presliding_env.analysis.linear_tail`.
"""

from __future__ import annotations

from dataclasses import dataclass

import presliding_env as pe
from presliding_env.analysis import linear_tail
from presliding_env.benchmark import Scenario, evaluate
from presliding_env.friction import make_friction

MOVES = ((250.0, 50.0), (-75.0, 300.0))  # (distance, start) in mm


@dataclass(frozen=True)
class ScanRow:
    ratio: float
    viscous: float
    amplitude_mm: float
    settle_ms: dict[str, float]  # "<move> <controller>" -> ms (inf: not settled)
    overshoot_um: dict[str, float]


def _move(distance: float, start: float, controller, axis: pe.AxisParams, friction: str) -> tuple[float, float]:
    """(settling time ms, overshoot µm) of one move, scored by the benchmark harness."""
    ref = pe.settling_move(distance, start_mm=start, hold_s=2.0)
    (r,) = evaluate(controller, [Scenario("calibration", ref, axis, make_friction(friction))])
    t = r["settling_time_s"]
    return (float("inf") if t is None else 1e3 * t), 1e3 * r["overshoot_mm"]


def scan_row(ratio: float) -> ScanRow:
    base = pe.AxisParams()
    ctrl = pe.PPI()
    m = base.total_inertia
    c = ratio * m * ctrl.ki / ctrl.kp
    share = base.motor_viscous / base.total_viscous  # keep the default split
    axis = base.replace(table_viscous=(1 - share) * c, motor_viscous=share * c)
    fffo = pe.PPIFFFO(nominal_viscous=c)
    settle, over = {}, {}
    cases = [(d, s, "2sep") for d, s in MOVES] + [(MOVES[0][0], MOVES[0][1], "none")]
    for d, s, friction in cases:
        for name, controller in (("P-PI", "p-pi"), ("FFFO", fffo)):
            key = f"{d:+g} mm{'' if friction == '2sep' else ' no table friction'} {name}"
            settle[key], over[key] = _move(d, s, controller, axis, friction)
    tail = linear_tail(m, ctrl.kp, ctrl.ki, ctrl.p, 500.0, viscous=c)
    return ScanRow(ratio, c, tail["amplitude_mm"], settle, over)


def format_scan(rows: list[ScanRow]) -> str:
    keys = list(rows[0].settle_ms)
    pairs = [(keys[i], keys[i + 1]) for i in range(0, len(keys), 2)]
    head = "| c/(m·Ki/Kp) | c Nm·s/mm | A µm | " + " | ".join(k.rsplit(" ", 1)[0] + " P-PI / FFFO ms" for k, _ in pairs)
    head += " | +250 mm overshoot P-PI / FFFO µm"
    lines = [head + " |", "|" + "---|" * (4 + len(pairs))]
    for r in rows:
        cells = [f"{r.settle_ms[a]:.1f} / {r.settle_ms[b]:.1f}" for a, b in pairs]
        a, b = pairs[0]
        cells.append(f"{r.overshoot_um[a]:.1f} / {r.overshoot_um[b]:.1f}")
        lines.append(f"| {r.ratio:g} | {r.viscous:.3g} | {1e3 * r.amplitude_mm:+.1f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
