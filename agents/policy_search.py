"""Policy search: CMA-ES over the parameters of the look-ahead, online-identifying,
delay-testing 2-DOF structure (``python -m agents search``; docs/agents.md, "The searched
compensator").

The policy is P-PI-AG-2DOF-ID-DD with a trajectory look-ahead, feeding forward the identified
inertia with the nominal Coulomb level (``Recipe.coulomb`` off, the shipped recipe): up to
fifteen parameters (:data:`SPACE`, :data:`PREVIEW_BRAKE`, :data:`DEADBAND`), squashed into
ranges around the defaults and started at the combination of the two baselines
P-PI-AG-2DOF-LA and P-PI-AG-2DOF-ID-DD (:data:`START`).  Each candidate runs the benchmark's
suites on training draws (:data:`DRAWS`; never the benchmark's seed 0) and is scored by
:func:`cost`, the parts of issue 22's bar for a learned compensator as penalties
(``Recipe.margin_mm`` > 0: the rule figures and the p90 overshoot charged from inside their
limits, :func:`margin_cost`).  The result is a controller (its ``to_dict``), which a run folder
stores in ``config.json`` with ``"kind": "controller"``; :func:`agents.model_io.load_agent`
loads it, and ``python -m agents ship`` puts it in the zoo.
Needs the ``limit`` extra (cmaes).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from presliding_env import portable_cma
from presliding_env.benchmark import evaluate, summarize
from presliding_env.control import PPIAG2DOFIDDD, two_dof_accel
from presliding_env.metrics import BAND_MM

SUITES = ("settle", "duty", "robust", "paper")
TIMES = ("median_settling_time_s", "p90_settling_time_s")
# the 2-DOF baselines whose best median and p90 on the same draws a candidate is held to
TWO_DOF = ("p-pi-2dof", "p-pi-fffo-ag-2dof", "p-pi-ag-2dof", "p-pi-ag-2dof-id", "p-pi-ag-2dof-la", "p-pi-ag-2dof-id-dd")
SPACE = [  # name, low, high, log scale
    ("share", 0.3, 0.9, False), ("look_ahead", 10.0, 60.0, False),
    ("landing_offset_mm", 0.001, 0.02, True), ("landing_tau_s", 0.002, 0.05, True),
    ("approach_kv", 0.005, 0.05, True), ("approach_c", 100.0, 1500.0, True), ("approach_limit_nm", 0.05, 0.6, True),
    ("kp", 0.005, 0.03, True), ("p", 40.0, 300.0, True),
    ("delay_safe_kp", 0.003, 0.012, True), ("delay_safe_p", 25.0, 150.0, True),
    ("delay_safe_residual_filter_s", 0.01, 0.2, True), ("identify_prior_samples", 1.0, 1e5, True),
]  # fmt: skip
PREVIEW_BRAKE = ("preview_share", 0.1, 0.6, False)  # the braking share onto the look-ahead
DEADBAND = ("delay_safe_fffo_deadband_mm", 0.001, 0.015, True)  # the delay-safe loop's FFFO deadband
VELOCITY_FF = ("delay_safe_velocity_ff", 0.0, 0.5, False)  # the delay-safe loop's share of the reference velocity
GUARD = ("brake_guard_share", 0.4, 1.0, False)  # the braking guard's trip, a share of the torque limit
START = {
    "share": 0.6, "look_ahead": 40.0, "landing_offset_mm": 0.009, "landing_tau_s": 0.01, "approach_kv": 0.0175,
    "approach_c": 400.0, "approach_limit_nm": 0.2, "kp": 0.01, "p": 100.0, "delay_safe_kp": 0.006,
    "delay_safe_p": 50.0, "delay_safe_residual_filter_s": 0.05, "identify_prior_samples": 1.0, "preview_share": 0.3,
    "delay_safe_fffo_deadband_mm": 0.006, "brake_guard_share": 0.7, "delay_safe_velocity_ff": 0.15,
}  # fmt: skip
# the sampled-exact trajectory's start: it tracks the trajectory exactly, so it brakes at a higher share
# without the lead that overshoots, and lands from nearer the target (the lowest summed training cost
# over recipe seeds 0-4 of shares 0.7-0.85 and three landings at the start: docs/experiments/zoh_start_scan.py)
START_ZOH = {**START, "share": 0.8, "landing_offset_mm": 0.003, "landing_tau_s": 0.006}
STARTS = {"la": START, "zoh": START_ZOH}
BEHIND_PER_MS = 60.0  # cost per ms by which a median or p90 is slower than the best 2-DOF baseline's


class Recipe(NamedTuple):
    """What a search runs: the structure's options and the search's size."""

    identify: bool = True  # search the online identification's prior weight (else: identification off)
    coulomb: bool = False  # the feed-forward takes the identified Coulomb level too (else: the inertia only)
    preview_brake: bool = True  # search the braking share onto the look-ahead
    brake_plan: bool = True  # that braking decided once per move (needs preview_brake)
    deadband: bool = True  # search the delay-safe loop's FFFO deadband
    zoh: bool = True  # the sampled-exact trajectory
    draws: str = "wide"
    validate: int = 10  # the points of lowest training cost re-scored on validation draws
    validation_sets: int = 1  # how many sets of validation draws (each like the training draws) they are scored on
    generations: int = 16  # 10 before: the 16-generation recipe met more held-out bars on 1028-1031 (docs/agents.md)
    population: int = 12
    behind_per_ms: float = BEHIND_PER_MS
    hinge: bool = False  # count time only where it is slower than the best 2-DOF baseline's
    margin_mm: float = 0.0  # charge the bar's hard figures from this far inside their limits (0: at them)
    guard: bool = False  # search the braking guard's trip (brake_guard_share; needs brake_plan)
    portable: bool = True  # candidates the same on any CPU (cma_minimise's ``portable``)
    start: str = "zoh"  # the search's start point, STARTS[start]
    schedule: bool = True  # the delay-safe loop's velocity gains scheduled on the identified inertia
    velocity_ff: bool = False  # search the delay-safe loop's share of the reference velocity fed forward


# what a run that recorded no such field ran with, for a field whose default changed what a search does
# (a field missing elsewhere is at its default, which adds nothing): runs before the portable sampling,
# before the named starts (they started at START), and before the delay-safe loop's inertia schedule
BEFORE_FIELD = {"portable": False, "start": "la", "schedule": False}


def recorded_recipe(cfg: dict[str, Any]) -> dict[str, Any]:
    """The recipe fields a run's ``config.json`` records, a field it lacks filled in with what the
    search ran with then: the default, or :data:`BEFORE_FIELD` where the default changed since."""
    before = {**Recipe._field_defaults, **BEFORE_FIELD}
    return {k: cfg.get(k, before[k]) for k in Recipe._fields}


SHIPPED = Recipe()  # the recipe of the shipped `search-la-dd` (``python -m agents search``'s defaults)


# -- the search space ---------------------------------------------------------------------
def _unit(space: list, name: str, value: float) -> float:
    _, lo, hi, log = next(s for s in space if s[0] == name)
    return (math.log(value / lo) / math.log(hi / lo)) if log else (value - lo) / (hi - lo)


def decode(z: np.ndarray, space: list) -> dict[str, float]:
    """CMA-ES's unbounded coordinates → parameters: a logistic squash into each range (log
    scale where marked)."""
    out = {}
    for (name, lo, hi, log), zi in zip(space, z, strict=True):
        t = 1.0 / (1.0 + math.exp(-zi))
        out[name] = lo * (hi / lo) ** t if log else lo + t * (hi - lo)
    return out


def encode(d: dict[str, float], space: list) -> np.ndarray:
    """The inverse of :func:`decode` (values at a range's end are pulled just inside it)."""
    t = np.clip([_unit(space, name, d[name]) for name, *_ in space], 1e-3, 1 - 1e-3)
    return np.log(t / (1 - t))


# The portable search: candidates that do not depend on how the CPU's BLAS rounds
# (presliding_env.portable_cma; docs/reproducibility.md, "Why the policy search is portable").
_cma_class = portable_cma.cma_class
_portable_cma_class = portable_cma.portable_cma_class
snap = portable_cma.snap  # CMA-ES coordinates rounded to Z_GRID
Z_GRID = portable_cma.GRID  # about 6e-8; a range spans about ±7
PARAMETER_BITS = 30  # decoded parameters are rounded to this many significant bits (about 1e-9)


def snap_parameters(d: dict[str, float]) -> dict[str, float]:
    """Each parameter rounded to :data:`PARAMETER_BITS` significant bits (what the libm ``exp``
    and ``pow`` of :func:`decode` may round differently by CPU is far below that)."""
    scale = 2.0**PARAMETER_BITS
    out = {}
    for name, value in d.items():
        m, e = math.frexp(value)
        out[name] = math.ldexp(round(m * scale) / scale, e)
    return out


def cma_minimise(
    start: dict[str, float],
    space: list,
    objective: Callable[[dict[str, float]], tuple[float, dict]] | None,
    generations: int,
    seed: int,
    population: int,
    sigma: float,
    best: tuple[float, dict, dict] | None = None,
    describe: Callable[[dict], str] = lambda summ: "",
    archive: list[tuple[float, dict, dict]] | None = None,
    objective_many: Callable[[list[dict[str, float]]], list[tuple[float, dict]]] | None = None,
    portable: bool = True,
) -> tuple[float, dict, dict]:
    """CMA-ES (the ``cmaes`` package) from ``start`` over ``space``: ``objective(point)`` →
    (cost, its summaries), or ``objective_many(points)`` → one (cost, summaries) per point for a
    whole generation at once (what a pool of workers evaluates); the result is the same either
    way.  Prints the best cost after each generation (and ``describe`` of its summaries);
    returns the best (cost, point, summaries) seen, ``best`` included.  ``archive``, if given,
    gets every evaluated (cost, point, summaries) appended.  ``portable`` (the default) makes the
    candidates the same on any CPU: the symmetric square-root sampling of
    :func:`presliding_env.portable_cma.portable_cma_class`, and the start, every candidate and its parameters rounded
    (:func:`snap`, :func:`snap_parameters`); off, the ``cmaes`` package as it is."""
    CMA = _portable_cma_class() if portable else _cma_class()
    rounded = snap if portable else np.asarray
    as_point = (lambda z: snap_parameters(decode(z, space))) if portable else (lambda z: decode(z, space))
    if objective_many is None:
        if objective is None:
            raise ValueError("cma_minimise needs objective or objective_many")
        single = objective

        def objective_many(points: list[dict[str, float]]) -> list[tuple[float, dict]]:
            return [single(d) for d in points]

    opt = CMA(mean=rounded(encode(start, space)), sigma=sigma, seed=seed, population_size=population)
    best = best or (math.inf, start, {})
    t0 = time.time()
    for g in range(generations):
        zs = [rounded(opt.ask()) for _ in range(opt.population_size)]
        points = [as_point(z) for z in zs]
        told = []
        for z, d, (c, summ) in zip(zs, points, objective_many(points), strict=True):
            told.append((z, c))
            if archive is not None:
                archive.append((c, d, summ))
            if c < best[0]:
                best = (c, d, summ)
        opt.tell(told)
        print(f"generation {g}: {time.time() - t0:.0f} s, best cost {best[0]:.1f}{describe(best[2])}", flush=True)
    return best


def controller(
    d: dict[str, float], zoh: bool = False, brake_plan: bool = False, coulomb: bool = True, schedule: bool = False
) -> PPIAG2DOFIDDD:
    """The structure at one point of the search space (without ``identify_prior_samples``
    in it: no online identification; with ``preview_share``: the braking floor onto the
    look-ahead as that share; ``zoh``: the sampled-exact trajectory, ``trajectory_zoh``;
    ``brake_plan``: that braking decided once per move, ``trajectory_brake_plan``; ``coulomb``
    off: the identification feeds forward its inertia only, ``identify_coulomb``)."""
    rest = {k: v for k, v in d.items() if k not in ("share", "look_ahead", "preview_share")}
    rest.setdefault("delay_safe_fffo_deadband_mm", 0.0)  # without the deadband: the loop as searched before it
    if zoh:
        rest["trajectory_zoh"] = True
    if brake_plan:
        rest["trajectory_brake_plan"] = True
    if schedule:
        rest["delay_safe_inertia_schedule"] = True
    if "preview_share" in d:
        rest["trajectory_preview_accel_mm_s2"] = two_dof_accel(share=d["preview_share"])
    return dataclasses.replace(
        PPIAG2DOFIDDD(),
        trajectory_accel_mm_s2=two_dof_accel(share=d["share"]),
        trajectory_preview_periods=int(round(d["look_ahead"])),
        identify_inertia="identify_prior_samples" in d,
        identify_coulomb=coulomb,
        **rest,
    )


def recipe_controller(recipe: Recipe) -> Callable[[dict[str, float]], PPIAG2DOFIDDD]:
    """The structure a recipe searches, as a function of a point: :func:`controller` with the
    recipe's options."""
    return functools.partial(
        controller, zoh=recipe.zoh, brake_plan=recipe.brake_plan, coulomb=recipe.coulomb, schedule=recipe.schedule
    )


# -- training draws and the cost ----------------------------------------------------------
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
    # "wider": one more `duty` and `robust` seed than "wide" (more mismatched plants to generalise from)
    "wider": Draws(1100, 4, {
        "settle": [(0, "full")], "duty": [(0, "reduced"), (1, "reduced"), (2, "reduced"), (3, "reduced")],
        "robust": [(0, "reduced"), (1, "reduced"), (2, "reduced")], "paper": [(0, "reduced")],
    }, 100.0, 100.0),
}  # fmt: skip
VALIDATION_OFFSET = 200  # validation: the same draws on seeds this much higher (1300+ for wide, 1200+ for pair)
MAX_VALIDATION_SETS = 4  # Recipe.validation_sets: at most this many such sets (200, 400, ... higher)


def training_draws(draws: str, recipe_seed: int, offset: int = 0) -> dict[str, list[tuple[int, str]]]:
    """Per suite, the (seed, size) pairs recipe seed ``recipe_seed`` trains on (``offset``
    added to every seed: its validation draws)."""
    d = DRAWS[draws]
    first = d.base + d.per_recipe * recipe_seed + offset
    return {s: [(first + i, size) for i, size in pairs] for s, pairs in d.suites.items()}


def validation_draws(draws: str, recipe_seed: int, sets: int = 1) -> dict[str, list[tuple[int, str]]]:
    """Per suite, the (seed, size) pairs of ``sets`` sets of validation draws: the training draws
    of recipe seed ``recipe_seed`` moved by 1, 2, ... times :data:`VALIDATION_OFFSET` (1300+,
    1500+, 1700+ for ``wide``), pooled per suite."""
    out: dict[str, list[tuple[int, str]]] = {}
    for m in range(1, sets + 1):
        for s, pairs in training_draws(draws, recipe_seed, m * VALIDATION_OFFSET).items():
            out.setdefault(s, []).extend(pairs)
    return out


def summaries(ctrl: Any, draws: dict[str, list[tuple[int, str]]]) -> dict[str, dict]:
    return {
        s: summarize([r for seed, size in pairs for r in evaluate(ctrl, s, [seed], size=size)])[0]
        for s, pairs in draws.items()
    }


def _one_thread() -> None:
    import numba

    numba.set_num_threads(1)


class Evaluator:
    """``many(controllers, draws)``: each controller's :func:`summaries`, in ``workers`` processes
    of one numba thread each (spawned once, reused) or, for ``workers`` = 1, here with numba's
    threads.  The records are the same bits either way: a worker runs the same whole-suite
    batches as this process would, and numba's thread count does not change a batch's result.
    The pool keeps both cores busy, where one batch at a time leaves them idle between batches."""

    def __init__(self, workers: int = 1) -> None:
        if not isinstance(workers, int) or not 1 <= workers <= 256:
            raise ValueError(f"workers={workers!r} must be a whole number from 1 to 256")
        self.pool = None
        if workers > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            ctx = multiprocessing.get_context("spawn")  # numba's OpenMP threads do not survive a fork
            self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_one_thread)

    def many(self, controllers: list[Any], draws: dict[str, list[tuple[int, str]]]) -> list[dict[str, dict]]:
        if self.pool is None:
            return [summaries(c, draws) for c in controllers]
        return list(self.pool.map(summaries, controllers, [draws] * len(controllers)))

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown()

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def best_2dof(rows: list[dict[str, dict]]) -> dict[str, dict[str, float]]:
    """Per suite, the best median and p90 [s] of the 2-DOF baselines' summaries ``rows``."""
    return {s: {q: min(r[s][q] for r in rows) for q in TIMES} for s in rows[0]}


def cost(
    summ: dict[str, dict],
    fffo: dict[str, dict],
    best: dict[str, dict[str, float]],
    draws: str = "wide",
    behind_per_ms: float = BEHIND_PER_MS,
    hinge: bool = False,
    margin_mm: float = 0.0,
) -> float:
    """Per suite: median + p90/2 [ms] ("never" counts as 600 ms), the stops that never settle
    (100 each for ``wide``, 2000 per unit of unsettled share for ``pair``), the rule breaks (100
    or 30 each), ``behind_per_ms`` per ms by which the median or p90 is slower than the best 2-DOF
    baseline's on the same draws, and penalties for median / p90 overshoot above the
    P-PI-FFFO's own + 1 µm there; ``hinge``: the median + p90/2 term counts only what is slower
    than the best 2-DOF baseline's.  ``margin_mm`` > 0 adds :func:`margin_cost`."""
    per_unsettled, per_break = DRAWS[draws].per_unsettled, DRAWS[draws].per_break
    j = 0.0
    for s, r in summ.items():
        if margin_mm > 0.0:
            j += margin_cost(r, fffo[s], margin_mm, per_break)
        floor = {q: min(best[s][q], 0.6) if hinge else 0.0 for q in TIMES}
        j += 1e3 * max(0.0, min(r["median_settling_time_s"], 0.6) - floor["median_settling_time_s"])
        j += 0.5e3 * max(0.0, min(r["p90_settling_time_s"], 0.6) - floor["p90_settling_time_s"])
        unsettled = 1.0 - r["fraction_settled"]
        j += 2000.0 * unsettled if per_unsettled is None else per_unsettled * round(unsettled * r["moves"])
        j += per_break * r["rule_breaks"]
        j += sum(behind_per_ms * 1e3 * max(0.0, min(r[q], 0.6) - min(best[s][q], 0.6)) for q in TIMES)
        j += 5e3 * max(0.0, r["median_overshoot_mm"] - fffo[s]["median_overshoot_mm"] - 1e-3)
        j += 2e3 * max(0.0, r["p90_overshoot_mm"] - fffo[s]["p90_overshoot_mm"] - 1e-3)
    return j


def margin_cost(r: dict, fffo: dict, margin_mm: float, per_break: float) -> float:
    """The bar's hard figures of one suite's summary ``r`` charged from ``margin_mm`` inside
    their limits, ``per_break`` per band (10 µm) beyond that point: the largest overrun and
    the largest motion before the start (limits: the band, rules 2 and 1), and the p90
    overshoot (limit: the P-PI-FFFO's own + 1 µm; the median's limit, a few µm, is smaller than
    a useful margin).  A search that meets the bar on its training draws only at the edge of a
    limit breaks it on other draws; this makes it keep a margin there."""
    figures = (
        (r["max_overrun_mm"], BAND_MM),
        (r["max_motion_before_start_mm"], BAND_MM),
        (r["p90_overshoot_mm"], fffo["p90_overshoot_mm"] + 1e-3),
    )
    return per_break / BAND_MM * sum(max(0.0, x - (limit - margin_mm)) for x, limit in figures)


def scorer(
    on: dict[str, list[tuple[int, str]]],
    draws: str,
    behind_per_ms: float = BEHIND_PER_MS,
    hinge: bool = False,
    evaluator: Evaluator | None = None,
    margin_mm: float = 0.0,
) -> tuple[Callable[[dict], float], dict[str, dict[str, dict]]]:
    """The cost on these draws (against the P-PI-FFFO and the best 2-DOF baselines on them)
    as a function of a candidate's summaries, and the baselines' summaries by name."""
    names = ("p-pi-fffo", *TWO_DOF)
    rows = dict(zip(names, (evaluator or Evaluator()).many(list(names), on), strict=True))
    fffo, bar = rows["p-pi-fffo"], best_2dof([rows[n] for n in TWO_DOF])
    return (lambda summ: cost(summ, fffo, bar, draws, behind_per_ms, hinge, margin_mm)), rows


def row(summ: dict[str, dict]) -> str:
    return " | ".join(
        f"{s} {r['median_settling_time_s'] * 1e3:.1f}/{r['p90_settling_time_s'] * 1e3:.1f} ms "
        f"{100 * r['fraction_settled']:.0f}% {r['rule_breaks']}br ov {r['median_overshoot_mm'] * 1e3:.1f}"
        f"/{r['p90_overshoot_mm'] * 1e3:.1f} µm"
        for s, r in summ.items()
    )


# -- the search ---------------------------------------------------------------------------
def check_recipe(recipe: Recipe) -> None:
    if recipe.start not in STARTS:
        raise ValueError(f"start={recipe.start!r} is unknown; choose one of {', '.join(map(repr, sorted(STARTS)))}")
    if recipe.draws not in DRAWS:
        raise ValueError(f"draws={recipe.draws!r} is unknown; choose one of {', '.join(map(repr, sorted(DRAWS)))}")
    if recipe.brake_plan and not recipe.preview_brake:
        raise ValueError("brake_plan chooses between the full rate and the searched gentle one: it needs preview_brake")
    if recipe.guard and not recipe.brake_plan:
        raise ValueError("guard acts once the look-ahead point has stopped, which brake_plan tracks: needs brake_plan")
    if not isinstance(recipe.margin_mm, (int, float)) or not 0.0 <= recipe.margin_mm <= BAND_MM:
        raise ValueError(f"margin_mm={recipe.margin_mm!r} must be from 0 to the band, {BAND_MM} mm")
    for name, low, high in (("generations", 1, 10_000), ("population", 4, 10_000), ("validate", 0, 10_000),
                            ("validation_sets", 1, MAX_VALIDATION_SETS)):  # fmt: skip  # cmaes: population >= 4
        value = getattr(recipe, name)
        if not isinstance(value, int) or isinstance(value, bool) or not low <= value <= high:
            raise ValueError(f"{name}={value!r} must be a whole number from {low} to {high}")


def search(seed: int, recipe: Recipe = SHIPPED, workers: int = 1) -> dict[str, Any]:
    """Run recipe seed ``seed`` (CMA-ES seed and training draws) with ``workers`` evaluating
    processes (the result does not depend on it); returns the result record: the recipe, the best
    parameters, the controller they make (``to_dict``), its training summaries, the validation
    scores and the wall time."""
    check_recipe(recipe)
    _cma_class()  # before the baselines run: a missing cmaes fails at once
    t0 = time.time()  # the recipe's wall time: baselines, start, search and validation
    with Evaluator(workers) as evaluator:
        result = _search(seed, recipe, evaluator)
    return {**result, "wall_s": round(time.time() - t0, 1)}


def _search(seed: int, recipe: Recipe, evaluator: Evaluator) -> dict[str, Any]:
    training = training_draws(recipe.draws, seed)
    space = SPACE if recipe.identify else [x for x in SPACE if x[0] != "identify_prior_samples"]
    space = space + [PREVIEW_BRAKE] if recipe.preview_brake else space
    space = space + [DEADBAND] if recipe.deadband else space
    space = space + [GUARD] if recipe.guard else space
    space = space + [VELOCITY_FF] if recipe.velocity_ff else space
    start = {name: STARTS[recipe.start][name] for name, *_ in space}
    make = recipe_controller(recipe)
    score, baselines = scorer(training, recipe.draws, recipe.behind_per_ms, recipe.hinge, evaluator, recipe.margin_mm)
    for name in [n for n in ("p-pi-fffo", "p-pi-ag-2dof-la", "p-pi-ag-2dof-id-dd") if n in baselines]:
        print(f"{name:20s} {row(baselines[name])}  cost {score(baselines[name]):.1f}", flush=True)
    start_summ = evaluator.many([make(start)], training)[0]
    best: tuple[float, dict, dict] = (score(start_summ), start, start_summ)
    print(f"{'start':20s} {row(start_summ)}  cost {best[0]:.1f}", flush=True)

    def objective_many(points: list[dict[str, float]]) -> list[tuple[float, dict]]:
        return [(score(summ), summ) for summ in evaluator.many([make(d) for d in points], training)]

    archive: list[tuple[float, dict, dict]] = [best]
    best = cma_minimise(start, space, None, recipe.generations, seed, recipe.population, sigma=0.5, best=best,
                        describe=lambda summ: f"  {row(summ)}", archive=archive,
                        objective_many=objective_many, portable=recipe.portable)  # fmt: skip
    validation = select_on_validation(
        archive, recipe.validate, validation_draws(recipe.draws, seed, recipe.validation_sets), recipe, make, evaluator
    )
    if validation:
        best = min(validation, key=lambda v: v["training_cost"] + v["validation_cost"])["entry"]
    return {
        "recipe_seed": seed,
        **recipe._asdict(),
        "training_seeds": sorted({sd for pairs in training.values() for sd, _ in pairs}),
        "training_draws": training,
        "cost": best[0],
        "validation": [{k: v for k, v in x.items() if k != "entry"} for x in validation],
        "parameters": best[1],
        "controller": make(best[1]).to_dict(),
        "training_summary": best[2],
    }


def select_on_validation(
    archive: list[tuple[float, dict, dict]],
    k: int,
    validation: dict[str, list[tuple[int, str]]],
    recipe: Recipe,
    make: Callable[[dict[str, float]], PPIAG2DOFIDDD],
    evaluator: Evaluator | None = None,
) -> list[dict[str, Any]]:
    """The ``k`` points of lowest training cost in ``archive``, each made by ``make`` and
    scored on the validation draws against their own baselines (the same cost); the recipe
    keeps the lowest sum of the two costs.  Empty for ``k`` = 0."""
    if k <= 0:
        return []
    t0 = time.time()
    evaluator = evaluator or Evaluator()
    score, _ = scorer(validation, recipe.draws, recipe.behind_per_ms, recipe.hinge, evaluator, recipe.margin_mm)
    entries = sorted(archive, key=lambda e: e[0])[:k]
    out = []
    for entry, summ in zip(entries, evaluator.many([make(e[1]) for e in entries], validation), strict=True):
        out.append({"training_cost": entry[0], "validation_cost": score(summ), "entry": entry})
        print(f"validation: training cost {entry[0]:.1f}, validation cost {out[-1]['validation_cost']:.1f}  "
              f"{row(summ)}", flush=True)  # fmt: skip
    print(f"validation of {len(out)} points: {time.time() - t0:.0f} s", flush=True)
    return out


def write_run(out: Path, result: dict[str, Any]) -> Path:
    """A run folder for the searched controller: ``config.json`` with ``"kind": "controller"``
    (what :func:`agents.model_io.load_agent` and ``agents ship`` read)."""
    from .model_io import write_config

    out.mkdir(parents=True, exist_ok=True)
    write_config(out, {"kind": "controller", "algo": "cma-es", **result})
    return out / "config.json"
