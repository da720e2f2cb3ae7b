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

import dataclasses

from delay_safe_feed_forward import cell, start

NO_DEADBAND = {"delay_safe_fffo_deadband_mm": 0.0}  # measured before the deadband (docs/agents.md)

GAINS = ((0.006, 50.0), (0.01, 100.0))
AXES = {"suite's axis": {}, "no backlash": {"backlash_mm": 0.0}, "rigid": {"kind": "rigid"}}


def main() -> None:
    delayed = start(__doc__, ("axis", "delay-safe kp, P"))
    for axis_name, change in AXES.items():
        for kp, p in GAINS:
            spec = {"controller": "p-pi-ag-2dof-id-dd", **NO_DEADBAND, "delay_safe_kp": kp, "delay_safe_p": p}
            cells = [cell(spec, [dataclasses.replace(sc, axis=dataclasses.replace(sc.axis, **change)) for sc in scs],
                          breaks=False) for scs in delayed.values()]  # fmt: skip
            print(f"| {axis_name} | {kp}, {p:g} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
