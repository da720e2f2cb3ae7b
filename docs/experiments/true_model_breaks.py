"""The shipped searched controller with the plant's own inertia (and Coulomb level) in its
feed-forward instead of the online estimate: are its rule breaks the identification's?
(docs/agents.md, "The searched compensator `search-la-dd`").

    python docs/experiments/true_model_breaks.py [--seed 0]

Per `robust` and `duty` (full suites of --seed): settled, median / p90 ms, median / p90
overshoot µm and the stops that break a rule with their overrun [µm], for the shipped
controller, for it with each plant's total inertia (privileged; identification off) and with
that inertia and the plant's Coulomb level (0.055 Nm × the drawn friction scale). Analysis
only: nothing is tuned on it. About half a minute on two cores.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import re
from pathlib import Path

from presliding_env.benchmark import _records_from_trajectory, make_suite, simulate_scenarios, summarize
from presliding_env.control import make_controller

SHIPPED = Path(__file__).resolve().parents[2] / "agents" / "zoo" / "search-la-dd" / "config.json"
COULOMB_NM = 0.055  # the 2SEP table's Coulomb level plus the bearings'


def row(make, suite: str, seed: int) -> str:
    scs = make_suite(suite, seed)
    trs = simulate_scenarios(scs, [make(sc) for sc in scs], seed)
    recs = [r for sc, tr in zip(scs, trs, strict=True) for r in _records_from_trajectory("x", sc, seed, tr)]
    s = summarize(recs)[0]
    breaks = [f"{r['scenario']} {r['overrun_mm'] * 1e3:.1f}" for r in recs if not r["obeys_rules"]]
    return (
        f"{s['fraction_settled'] * 100:.0f} %, {s['median_settling_time_s'] * 1e3:.1f} / "
        f"{s['p90_settling_time_s'] * 1e3:.1f} ms, {s['median_overshoot_mm'] * 1e3:.1f} / "
        f"{s['p90_overshoot_mm'] * 1e3:.1f} µm; breaks: {'; '.join(breaks) or 'none'}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=0, help="benchmark seed (default 0)")
    args = ap.parse_args()
    base = make_controller(json.loads(SHIPPED.read_text())["controller"])

    def true_inertia(sc):
        return dataclasses.replace(base, identify_inertia=False, ff_inertia=sc.axis.total_inertia)

    def true_model(sc):
        m = re.search(r"F×([\d.]+)", sc.name)
        return dataclasses.replace(true_inertia(sc), ff_coulomb_nm=COULOMB_NM * (float(m.group(1)) if m else 1.0))

    variants = {"shipped": lambda sc: base, "true inertia": true_inertia, "true inertia and Coulomb": true_model}
    for suite in ("robust", "duty"):
        for label, make in variants.items():
            print(f"{suite:6s} {label:26s} {row(make, suite, args.seed)}", flush=True)


if __name__ == "__main__":
    main()
