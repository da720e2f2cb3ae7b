"""Whether the delay-safe loop's velocity gains should follow the inertia (docs/benchmark.md,
"The delay-safe loop's inertia schedule"), on training draws only.

    python docs/experiments/delay_safe_schedule.py [--costs]

The delayed plants of the reduced `duty` and `robust` suites of the training seeds 1100-1111
under the searched point the previous `search-la-dd` shipped (recipe seed 1 of the search
before the schedule, :data:`PREVIOUS`): its delay-safe kp and ki multiplied per plant by
max(1, J/J_nominal)^k with the plant's own inertia J (privileged; k = 0, 1, 2) or by J/J_nominal
itself (scaled down on the lighter plants too), and the same point with
``delay_safe_inertia_schedule`` (the identified inertia instead, k = 1); then P-PI-AG-2DOF-ID-DD
with the schedule off and on: settled, median / p90 [ms], rule breaks, median / p90 / max
overshoot [µm], over all delayed plants and over those with 1.2x the inertia. About a minute on
two cores.

``--costs``: also the policy search's training cost (``agents.policy_search.cost`` on
``training_draws("wide", k)`` for recipe seeds 0-4) of the search's start ``START_ZOH`` and of
:data:`PREVIOUS`, each with and without the schedule, and their sums.  About two and a half
minutes more.
"""

from __future__ import annotations

import argparse

from delay_safe_feed_forward import cell_of, delayed_plants

from agents import policy_search as ps
from presliding_env.benchmark import evaluate
from presliding_env.params import AxisParams

SEEDS = tuple(range(1100, 1112))
# the parameters of the `search-la-dd` shipped before the schedule (recipe seed 1, trained on 1103-1105)
PREVIOUS = {
    "share": 0.7562117837369442, "look_ahead": 49.252115309238434, "landing_offset_mm": 0.004371497409010772,
    "landing_tau_s": 0.006883366688271053, "approach_kv": 0.009475488259340636, "approach_c": 391.03865814208984,
    "approach_limit_nm": 0.16030515148304403, "kp": 0.01209076507075224, "p": 150.5639111995697,
    "delay_safe_kp": 0.006654913391685113, "delay_safe_p": 82.29944884777069,
    "delay_safe_residual_filter_s": 0.0378625524463132, "identify_prior_samples": 1.023218685761094,
    "preview_share": 0.3698967909440398, "delay_safe_fffo_deadband_mm": 0.008856617918354459,
}  # fmt: skip
HEAVY = 1.1  # "1.2x the inertia": the plants whose inertia is above this many times the nominal


def scenario_of(record: dict) -> str:
    """The scenario a record belongs to (a `duty` record is one stop, named after its cycle)."""
    return record["scenario"].rsplit("/move", 1)[0]


def scaled_by_own_inertia(spec: dict, axis: AxisParams, power: float = 1.0, floor: bool = True) -> dict:
    """``spec`` (a controller's ``to_dict``) with its delay-safe kp and ki multiplied by
    (J/J_nominal)^power of the plant's own inertia J (privileged), at least 1 with ``floor``,
    and the identified schedule off."""
    ratio = axis.total_inertia / AxisParams().total_inertia
    f = (max(1.0, ratio) if floor else ratio) ** power
    return {**spec, "delay_safe_inertia_schedule": False, "delay_safe_kp": spec["delay_safe_kp"] * f,
            "ki": spec["ki"] * f}  # fmt: skip


def make(point: dict[str, float], schedule: bool):
    return ps.recipe_controller(ps.SHIPPED._replace(schedule=schedule))(point)


def plants_table() -> None:
    j0 = AxisParams().total_inertia
    delayed = delayed_plants(SEEDS)
    print(f"delayed plants of seeds {SEEDS[0]}-{SEEDS[-1]}: {', '.join(f'{s} {len(v)}' for s, v in delayed.items())}\n")
    print("| delay-safe kp, ki | suite | all delayed plants | 1.2x inertia |\n|---|---|---|---|")
    base = make(PREVIOUS, False).to_dict()
    for suite, scs in delayed.items():
        rows = {}
        for k in (0, 1, 2):
            recs = []
            for sc in scs:  # privileged: each plant's own inertia
                recs += evaluate(scaled_by_own_inertia(base, sc.axis, k), [sc], seeds=[0])
            rows[f"× max(1, J/J_nominal)^{k}, the plant's own J"] = recs
        recs = []
        for sc in scs:  # privileged, and scaled down on the lighter plants too
            recs += evaluate(scaled_by_own_inertia(base, sc.axis, floor=False), [sc], seeds=[0])
        rows["× J/J_nominal, the plant's own J (no floor at 1)"] = recs
        scheduled = evaluate(make(PREVIOUS, True), scs, seeds=[0])
        rows["× max(1, identified/nominal), `delay_safe_inertia_schedule`"] = scheduled
        for schedule in (False, True):  # the baseline, whose delay-safe loop is P-PI-FFFO at P 50
            spec = {"controller": "p-pi-ag-2dof-id-dd", "delay_safe_inertia_schedule": schedule}
            rows[f"P-PI-AG-2DOF-ID-DD, schedule {'on' if schedule else 'off'}"] = evaluate(spec, scs, seeds=[0])
        heavy_names = {sc.name for sc in scs if sc.axis.total_inertia / j0 > HEAVY}
        for label, recs in rows.items():  # a record is one stop, named after its scenario
            heavy = [r for r in recs if scenario_of(r) in heavy_names]
            print(f"| {label} | `{suite}` | {cell_of(recs)} | {cell_of(heavy)} |", flush=True)


def costs_table() -> None:
    names = [n for n, *_ in ps.SPACE] + [ps.PREVIEW_BRAKE[0], ps.DEADBAND[0]]
    points = {"start (START_ZOH)": {k: ps.START_ZOH[k] for k in names}, "previous search-la-dd": PREVIOUS}
    grid = [(label, schedule) for label in points for schedule in (False, True)]
    total = dict.fromkeys(grid, 0.0)
    print("\n| recipe seed | point | schedule | training cost |\n|---|---|---|---|")
    with ps.Evaluator(2) as ev:
        for seed in range(5):
            training = ps.training_draws("wide", seed)
            score, _ = ps.scorer(training, "wide", evaluator=ev)
            made = [make(points[label], schedule) for label, schedule in grid]
            for key, summ in zip(grid, ev.many(made, training), strict=True):
                total[key] += score(summ)
                print(f"| {seed} | {key[0]} | {'on' if key[1] else 'off'} | {score(summ):.1f} |", flush=True)
    for (label, schedule), c in total.items():
        print(f"| 0-4 summed | {label} | {'on' if schedule else 'off'} | {c:.1f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--costs", action="store_true", help="also the search's training costs with and without it")
    args = ap.parse_args()
    plants_table()
    if args.costs:
        costs_table()


if __name__ == "__main__":
    main()
