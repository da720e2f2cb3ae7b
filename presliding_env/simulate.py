"""Whole closed-loop episodes in numba: one (``simulate``) and a batch (``simulate_batch``).

Both loop over :func:`presliding_env.loop.closed_loop_step` — the same kernel the
environments call — and record one row per control step in the format of :mod:`presliding_env.record`.
"""

from __future__ import annotations

import zlib
from typing import Any

import numpy as np
from numba import prange

from . import layout as L
from ._jit import kernel, parallel_kernel
from ._validate import check_range
from .control import Controller, make_controller, set_reference_ahead
from .friction import FrictionParams
from .loop import closed_loop_step
from .params import AxisParams, SensorParams, build_params, initial_state
from .record import N_REC, Trajectory, record_controller, record_plant
from .references import Reference


@kernel
def run_episode(s, p, x_ref, u_residual, noise, rec) -> None:
    """Run len(x_ref) control steps from state s (modified in place) into rec[n, N_REC]."""
    for k in range(x_ref.size):
        record_plant(s, rec, k, x_ref[k])
        set_reference_ahead(s, p, x_ref, k)
        u = closed_loop_step(s, p, x_ref[k], u_residual[k], noise[k])
        record_controller(s, rec, k, u)


@parallel_kernel
def run_episode_batch(states, params, x_ref, u_residual, noise, rec) -> None:
    """Batched :func:`run_episode` over rows (prange): states[b], params[b], x_ref[b], …"""
    for b in prange(states.shape[0]):
        run_episode(states[b], params[b], x_ref[b], u_residual[b], noise[b], rec[b])


def _residual_array(residual: Any, n: int) -> np.ndarray:
    if residual is None:
        return np.zeros(n)
    r = np.asarray(residual, dtype=np.float64)
    if r.shape != (n,):
        raise ValueError(f"residual_nm must have shape ({n},) (one torque per control step), got {r.shape}")
    if not np.all(np.isfinite(r)):
        raise ValueError("residual_nm contains NaN or infinite values; every torque must be finite")
    return r


def prepare(
    reference: Reference,
    controller: str | Controller | None = "p-pi",
    axis: AxisParams | None = None,
    friction: FrictionParams | str | dict[str, Any] | None = "2sep",
    sensors: SensorParams | None = None,
    initial_position_mm: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(state, params) arrays for an episode, checking the reference against the axis."""
    if not isinstance(reference, Reference):
        raise ValueError(
            f"reference must be a presliding_env.Reference (settling_move, paper_profile, ProfileBuilder), "
            f"got {type(reference).__name__}"
        )
    if axis is not None and not isinstance(axis, AxisParams):
        raise ValueError(f"axis must be an AxisParams or None (e.g. AxisParams(kind='rigid')), got {axis!r}")
    if sensors is not None and not isinstance(sensors, SensorParams):
        raise ValueError(f"sensors must be a SensorParams or None, got {sensors!r}")
    axis = axis or AxisParams()
    if abs(reference.dt - axis.control_period_s) > 1e-12:
        raise ValueError(
            f"reference.dt={reference.dt:g} s differs from axis.control_period_s={axis.control_period_s:g} s"
        )
    if not np.all(np.isfinite(reference.x_ref_mm)):
        raise ValueError("reference.x_ref_mm contains NaN or infinite values")
    p = build_params(axis, friction, sensors, make_controller(controller))
    lo, hi = axis.stroke_min_mm, axis.stroke_max_mm
    if initial_position_mm is None:
        if not lo <= reference.start_mm <= hi:
            raise ValueError(f"reference starts at {reference.start_mm:g} mm, outside the stroke [{lo:g}, {hi:g}] mm")
        x0 = reference.start_mm
    else:
        x0 = check_range("simulate", "initial_position_mm", initial_position_mm, lo, hi, unit="mm (the stroke)")
    return initial_state(p, x0), p


def simulate(
    reference: Reference,
    controller: str | Controller | None = "p-pi",
    axis: AxisParams | None = None,
    friction: FrictionParams | str | dict[str, Any] | None = "2sep",
    sensors: SensorParams | None = None,
    residual_nm: Any = None,
    seed: int | np.random.Generator | None = None,
    initial_position_mm: float | None = None,
) -> Trajectory:
    """Simulate a closed-loop episode entirely in numba.

    Parameters
    ----------
    reference : Reference from :mod:`presliding_env.references`.
    controller : "p-pi", "pi-pi", "p-pi-fffo", "p-pi-fffo-ag", "none" or a Controller instance.
    axis, friction, sensors : plant, friction model (name, params or dict) and sensor options.
    residual_nm : optional torque added to the controller output, one value per step [Nm].
    seed : seeds the encoder-noise stream (used only when ``sensors.noise_std_mm > 0``).
    """
    s, p = prepare(reference, controller, axis, friction, sensors, initial_position_mm)
    n = reference.n_steps
    rng = np.random.default_rng(seed)
    noise = rng.standard_normal(n) if p[L.NOISE_STD] > 0 else np.zeros(n)
    rec = np.empty((n, N_REC))
    run_episode(s, p, reference.x_ref_mm, _residual_array(residual_nm, n), noise, rec)
    return Trajectory(rec, reference, p, s)


NOISE_STREAM = 5  # the seed sequence [5, seed, crc32(key)] draws one episode's encoder noise


def episode_noise(seed: int, key: str, n_steps: int) -> np.ndarray:
    """One episode's standard-normal encoder-noise samples, from its own stream: a function of
    ``seed`` and the episode's ``key`` (a benchmark scenario's name) alone, so an episode sees
    the same noise in any batch, and the first samples of a longer draw are the samples of a
    shorter one."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed={seed!r} must be a whole number >= 0")
    return np.random.default_rng([NOISE_STREAM, int(seed), zlib.crc32(str(key).encode())]).standard_normal(n_steps)


def batch_noise(params: np.ndarray, lengths: list[int], seed: int | None, keys: list[str] | None = None) -> np.ndarray:
    """The encoder-noise samples of a batch as :func:`simulate_batch` draws them: row ``b`` holds
    :func:`episode_noise` of ``seed`` and ``keys[b]`` (default: the row number) over the episode's
    own ``lengths[b]`` steps, then zeros; rows whose episode has no noise are zero.  ``seed``
    None: a fresh seed, not reproducible."""
    nb = params.shape[0]
    if len(lengths) != nb or (keys is not None and len(keys) != nb):
        raise ValueError(f"batch_noise: {nb} episodes, {len(lengths)} lengths and {len(keys or [])} keys")
    root = int(np.random.SeedSequence().entropy) if seed is None else seed
    noise = np.zeros((nb, max(lengths)))
    for b, n in enumerate(lengths):
        if params[b, L.NOISE_STD] > 0:
            noise[b, :n] = episode_noise(root, keys[b] if keys is not None else str(b), n)
    return noise


def simulate_batch(
    references: list[Reference],
    controllers: list[Any] | Any = "p-pi",
    axes: list[AxisParams | None] | AxisParams | None = None,
    frictions: list[Any] | Any = "2sep",
    sensors: list[SensorParams | None] | SensorParams | None = None,
    seed: int | None = None,
    residuals_nm: list[Any] | None = None,
    noise_keys: list[str] | None = None,
) -> list[Trajectory]:
    """Simulate many episodes in parallel (numba prange over rows).

    Every argument may be a single value (shared) or a list with one entry per episode; the
    references are padded to the longest by holding their last value (padding is dropped
    from the returned trajectories).  ``residuals_nm``: one torque array per episode (its
    reference's length), added to the controller output as in :func:`simulate`.

    Encoder noise: each episode draws its own stream from ``seed`` and its entry of
    ``noise_keys`` (default: its row number; the benchmark passes the scenarios' names), so
    an episode's noise does not depend on the other episodes of the batch (:func:`batch_noise`).
    """
    if not isinstance(references, (list, tuple)):
        raise ValueError(f"simulate_batch: references must be a list of Reference, got {type(references).__name__}")
    references = list(references)
    nb = len(references)
    if nb == 0:
        raise ValueError("simulate_batch: references is empty; pass at least one Reference")
    if noise_keys is not None and len(noise_keys) != nb:
        raise ValueError(f"noise_keys has {len(noise_keys)} entries for {nb} references")

    def per(x: Any) -> list[Any]:
        if isinstance(x, list):
            if len(x) != nb:
                raise ValueError(f"got {len(x)} entries for {nb} references")
            return x
        return [x] * nb

    ctrl, ax, fr, se = per(controllers), per(axes), per(frictions), per(sensors)
    n_max = max(r.n_steps for r in references)
    states = np.empty((nb, L.N_STATE))
    params = np.empty((nb, L.N_PARAMS))
    x_ref = np.empty((nb, n_max))
    for b, ref in enumerate(references):
        states[b], params[b] = prepare(ref, ctrl[b], ax[b], fr[b], se[b])
        x_ref[b, : ref.n_steps] = ref.x_ref_mm
        x_ref[b, ref.n_steps :] = ref.x_ref_mm[-1]
    noise = batch_noise(params, [r.n_steps for r in references], seed, noise_keys)
    residual = np.zeros((nb, n_max))
    if residuals_nm is not None:
        if len(residuals_nm) != nb:
            raise ValueError(f"residuals_nm has {len(residuals_nm)} entries for {nb} references")
        for b, ref in enumerate(references):
            residual[b, : ref.n_steps] = _residual_array(residuals_nm[b], ref.n_steps)
    rec = np.empty((nb, n_max, N_REC))
    run_episode_batch(states, params, x_ref, residual, noise, rec)
    return [Trajectory(rec[b, : ref.n_steps], ref, params[b], states[b]) for b, ref in enumerate(references)]
