"""The one distribution of single settling moves, for the environments and the benchmark.

A move is scored from the end of its ramp: a signed distance, a start position on the
stroke, and an *approach* — a short prior move (and dwell) that sets the friction history
the scored move starts from:

* ``"same"``: the approach ran in the scored move's direction (the friction is sliding-side);
* ``"reverse"``: the approach ran the other way, so the scored move starts with a motion
  reversal — the presliding regime of the paper's Sect. 2;
* ``"rest"``: no approach, virgin friction.

:class:`MoveDistribution` draws random moves (``sample``; the envs' ``task="settle"``) and
builds the benchmark's grid of moves (``grid``), both through :meth:`MoveDistribution.place`
and :func:`presliding_env.references.settling_move`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validate import check_int, check_range, checked
from .params import AxisParams
from .references import DEFAULT_SPEED_MM_S, Reference, settling_move

APPROACHES = ("same", "reverse", "rest")


def approach_kind(distance_mm: float, approach_mm: float) -> str:
    """ "same", "reverse" or "rest" for a move of ``distance_mm`` after ``approach_mm``."""
    if approach_mm == 0.0 or distance_mm == 0.0:
        return "rest"
    return "same" if (approach_mm > 0) == (distance_mm > 0) else "reverse"


@dataclass(frozen=True)
class SampledMove:
    """A reference of one scored move, and how it was drawn."""

    reference: Reference
    distance_mm: float
    approach_mm: float
    start_mm: float

    @property
    def approach(self) -> str:
        return approach_kind(self.distance_mm, self.approach_mm)


@dataclass(frozen=True)
class MoveDistribution:
    """Random single moves: |distance| log-uniform in [min_distance_mm, max_distance_mm] with a
    random sign, a prior approach of log-uniform length in [min_approach_mm, max_approach_mm]
    and random direction, and a start drawn uniformly where the approach and the move stay
    ``margin_mm`` inside the stroke.  Ramps at ``speed_mm_s``; ``dwell_s`` after the approach;
    ``hold_s`` scored hold after the move.
    """

    min_distance_mm: float = 0.01
    max_distance_mm: float = 50.0
    min_approach_mm: float = 0.005
    max_approach_mm: float = 2.0
    margin_mm: float = 10.0
    speed_mm_s: float = DEFAULT_SPEED_MM_S
    dwell_s: float = 0.05
    hold_s: float = 0.3

    def __post_init__(self) -> None:
        o = "MoveDistribution"
        checked(self, o, "min_distance_mm", check_range, 0.0, 1e4, low_open=True, unit="mm")
        checked(self, o, "max_distance_mm", check_range, self.min_distance_mm, 1e4, unit="mm")
        checked(self, o, "min_approach_mm", check_range, 0.0, 1e4, low_open=True, unit="mm")
        checked(self, o, "max_approach_mm", check_range, self.min_approach_mm, 1e4, unit="mm")
        checked(self, o, "margin_mm", check_range, 0.0, 1e4, unit="mm")
        checked(self, o, "speed_mm_s", check_range, 0.0, 1e5, low_open=True, unit="mm/s")
        checked(self, o, "dwell_s", check_range, 0.0, 1e4, unit="s")
        checked(self, o, "hold_s", check_range, 0.0, 1e4, low_open=True, unit="s")

    # -- placement and construction, shared by sample() and grid() --------------------------
    def start_window(
        self, axis: AxisParams, distance_mm: float, approach_mm: float, clear_approach: bool = True
    ) -> tuple[float, float]:
        """Allowed start positions (lo, hi) for a move: margin, move and (optionally) approach inside the stroke."""
        a = approach_mm if clear_approach else 0.0
        lo = axis.stroke_min_mm + self.margin_mm + max(0.0, -distance_mm) + max(0.0, a)
        hi = axis.stroke_max_mm - self.margin_mm - max(0.0, distance_mm) - max(0.0, -a)
        return lo, hi

    def build(
        self, distance_mm: float, approach_mm: float, start_mm: float, dwell_s: float | None = None
    ) -> SampledMove:
        """The reference: approach (if any) and dwell, then the scored move and its hold."""
        ref = settling_move(
            distance_mm,
            start_mm,
            speed_mm_s=self.speed_mm_s,
            hold_s=self.hold_s,
            settle_before_s=self.dwell_s if dwell_s is None else dwell_s,
            approach_mm=approach_mm,
        )
        return SampledMove(ref, float(distance_mm), float(approach_mm), float(start_mm))

    # -- random draws ------------------------------------------------------------------------
    def sample(
        self,
        rng: np.random.Generator,
        axis: AxisParams | None = None,
        distance_mm: float | None = None,
        approach_mm: float | None = None,
        start_mm: float | None = None,
    ) -> SampledMove:
        """One random move; ``distance_mm``, ``approach_mm``, ``start_mm`` fix that part.

        The generator is advanced by the same draws whatever is fixed (distance only when it
        is drawn), so fixing the start or the approach does not shift later episodes.
        """
        axis = axis or AxisParams()
        lim = axis.stroke_max_mm - axis.stroke_min_mm
        if distance_mm is None:
            d = float(np.exp(rng.uniform(np.log(self.min_distance_mm), np.log(self.max_distance_mm))))
            d *= float(rng.choice([-1.0, 1.0]))
        else:
            d = check_range("reset options", "distance_mm", distance_mm, -lim, lim, unit="mm")
        drawn_approach = float(
            rng.choice([-1.0, 1.0]) * np.exp(rng.uniform(np.log(self.min_approach_mm), np.log(self.max_approach_mm)))
        )
        if approach_mm is None:
            a = drawn_approach
        else:
            a = check_range("reset options", "approach_mm", approach_mm, -lim, lim, unit="mm")
        lo, hi = self.start_window(axis, d, a)
        if start_mm is None:
            if lo >= hi:
                raise ValueError(
                    f"reset options: distance_mm={d:g} with approach_mm={a:g} does not fit the "
                    f"{axis.stroke_min_mm:g}–{axis.stroke_max_mm:g} mm stroke with a {self.margin_mm:g} mm margin"
                )
            x0 = float(rng.uniform(lo, hi))
        else:
            rng.uniform(0.0, 1.0)  # the draw a random start would take
            x0 = check_range(
                "reset options",
                "start_mm",
                start_mm,
                axis.stroke_min_mm + max(0.0, -d) + max(0.0, a),
                axis.stroke_max_mm - max(0.0, d) - max(0.0, -a),
                unit="mm (the approach and the move must stay on the stroke)",
            )
        return self.build(d, a, x0)

    def grid(
        self,
        rng: np.random.Generator,
        distances_mm: np.ndarray,
        approach_mm: float = 1.0,
        axis: AxisParams | None = None,
    ) -> list[SampledMove]:
        """Every distance × both directions × every approach history, random starts.

        The approach is ``approach_mm`` long, at most ``margin_mm`` so that it stays on the
        stroke; starts keep the move inside the stroke.  Used by the benchmark's settle suite.
        """
        axis = axis or AxisParams()
        o = "MoveDistribution.grid"
        approach_mm = check_range(o, "approach_mm", approach_mm, 0.0, self.margin_mm, unit="mm (at most margin_mm)")
        lim = axis.stroke_max_mm - axis.stroke_min_mm - 2.0 * self.margin_mm
        distances_mm = np.asarray(distances_mm, dtype=np.float64).ravel()
        for d in distances_mm:
            check_range(o, "distances_mm", d, 0.0, lim, low_open=True, unit="mm (the stroke less both margins)")
        out = []
        for d in distances_mm:
            for sign in (1.0, -1.0):
                for kind in APPROACHES:
                    a = {"same": sign * approach_mm, "reverse": -sign * approach_mm, "rest": 0.0}[kind]
                    lo, hi = self.start_window(axis, sign * d, a, clear_approach=False)
                    start = float(rng.uniform(lo, hi))
                    out.append(self.build(sign * d, a, start, dwell_s=self.dwell_s if a else 0.0))
        return out


@dataclass(frozen=True)
class DutyCycleDistribution:
    """Random duty cycles: ``min_moves``–``max_moves`` moves in a row, every stop scored.

    Each move has a log-uniform |distance| in [min_distance_mm, max_distance_mm] (a
    ``reversal_fraction`` of them short, 5–200 µm, against the previous move: the hunting and
    correction moves of a real cycle), a random direction that keeps it on the stroke, a
    reference speed uniform in [min_speed_mm_s, max_speed_mm_s] and a dwell uniform in
    [min_dwell_s, max_dwell_s] after it; the last stop is held ``hold_s``.
    """

    min_moves: int = 1
    max_moves: int = 8
    min_distance_mm: float = 0.01
    max_distance_mm: float = 200.0
    min_speed_mm_s: float = 50.0
    max_speed_mm_s: float = 500.0
    min_dwell_s: float = 0.03
    max_dwell_s: float = 1.0
    reversal_fraction: float = 0.2
    margin_mm: float = 10.0
    hold_s: float = 0.3

    def __post_init__(self) -> None:
        o = "DutyCycleDistribution"
        checked(self, o, "min_moves", check_int, 1, 100)
        checked(self, o, "max_moves", check_int, self.min_moves, 100)
        checked(self, o, "min_distance_mm", check_range, 0.0, 1e4, low_open=True, unit="mm")
        checked(self, o, "max_distance_mm", check_range, self.min_distance_mm, 1e4, unit="mm")
        checked(self, o, "min_speed_mm_s", check_range, 0.0, 1e5, low_open=True, unit="mm/s")
        checked(self, o, "max_speed_mm_s", check_range, self.min_speed_mm_s, 1e5, unit="mm/s")
        checked(self, o, "min_dwell_s", check_range, 0.0, 100.0, unit="s")
        checked(self, o, "max_dwell_s", check_range, self.min_dwell_s, 100.0, unit="s")
        checked(self, o, "reversal_fraction", check_range, 0.0, 1.0)
        checked(self, o, "margin_mm", check_range, 0.0, 1e4, unit="mm")
        checked(self, o, "hold_s", check_range, 0.0, 100.0, low_open=True, unit="s")

    def sample(self, rng: np.random.Generator, axis: AxisParams | None = None) -> Reference:
        from .references import ProfileBuilder

        axis = axis or AxisParams()
        lo, hi = axis.stroke_min_mm + self.margin_mm, axis.stroke_max_mm - self.margin_mm
        n = int(rng.integers(self.min_moves, self.max_moves + 1))
        x = float(rng.uniform(lo, hi))
        b = ProfileBuilder(x).hold(float(rng.uniform(self.min_dwell_s, self.max_dwell_s)))
        last = 0.0
        for j in range(n):
            if j > 0 and rng.random() < self.reversal_fraction:
                d = -np.sign(last) * float(np.exp(rng.uniform(np.log(0.005), np.log(0.2))))
            else:
                d = float(np.exp(rng.uniform(np.log(self.min_distance_mm), np.log(self.max_distance_mm))))
                d *= float(rng.choice([-1.0, 1.0]))
            if not lo <= x + d <= hi:  # turn it around to stay on the stroke
                d = -d
            d = float(np.clip(x + d, lo, hi) - x)
            if d == 0.0:  # only on a stroke shorter than the margins allow
                d = self.min_distance_mm if x + self.min_distance_mm <= hi else -self.min_distance_mm
            speed = float(rng.uniform(self.min_speed_mm_s, self.max_speed_mm_s))
            dwell = self.hold_s if j == n - 1 else float(rng.uniform(self.min_dwell_s, self.max_dwell_s))
            b.move_to(x + d, speed).hold(max(dwell, 1e-3))
            x, last = x + d, d
        return b.build()  # every move scored
