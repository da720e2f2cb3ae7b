"""What holds the delay-safe loop to its low gains (docs/agents.md, "Selection on validation
draws and the sampled-exact trajectory in the policy search"), on training draws only.

    python docs/experiments/delay_safe_backlash.py

The delayed plants (one period of computation delay) of the reduced `duty` and `robust`
suites of the training seeds 1100-1105 under P-PI-AG-2DOF-ID-DD, which runs its delay-safe
FFFO loop on them, with that loop's gains (kp 0.006, P 50) and with the undelayed loop's (kp
0.01, P 100): on the suite's axes, on the same axes without backlash, and on rigid axes
(mass, friction, map and delay as drawn). Settled, median / p90 [ms], median / p90 overshoot
[µm]. About ten seconds.
"""

from __future__ import annotations

import argparse
import dataclasses
import math

from presliding_env.benchmark import evaluate, make_suite, summarize

SEEDS = (1100, 1101, 1102, 1103, 1104, 1105)
GAINS = ((0.006, 50.0), (0.01, 100.0))
AXES = {"suite's axis": {}, "no backlash": {"backlash_mm": 0.0}, "rigid": {"kind": "rigid"}}


def _ms(t: float) -> str:
    return f"{t * 1e3:.1f}" if math.isfinite(t) else "never"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.parse_args()
    delayed = {s: [sc for sd in SEEDS for sc in make_suite(s, sd, "reduced") if sc.sensors.delay_steps >= 1]
               for s in ("duty", "robust")}  # fmt: skip
    print(f"delayed plants: {', '.join(f'{s} {len(v)}' for s, v in delayed.items())}\n")
    print("| axis | delay-safe kp, P | " + " | ".join(f"`{s}`" for s in delayed) + " |")
    print("|---|---|---|---|")
    for axis_name, change in AXES.items():
        for kp, p in GAINS:
            spec = {"controller": "p-pi-ag-2dof-id-dd", "delay_safe_kp": kp, "delay_safe_p": p}
            cells = []
            for scs in delayed.values():
                plants = [dataclasses.replace(sc, axis=dataclasses.replace(sc.axis, **change)) for sc in scs]
                r = summarize(evaluate(spec, plants, seeds=[0]))[0]
                cells.append(
                    f"{r['fraction_settled'] * 100:.0f} %, {_ms(r['median_settling_time_s'])} / "
                    f"{_ms(r['p90_settling_time_s'])}, {r['median_overshoot_mm'] * 1e3:.1f} / "
                    f"{r['p90_overshoot_mm'] * 1e3:.1f}"
                )
            print(f"| {axis_name} | {kp}, {p:g} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
