"""The scan that chose P-PI-AG-2DOF-ID-DD's delay test and delay-safe loop (docs/benchmark.md,
"Delay fallback: P-PI-AG-2DOF-ID-DD"), on training draws only.

    python docs/experiments/delay_fallback_scan.py

1. The test's "at rest" threshold (encoder counts per period): on the `robust` and `duty`
   plants of the training seeds 1000-1002 (never the benchmark's seed 0), how many plants of
   each true delay end with each verdict (not known, no delay, delayed).
2. The delay-safe loop (velocity-loop kp, position gain P, FFFO residual filter) with the
   chosen test: settled, median / p90 ms of the delayed stops of `robust` and `duty` pooled,
   and of all `robust` stops; the choice is the most delayed stops settled, then the shortest
   median.
About four minutes on two cores.
"""

from __future__ import annotations

import argparse
import collections
import itertools
import math

from presliding_env import layout as L
from presliding_env.benchmark import delay_of, evaluate, make_suite, simulate_scenarios, summarize
from presliding_env.control import make_controller
from presliding_env.params import SensorParams

SEEDS = (1000, 1001, 1002)
NO_DEADBAND = {"delay_safe_fffo_deadband_mm": 0.0}  # this scan chose the delay-safe loop before the deadband
COUNTS = (2, 3, 4, 6)
KPS = (0.004, 0.005, 0.006, 0.008, 0.01)
PS = (30.0, 40.0, 50.0, 70.0, 100.0)
TAUS_S = (0.05, 0.1)


def _ms(t: float) -> str:
    return "never" if not math.isfinite(t) else f"{t * 1e3:.1f}"


def verdicts(spec: dict) -> dict[str, collections.Counter]:
    ctrl = make_controller(spec)
    out = {}
    for suite in ("robust", "duty"):
        tally: collections.Counter = collections.Counter()
        for seed in SEEDS:
            scs = make_suite(suite, seed=seed)
            trs = simulate_scenarios(scs, ctrl, seed)
            for sc, tr in zip(scs, trs, strict=True):
                tally[(sc.sensors.delay_steps, int(tr.final_state[L.DD_MODE]))] += 1
        out[suite] = tally
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.parse_args()
    count = SensorParams().resolution_mm
    print("1. the test's rest threshold: plants by (true delay, verdict: 0 not known, 1 no delay, 2 delayed)\n")
    print("| at rest | `robust` | `duty` |")
    print("|---|---|---|")
    for n in COUNTS:
        v = verdicts({"controller": "p-pi-ag-2dof-id-dd", "delay_rest_mm": n * count, **NO_DEADBAND})
        cells = [", ".join(f"{d}→{m}: {k}" for (d, m), k in sorted(v[s].items())) for s in ("robust", "duty")]
        print(f"| ≤ {n} counts | " + " | ".join(cells) + " |", flush=True)
    print("\n2. the delay-safe loop: delayed stops of `robust` + `duty`; all `robust` stops\n")
    print("| kp | P | residual filter | delayed: settled, median / p90 ms | `robust`: settled, median / p90 ms |")
    print("|---|---|---|---|---|")
    best = None
    for kp, p, tau in itertools.product(KPS, PS, TAUS_S):
        spec = {"controller": "p-pi-ag-2dof-id-dd", **NO_DEADBAND, "delay_safe_kp": kp, "delay_safe_p": p,
                "delay_safe_residual_filter_s": tau}  # fmt: skip
        records = {s: evaluate(spec, s, seeds=SEEDS, name="dd") for s in ("robust", "duty")}
        delayed = [r for rs in records.values() for r in rs if delay_of(r) == "1-period delay"]
        d, rob = summarize(delayed)[0], summarize(records["robust"])[0]
        cells = [f"{x['fraction_settled'] * 100:.0f} %, {_ms(x['median_settling_time_s'])} / "
                 f"{_ms(x['p90_settling_time_s'])}" for x in (d, rob)]  # fmt: skip
        print(f"| {kp} | {p:g} | {tau * 1e3:g} ms | " + " | ".join(cells) + " |", flush=True)
        key = (-d["fraction_settled"], d["median_settling_time_s"])
        if best is None or key < best[0]:
            best = (key, f"kp {kp}, P {p:g}, residual filter {tau * 1e3:g} ms")
    print(f"\nchosen: {best[1]}")


if __name__ == "__main__":
    main()
