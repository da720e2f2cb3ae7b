"""Iterative learning control: a feed-forward torque learned over repetitions of one reference.

The variant is the textbook *Q-filtered P-type (optionally PD-type) ILC with a lead*
(Bristow, Tharayil & Alleyne, IEEE Control Systems Magazine 26(3), 2006), added to the
torque of a reference controller (P-PI or P-PI-FFFO, whose loop stays as it is)::

    u_{j+1}(k) = Q[ u_j(k) + w(k)·( L_p·e_j(k+δ) + L_d·(e_j(k+δ) − e_j(k+δ−1))/Ts ) ],  |u| ≤ u_max

with e_j = x_ref − x̂ the measured error of repetition j, δ the lead in samples (the closed
loop's delay from torque to encoder, so the update acts where the error it corrects was
caused), w(k) = w_0(k)·w_0(k+δ) the learning window (w_0 is 1 from ``window_before_stop_s``
before each scored stop to the end of its hold, 0 elsewhere, or 1 everywhere; both ends of
the lead must lie inside it, so the end of a hold never learns from the next ramp) and Q a
zero-phase low-pass (a first-order
filter run forward and backward, so it adds no lag).  Why this one: the P-PI loop is a
well-damped closed loop whose phase lag at the settling frequencies is nearly a pure delay,
which a lead inverts well enough for a P-type update to converge; the Q-filter trades the
last bit of tracking for robustness — it stops the learning of high-frequency content
(encoder quantization, presliding chatter) that a P-type update would otherwise amplify over
repetitions.  A model-inverse ILC would need the friction model the FFFO already uses.

:func:`learn` runs all references of a batch through ``iterations`` repetitions (one
:func:`presliding_env.simulate.simulate_batch` call each) and records the error norm and the
settling times of every repetition (error norms: the RMS error over the scored holds, from
each stop to the end of its hold, and over their tails from 20 ms after each stop, where the
first milliseconds of the loop's own deceleration transient no longer dominate).  Each
repetition draws fresh encoder noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._jit import kernel
from ._validate import check_choice, check_int, check_range, checked, store
from .fields import documented, param, validate_fields
from .metrics import move_metrics
from .references import Reference
from .simulate import Trajectory, simulate_batch

ILC_BASES = ("p-pi", "p-pi-fffo")
TAIL_S = 0.02  # the tail error norm starts this long after each stop (the loop's own decay before)


@kernel
def zero_phase_lowpass(x, a: float, out) -> None:
    """First-order low-pass (y += a·(x − y)) forward, then backward, into ``out``: no phase lag."""
    n = x.size
    if n == 0:
        return
    y = x[0]
    for k in range(n):
        y += a * (x[k] - y)
        out[k] = y
    y = out[n - 1]
    for k in range(n - 1, -1, -1):
        y += a * (out[k] - y)
        out[k] = y


@kernel
def ilc_update(u, error, window, kp: float, kd_over_ts: float, lead: int, a_q: float, limit: float, out) -> None:
    """One repetition's update (module docstring) of the feed-forward ``u`` into ``out``."""
    n = u.size
    for k in range(n):
        i = min(k + lead, n - 1)
        de = error[i] - error[i - 1] if i > 0 else 0.0
        out[k] = u[k] + window[k] * window[i] * (kp * error[i] + kd_over_ts * de)
    if a_q < 1.0:
        zero_phase_lowpass(out, a_q, out)  # in place: each pass reads x[k] before writing out[k]
    for k in range(n):
        if out[k] > limit:
            out[k] = limit
        elif out[k] < -limit:
            out[k] = -limit


@documented
@dataclass(frozen=True)
class ILC:
    """Q-filtered P/PD-type ILC with a lead, on top of a reference controller.

    {fields}

    The defaults were chosen on a tuning profile that is not a benchmark profile (stops at
    300, 120, 360, 60, 210 mm from 40 mm, 0.6 s dwell; a grid over gain, lead, cutoff and
    window, 40 repetitions each; ``docs/benchmark.md``), then measured on ``paper``.
    """

    base: str = param("p-pi", "reference controller", kind="custom", range_text='"p-pi" or "p-pi-fffo"')
    gain_nm_mm: float = param(1.0, "P learning gain L_p", "Nm/mm", low=0.0, high=100.0)
    d_gain_nm_s_mm: float = param(0.0, "D learning gain L_d", "Nm·s/mm", low=0.0, high=1.0)
    lead_steps: int = param(10, "lead δ in control periods", low=0, high=100)
    q_cutoff_hz: float = param(
        400.0, "zero-phase Q-filter cutoff (inf: none)", "Hz", kind="custom", range_text="(0, 1000] or inf"
    )
    window_before_stop_s: float | None = param(
        0.005, "learn from this long before each scored stop to the end of its hold (None: everywhere)", "s",
        kind="custom", range_text="[0, 10] or None",
    )  # fmt: skip
    limit_nm: float = param(0.3, "feed-forward torque limit", "Nm", low=0.0, high=1.9, low_open=True)

    def __post_init__(self) -> None:
        o = "ILC"
        if not isinstance(self.base, str):
            raise ValueError(f"ILC.base must be a controller name, got {self.base!r}")
        checked(self, o, "base", check_choice, ILC_BASES)
        validate_fields(self)
        if (
            isinstance(self.q_cutoff_hz, (int, float))
            and not isinstance(self.q_cutoff_hz, bool)
            and self.q_cutoff_hz == math.inf
        ):
            store(self, "q_cutoff_hz", math.inf)
        else:
            checked(self, o, "q_cutoff_hz", check_range, 0.0, 1000.0, low_open=True, unit="Hz (or inf)")
        if self.window_before_stop_s is not None:
            checked(self, o, "window_before_stop_s", check_range, 0.0, 10.0, unit="s (or None)")

    @property
    def name(self) -> str:
        return f"{self.base}-ilc"

    def window(self, reference: Reference) -> np.ndarray:
        """The learning window w(k) of ``reference``."""
        w = np.zeros(reference.n_steps)
        if self.window_before_stop_s is None:
            w[:] = 1.0
            return w
        before = int(round(self.window_before_stop_s / reference.dt))
        for j in reference.measured:
            m = reference.moves[j]
            w[max(0, m.end_step - before) : m.hold_end_step] = 1.0
        return w

    def update(self, u: np.ndarray, error_mm: np.ndarray, reference: Reference) -> np.ndarray:
        """The next repetition's feed-forward from this one's ``u`` and measured error (both
        one value per step of ``reference``)."""
        if not isinstance(reference, Reference):
            raise ValueError(
                f"ILC.update: reference must be a presliding_env.Reference, got {type(reference).__name__}"
            )
        n = reference.n_steps
        u = np.asarray(u, dtype=np.float64)
        error_mm = np.asarray(error_mm, dtype=np.float64)
        for name, arr in (("u", u), ("error_mm", error_mm)):
            if arr.shape != (n,):
                raise ValueError(
                    f"ILC.update: {name} must have shape ({n},) (one value per reference step), got {arr.shape}"
                )
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"ILC.update: {name} contains NaN or infinite values")
        ts = reference.dt
        a_q = 1.0 if self.q_cutoff_hz == math.inf else 1.0 - math.exp(-2.0 * math.pi * self.q_cutoff_hz * ts)
        out = np.empty_like(u)
        ilc_update(
            np.ascontiguousarray(u, dtype=np.float64),
            np.ascontiguousarray(error_mm, dtype=np.float64),
            self.window(reference),
            self.gain_nm_mm,
            self.d_gain_nm_s_mm / ts,
            self.lead_steps,
            a_q,
            self.limit_nm,
            out,
        )
        return out


ILC_CONTROLLERS = {f"{b}-ilc": ILC(base=b) for b in ILC_BASES}


def make_ilc(spec: Any) -> ILC | None:
    """The ILC of ``spec`` ("p-pi-ilc", "p-pi-fffo-ilc" or an ILC), else None."""
    if isinstance(spec, ILC):
        return spec
    if isinstance(spec, str) and spec.lower() in ILC_CONTROLLERS:
        return ILC_CONTROLLERS[spec.lower()]
    return None


@dataclass
class ILCHistory:
    """One reference's learning: per repetition j = 0..N (0: the base controller alone)."""

    error_rms_mm: list[float] = field(default_factory=list)  # RMS error over the scored holds
    tail_rms_mm: list[float] = field(default_factory=list)  # the same from TAIL_S after each stop
    settling_times_s: list[list[float | None]] = field(default_factory=list)  # per scored move
    feedforward_nm: np.ndarray = field(default_factory=lambda: np.zeros(0))  # u_N, used in the last run


def scored_settling_times(ref: Reference, tr: Trajectory) -> list[float | None]:
    """Settling time of every scored stop of ``tr`` (None: never settled)."""
    out = []
    for j in ref.measured:
        m = ref.moves[j]
        sl = slice(m.end_step, m.hold_end_step)
        met = move_metrics(tr.error_mm[sl], tr.table_error_mm[sl], tr.torque_nm[sl], ref.dt, m.distance_mm)
        out.append(met.settling_time_s)
    return out


def learn(
    ilc: ILC,
    references: list[Reference],
    axes: list[Any] | Any = None,
    frictions: list[Any] | Any = "2sep",
    sensors: list[Any] | Any = None,
    iterations: int = 40,
    seed: int = 0,
    feedforward_nm: list[np.ndarray] | None = None,
    noise_keys: list[str] | None = None,
) -> tuple[list[Trajectory], list[ILCHistory]]:
    """``iterations`` learning repetitions of every reference (all in one batch each), then the
    scored repetition with the learned feed-forward.  Returns that repetition's trajectories
    and each reference's :class:`ILCHistory`.  ``feedforward_nm`` starts from a learned one;
    ``noise_keys``: each reference's noise stream (``simulate_batch``; the benchmark passes the
    scenarios' names), fresh noise in every repetition."""
    check_int("learn", "iterations", iterations, 0, 10_000)
    n = len(references)
    u = [np.zeros(r.n_steps) for r in references] if feedforward_nm is None else [np.array(f) for f in feedforward_nm]
    hist = [ILCHistory() for _ in references]
    scored, tails = [], []
    for r in references:
        mask = np.zeros(r.n_steps, dtype=bool)
        tail = np.zeros(r.n_steps, dtype=bool)
        for jm in r.measured:
            m = r.moves[jm]
            mask[m.end_step : m.hold_end_step] = True
            tail[min(m.hold_end_step - 1, m.end_step + int(round(TAIL_S / r.dt))) : m.hold_end_step] = True
        scored.append(mask if mask.any() else np.ones(r.n_steps, dtype=bool))
        tails.append(tail if tail.any() else np.ones(r.n_steps, dtype=bool))
    seeds = np.random.SeedSequence([seed, 0x11C]).generate_state(iterations + 1)
    trs: list[Trajectory] = []
    for j in range(iterations + 1):
        trs = simulate_batch(
            list(references), ilc.base, axes, frictions, sensors, seed=int(seeds[j]), residuals_nm=u,
            noise_keys=noise_keys,
        )  # fmt: skip
        for i in range(n):
            e = trs[i].error_mm
            hist[i].error_rms_mm.append(float(np.sqrt(np.mean(e[scored[i]] ** 2))))
            hist[i].tail_rms_mm.append(float(np.sqrt(np.mean(e[tails[i]] ** 2))))
            hist[i].settling_times_s.append(scored_settling_times(references[i], trs[i]))
            if j < iterations:
                u[i] = ilc.update(u[i], e, references[i])
    for i in range(n):
        hist[i].feedforward_nm = u[i]
    return trs, hist
