"""The scan that chose P-PI-AG-2DOF-LA's reference look-ahead and trajectory share
(docs/benchmark.md, "Look-ahead: P-PI-AG-2DOF-LA"), on training draws only.

    python docs/experiments/preview_scan.py

P-PI-AG-2DOF and its online-identifying variant P-PI-AG-2DOF-ID with the trajectory chasing
the reference H periods ahead and accelerating with a share of the torque; the landing stays
P-PI-AG-2DOF's (9 µm, 10 ms). Every setting runs the reduced `settle`, `duty`, `paper` and
`robust` suites of the training seeds 1000-1002 (never the benchmark's seed 0), records pooled
per suite; printed per suite: settled, median / p90 settling time [ms], median / p90
overshoot [µm], and the rule breaks over all four. The choice: the fastest `settle` (median +
p90) whose median overshoot on `settle`, `duty` and `paper` stays within the P-PI-FFFO's + 1 µm
and that breaks no rule on `settle` and `paper`; of equally fast ones the shortest look-ahead.
About two minutes on two cores.
"""

from __future__ import annotations

import argparse
import itertools
import math
from dataclasses import replace

from presliding_env.benchmark import evaluate, summarize
from presliding_env.control import make_controller, two_dof_accel

SEEDS = (1000, 1001, 1002)
SUITES = ("settle", "duty", "paper", "robust")
BASES = ("p-pi-ag-2dof", "p-pi-ag-2dof-id")
HORIZONS = (10, 20, 40, 60)  # periods of 500 µs
SHARES = (0.5, 0.6, 0.7, 0.8)
NOMINAL = ("settle", "paper")  # the suites on the nominal plant: no rule break allowed there


def _ms(t: float) -> str:
    return "never" if not math.isfinite(t) else f"{t * 1e3:.1f}"


def scores(label: str, ctrl) -> dict[str, dict]:
    return {s: summarize(evaluate(ctrl, s, seeds=SEEDS, size="reduced", name=label))[0] for s in SUITES}


def row(label: str, sums: dict[str, dict]) -> str:
    cells = [
        f"{s['fraction_settled'] * 100:.0f} %, {_ms(s['median_settling_time_s'])} / {_ms(s['p90_settling_time_s'])}, "
        f"{s['median_overshoot_mm'] * 1e3:.1f} / {s['p90_overshoot_mm'] * 1e3:.1f}"
        for s in sums.values()
    ]
    breaks = sum(s["rule_breaks"] for s in sums.values())
    return f"| {label} | " + " | ".join(cells) + f" | {breaks} |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.parse_args()
    print("| setting | " + " | ".join(f"`{s}`: settled, ms, µm" for s in SUITES) + " | rule breaks |")
    print("|---|" + "---|" * (len(SUITES) + 1))
    fffo = scores("p-pi-fffo", make_controller("p-pi-fffo"))
    print(row("p-pi-fffo", fffo), flush=True)
    bound = {s: fffo[s]["median_overshoot_mm"] + 0.001 for s in ("settle", "duty", "paper")}
    best = None
    for base, h, share in itertools.product(BASES, HORIZONS, SHARES):
        ctrl = replace(
            make_controller(base), trajectory_preview_periods=h, trajectory_accel_mm_s2=two_dof_accel(share=share)
        )
        label = f"{base}, H {h} ({h / 2:g} ms), share {share}"
        sums = scores(label, ctrl)
        print(row(label, sums), flush=True)
        ok = all(sums[s]["median_overshoot_mm"] <= b for s, b in bound.items())
        ok = ok and all(sums[s]["rule_breaks"] == 0 for s in NOMINAL)
        speed = sums["settle"]["median_settling_time_s"] + sums["settle"]["p90_settling_time_s"]
        if ok and (best is None or (speed, h) < best[:2]):
            best = (speed, h, label)
    print(f"\nchosen: {best[2] if best else 'none within the bounds'}")


if __name__ == "__main__":
    main()
