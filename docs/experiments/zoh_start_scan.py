"""Where the policy search with the sampled-exact trajectory starts (docs/agents.md, "The
searched compensator `search-la-dd`"), on training draws only.

    python docs/experiments/zoh_start_scan.py [--seeds 0,1,2,3,4]

The search's look-ahead start (``agents.policy_search.START``: P-PI-AG-2DOF-LA's share 0.6 and
9 µm / 10 ms landing, with the delay-safe loop's defaults) and, with ``trajectory_zoh``, shares
0.7, 0.8 and 0.85 × landings of 2 µm / 10 ms, 4 µm / 15 ms and 3 µm / 6 ms, each scored by the
recipe's own cost on the training draws of every recipe seed given (``training_draws("wide",
k)``, against the baselines on the same draws). Prints each point's summaries per seed and
the summed cost, lowest first; the lowest zoh point is ``START_ZOH``. About four minutes on
two cores.
"""

from __future__ import annotations

import argparse
import itertools

from agents import policy_search as ps

SHARES = (0.7, 0.8, 0.85)
LANDINGS = ((0.002, 0.01), (0.004, 0.015), (0.003, 0.006))  # offset [mm], time constant [s]


def points() -> dict[str, tuple[dict[str, float], bool]]:
    """The scanned start points by label, each with whether it runs the sampled-exact trajectory."""
    names = [n for n, *_ in ps.SPACE] + [ps.PREVIEW_BRAKE[0], ps.DEADBAND[0]]
    base = {k: ps.START[k] for k in names}
    grid = {"look-ahead start": (base, False)}
    for share, (offset, tau) in itertools.product(SHARES, LANDINGS):
        label = f"zoh, share {share}, landing {offset * 1e3:g} µm / {tau * 1e3:g} ms"
        grid[label] = ({**base, "share": share, "landing_offset_mm": offset, "landing_tau_s": tau}, True)
    return grid


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="0,1,2,3,4", help="recipe seeds whose training draws score (default 0-4)")
    args = ap.parse_args()
    seeds = [int(x) for x in args.seeds.split(",")]
    grid = points()
    total = dict.fromkeys(grid, 0.0)
    with ps.Evaluator(2) as ev:
        for seed in seeds:
            training = ps.training_draws("wide", seed)
            score, _ = ps.scorer(training, "wide", evaluator=ev)
            made = [ps.controller(d, zoh=zoh, brake_plan=True, coulomb=False) for d, zoh in grid.values()]
            for label, summ in zip(grid, ev.many(made, training), strict=True):
                c = score(summ)
                total[label] += c
                print(f"recipe seed {seed} | {label} | {ps.row(summ)} | cost {c:.1f}", flush=True)
    print("\n| start | summed training cost |\n|---|---|")
    for label, c in sorted(total.items(), key=lambda x: x[1]):
        print(f"| {label} | {c:.1f} |")


if __name__ == "__main__":
    main()
