"""Where P-PI-AG-2DOF-LA's rule-2 breaks on the nominal `duty` plants come from, and what a
gentler braking onto the look-ahead does (docs/benchmark.md, "Braking onto the look-ahead"),
on training draws only.

    python docs/experiments/look_ahead_braking.py

Part 1: P-PI-AG-2DOF-LA on the nominal cycles of the reduced `duty` suites of the training
seeds 1010-1013 (the mismatched third left out), on the suite's axis, without backlash, and
on a rigid axis: the stops that pass their target by more than the band while the reference
still moves, and by how much; then, for the first of them on the rigid axis, the lead of the
motor encoder over the trajectory while it brakes (the controller replayed on the recorded
run). Part 2: P-PI-AG-2DOF-LA at trajectory shares 0.6-0.8 with floors of its braking onto
the look-ahead (``trajectory_preview_accel_mm_s2`` as a share; "-" = off) on the full `settle` suite of seed
1100, the reduced `duty` of 1010-1013, the reduced `robust` of 1010-1011 and `paper` of 1100:
settled, median / p90 [ms], rule breaks, median / p90 overshoot [µm]. About two minutes.
``--brake-plan``: part 2 only, each floor with the braking decided once per move as well
(``trajectory_brake_plan``: the full share on moves the trajectory cannot finish before the
reference, the floor on the others), beside the rows without it.
"""

from __future__ import annotations

import argparse
import dataclasses
import math

import numpy as np

from presliding_env import layout as L
from presliding_env.benchmark import evaluate, make_suite, simulate_scenarios, summarize
from presliding_env.control import make_controller, two_dof_accel
from presliding_env.record import REC_V_MEAS

DUTY_SEEDS = (1010, 1011, 1012, 1013)
AXES = {"suite's axis": {}, "no backlash": {"backlash_mm": 0.0}, "rigid": {"kind": "rigid"}}
SETTINGS = ((0.6, None), (0.6, 0.2), (0.6, 0.3), (0.6, 0.4), (0.7, 0.3), (0.8, 0.3))
DRAWS = (("settle", (1100,), "full"), ("duty", DUTY_SEEDS, "reduced"), ("robust", (1010, 1011), "reduced"),
         ("paper", (1100,), "reduced"))  # fmt: skip


def _ms(t: float) -> str:
    return f"{t * 1e3:.1f}" if math.isfinite(t) else "never"


def nominal_cycles(seed: int, axis_change: dict) -> list:
    return [
        dataclasses.replace(sc, axis=dataclasses.replace(sc.axis, **axis_change))
        for sc in make_suite("duty", seed, "reduced")
        if "×" not in sc.name  # the mismatched cycles name their scale factors
    ]


def braking_lead(ctrl, scenario, seed: int, move: int) -> list[tuple[int, float, float]]:
    """(period from the start of braking, motor lead over the trajectory [µm], trajectory
    velocity [mm/s]) for one move, the controller replayed on the recorded run."""
    tr = simulate_scenarios([scenario], ctrl, seed=seed)[0]
    xr, xm, vm = tr.x_ref_mm, tr.x_meas_mm, tr.data[:, REC_V_MEAS]
    h = ctrl.trajectory_preview_periods
    b = ctrl.bind(scenario.axis)
    r_now, w_now = [], []
    for k in range(xr.size):
        r_now.append(b.state[L.TG_R])  # where the trajectory is at this period's instant
        w_now.append(b.state[L.TG_W])
        b.step(float(xr[k]), float(xm[k]), float(vm[k]), 0.0, float(xr[min(k + h, xr.size - 1)]))
    m = scenario.reference.moves[move]
    d = 1.0 if m.distance_mm > 0 else -1.0
    w = d * np.array(w_now[m.start_step : m.end_step])
    moving = int(np.argmax(w > 0.0))
    k0 = moving + int(np.argmax(w[moving:] <= 0.0))  # where the trajectory has stopped
    while k0 > 0 and w[k0 - 1] > w[k0]:  # back to where the last braking began
        k0 -= 1
    k0 += m.start_step
    w = d * np.array(w_now)
    return [(k - k0, 1e3 * d * (xm[k] - r_now[k]), float(w[k])) for k in range(k0, k0 + 12, 2)]


def part1() -> None:
    la = make_controller("p-pi-ag-2dof-la")
    first = None
    for label, change in AXES.items():
        overruns = []
        for seed in DUTY_SEEDS:
            scs = nominal_cycles(seed, change)
            for r in evaluate(la, scs, [seed]):
                if r["overrun_mm"] > 0.01:
                    overruns.append(round(r["overrun_mm"] * 1e3, 1))
                    if label == "rigid" and first is None:
                        name, move = r["scenario"].split("/move")
                        first = (next(sc for sc in scs if sc.name == name), seed, int(move.split("@")[0]))
        print(f"{label:14s} rule-2 breaks {len(overruns):2d}, overrun µm {sorted(overruns)}")
    if first is not None:
        print(f"lead of the motor over the braking trajectory, rigid axis, {first[0].name} move {first[2]}:")
        for k, lead, w in braking_lead(la, *first):
            print(f"  period {k:2d}: trajectory {w:6.1f} mm/s, motor ahead by {lead:5.1f} µm")


def part2(brake_plan: bool = False) -> None:
    la = make_controller("p-pi-ag-2dof-la")
    print("| share | braking floor (share) | " + " | ".join(f"`{s}`" for s, *_ in DRAWS) + " |")
    print("|---|---|" + "---|" * len(DRAWS))
    rows = [(sh, b, plan) for sh, b in SETTINGS for plan in ((False, True) if brake_plan and b else (False,))]
    for share, brake, plan in rows:
        ctrl = dataclasses.replace(
            la, trajectory_accel_mm_s2=two_dof_accel(share=share),
            trajectory_preview_accel_mm_s2=two_dof_accel(share=brake) if brake else 0.0, trajectory_brake_plan=plan,
        )  # fmt: skip
        cells = []
        for suite, seeds, size in DRAWS:
            s = summarize(evaluate(ctrl, suite, list(seeds), size=size))[0]
            cells.append(
                f"{100 * s['fraction_settled']:.0f} %, {_ms(s['median_settling_time_s'])} / "
                f"{_ms(s['p90_settling_time_s'])}, {s['rule_breaks']}, "
                f"{s['median_overshoot_mm'] * 1e3:.1f} / {s['p90_overshoot_mm'] * 1e3:.1f}"
            )
        print(f"| {share} | {brake or '-'}{' + plan' if plan else ''} | " + " | ".join(cells) + " |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--brake-plan", action="store_true", help="part 2 only, with the braking decided once per move")
    args = ap.parse_args()
    if not args.brake_plan:
        part1()
    part2(args.brake_plan)


if __name__ == "__main__":
    main()
