"""P-PI-AG-2DOF with and without the online inertia identification, over its prior weight, on
training draws only (docs/benchmark.md, "Online inertia identification").

    python docs/experiments/identify_scan.py

Per setting: the reduced `settle` suite (the nominal plant) and the undelayed / delayed stops
of the full `robust` suite (mismatched plants), seeds 1000-1002 pooled, never the benchmark's
seed 0: settled, median / p90 settling time [ms], median / p90 overshoot [µm]. The
"true plant" row gives the feed-forward each plant's own inertia and Coulomb level
(privileged): what a perfect identification would reach. About two minutes on two cores.
"""

from __future__ import annotations

import argparse
import math
import re

from presliding_env.benchmark import _records_from_trajectory, evaluate, make_suite, simulate_scenarios, summarize
from presliding_env.control import make_controller

SEEDS = (1000, 1001, 1002)
PRIORS = (1.0, 4.0, 16.0, 64.0)


def _ms(t: float) -> str:
    return "never" if not math.isfinite(t) else f"{t * 1e3:.1f}"


def _cell(s: dict) -> str:
    return (
        f"{s['fraction_settled'] * 100:.0f} %, {_ms(s['median_settling_time_s'])} / {_ms(s['p90_settling_time_s'])}, "
        f"{s['median_overshoot_mm'] * 1e3:.1f} / {s['p90_overshoot_mm'] * 1e3:.1f}"
    )


def _true_plant(sc, spec: dict) -> dict:
    m = re.search(r"F×([\d.]+)", sc.name)
    coulomb = 0.05 * (float(m.group(1)) if m else 1.0)
    return {**spec, "ff_inertia": sc.axis.total_inertia, "ff_coulomb_nm": coulomb}


def robust_cells(spec: dict, true_plant: bool = False) -> list[str]:
    groups: dict[int, list] = {0: [], 1: []}
    for seed in SEEDS:
        scs = make_suite("robust", seed)
        ctrls = [make_controller(_true_plant(sc, spec) if true_plant else spec) for sc in scs]
        trs = simulate_scenarios(scs, ctrls, seed)
        for sc, tr in zip(scs, trs, strict=True):
            groups[sc.sensors.delay_steps] += _records_from_trajectory("x", sc, seed, tr)
    return [_cell(summarize(groups[d])[0]) for d in (0, 1)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.parse_args()
    print("| setting | `settle` (nominal plant) | `robust` without delay | `robust` with delay |")
    print("|---|---|---|---|")
    settings = [("P-PI-AG-2DOF (nominal model)", {"controller": "p-pi-ag-2dof"}, False)]
    settings += [
        (f"identified, prior {w:g} samples", {"controller": "p-pi-ag-2dof", "identify_inertia": True,
                                              "identify_prior_samples": w}, False)
        for w in PRIORS
    ]  # fmt: skip
    settings.append(("true plant's inertia and Coulomb level (privileged)", {"controller": "p-pi-ag-2dof"}, True))
    for label, spec, true_plant in settings:
        settle = "–" if true_plant else _cell(summarize(evaluate(spec, "settle", seeds=SEEDS, size="reduced"))[0])
        print(f"| {label} | {settle} | " + " | ".join(robust_cells(spec, true_plant)) + " |", flush=True)


if __name__ == "__main__":
    main()
