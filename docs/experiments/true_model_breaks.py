"""The shipped searched controller with the plant's own inertia (and Coulomb level) in its
feed-forward instead of the online estimate: are its rule breaks the identification's?
(docs/agents.md, "The searched compensator `search-la-dd`").

    python docs/experiments/true_model_breaks.py [--seed 0] [--factors]

Per `robust` and `duty` (full suites of --seed): settled, median / p90 ms, median / p90
overshoot µm and the stops that break a rule with their overrun [µm], for the shipped
controller, for it with each plant's total inertia (privileged; identification off) and with
that inertia and the plant's Coulomb level (0.055 Nm × the drawn friction scale).
``--factors``: for each scenario where the shipped controller breaks a rule, the same run with
one of its drawn mismatches undone at a time (no backlash, the friction unscaled, the nominal
inertia, no friction map), each stop's overrun / overshoot µm and settling time ms. Analysis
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
from presliding_env.friction import make_friction
from presliding_env.friction_map import FrictionMap
from presliding_env.params import AxisParams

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


def undone(sc) -> dict:
    """The scenario with one of its drawn mismatches undone at a time (the plant's name says
    which were drawn: ``<model>/F×<scale>/m×<scale>/b=<µm>µm``)."""
    m = re.search(r"/(\w+)/F×[\d.]+/m×[\d.]+/", sc.name)
    nominal = AxisParams()
    return {
        "as drawn": sc,
        "no backlash": dataclasses.replace(sc, axis=dataclasses.replace(sc.axis, backlash_mm=0.0)),
        "friction unscaled": dataclasses.replace(sc, friction=make_friction(m.group(1))),
        "nominal inertia": dataclasses.replace(
            sc,
            axis=dataclasses.replace(sc.axis, motor_inertia=nominal.motor_inertia, table_inertia=nominal.table_inertia),
        ),
        "no friction map": dataclasses.replace(sc, axis=dataclasses.replace(sc.axis, friction_map=FrictionMap())),
    }


def factors(base, seed: int) -> None:
    for suite in ("robust", "duty"):
        scs = make_suite(suite, seed)
        trs = simulate_scenarios(scs, [base] * len(scs), seed)
        for sc, tr in zip(scs, trs, strict=True):
            if all(r["obeys_rules"] for r in _records_from_trajectory("x", sc, seed, tr)):
                continue
            variants = undone(sc)
            print(sc.name, "(per stop: overrun / overshoot µm, settling ms)")
            for (label, v), t in zip(
                variants.items(), simulate_scenarios(list(variants.values()), base, seed), strict=True
            ):
                stops = _records_from_trajectory("x", v, seed, t)
                cells = [
                    f"{r['overrun_mm'] * 1e3:.1f} / {r['overshoot_mm'] * 1e3:.1f}, {r['settling_time_s'] * 1e3:.1f}"
                    for r in stops
                ]
                print(f"  {label:18s} " + " | ".join(cells), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=0, help="benchmark seed (default 0)")
    ap.add_argument("--config", type=Path, default=SHIPPED,
                    help="a searched controller's config.json (default: the shipped search-la-dd; "
                    "tests/data/search_la_dd_library.json: the one shipped before the portable search)")  # fmt: skip
    ap.add_argument("--factors", action="store_true", help="undo each drawn mismatch of the rule-breaking scenarios")
    args = ap.parse_args()
    base = make_controller(json.loads(args.config.read_text())["controller"])
    if args.factors:
        factors(base, args.seed)
        return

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
