"""Reference motion profiles sampled at the control period.

A :class:`Reference` is the position reference per control step plus the list of moves it
contains (where each ends and what it settles to), so metrics know their windows.
Moves are ramps at constant speed (default 500 mm/s, as in the paper) followed by a hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._validate import check_range, store

DEFAULT_SPEED_MM_S = 500.0
DEFAULT_TS = 5e-4
MAX_REFERENCE_STEPS = 20_000_000  # 10,000 s at 500 µs, 160 MB of float64: the largest reference built


@dataclass(frozen=True)
class Move:
    """One move: ramp from ``start_mm`` to ``target_mm``; steps index the reference array."""

    start_mm: float
    target_mm: float
    start_step: int  # first step of the ramp
    end_step: int  # first step with zero reference velocity (the ramp reached the target one step before)
    hold_end_step: int  # end of the hold window (exclusive)

    @property
    def distance_mm(self) -> float:
        return self.target_mm - self.start_mm


@dataclass(frozen=True)
class Reference:
    """Position reference x_ref[k] at t_k = k·dt, and its moves (``measured`` ones are scored)."""

    x_ref_mm: np.ndarray
    dt: float
    moves: tuple[Move, ...] = field(default_factory=tuple)
    measured: tuple[int, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        store(self, "dt", check_range("Reference", "dt", self.dt, 1e-6, 1.0, unit="s"))
        x = np.asarray(self.x_ref_mm)
        if x.ndim != 1 or x.size < 1 or not np.issubdtype(x.dtype, np.number):
            raise ValueError(f"Reference.x_ref_mm must be a non-empty 1-D array of positions, got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ValueError("Reference.x_ref_mm contains NaN or infinite values")
        for j in self.measured:
            if not 0 <= j < len(self.moves):
                raise ValueError(f"Reference.measured names move {j}; the reference has {len(self.moves)} moves")
        for m in self.moves:
            if not 0 <= m.start_step <= m.end_step <= m.hold_end_step <= x.size:
                raise ValueError(f"Reference.moves: steps of {m} do not fit the {x.size}-step reference")

    @property
    def n_steps(self) -> int:
        return int(self.x_ref_mm.size)

    @property
    def start_mm(self) -> float:
        return float(self.x_ref_mm[0])

    def velocity_mm_s(self) -> np.ndarray:
        """Reference velocity by backward difference (0 at k = 0)."""
        v = np.zeros_like(self.x_ref_mm)
        v[1:] = np.diff(self.x_ref_mm) / self.dt
        return v


class ProfileBuilder:
    """Builds a reference from a start position by appending ramps and holds."""

    def __init__(self, start_mm: float, dt: float = DEFAULT_TS) -> None:
        self.dt = check_range("ProfileBuilder", "dt", dt, 1e-6, 1.0, unit="s")
        self.x = check_range("ProfileBuilder", "start_mm", start_mm, -1e6, 1e6, unit="mm")
        self.samples: list[np.ndarray] = []
        self.moves: list[Move] = []
        self.n = 0

    def _check_length(self, what: str, k: float) -> None:
        """Refuse ``k`` more steps if the reference would grow past :data:`MAX_REFERENCE_STEPS`."""
        if not self.n + k + 1 <= MAX_REFERENCE_STEPS:
            raise ValueError(
                f"ProfileBuilder.{what}: the reference would have {self.n + k + 1:.3g} steps; the limit is "
                f"{MAX_REFERENCE_STEPS:,} ({MAX_REFERENCE_STEPS * self.dt:g} s at dt={self.dt:g} s): "
                "use a shorter duration or a higher speed"
            )

    def hold(self, duration_s: float) -> ProfileBuilder:
        duration_s = check_range("ProfileBuilder.hold", "duration_s", duration_s, 0.0, 1e4, unit="s")
        k_float = duration_s / self.dt
        self._check_length("hold", k_float)
        k = int(round(k_float))
        self.samples.append(np.full(k, self.x))
        self.n += k
        if self.moves and self.moves[-1].hold_end_step == self.moves[-1].end_step:
            m = self.moves[-1]
            self.moves[-1] = Move(m.start_mm, m.target_mm, m.start_step, m.end_step, self.n)
        return self

    def move_to(self, target_mm: float, speed_mm_s: float = DEFAULT_SPEED_MM_S) -> ProfileBuilder:
        o = "ProfileBuilder.move_to"
        speed_mm_s = check_range(o, "speed_mm_s", speed_mm_s, 0.0, 1e5, low_open=True, unit="mm/s")
        target = check_range(o, "target_mm", target_mm, -1e6, 1e6, unit="mm")
        dist = target - self.x
        per_step = speed_mm_s * self.dt
        ratio = 0.0 if dist == 0.0 else (abs(dist) / per_step if per_step > 0.0 else math.inf)
        self._check_length("move_to", ratio)
        n_ramp = max(1, math.ceil(ratio))
        # k-th ramp sample at t = k·dt after the ramp start, clipped at the target
        k = np.arange(1, n_ramp + 1)
        ramp = self.x + np.sign(dist) * np.minimum(k * speed_mm_s * self.dt, abs(dist))
        ramp[-1] = target
        start = self.n
        self.samples.append(ramp)
        self.n += n_ramp
        self.moves.append(Move(self.x, target, start, self.n, self.n))
        self.x = target
        return self

    def build(self, measured: tuple[int, ...] | None = None) -> Reference:
        x = np.concatenate(self.samples) if self.samples else np.zeros(0)
        # each sample is the reference *during* step k; prepend the start so x_ref[0] = start
        x = np.concatenate([[self.moves[0].start_mm if self.moves else self.x], x])
        moves = tuple(
            Move(m.start_mm, m.target_mm, m.start_step + 1, m.end_step + 1, m.hold_end_step + 1) for m in self.moves
        )
        if measured is None:
            measured = tuple(range(len(moves)))
        return Reference(x.astype(np.float64), self.dt, moves, measured)


def settling_move(
    distance_mm: float,
    start_mm: float = 200.0,
    speed_mm_s: float = DEFAULT_SPEED_MM_S,
    hold_s: float = 1.0,
    settle_before_s: float = 0.0,
    approach_mm: float = 0.0,
    dt: float = DEFAULT_TS,
) -> Reference:
    """A single scored move of signed length ``distance_mm`` followed by ``hold_s`` at rest.

    ``approach_mm`` (signed) first moves by that amount and dwells ``settle_before_s``, so the
    scored move starts with a chosen friction history (same or opposite direction).
    """
    check_range("settling_move", "distance_mm", distance_mm, -1e4, 1e4, unit="mm")
    check_range("settling_move", "hold_s", hold_s, 0.0, 1e4, low_open=True, unit="s")
    b = ProfileBuilder(start_mm - approach_mm, dt)
    measured = 0
    if approach_mm != 0.0:
        b.move_to(start_mm, speed_mm_s).hold(max(settle_before_s, 0.0))
        measured = 1
    elif settle_before_s > 0:
        b.hold(settle_before_s)
    b.move_to(start_mm + distance_mm, speed_mm_s).hold(hold_s)
    return b.build(measured=(measured,))


PAPER_START_MM = 25.0
PAPER_TARGETS_MM = (250.0, 75.0, 325.0, 150.0, 25.0)


def paper_profile(
    dwell_s: float = 1.0,
    speed_mm_s: float = DEFAULT_SPEED_MM_S,
    start_mm: float = PAPER_START_MM,
    dt: float = DEFAULT_TS,
) -> Reference:
    """The paper's Fig. 8 style profile: bidirectional ±500 mm/s moves with dwell.

    Targets 250 → 75 → 325 → 150 → 25 mm from 25 mm; the paper's close-ups are the settling
    at 250 mm (move 0, positive) and 75 mm (move 1, negative).
    """
    b = ProfileBuilder(start_mm, dt).hold(0.05)
    for target in PAPER_TARGETS_MM:
        b.move_to(target, speed_mm_s).hold(dwell_s)
    return b.build()
