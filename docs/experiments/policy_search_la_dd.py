"""Policy search over the look-ahead, online-identifying, delay-testing 2-DOF structure by
CMA-ES on training draws (the experiment behind docs/agents.md, "Policy search over the
look-ahead and delay-test structure").

    python docs/experiments/policy_search_la_dd.py --seed 0 --generations 25 --out runs/search-la-dd-0

The structure is P-PI-AG-2DOF-ID-DD with a trajectory look-ahead (what P-PI-AG-2DOF-LA adds):
thirteen parameters (trajectory share and look-ahead, landing offset and time constant,
approach gain kv, c and limit, velocity-loop kp, position gain P, the delay-safe loop's kp, P
and residual filter, and the online identification's prior weight; ``--no-identify``: the
twelve without the identification; ``--preview-brake``: fourteen, with the floor of the
braking onto the look-ahead, ``trajectory_preview_accel_mm_s2``, as a share 0.1-0.6 of the
torque, started at 0.3), squashed into ranges around the defaults and started at the
combination of the two baselines (share 0.6, look-ahead 40). With ``--draws pair`` (the
default, the first runs) recipe seed k scores each candidate on the reduced `settle`, `duty`,
`robust` and `paper` suites of the training seeds 1000 + 2k and 1001 + 2k; with ``--draws
wide`` on the full `settle` suite of seed 1100 + 3k, the reduced `duty` of 1100 + 3k to 1102 +
3k, the reduced `robust` of the first two and the `paper` of the first (``DRAWS``; never the
benchmark's seed 0). The cost, per suite: median + p90/2 [ms] ("never" counts as 600 ms), for
the stops that never settle 2000 per unit of unsettled fraction (pair) or 100 each (wide), 30
(pair) or 100 (wide) per rule break, 60 (``--behind-weight``) per ms by which the median or
p90 is slower than the best 2-DOF baseline's on the same draws, and penalties for median /
p90 overshoot above the P-PI-FFFO's own + 1 µm there (the parts of issue 22's bar);
``--hinge``: the median + p90/2 term counts only what is slower than the best 2-DOF
baseline's, so time below the bar earns nothing.
``--validate K``: the K points of lowest training cost are scored on the same kinds of draws
200 seeds higher and the lowest sum of both costs is kept; ``--zoh``: the sampled-exact
trajectory (``trajectory_zoh``) in the structure; ``--deadband``: the delay-safe loop's FFFO
deadband (``delay_safe_fffo_deadband_mm``, 1-15 µm log scale, started at 6 µm) as one more
parameter; ``--brake-plan`` (with ``--preview-brake``): the braking onto the look-ahead decided
once per move (``trajectory_brake_plan``: the full rate on moves the trajectory cannot finish
before the reference, the searched gentle one on the others).
Writes the best parameters and the controller they make to ``--out``/config.json (a run
folder of ``agents.policy_search``, which holds the search itself; ``python -m agents search``
runs its shipped recipe); ``--evaluate SEED`` measures that controller on SEED's full suites.
Wall time on two cores: 9.7–10.9 min
for 25 generations of ``pair``, 10.1 min for 22 of ``wide`` and 8.7 min for 21 of ``wide`` with
``--preview-brake``, 7.9–9.5 min for 17 of ``wide`` with ``--preview-brake --validate 10``
(with ``--zoh`` too: 8.6–9.3 min; with ``--zoh --deadband``: 7.9–9.6 min); on a machine with
0.57–0.63× that throughput (docs/speed.md), 13.2 min for 17 and 9.0–11.0 min for 11 generations
with ``--preview-brake --validate 10 --deadband``; needs the
``limit`` extra (cmaes). Score a result against the bar with ``half_gap_scorecard.py
--searched``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from agents.policy_search import BEHIND_PER_MS, DRAWS, SUITES, Recipe, row, search, summaries, write_run
from presliding_env.control import make_controller


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=0, help="recipe seed: CMA-ES seed and training draws")
    ap.add_argument("--generations", type=int, default=25)
    ap.add_argument("--population", type=int, default=12)
    ap.add_argument("--out", type=Path, default=Path("runs/search-la-dd"))
    ap.add_argument("--no-identify", action="store_true", help="the structure without the online identification")
    ap.add_argument(
        "--preview-brake",
        action="store_true",
        help="search the braking share onto the look-ahead as well (trajectory_preview_accel_mm_s2)",
    )
    ap.add_argument("--zoh", action="store_true", help="the sampled-exact trajectory (trajectory_zoh) in the structure")
    ap.add_argument(
        "--deadband",
        action="store_true",
        help="search the delay-safe loop's FFFO deadband as well (delay_safe_fffo_deadband_mm, 1-15 µm, from 6 µm)",
    )
    ap.add_argument(
        "--brake-plan",
        action="store_true",
        help="with --preview-brake: that braking decided once per move (trajectory_brake_plan)",
    )
    ap.add_argument(
        "--behind-weight",
        type=float,
        default=BEHIND_PER_MS,
        metavar="W",
        help="cost per ms by which a median or p90 is slower than the best 2-DOF baseline's on the same draws",
    )
    ap.add_argument(
        "--hinge",
        action="store_true",
        help="count a median or p90 only where it is slower than the best 2-DOF baseline's (no credit below the bar)",
    )
    ap.add_argument("--draws", choices=sorted(DRAWS), default="pair", help="training draws (see DRAWS)")
    ap.add_argument(
        "--validate",
        type=int,
        default=0,
        metavar="K",
        help="score the K points of lowest training cost on validation draws (seeds +200) and keep the lowest "
        "sum of both costs (0: keep the lowest training cost)",
    )
    ap.add_argument("--evaluate", type=int, metavar="SEED", help="measure --out's best.json on this seed's full suites")
    args = ap.parse_args()
    if args.brake_plan and not args.preview_brake:
        ap.error("--brake-plan chooses between the full rate and the searched gentle one: it needs --preview-brake")
    if args.evaluate is None:
        # portable=False: the cmaes package's own sampling, which its recorded runs used; start la: theirs
        recipe = Recipe(identify=not args.no_identify, coulomb=True, preview_brake=args.preview_brake,
                        brake_plan=args.brake_plan,
                        deadband=args.deadband, zoh=args.zoh, draws=args.draws, validate=args.validate,
                        generations=args.generations, population=args.population, behind_per_ms=args.behind_weight,
                        hinge=args.hinge, portable=False, start="la")  # fmt: skip
        result = search(args.seed, recipe)
        print("best parameters", json.dumps(result["parameters"]))
        print(f"wrote {write_run(args.out, result)}")
        return
    found = args.out / "config.json"
    best = json.loads((found if found.exists() else args.out / "best.json").read_text())  # best.json: older runs
    summ = summaries(make_controller(best["controller"]), {s: [(args.evaluate, "full")] for s in SUITES})
    print(f"recipe seed {best['recipe_seed']} on seed {args.evaluate}: {row(summ)}")


if __name__ == "__main__":
    main()
