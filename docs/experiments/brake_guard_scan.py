"""The shipped searched controller with the braking guard over its trip, on training draws only
(docs/agents.md, "Policy search with the braking guard").

    python docs/experiments/brake_guard_scan.py --seeds 1502,1503 --shares 0,0.3,0.5,0.7
    python docs/experiments/brake_guard_scan.py --seeds 1500,1501,1504,1505 --shares 0,0.6,0.7,0.8,0.9

Per suite (`duty`, `robust`, `settle`, full, the seeds pooled; never the benchmark's seed 0) and
trip (``brake_guard_share``, 0 = off, the shipped controller; margin 5 µm): settled, median /
p90 settling time [ms], median / p90 overshoot [µm] and the moves that break a rule. About a
minute per seed on two cores.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path

from presliding_env.benchmark import evaluate, summarize
from presliding_env.control import make_controller

SHIPPED = Path(__file__).resolve().parents[2] / "agents" / "zoo" / "search-la-dd" / "config.json"


def _ms(t: float) -> str:
    return "never" if not math.isfinite(t) else f"{t * 1e3:.1f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="1502,1503", help="training seeds, comma-separated (default 1502,1503)")
    ap.add_argument("--shares", default="0,0.3,0.5,0.7", help="guard trips to run, comma-separated (0: off)")
    ap.add_argument("--config", type=Path, default=SHIPPED,
                    help="a searched controller's config.json (default: the shipped search-la-dd; "
                    "tests/data/search_la_dd_library.json: the one shipped before the portable search)")  # fmt: skip
    ap.add_argument("--margin-mm", type=float, default=0.005, help="brake_guard_margin_mm (default 0.005)")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    if 0 in seeds:
        ap.error("--seeds: seed 0 is the benchmark's; scan on training draws")
    base = make_controller(json.loads(args.config.read_text())["controller"])
    for suite in ("duty", "robust", "settle"):
        for share in (float(x) for x in args.shares.split(",")):
            ctrl = dataclasses.replace(base, brake_guard_share=share, brake_guard_margin_mm=args.margin_mm)
            recs = evaluate(ctrl, suite, seeds)
            s = summarize(recs)[0]
            print(
                f"{suite:6s} trip {share:.1f}: {s['fraction_settled'] * 100:.1f} %, "
                f"{_ms(s['median_settling_time_s'])} / {_ms(s['p90_settling_time_s'])} ms, "
                f"{s['median_overshoot_mm'] * 1e3:.1f} / {s['p90_overshoot_mm'] * 1e3:.1f} µm, "
                f"rule breaks {sum(not r['obeys_rules'] for r in recs)}",
                flush=True,
            )


if __name__ == "__main__":
    main()
