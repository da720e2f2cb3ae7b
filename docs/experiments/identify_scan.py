"""P-PI-AG-2DOF with and without the online inertia identification, over its prior weight, on
training draws only (docs/benchmark.md, "Online inertia identification").

    python docs/experiments/identify_scan.py
    python docs/experiments/identify_scan.py --base p-pi-ag-2dof-la --settle full

Per setting: the reduced `settle` suite (the nominal plant) and the undelayed / delayed stops
of the full `robust` suite (mismatched plants), seeds 1000-1002 pooled, never the benchmark's
seed 0: settled, median / p90 settling time [ms], median / p90 overshoot [µm]. The
"true plant" row gives the feed-forward each plant's own inertia and Coulomb level
(privileged): what a perfect identification would reach. The "inertia only" row feeds
forward the identified inertia with the nominal Coulomb level (``identify_coulomb=False``); the
last line gives the identified Coulomb level at the end of each nominal-plant `settle` stop
over the nominal one (median and 10-90 % range). About two minutes on two cores.
"""

from __future__ import annotations

import argparse
import math
import re

import numpy as np

from presliding_env import layout as L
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


def coulomb_estimates(spec: dict, size: str) -> str:
    """The identified Coulomb level over the nominal one at the end of each `settle` stop that
    collected samples: median [10 %, 90 %]."""
    ctrl = make_controller(spec)
    ratios = []
    for seed in SEEDS:
        for tr in simulate_scenarios(make_suite("settle", seed, size), ctrl, seed):
            if tr.final_state[L.ID_N] > 0:
                ratios.append(tr.final_state[L.ID_FC] / ctrl.ff_coulomb_nm)
    lo, mid, hi = np.percentile(ratios, [10, 50, 90])
    return f"{mid:.2f} [{lo:.2f}, {hi:.2f}] over {len(ratios)} stops"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", default="p-pi-ag-2dof", help="the 2-DOF controller identified (default p-pi-ag-2dof)")
    ap.add_argument("--settle", choices=["reduced", "full"], default="reduced", help="the settle suite's size")
    args = ap.parse_args()
    base = {"controller": args.base}
    print(f"| setting | `settle` (nominal plant, {args.settle}) | `robust` without delay | `robust` with delay |")
    print("|---|---|---|---|")
    settings = [(f"{args.base} (nominal model)", base, False)]
    settings += [
        (f"identified, prior {w:g} samples", {**base, "identify_inertia": True, "identify_prior_samples": w}, False)
        for w in PRIORS
    ]
    inertia_only = {**base, "identify_inertia": True, "identify_coulomb": False}
    settings.append(("identified, prior 1 sample, inertia only", inertia_only, False))
    settings.append(("true plant's inertia and Coulomb level (privileged)", base, True))
    for label, spec, true_plant in settings:
        settle = "–" if true_plant else _cell(summarize(evaluate(spec, "settle", seeds=SEEDS, size=args.settle))[0])
        print(f"| {label} | {settle} | " + " | ".join(robust_cells(spec, true_plant)) + " |", flush=True)
    estimates = coulomb_estimates({**base, "identify_inertia": True}, args.settle)
    print(f"identified Coulomb level / nominal at the end of the nominal-plant settle stops: {estimates}")


if __name__ == "__main__":
    main()
