"""Benchmark suites and ``evaluate`` — one harness for reference controllers and agents.

A suite is a named, versioned, seeded list of :class:`Scenario`; ``evaluate`` runs each
scenario for each seed and returns one record per scored move (controller, scenario, seed,
distance, approach, settling time, overshoot, IAE, …); ``summarize`` groups them.
Reference controllers run as one numba batch (prange); anything with SB3's
``predict(obs, state, episode_start, deterministic)`` runs through the native vector env
(one sub-env per scenario, one batched ``predict`` per control step) with the same axis,
friction and reference.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .control import Controller, make_controller
from .friction import FrictionParams, make_friction
from .friction_map import FrictionMap
from .ilc import learn, make_ilc
from .metrics import BAND_MM, move_metrics
from .moves import DutyCycleDistribution, MoveDistribution
from .params import AxisParams, SensorParams
from .references import Reference, paper_profile
from .simulate import Trajectory, simulate_batch

LIMIT = "limit"  # the privileged planner's name in evaluate() and the tables
SUITE_VERSION = "4"  # 4: each scenario's encoder noise is its own stream (seed, name), in any batch
# 3: mismatched plants draw a computation delay; settled = stays 20 ms in the band
# 2: robust/duty plants vary friction along the stroke; 2SEP memory, refined impacts


@dataclass(frozen=True)
class Scenario:
    """One scored run: a reference, the plant (axis, friction, sensors) and its name."""

    name: str
    reference: Reference
    axis: AxisParams = field(default_factory=AxisParams)
    friction: FrictionParams = field(default_factory=lambda: make_friction("2sep"))
    sensors: SensorParams = field(default_factory=SensorParams)
    tags: tuple[str, ...] = ()
    approach: str = "profile"  # "same", "reverse", "rest" (presliding_env.moves) or "profile"


SETTLE_MOVES = MoveDistribution(margin_mm=60.0, dwell_s=0.1, hold_s=0.6)  # the settle grid's placement


def _settle_moves(rng: np.random.Generator, n_distances: int) -> list[tuple[str, str, Reference]]:
    out = []
    for m in SETTLE_MOVES.grid(rng, np.geomspace(0.01, 200.0, n_distances)):
        out.append((f"settle/{m.distance_mm:+.4g}mm/{m.approach}", m.approach, m.reference))
    return out


def make_suite(name: str, seed: int = 0, size: str = "full") -> list[Scenario]:
    """Scenarios of suite ``name`` ("paper", "settle", "robust", "duty"); ``size="reduced"`` for tests.

    ``settle``: 18 log-spaced distances 0.01–200 mm (6 reduced) × both directions × three
    approach histories (same direction, reversed, from rest) = 108 moves.
    ``robust``: the settle moves under plant/model mismatch — friction ×0.7/×1.3, inertia
    ×0.8/×1.2, backlash 0–40 µm, encoder noise, GMS / LuGre plants, friction along the stroke
    and a computation delay of 0–1 control periods.
    ``paper``: the Fig. 8 style profile, all five stops scored.
    ``duty``: 24 seeded duty cycles (8 reduced), every stop scored, a third on a mismatched plant.
    """
    _check_size(size)
    rng = np.random.default_rng(seed)
    delays = np.random.default_rng([seed, DELAY_STREAM])  # its own stream: the other draws stay as they were
    n = 18 if size == "full" else 6
    if name == "paper":
        ref = paper_profile()
        return [Scenario("paper/fig8", ref)]
    if name == "settle":
        return [Scenario(nm, ref, tags=("settle",), approach=ap) for nm, ap, ref in _settle_moves(rng, n)]
    if name == "robust":
        base = _settle_moves(rng, max(4, n // 3))
        out = []
        for nm, ap, ref in base:
            ax, fr, se, tag = _mismatch(rng, delays)
            out.append(Scenario(f"robust/{nm.split('/', 1)[1]}/{tag}", ref, ax, fr, se, ("robust", fr.name), ap))
        return out
    if name == "duty":
        return _duty_suite(rng, delays, 24 if size == "full" else 8)
    raise ValueError(f"suite={name!r} is unknown; choose one of {', '.join(map(repr, SUITES))}")


MISMATCH_FRICTION_MAP = 0.2  # largest friction variation along the stroke of a mismatched plant
DUTY_CYCLES = DutyCycleDistribution(max_moves=6, hold_s=0.3)  # the duty suite's cycles


DELAY_STREAM = 3  # the seed sequence [seed, 3] draws the mismatched plants' computation delays


def _mismatch(
    rng: np.random.Generator, delays: np.random.Generator
) -> tuple[AxisParams, FrictionParams, SensorParams, str]:
    """A plant drawn like the robust suite's: friction ×0.7/×1.3, inertia ×0.8/×1.2, backlash
    0–40 µm, encoder noise, a GMS or LuGre plant in half of the draws, friction varying along
    the stroke by up to ±20 % (:class:`FrictionMap`), and a computation delay of 0 or 1
    control period (from ``delays``, a stream of its own)."""
    f_scale = float(rng.choice([0.7, 1.3]))
    m_scale = float(rng.choice([0.8, 1.2]))
    backlash = float(rng.uniform(0.0, 0.04))
    model = str(rng.choice(["2sep", "2sep", "gms", "lugre"]))
    fr = make_friction(model).scaled(force_scale=f_scale, stiffness_scale=f_scale)
    ax = AxisParams(motor_inertia=1.5e-5 * m_scale, table_inertia=1.6e-5 * m_scale, backlash_mm=backlash)
    delay = int(delays.integers(0, 2))
    se = SensorParams(noise_std_mm=float(rng.uniform(0.0, 3e-4)), delay_steps=delay)
    ax = replace(ax, friction_map=FrictionMap.random(rng, MISMATCH_FRICTION_MAP))
    return ax, fr, se, f"{model}/F×{f_scale}/m×{m_scale}/b={backlash * 1e3:.0f}µm/map/delay={delay}"


def _duty_suite(rng: np.random.Generator, delays: np.random.Generator, n: int) -> list[Scenario]:
    """``n`` seeded duty cycles (1–6 moves of 0.01–200 mm at 50–500 mm/s with 30 ms–1 s dwells,
    short reversals among them), every stop scored; every third one on a mismatched plant."""
    out = []
    for i in range(n):
        ref = DUTY_CYCLES.sample(rng)
        if i % 3 == 2:
            ax, fr, se, tag = _mismatch(rng, delays)
            out.append(Scenario(f"duty/cycle{i}/{tag}", ref, ax, fr, se, ("duty", "robust")))
        else:
            out.append(Scenario(f"duty/cycle{i}", ref, tags=("duty",)))
    return out


SUITES = ("paper", "settle", "robust", "duty")
SIZES = ("full", "reduced")


def _check_size(size: Any) -> None:
    if not isinstance(size, str) or size not in SIZES:
        raise ValueError(f"size={size!r} is unknown; choose one of {', '.join(map(repr, SIZES))}")


# Benchmark rules, checked on every scored move from the encoder (what a drive measures):
PRE_START_WINDOW_S = 0.01  # 1. an axis inside the band in this window before the reference starts
MAX_MOTION_BEFORE_START_MM = BAND_MM  # may not move toward the move's target by more than the band;
MAX_OVERRUN_MM = BAND_MM  # 2. while the reference moves, the axis may not pass the move's target by more than the band


def rule_figures(tr: Trajectory, move: Any, dt: float) -> dict[str, Any]:
    """The rule figures of one move (docs/benchmark.md, "Rules"):

    * ``motion_before_start_mm``: how far the encoder moves toward the move's target in the
      10 ms before its reference starts, if it was inside the band of the holding reference at
      the window's start (0 otherwise: an axis still finishing the previous move is not judged);
    * ``overrun_mm``: how far the encoder passes the move's target while the reference moves
      (beyond where it started, if it started past it);
    * ``peak_lead_mm``: how far the encoder pulls ahead of the moving reference, beyond the lead
      it had when the reference started (no rule: braking into the target at the torque limit
      leads a reference that moves at full speed until its last sample);
    * ``peak_tracking_error_mm``: the largest |x_ref − x̂| while the reference moves;
    * ``obeys_rules``: the first two within the band.
    """
    d = 1.0 if move.distance_mm > 0 else -1.0
    x, xr = tr.x_meas_mm, tr.x_ref_mm
    k0 = max(0, move.start_step - int(round(PRE_START_WINDOW_S / dt)))
    before = 0.0
    if move.start_step > k0 and abs(x[k0] - xr[k0]) <= BAND_MM:
        before = float(max(0.0, np.max(d * (x[k0 : move.start_step] - x[k0]))))
    during = slice(move.start_step, move.end_step)
    ahead = d * (x[during] - xr[during])
    lead = float(max(0.0, np.max(ahead) - max(0.0, ahead[0]))) if ahead.size else 0.0
    peak = float(np.max(np.abs(ahead))) if ahead.size else 0.0
    past = d * (x[during] - move.target_mm)
    overrun = float(max(0.0, np.max(past) - max(0.0, past[0]))) if past.size else 0.0
    return {
        "motion_before_start_mm": before,
        "overrun_mm": overrun,
        "peak_lead_mm": lead,
        "peak_tracking_error_mm": peak,
        "obeys_rules": bool(before <= MAX_MOTION_BEFORE_START_MM and overrun <= MAX_OVERRUN_MM),
    }


def _records_from_trajectory(
    controller_name: str, scenario: Scenario, seed: int, tr: Trajectory, extra: dict[str, Any] | None = None
) -> list[dict[str, Any]]:
    ref = scenario.reference
    out = []
    for j in ref.measured:
        m = ref.moves[j]
        sl = slice(m.end_step, m.hold_end_step)
        met = move_metrics(tr.error_mm[sl], tr.table_error_mm[sl], tr.torque_nm[sl], ref.dt, m.distance_mm)
        out.append(
            {
                "controller": controller_name,
                "scenario": scenario.name if len(ref.measured) == 1 else f"{scenario.name}/move{j}@{m.target_mm:g}mm",
                "seed": seed,
                "distance_mm": m.distance_mm,
                "approach": scenario.approach,
                "end_stop_hit": tr.end_stop_hit,
                **met.to_dict(),
                **rule_figures(tr, m, ref.dt),
                **(extra or {}),
            }
        )
    return out


def _controller_name(c: Any) -> str:
    if isinstance(c, Controller):
        return c.name
    return getattr(c, "name", type(c).__name__)


def simulate_scenarios(
    scenarios: Sequence[Scenario], controller: Any, seed: int = 0, residuals_nm: Any = None
) -> list[Trajectory]:
    """Each scenario's reference on its own plant and sensors, in one numba batch:
    ``simulate_batch`` with the scenarios' references, axes, frictions and sensors
    (``controller``: a name, instance or dict, or one per scenario); each scenario's encoder
    noise is its own stream, drawn from ``seed`` and its name."""
    scenarios = list(scenarios)
    return simulate_batch(
        [sc.reference for sc in scenarios],
        controller,
        [sc.axis for sc in scenarios],
        [sc.friction for sc in scenarios],
        [sc.sensors for sc in scenarios],
        seed=seed,
        residuals_nm=residuals_nm,
        noise_keys=[sc.name for sc in scenarios],
    )


def evaluate(
    policy_or_controller: Any,
    suite: str | Sequence[Scenario] = "settle",
    seeds: Iterable[int] = (0,),
    n_workers: int | None = None,
    name: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    size: str = "full",
    ilc_iterations: int = 40,
) -> list[dict[str, Any]]:
    """Run a suite; returns one record per scored move and seed (keys: ``docs/benchmark.md``).

    ``policy_or_controller``: a controller name/instance (runs in one numba batch, with
    ``n_workers`` numba threads if given), an object whose ``controller`` attribute is a controller
    instance (a searched controller loaded by ``agents.model_io.load_agent``: that controller,
    under the object's ``name``), an iterative learning controller ("p-pi-ilc",
    "p-pi-fffo-ilc" or an :class:`presliding_env.ilc.ILC`: it learns each scenario's reference
    for ``ilc_iterations`` repetitions and the last one is scored; records carry
    ``ilc_iterations``) or an object with ``predict()`` (runs through the environment).  The
    seed selects the scenario draw and the noise stream.
    """
    records: list[dict[str, Any]] = []
    _check_size(size)
    seeds = list(seeds)
    if isinstance(getattr(policy_or_controller, "controller", None), Controller):
        name = name or policy_or_controller.name
        policy_or_controller = policy_or_controller.controller
    if not isinstance(suite, str):
        suite = list(suite)
        bad = [i for i, sc in enumerate(suite) if not isinstance(sc, Scenario)]
        if bad:
            raise ValueError(f"suite must be a suite name or a list of Scenario; entry {bad[0]} is {suite[bad[0]]!r}")
    is_limit = isinstance(policy_or_controller, str) and policy_or_controller == LIMIT
    is_policy = hasattr(policy_or_controller, "predict") and not isinstance(policy_or_controller, (str, Controller))
    cname = name or (
        _controller_name(policy_or_controller) if not isinstance(policy_or_controller, str) else policy_or_controller
    )
    if n_workers is not None:
        import numba

        numba.set_num_threads(max(1, min(n_workers, numba.config.NUMBA_NUM_THREADS)))  # type: ignore[attr-defined]
    for i, seed in enumerate(seeds):
        scenarios = make_suite(suite, seed, size) if isinstance(suite, str) else list(suite)
        ilc = make_ilc(policy_or_controller)
        if ilc is not None:
            trs, _ = learn(
                ilc,
                [sc.reference for sc in scenarios],
                [sc.axis for sc in scenarios],
                [sc.friction for sc in scenarios],
                [sc.sensors for sc in scenarios],
                iterations=ilc_iterations,
                seed=seed,
                noise_keys=[sc.name for sc in scenarios],
            )
            for sc, tr in zip(scenarios, trs, strict=True):
                records += _records_from_trajectory(cname, sc, seed, tr, {"ilc_iterations": ilc_iterations})
        elif is_policy:
            from .envs.rollout import rollout_policy

            trs = rollout_policy(policy_or_controller, scenarios, seed)
            for sc, tr in zip(scenarios, trs, strict=True):
                records += _records_from_trajectory(cname, sc, seed, tr)
        else:  # a reference controller, or the limit: its planned torques as the residual of "none"
            if is_limit:
                from .oracle import suite_plans

                residuals = suite_plans(suite if isinstance(suite, str) else None, scenarios, seed, size)
                ctrl, extra = make_controller("none"), {"privileged": True}
            else:
                ctrl, residuals, extra = make_controller(policy_or_controller), None, None
            trs = simulate_scenarios(scenarios, ctrl, seed, residuals_nm=residuals)
            for sc, tr in zip(scenarios, trs, strict=True):
                records += _records_from_trajectory(cname, sc, seed, tr, extra)
        if progress:
            progress(i + 1, len(seeds))
    return records


def approach_of(record: dict[str, Any]) -> str:
    """Approach history of a scored move ("same", "reverse", "rest"; "profile" for profiles).

    "reverse" moves start right after a motion reversal: the presliding regime of the paper's Sect. 2.
    """
    return str(record.get("approach", "profile"))


DISTANCE_BANDS = ((0.0, 0.1), (0.1, 1.0), (1.0, 10.0), (10.0, 100.0), (100.0, np.inf))


def distance_band(record: dict[str, Any]) -> str:
    """The |distance| band of a scored move: "<0.1 mm", "0.1–1 mm", …, "≥100 mm"."""
    d = abs(float(record["distance_mm"]))
    for lo, hi in DISTANCE_BANDS:
        if lo <= d < hi:
            return f"<{hi:g} mm" if lo == 0 else (f"≥{lo:g} mm" if hi == np.inf else f"{lo:g}–{hi:g} mm")
    return "?"


def delay_of(record: dict[str, Any]) -> str:
    """The computation delay of a scored move's plant: "no delay" or "1-period delay" (from the
    scenario's ``delay=N`` tag, which the mismatched `robust` and `duty` plants carry; every
    other plant computes without delay)."""
    tag = next((t for t in str(record.get("scenario", "")).split("/") if t.startswith("delay=")), "delay=0")
    n = int(tag.split("=", 1)[1])
    return "no delay" if n == 0 else f"{n}-period delay"


_BAND_LABELS = [distance_band({"distance_mm": lo}) for lo, _ in DISTANCE_BANDS]
GROUP_ORDER = {  # summarize(by=...) rows: distance bands from short to long, the undelayed plants first
    "distance": _BAND_LABELS.index,
    "delay": lambda g: (g != "no delay", g),
}


def _times(rs: list[dict[str, Any]], key: str) -> np.ndarray:
    return np.array([np.inf if r.get(key) is None else r[key] for r in rs])


def summarize(records: list[dict[str, Any]], by: str | None = None) -> list[dict[str, Any]]:
    """Per controller (and per approach history with ``by="approach"``, per |distance| band
    with ``by="distance"``, per computation delay of the plant with ``by="delay"``): moves,
    fraction settled, median / p90 settling time (unsettled count as +inf), median / p90 / max
    overshoot, median IAE, and the same settling figures and the median |final error| measured
    at the table (``table_*``) rather than at the motor encoder."""
    groupers = {None: None, "approach": approach_of, "distance": distance_band, "delay": delay_of}
    if by not in groupers:
        raise ValueError(f"by={by!r} is unknown; choose None, 'approach', 'distance' or 'delay'")
    key_of = groupers[by]
    required = ("controller", "settling_time_s", "overshoot_mm", "iae_mm_s", "distance_mm")
    for i, r in enumerate(records):
        missing = [k for k in required if not isinstance(r, dict) or k not in r]
        if missing:
            raise ValueError(f"summarize: record {i} lacks {missing}; records come from evaluate()")
    out = []
    for c in dict.fromkeys(r["controller"] for r in records):
        mine = [r for r in records if r["controller"] == c]
        if key_of is None:
            groups: list[Any] = [None]
        else:
            groups = list(dict.fromkeys(key_of(r) for r in mine))  # in order of appearance ...
            if by in GROUP_ORDER:  # ... or in the grouping's own order
                groups.sort(key=GROUP_ORDER[by])
        for g in groups:
            rs = [r for r in mine if key_of is None or key_of(r) == g]
            ts = _times(rs, "settling_time_s")
            row: dict[str, Any] = {"controller": c} if g is None else {"controller": c, "group": g}
            row.update(
                moves=len(rs),
                fraction_settled=float(np.mean(np.isfinite(ts))),
                median_settling_time_s=float(np.median(ts)),
                p90_settling_time_s=float(np.quantile(ts, 0.9, method="higher")),
                median_overshoot_mm=float(np.median([r["overshoot_mm"] for r in rs])),
                p90_overshoot_mm=float(np.quantile([r["overshoot_mm"] for r in rs], 0.9, method="higher")),
                max_overshoot_mm=float(max(r["overshoot_mm"] for r in rs)),
                median_iae_mm_s=float(np.median([r["iae_mm_s"] for r in rs])),
            )
            if any(r.get("privileged") for r in rs):
                row["privileged"] = True
            if all("obeys_rules" in r for r in rs):
                row.update(
                    rule_breaks=int(sum(not r["obeys_rules"] for r in rs)),
                    max_motion_before_start_mm=float(max(r["motion_before_start_mm"] for r in rs)),
                    max_overrun_mm=float(max(r["overrun_mm"] for r in rs)),
                    max_lead_mm=float(max(r["peak_lead_mm"] for r in rs)),
                )
            if all("table_settling_time_s" in r for r in rs):
                tt = _times(rs, "table_settling_time_s")
                row.update(
                    table_fraction_settled=float(np.mean(np.isfinite(tt))),
                    table_median_settling_time_s=float(np.median(tt)),
                    table_p90_settling_time_s=float(np.quantile(tt, 0.9, method="higher")),
                    table_median_abs_final_error_mm=float(np.median([abs(r["table_final_error_mm"]) for r in rs])),
                )
            out.append(row)
    return out


def normalised_score(t: float, t_fffo: float, t_limit: float) -> float:
    """(T_FFFO − T) / (T_FFFO − T_limit): 0 is the P-PI-FFFO, 1 the limit; −inf for a
    controller whose figure is "never" (more unsettled stops than the quantile allows), NaN
    when the FFFO is at the limit or itself "never"."""
    if not (math.isfinite(t_fffo) and math.isfinite(t_limit)) or t_fffo <= t_limit:
        return math.nan
    if not math.isfinite(t):
        return -math.inf
    return (t_fffo - t) / (t_fffo - t_limit)


def add_normalised_scores(summary: list[dict[str, Any]], reference: str = "p-pi-fffo", limit: str = LIMIT) -> bool:
    """Add ``score_median`` and ``score_p90`` (:func:`normalised_score`) to every row of a
    :func:`summarize` result that holds both ``reference`` and ``limit`` rows (matched by
    group when grouped); returns whether it could."""

    def key(r: dict[str, Any]) -> Any:
        return r.get("group")

    ref = {key(r): r for r in summary if r["controller"] == reference}
    lim = {key(r): r for r in summary if r["controller"] == limit}
    if not ref or not lim:
        return False
    for r in summary:
        g = key(r)
        if g not in ref or g not in lim:
            continue
        for q in ("median", "p90"):
            f = f"{q}_settling_time_s"
            r[f"score_{q}"] = normalised_score(r[f], ref[g][f], lim[g][f])
    return True
