"""Whether the delay-safe loop can take the 2-DOF feed-forward (docs/agents.md, "Selection on
validation draws and the sampled-exact trajectory in the policy search"), on training draws
only.

    python docs/experiments/delay_safe_feed_forward.py

The delayed plants (one period of computation delay) of the reduced `duty` and `robust`
suites of the training seeds 1100-1105 under P-PI-FFFO with the delay-safe gains of a searched
point (kp 0.0068, P 77.6, residual filter 59 ms): alone (what P-PI-AG-2DOF-ID-DD runs once it
has read the delay), with the 2-DOF trajectory and feed-forward at trajectory shares 0.15-0.4
and with or without an 8 µm landing offset, and with the velocity feed-forward alone (no
torque term) at half or no inertia: settled, median / p90 [ms], rule breaks, median / p90 /
max overshoot [µm]. About ten seconds.
"""

from __future__ import annotations

import argparse
import itertools
import math
from typing import Any

from presliding_env.benchmark import evaluate, make_suite, summarize
from presliding_env.control import two_dof_accel
from presliding_env.params import AxisParams

SEEDS = (1100, 1101, 1102, 1103, 1104, 1105)
SAFE = {"kp": 0.0068, "p": 77.6, "residual_filter_s": 0.059}


def _ms(t: float) -> str:
    return f"{t * 1e3:.1f}" if math.isfinite(t) else "never"


def delayed_plants(seeds: tuple[int, ...] = SEEDS) -> dict[str, list]:
    """Per suite (`duty`, `robust`), the delayed scenarios of the reduced suites of ``seeds``."""
    return {s: [sc for sd in seeds for sc in make_suite(s, sd, "reduced") if sc.sensors.delay_steps >= 1]
            for s in ("duty", "robust")}  # fmt: skip


def cell(spec: Any, scenarios: list, breaks: bool = True) -> str:
    """Settled, median / p90 ms, [rule breaks,] median / p90 [/ max] overshoot µm of spec on scenarios."""
    return cell_of(evaluate(spec, scenarios, seeds=[0]), breaks)


def cell_of(records: list[dict], breaks: bool = True) -> str:
    """:func:`cell` of records already measured."""
    r = summarize(records)[0]
    times = f"{r['fraction_settled'] * 100:.0f} %, {_ms(r['median_settling_time_s'])} / {_ms(r['p90_settling_time_s'])}"
    over = f"{r['median_overshoot_mm'] * 1e3:.1f} / {r['p90_overshoot_mm'] * 1e3:.1f}"
    if not breaks:
        return f"{times}, {over}"
    return f"{times}, {r['rule_breaks']}, {over} / {r['max_overshoot_mm'] * 1e3:.1f}"


def start(doc: str, columns: tuple[str, ...], seeds: tuple[int, ...] = SEEDS) -> dict[str, list]:
    """Parse the (empty) command line, collect the delayed plants of ``seeds`` and print the table's head."""
    argparse.ArgumentParser(description=doc.split("\n\n")[0]).parse_args()
    delayed = delayed_plants(seeds)
    print(f"delayed plants: {', '.join(f'{s} {len(v)}' for s, v in delayed.items())}\n")
    print("| " + " | ".join(columns + tuple(f"`{s}`" for s in delayed)) + " |")
    print("|" + "---|" * (len(columns) + len(delayed)))
    return delayed


def main() -> None:
    delayed = start(__doc__, ("loop",))

    def line(label: str, spec: dict) -> None:
        print(f"| {label} | " + " | ".join(cell(spec, scs) for scs in delayed.values()) + " |", flush=True)

    line("FFFO alone", {"controller": "p-pi-fffo", **SAFE})
    for share, landing in itertools.product((0.15, 0.25, 0.4), (0.0, 0.008)):
        spec = {"controller": "p-pi-fffo-2dof", **SAFE, "trajectory_accel_mm_s2": two_dof_accel(share=share),
                "landing_offset_mm": landing, "landing_tau_s": 0.01}  # fmt: skip
        line(f"2-DOF, share {share}, landing {landing * 1e3:g} µm", spec)
    for share, inertia in itertools.product((0.15, 0.3), (0.0, 0.5)):
        spec = {"controller": "p-pi-fffo-2dof", **SAFE, "trajectory_accel_mm_s2": two_dof_accel(share=share),
                "ff_inertia": inertia * AxisParams().total_inertia, "ff_viscous": 0.0}  # fmt: skip
        line(f"trajectory + velocity feed-forward, share {share}, inertia ×{inertia}", spec)


if __name__ == "__main__":
    main()
