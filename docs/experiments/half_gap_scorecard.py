"""How far each controller and shipped agent is from the bar issue 22 sets a learned
compensator (docs/agents.md, "How far from closing half the gap"), on benchmark seed 0.

    python docs/experiments/half_gap_scorecard.py [--models agents/zoo/ppo-duty-ag] [--searched runs/search-la-dd-0 ...]

Per suite (`settle`, `robust`, `duty`, `paper`) the bar is: median and p90 at most halfway
from P-PI-FFFO-AG to the limit (where P-PI-FFFO-AG's own figure is finite), no worse than the
best 2-DOF baseline, every stop settled, no rule broken, median and p90 overshoot at most the
P-PI-FFFO's + 1 µm. Prints each candidate's figures with the bar beside them and which parts
it misses. This only measures; nothing here is tuned on seed 0. ``--seed`` scores another
draw (a held-out check of a search on training seeds; where the limit of that draw is not
stored, the bar is the 2-DOF and overshoot parts). About a minute on two cores.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from agents.policy_search import TWO_DOF
from presliding_env.benchmark import LIMIT, evaluate, summarize
from presliding_env.control import make_controller
from presliding_env.oracle import has_stored_plans

SUITES = ("settle", "robust", "duty", "paper")
BASE, FFFO = "p-pi-fffo-ag", "p-pi-fffo"
CANDIDATES = (
    "p-pi-fffo-ag",
    "p-pi-2dof",
    "p-pi-fffo-ag-2dof",
    "p-pi-ag-2dof",
    "p-pi-ag-2dof-id",
    "p-pi-ag-2dof-la",
    "p-pi-ag-2dof-id-dd",
)


def _ms(t: float) -> str:
    return "never" if not math.isfinite(t) else f"{t * 1e3:.1f}"


def bar(rows: dict[str, dict]) -> dict[str, float]:
    """The figures a candidate must reach on one suite (seconds, mm); without the limit's row
    (a seed whose limit is not stored) only the 2-DOF and overshoot parts."""
    base, lim, fffo = rows[BASE], rows.get(LIMIT), rows[FFFO]
    out = {}
    for q in ("median", "p90"):
        key = f"{q}_settling_time_s"
        half = 0.5 * (base[key] + lim[key]) if lim and math.isfinite(base[key]) else math.inf
        best_2dof = min(rows[c][key] for c in TWO_DOF)
        out[q] = min(half, best_2dof)
    out["overshoot_median"] = fffo["median_overshoot_mm"] + 1e-3
    out["overshoot_p90"] = fffo["p90_overshoot_mm"] + 1e-3
    return out


def misses(row: dict, b: dict[str, float]) -> list[str]:
    out = []
    if row["median_settling_time_s"] > b["median"]:
        out.append("median")
    if row["p90_settling_time_s"] > b["p90"]:
        out.append("p90")
    if row["fraction_settled"] < 1.0:
        out.append(f"settled {row['fraction_settled'] * 100:.0f} %")
    if row.get("rule_breaks", 0):
        out.append(f"{row['rule_breaks']} rule breaks")
    if row["median_overshoot_mm"] > b["overshoot_median"]:
        out.append("overshoot")
    if row["p90_overshoot_mm"] > b["overshoot_p90"]:
        out.append("p90 overshoot")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--models", nargs="*", default=["agents/zoo/ppo-duty-ag"], help="agent directories")
    ap.add_argument("--seed", type=int, default=0, help="benchmark seed (another one: a held-out check)")
    ap.add_argument("--size", choices=("full", "reduced"), default="full")
    ap.add_argument("--searched", nargs="*", default=[], type=Path,
                    help="run folders of a policy search (agents search, policy_search_la_dd.py)")  # fmt: skip
    args = ap.parse_args()
    searched = {}
    for folder in args.searched:
        file = folder / "config.json"
        found = json.loads((file if file.exists() else folder / "best.json").read_text())  # best.json: older runs
        searched[folder.name] = make_controller(found["controller"])
    agents = []
    if args.models:
        import torch

        from agents.model_io import load_agent

        torch.set_num_threads(1)
        agents = [load_agent(Path(m)) for m in args.models]
    print("| suite | candidate | settled | median / p90 ms | overshoot median / p90 µm | bar: median / p90 ms, "
          "overshoot µm | misses |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for suite in SUITES:
        records = []
        for c in sorted({*CANDIDATES, FFFO, *TWO_DOF}):
            records += evaluate(c, suite, [args.seed], size=args.size)
        if has_stored_plans(suite, args.seed, args.size):
            records += evaluate(LIMIT, suite, [args.seed], size=args.size)
        for a in agents:
            records += evaluate(a, suite, [args.seed], name=a.name, size=args.size)
        for name, c in searched.items():
            records += evaluate(c, suite, [args.seed], name=name, size=args.size)
        rows = {r["controller"]: r for r in summarize(records)}
        b = bar(rows)
        for name in (*CANDIDATES, *(a.name for a in agents), *searched):
            r = rows[name]
            miss = misses(r, b)
            print(
                f"| {suite} | {name} | {r['fraction_settled'] * 100:.0f} % "
                f"| {_ms(r['median_settling_time_s'])} / {_ms(r['p90_settling_time_s'])} "
                f"| {r['median_overshoot_mm'] * 1e3:.1f} / {r['p90_overshoot_mm'] * 1e3:.1f} "
                f"| {_ms(b['median'])} / {_ms(b['p90'])}, {b['overshoot_median'] * 1e3:.1f} / "
                f"{b['overshoot_p90'] * 1e3:.1f} | {', '.join(miss) or 'none'} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
