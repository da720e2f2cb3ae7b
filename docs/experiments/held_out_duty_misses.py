"""Which `duty` stops a searched controller leaves unsettled or breaks a rule on, on a held-out
draw, and whether the delay-safe loop's inertia schedule given each plant's own inertia
(privileged) would settle the delayed mismatched cycles holding them (docs/agents.md, "Policy
search with more generations"). Analysis only; benchmark seed 0 is never the default.

    python docs/experiments/held_out_duty_misses.py [--runs runs/search-la-dd/search-seed{0..4}] [--seed 1020]

Per run folder (a searched controller's ``config.json``; default the shipped
``agents/zoo/search-la-dd``): the stops that miss, then, over the stops of the delayed cycles
that hold a miss, how many stay unsettled with the identified schedule (as searched) and with the
delay-safe kp and ki multiplied by max(1, J/J_nominal)^k of the plant's own J instead (k = 1, 2;
the schedule off: ``delay_safe_schedule.scaled_by_own_inertia``). About 10 s per run folder.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from delay_safe_schedule import scaled_by_own_inertia, scenario_of

from presliding_env.benchmark import evaluate, make_suite


def miss(record: dict) -> str:
    return "unsettled" if not record["settled"] else f"overrun {record['overrun_mm'] * 1e3:.1f} µm"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", nargs="*", type=Path, default=[Path("agents/zoo/search-la-dd")],
                    help="folders holding a searched controller's config.json")  # fmt: skip
    ap.add_argument("--seed", type=int, default=1020, help="the held-out draw (default 1020)")
    args = ap.parse_args()
    scenarios = {sc.name: sc for sc in make_suite("duty", args.seed)}
    for folder in args.runs:
        ctrl = json.loads((folder / "config.json").read_text())["controller"]
        records = evaluate(ctrl, "duty", [args.seed])
        bad = [r for r in records if not r["settled"] or not r["obeys_rules"]]
        print(f"{folder}: " + ("; ".join(f"{r['scenario']} {miss(r)}" for r in bad) or "no stop misses"))
        delayed = sorted({scenario_of(r) for r in bad if scenarios[scenario_of(r)].sensors.delay_steps >= 1})
        if not delayed:
            continue
        counts = []
        for label, k in (("identified", 0), ("own J", 1), ("own J^2", 2)):
            recs = []
            for name in delayed:
                sc = scenarios[name]
                spec = ctrl if k == 0 else scaled_by_own_inertia(ctrl, sc.axis, k)
                recs += evaluate(spec, [sc], seeds=[args.seed])
            counts.append(f"{label} {sum(not r['settled'] for r in recs)} of {len(recs)}")
        print(f"  unsettled over the stops of {', '.join(n.split('/')[1] for n in delayed)}: " + ", ".join(counts))


if __name__ == "__main__":
    main()
