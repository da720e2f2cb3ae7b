"""The delay-safe loop's velocity feed-forward share (``delay_safe_velocity_ff``; docs/benchmark.md,
"The delay-safe loop's velocity feed-forward"), on training draws only.

    python docs/experiments/delay_safe_velocity_ff.py [--costs]

The delayed plants (one period of computation delay) of the reduced `duty` and `robust` suites
of the training seeds 1100-1111 under the searched point of ``--run`` (default: recipe seed 1
of ``runs/search-la-dd``, the shipped `search-la-dd`) with shares 0-1 of the reference's own
velocity added to the delay-safe loop's velocity command: settled, median / p90 [ms], rule
breaks, median / p90 / max overshoot [µm]. About a minute.

``--costs``: also the policy search's training cost (``agents.policy_search.scorer`` on
``training_draws("wide", k)``) of each recipe seed k = 0-4's searched point in ``--runs``
(default ``runs/search-la-dd``) with shares 0-0.3, and their sum. About three minutes.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

from delay_safe_feed_forward import cell_of

from presliding_env.benchmark import evaluate, make_suite

SEEDS = tuple(range(1100, 1112))
SHARES = (0.0, 0.25, 0.5, 0.75, 1.0)
COST_SHARES = (0.0, 0.05, 0.1, 0.2, 0.3)


def row(spec: dict, plants: dict[str, list]) -> str:
    """One table row: per suite, ``spec`` on its delayed plants, each with its own draw's seed."""
    cells = []
    for scs in plants.values():
        by_seed = {seed: [sc for sd, sc in scs if sd == seed] for seed in SEEDS}
        cells.append(cell_of([r for seed, mine in by_seed.items() if mine for r in evaluate(spec, mine, seeds=[seed])]))
    return " | ".join(cells)


def plants_table(run: Path) -> None:
    ctrl = json.loads((run / "config.json").read_text())["controller"]
    plants = {
        suite: [(sd, sc) for sd in SEEDS for sc in make_suite(suite, sd, "reduced") if sc.sensors.delay_steps >= 1]
        for suite in ("duty", "robust")
    }
    print(f"delayed plants: duty {len(plants['duty'])}, robust {len(plants['robust'])}\n")
    print("| share | `duty` | `robust` |\n|---|---|---|")
    for share in SHARES:
        print(f"| {share:g} | {row({**ctrl, 'delay_safe_velocity_ff': share}, plants)} |", flush=True)


def costs_table(runs: Path) -> None:
    from agents import policy_search as ps

    total = dict.fromkeys(COST_SHARES, 0.0)
    print("\n| recipe seed | " + " | ".join(f"share {b:g}" for b in COST_SHARES) + " |")
    print("|---" * (len(COST_SHARES) + 1) + "|")
    with ps.Evaluator(2) as ev:
        for seed in range(5):
            cfg = json.loads((runs / f"search-seed{seed}" / "config.json").read_text())
            base = ps.recipe_controller(ps.Recipe(**ps.recorded_recipe(cfg)))(cfg["parameters"])
            training = ps.training_draws("wide", seed)
            score, _ = ps.scorer(training, "wide", evaluator=ev)
            made = [dataclasses.replace(base, delay_safe_velocity_ff=b) for b in COST_SHARES]
            costs = [score(summ) for summ in ev.many(made, training)]
            for b, c in zip(COST_SHARES, costs, strict=True):
                total[b] += c
            print(f"| {seed} | " + " | ".join(f"{c:.1f}" for c in costs) + " |", flush=True)
    print("| 0-4 summed | " + " | ".join(f"{c:.1f}" for c in total.values()) + " |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", type=Path, default=Path("runs/search-la-dd/search-seed1"),
                    help="folder holding a searched controller's config.json")  # fmt: skip
    ap.add_argument("--costs", action="store_true", help="also the search's training costs of each recipe seed")
    ap.add_argument("--runs", type=Path, default=Path("runs/search-la-dd"),
                    help="a search's output folder, holding search-seed0 ... search-seed4")  # fmt: skip
    args = ap.parse_args()
    plants_table(args.run)
    if args.costs:
        costs_table(args.runs)


if __name__ == "__main__":
    main()
