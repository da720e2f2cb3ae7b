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
Writes the best parameters and the controller they make to ``--out``/best.json; ``--evaluate
SEED`` measures that controller on SEED's full suites. Wall time on two cores: 9.7–10.9 min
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
import dataclasses
import functools
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

from half_gap_scorecard import TWO_DOF
from policy_search_2dof import cma_minimise

from presliding_env.benchmark import evaluate, summarize
from presliding_env.control import PPIAG2DOFIDDD, make_controller, two_dof_accel

SUITES = ("settle", "duty", "robust", "paper")
TIMES = ("median_settling_time_s", "p90_settling_time_s")
SPACE = [  # name, low, high, log scale
    ("share", 0.3, 0.9, False), ("look_ahead", 10.0, 60.0, False),
    ("landing_offset_mm", 0.001, 0.02, True), ("landing_tau_s", 0.002, 0.05, True),
    ("approach_kv", 0.005, 0.05, True), ("approach_c", 100.0, 1500.0, True), ("approach_limit_nm", 0.05, 0.6, True),
    ("kp", 0.005, 0.03, True), ("p", 40.0, 300.0, True),
    ("delay_safe_kp", 0.003, 0.012, True), ("delay_safe_p", 25.0, 150.0, True),
    ("delay_safe_residual_filter_s", 0.01, 0.2, True), ("identify_prior_samples", 1.0, 1e5, True),
]  # fmt: skip
PREVIEW_BRAKE = ("preview_share", 0.1, 0.6, False)  # --preview-brake: the braking share onto the look-ahead
DEADBAND = ("delay_safe_fffo_deadband_mm", 0.001, 0.015, True)  # --deadband: the delay-safe loop's FFFO deadband
START = {
    "share": 0.6, "look_ahead": 40.0, "landing_offset_mm": 0.009, "landing_tau_s": 0.01, "approach_kv": 0.0175,
    "approach_c": 400.0, "approach_limit_nm": 0.2, "kp": 0.01, "p": 100.0, "delay_safe_kp": 0.006,
    "delay_safe_p": 50.0, "delay_safe_residual_filter_s": 0.05, "identify_prior_samples": 1.0, "preview_share": 0.3,
    "delay_safe_fffo_deadband_mm": 0.006,
}  # fmt: skip


def controller(d: dict[str, float], zoh: bool = False, brake_plan: bool = False) -> PPIAG2DOFIDDD:
    """The structure at one point of the search space (without ``identify_prior_samples``
    in it: no online identification; with ``preview_share``: the braking floor onto the
    look-ahead as that share; ``zoh``: the sampled-exact trajectory, ``trajectory_zoh``;
    ``brake_plan``: that braking decided once per move, ``trajectory_brake_plan``)."""
    rest = {k: v for k, v in d.items() if k not in ("share", "look_ahead", "preview_share")}
    rest.setdefault("delay_safe_fffo_deadband_mm", 0.0)  # without --deadband: the loop as searched before it
    if zoh:
        rest["trajectory_zoh"] = True
    if brake_plan:
        rest["trajectory_brake_plan"] = True
    if "preview_share" in d:
        rest["trajectory_preview_accel_mm_s2"] = two_dof_accel(share=d["preview_share"])
    return dataclasses.replace(
        PPIAG2DOFIDDD(),
        trajectory_accel_mm_s2=two_dof_accel(share=d["share"]),
        trajectory_preview_periods=int(round(d["look_ahead"])),
        identify_inertia="identify_prior_samples" in d,
        **rest,
    )


class Draws(NamedTuple):
    """Training draws per suite as (seed index, size) pairs (recipe seed k uses seeds base +
    per_recipe·k + index), and what the cost charges per stop that never settles (None: 2000 ×
    the unsettled share of the suite) and per rule break."""

    base: int
    per_recipe: int
    suites: dict[str, list[tuple[int, str]]]
    per_unsettled: float | None
    per_break: float


# "pair" (the first runs): the reduced suites of two seeds.  "wide": the full `settle` grid (18
# distances: its p90 is no longer the 4th-slowest of 36 stops, which a search can place just
# above), `duty` on three seeds, `robust` on two, `paper` on one; 100 per unsettled stop and per
# rule break (the bar's hard parts outweigh any 1.7 ms of p90).
DRAWS = {
    "pair": Draws(1000, 2, {s: [(0, "reduced"), (1, "reduced")] for s in SUITES}, None, 30.0),
    "wide": Draws(1100, 3, {
        "settle": [(0, "full")], "duty": [(0, "reduced"), (1, "reduced"), (2, "reduced")],
        "robust": [(0, "reduced"), (1, "reduced")], "paper": [(0, "reduced")],
    }, 100.0, 100.0),
}  # fmt: skip


VALIDATION_OFFSET = 200  # --validate: the same draws on seeds this much higher (1300+ for wide, 1200+ for pair)


def training_draws(draws: str, recipe_seed: int, offset: int = 0) -> dict[str, list[tuple[int, str]]]:
    """Per suite, the (seed, size) pairs recipe seed ``recipe_seed`` trains on (``offset``
    added to every seed: its validation draws)."""
    d = DRAWS[draws]
    first = d.base + d.per_recipe * recipe_seed + offset
    return {s: [(first + i, size) for i, size in pairs] for s, pairs in d.suites.items()}


def summaries(ctrl: Any, draws: dict[str, list[tuple[int, str]]]) -> dict[str, dict]:
    return {
        s: summarize([r for seed, size in pairs for r in evaluate(ctrl, s, [seed], size=size)])[0]
        for s, pairs in draws.items()
    }


def best_2dof(draws: dict[str, list[tuple[int, str]]]) -> dict[str, dict[str, float]]:
    """Per suite, the best median and p90 [s] of the 2-DOF baselines on these draws."""
    rows = [summaries(name, draws) for name in TWO_DOF]
    return {s: {q: min(r[s][q] for r in rows) for q in TIMES} for s in SUITES}


BEHIND_PER_MS = 60.0  # cost per ms by which a median or p90 is slower than the best 2-DOF baseline's (--behind-weight)


def cost(
    summ: dict[str, dict],
    fffo: dict[str, dict],
    best: dict[str, dict[str, float]],
    draws: str = "pair",
    behind_per_ms: float = BEHIND_PER_MS,
    hinge: bool = False,
) -> float:
    per_unsettled, per_break = DRAWS[draws].per_unsettled, DRAWS[draws].per_break
    j = 0.0
    for s, r in summ.items():
        floor = {q: min(best[s][q], 0.6) if hinge else 0.0 for q in TIMES}  # --hinge: no credit below the bar
        j += 1e3 * max(0.0, min(r["median_settling_time_s"], 0.6) - floor["median_settling_time_s"])
        j += 0.5e3 * max(0.0, min(r["p90_settling_time_s"], 0.6) - floor["p90_settling_time_s"])
        unsettled = 1.0 - r["fraction_settled"]
        j += 2000.0 * unsettled if per_unsettled is None else per_unsettled * round(unsettled * r["moves"])
        j += per_break * r["rule_breaks"]
        j += sum(behind_per_ms * 1e3 * max(0.0, min(r[q], 0.6) - min(best[s][q], 0.6)) for q in TIMES)
        j += 5e3 * max(0.0, r["median_overshoot_mm"] - fffo[s]["median_overshoot_mm"] - 1e-3)
        j += 2e3 * max(0.0, r["p90_overshoot_mm"] - fffo[s]["p90_overshoot_mm"] - 1e-3)
    return j


def scorer(
    on: dict[str, list[tuple[int, str]]], draws: str, behind_per_ms: float = BEHIND_PER_MS, hinge: bool = False
) -> tuple[Callable[[dict], float], dict[str, dict]]:
    """The cost on these draws (against the P-PI-FFFO and the best 2-DOF baselines on them)
    as a function of a candidate's summaries, and the P-PI-FFFO's summaries."""
    fffo, bar = summaries("p-pi-fffo", on), best_2dof(on)
    return (lambda summ: cost(summ, fffo, bar, draws, behind_per_ms, hinge)), fffo


def row(summ: dict[str, dict]) -> str:
    return " | ".join(
        f"{s} {r['median_settling_time_s'] * 1e3:.1f}/{r['p90_settling_time_s'] * 1e3:.1f} ms "
        f"{100 * r['fraction_settled']:.0f}% {r['rule_breaks']}br ov {r['median_overshoot_mm'] * 1e3:.1f}"
        f"/{r['p90_overshoot_mm'] * 1e3:.1f} µm"
        for s, r in summ.items()
    )


def search(
    seed: int,
    generations: int,
    population: int,
    out: Path,
    identify: bool = True,
    draws: str = "pair",
    preview_brake: bool = False,
    validate: int = 0,
    zoh: bool = False,
    deadband: bool = False,
    behind_per_ms: float = BEHIND_PER_MS,
    hinge: bool = False,
    brake_plan: bool = False,
) -> dict[str, Any]:
    t0 = time.time()  # the recipe's wall time: baselines, start, search and validation
    training = training_draws(draws, seed)
    space = SPACE if identify else [x for x in SPACE if x[0] != "identify_prior_samples"]
    space = space + [PREVIEW_BRAKE] if preview_brake else space
    space = space + [DEADBAND] if deadband else space
    start = {name: START[name] for name, *_ in space}
    make = functools.partial(controller, zoh=zoh, brake_plan=brake_plan)
    score, fffo = scorer(training, draws, behind_per_ms, hinge)
    for name in ("p-pi-fffo", "p-pi-ag-2dof-la", "p-pi-ag-2dof-id-dd"):
        summ = fffo if name == "p-pi-fffo" else summaries(name, training)
        print(f"{name:20s} {row(summ)}  cost {score(summ):.1f}", flush=True)
    start_summ = summaries(make(start), training)
    best: tuple[float, dict, dict] = (score(start_summ), start, start_summ)
    print(f"{'start':20s} {row(start_summ)}  cost {best[0]:.1f}", flush=True)

    def objective(d: dict[str, float]) -> tuple[float, dict]:
        summ = summaries(make(d), training)
        return score(summ), summ

    archive: list[tuple[float, dict, dict]] = [best]
    best = cma_minimise(start, space, objective, generations, seed, population, sigma=0.5, best=best,
                        describe=lambda summ: f"  {row(summ)}", archive=archive)  # fmt: skip
    validation = select_on_validation(archive, validate, training_draws(draws, seed, VALIDATION_OFFSET), draws, make,
                                      behind_per_ms, hinge)  # fmt: skip
    if validation:
        best = min(validation, key=lambda v: v["training_cost"] + v["validation_cost"])["entry"]
    result = {
        "recipe_seed": seed,
        "identify": identify,
        "preview_brake": preview_brake,
        "zoh": zoh,
        "deadband": deadband,
        "brake_plan": brake_plan,
        "behind_per_ms": behind_per_ms,
        "hinge": hinge,
        "draws": draws,
        "training_seeds": sorted({sd for pairs in training.values() for sd, _ in pairs}),
        "training_draws": training,
        "generations": generations,
        "population": population,
        "wall_s": round(time.time() - t0, 1),
        "cost": best[0],
        "validation": [{k: v for k, v in x.items() if k != "entry"} for x in validation],
        "parameters": best[1],
        "controller": make(best[1]).to_dict(),
        "training_summary": best[2],
    }
    out.mkdir(parents=True, exist_ok=True)
    (out / "best.json").write_text(json.dumps(result, indent=1, default=float))
    print("best parameters", json.dumps(best[1]))
    print(f"wrote {out / 'best.json'}")
    return result


def select_on_validation(
    archive: list[tuple[float, dict, dict]],
    k: int,
    validation: dict[str, list[tuple[int, str]]],
    draws: str,
    make: Callable[[dict[str, float]], PPIAG2DOFIDDD],
    behind_per_ms: float = BEHIND_PER_MS,
    hinge: bool = False,
) -> list[dict[str, Any]]:
    """The ``k`` points of lowest training cost in ``archive``, each made by ``make`` and
    scored on the validation draws against their own baselines (the same cost); the recipe
    keeps the lowest sum of the two costs.  Empty for ``k`` = 0."""
    if k <= 0:
        return []
    t0 = time.time()
    score, _ = scorer(validation, draws, behind_per_ms, hinge)
    out = []
    for entry in sorted(archive, key=lambda e: e[0])[:k]:
        summ = summaries(make(entry[1]), validation)
        out.append({"training_cost": entry[0], "validation_cost": score(summ), "entry": entry})
        print(f"validation: training cost {entry[0]:.1f}, validation cost {out[-1]['validation_cost']:.1f}  "
              f"{row(summ)}", flush=True)  # fmt: skip
    print(f"validation of {len(out)} points: {time.time() - t0:.0f} s", flush=True)
    return out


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
        search(args.seed, args.generations, args.population, args.out, not args.no_identify, args.draws,
               args.preview_brake, args.validate, args.zoh, args.deadband, args.behind_weight, args.hinge,
               args.brake_plan)  # fmt: skip
        return
    best = json.loads((args.out / "best.json").read_text())
    summ = summaries(make_controller(best["controller"]), {s: [(args.evaluate, "full")] for s in SUITES})
    print(f"recipe seed {best['recipe_seed']} on seed {args.evaluate}: {row(summ)}")


if __name__ == "__main__":
    main()
