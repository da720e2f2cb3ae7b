"""Identification from a drive's logs: the rigid-body part of the axis (inertia, viscous
damping, Coulomb level) from time, motor torque and encoder position.

A log is what a drive records every sample: ``t_s`` [s], ``torque_nm`` (the torque reference
applied over the sample) and ``position_mm`` (the encoder, table-equivalent mm).  Velocity and
acceleration come from the encoder by a Savitzky–Golay filter (scipy); the torque balance of
the sliding samples, u = m·a + c·v + Fc·sgn(v), is solved by linear least squares with the
parameters' standard errors from the residual.  Samples below ``min_speed_mm_s`` are left out:
there the Stribeck rise and presliding hold the force off the Coulomb level.

:func:`tracking_experiment` runs the experiment on the simulator: a low-gain P-PI tracking a
slow back-and-forth reference (the paper's first identification experiment), logging what a
drive logs, quantization and noise included, so the pipeline can be checked end to end.
Requires scipy (``pip install presliding-env[analysis]``).
"""

from __future__ import annotations

import csv
import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ._validate import check_range
from .params import AxisParams, SensorParams
from .references import ProfileBuilder

LOG_COLUMNS = ("t_s", "torque_nm", "position_mm")
MIN_SAMPLES = 200


@dataclass(frozen=True)
class AxisLog:
    """A drive log: uniformly sampled time [s], torque reference [Nm], encoder position [mm]."""

    t_s: np.ndarray
    torque_nm: np.ndarray
    position_mm: np.ndarray

    def __post_init__(self) -> None:
        arrays = {}
        for name in LOG_COLUMNS:
            a = np.asarray(getattr(self, name), dtype=np.float64).reshape(-1)
            if not np.all(np.isfinite(a)):
                raise ValueError(
                    f"AxisLog.{name} contains NaN or infinite values (row {int(np.argmin(np.isfinite(a)))})"
                )
            arrays[name] = a
        n = {a.size for a in arrays.values()}
        if len(n) != 1:
            raise ValueError(f"AxisLog columns differ in length: { ({k: v.size for k, v in arrays.items()}) }")
        if arrays["t_s"].size < MIN_SAMPLES:
            raise ValueError(f"AxisLog has {arrays['t_s'].size} samples; at least {MIN_SAMPLES} are needed")
        dt = np.diff(arrays["t_s"])
        if np.any(dt <= 0.0) or np.ptp(dt) > 1e-6 * np.median(dt):
            raise ValueError(
                "AxisLog.t_s must be uniformly sampled and increasing (a drive's sample clock); "
                f"steps range {dt.min():g} to {dt.max():g} s"
            )
        for name, a in arrays.items():
            object.__setattr__(self, name, a)

    @property
    def dt(self) -> float:
        return float(np.median(np.diff(self.t_s)))


def log_of(trajectory: Any) -> AxisLog:
    """The log a drive records of any simulated run (:class:`presliding_env.Trajectory` from
    ``simulate``, an env's ``trajectory``): time, applied torque and the encoder reading, with
    the run's quantization and noise.  Every experiment below records through it."""
    return AxisLog(trajectory.t, trajectory.torque_nm, trajectory.x_meas_mm)


def load_log(path: str | Path) -> AxisLog:
    """An :class:`AxisLog` from a CSV with a header naming ``t_s, torque_nm, position_mm`` (other
    columns ignored) or an ``.npz`` with those arrays."""
    path = Path(path)
    if path.suffix == ".npz":
        with np.load(path, allow_pickle=False) as z:
            missing = [c for c in LOG_COLUMNS if c not in z.files]
            if missing:
                raise ValueError(f"{path}: missing arrays {missing}; a log needs {', '.join(LOG_COLUMNS)}")
            return AxisLog(*(z[c] for c in LOG_COLUMNS))
    with path.open(newline="") as f:
        reader = csv.DictReader(f)
        header = reader.fieldnames or []
        missing = [c for c in LOG_COLUMNS if c not in header]
        if missing:
            raise ValueError(
                f"{path}: missing columns {missing}; a log needs {', '.join(LOG_COLUMNS)} (units in the names)"
            )
        rows = list(reader)
    try:
        cols = [np.array([float(r[c]) for r in rows]) for c in LOG_COLUMNS]
    except ValueError as exc:
        raise ValueError(f"{path}: a value is not a number ({exc})") from None
    return AxisLog(*cols)


@dataclass(frozen=True)
class RigidFit:
    """Identified rigid-body parameters, their standard errors and the fit's residual."""

    inertia: float  # m [Nm·s²/mm] (motor-torque equivalent)
    viscous: float  # c [Nm·s/mm]
    coulomb_nm: float  # Fc [Nm]
    inertia_se: float
    viscous_se: float
    coulomb_se: float
    residual_rms_nm: float
    samples: int

    def to_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in asdict(self).items()}

    def fffo_nominal(self) -> dict[str, Any]:
        """Keyword arguments of :class:`~presliding_env.PPIFFFO` for this identified plant (the
        2SEP shape parameters keep their defaults; ``fs_nm`` at least ``fc_nm``)."""
        from .control import PPIFFFO

        nominal = PPIFFFO().nominal
        fc = max(self.coulomb_nm, 1e-6)
        return {
            "nominal_inertia": self.inertia,
            "nominal_viscous": max(self.viscous, 0.0),
            "nominal": nominal.replace(fc_nm=fc, fs_nm=max(nominal.fs_nm, fc)),
        }


def identify_rigid(log: AxisLog, min_speed_mm_s: float = 20.0, window_s: float = 0.01) -> RigidFit:
    """Least-squares fit of u = m·a + c·v + Fc·sgn(v) over the samples faster than
    ``min_speed_mm_s``; v and a from a Savitzky–Golay filter of the encoder over ``window_s``."""
    from scipy.signal import savgol_filter

    min_speed = check_range("identify_rigid", "min_speed_mm_s", min_speed_mm_s, 0.0, 1e4, low_open=True, unit="mm/s")
    dt = log.dt
    window = check_range("identify_rigid", "window_s", window_s, 5 * dt, 1.0, unit="s")
    n_win = max(5, int(round(window / dt)) | 1)
    v = savgol_filter(log.position_mm, n_win, 3, deriv=1, delta=dt)
    a = savgol_filter(log.position_mm, n_win, 3, deriv=2, delta=dt)
    # the torque of sample k acts over [t_k, t_k+1): compare it with the motion half a sample later
    u = 0.5 * (log.torque_nm[:-1] + log.torque_nm[1:])
    v_mid, a_mid = 0.5 * (v[:-1] + v[1:]), 0.5 * (a[:-1] + a[1:])
    keep = np.abs(v_mid) > min_speed
    keep[:n_win] = keep[-n_win:] = False  # the filter's edges
    if keep.sum() < 50:
        raise ValueError(
            f"identify_rigid: only {int(keep.sum())} samples move faster than {min_speed:g} mm/s; "
            "the log needs sliding motion in both directions"
        )
    x = np.column_stack([a_mid[keep], v_mid[keep], np.sign(v_mid[keep])])
    y = u[keep]
    coef, *_ = np.linalg.lstsq(x, y, rcond=None)
    resid = y - x @ coef
    dof = max(1, y.size - 3)
    sigma2 = float(resid @ resid) / dof
    cov = sigma2 * np.linalg.inv(x.T @ x)
    se = np.sqrt(np.diag(cov))
    return RigidFit(
        inertia=float(coef[0]), viscous=float(coef[1]), coulomb_nm=float(coef[2]),
        inertia_se=float(se[0]), viscous_se=float(se[1]), coulomb_se=float(se[2]),
        residual_rms_nm=math.sqrt(sigma2), samples=int(y.size),
    )  # fmt: skip


def tracking_reference(
    amplitude_mm: float = 20.0, speeds_mm_s: tuple[float, ...] = (50.0, 100.0, 200.0), start_mm: float = 200.0
):
    """Back-and-forth moves of ``amplitude_mm`` at each speed (a slow, low-gain tracking task)."""
    b = ProfileBuilder(start_mm).hold(0.05)
    for speed in speeds_mm_s:
        b.move_to(start_mm + amplitude_mm, speed).hold(0.02).move_to(start_mm, speed).hold(0.02)
    return b.hold(0.05).build()


def tracking_experiment(
    axis: AxisParams | None = None,
    friction: Any = "2sep",
    sensors: SensorParams | None = None,
    seed: int = 0,
    reference: Any = None,
) -> AxisLog:
    """The identification experiment run on the simulator: a low-gain P-PI (Kp 0.005, Ki 0.05,
    P 50) tracking :func:`tracking_reference`; returns the log a drive would record."""
    from .control import PPI
    from .simulate import simulate

    ref = reference if reference is not None else tracking_reference()
    tr = simulate(ref, PPI(kp=0.005, ki=0.05, p=50.0), axis=axis, friction=friction, sensors=sensors, seed=seed)
    return log_of(tr)


def write_log(log: AxisLog, path: str | Path) -> Path:
    """Write ``log`` as CSV (``.csv``) or npz (``.npz``) in the documented columns."""
    path = Path(path)
    if path.suffix == ".npz":
        np.savez(path, **{c: getattr(log, c) for c in LOG_COLUMNS})
        return path
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(LOG_COLUMNS)
        w.writerows(zip(*(getattr(log, c) for c in LOG_COLUMNS), strict=True))
    return path


# ---------------------------------------------------------------------------------------
# Backlash and presliding stiffness: a torque staircase at rest, fitted by simulation

STAIRCASE_LEVELS = (0.3, 0.6)  # torque levels of the staircase, in units of the Coulomb level
CONTACT_STARTS = ((0.01, 10.0), (0.03, 10.0), (0.01, 40.0), (0.03, 40.0))  # (backlash mm, k Nm/mm) starts


def staircase_torque(coulomb_nm: float, levels: tuple[float, ...] = STAIRCASE_LEVELS, hold_s: float = 0.04,
                     cycles: int = 3, dt: float = 5e-4) -> np.ndarray:  # fmt: skip
    """Open-loop torque steps at rest, below breakaway: 0, +l·Fc for each level, 0, −l·Fc …, 0,
    ``cycles`` times, each held ``hold_s``.  The motor crosses the backlash at every sign change
    and presses the nut, whose table then moves in presliding only."""
    fc = check_range("staircase_torque", "coulomb_nm", coulomb_nm, 0.0, 1.9, low_open=True, unit="Nm")
    if not levels or not all(0.0 < lv < 1.0 for lv in levels):
        raise ValueError(f"staircase_torque: levels={levels!r} must be fractions of the Coulomb level in (0, 1)")
    n = max(1, int(round(hold_s / dt)))
    steps = [np.zeros(n)]
    for _ in range(int(cycles)):
        for sign in (1.0, -1.0):
            steps += [np.full(n, sign * lv * fc) for lv in levels] + [np.zeros(n)]
    return np.concatenate(steps)


def _run_torque(torque_nm: np.ndarray, axis: AxisParams, friction: Any, sensors: SensorParams, seed: int,
                start_mm: float) -> Any:  # fmt: skip
    from .simulate import simulate

    ref = ProfileBuilder(start_mm, axis.control_period_s).hold((torque_nm.size - 1) * axis.control_period_s).build()
    u = np.zeros(ref.n_steps)
    u[: min(ref.n_steps, torque_nm.size)] = torque_nm[: ref.n_steps]
    return simulate(ref, "none", axis, friction, sensors, residual_nm=u, seed=seed)


def backlash_experiment(
    axis: AxisParams | None = None,
    friction: Any = "2sep",
    sensors: SensorParams | None = None,
    seed: int = 0,
    coulomb_nm: float = 0.05,
    start_mm: float = 200.0,
) -> AxisLog:
    """The torque staircase (:func:`staircase_torque` at ``coulomb_nm``, e.g. the rigid fit's
    level) run on the simulator at rest; returns the log a drive would record."""
    axis = axis or AxisParams()
    torque = staircase_torque(coulomb_nm, dt=axis.control_period_s)
    tr = _run_torque(torque, axis, friction, sensors or SensorParams(), seed, start_mm)
    return log_of(tr)


@dataclass(frozen=True)
class ContactFit:
    """Backlash and the initial presliding stiffness found from a staircase log, with standard errors."""

    backlash_mm: float
    k_nm_mm: float
    backlash_se: float
    k_se: float
    residual_rms_mm: float
    shape_field: str = ""  # the model's presliding shape parameter fitted too ("" = none)
    shape: float = math.nan
    shape_se: float = math.nan

    def to_dict(self) -> dict[str, Any]:
        return {k: (v if isinstance(v, str) else float(v)) for k, v in asdict(self).items()}


def _fit_errors(fit: Any) -> tuple[float, np.ndarray]:
    """RMS residual and the parameters' standard errors of a scipy ``least_squares`` result,
    from the Jacobian with independent residuals assumed (a lower bound for correlated ones)."""
    sigma2 = float(fit.fun @ fit.fun) / max(1, fit.fun.size - fit.x.size)
    try:
        se = np.sqrt(np.abs(np.diag(sigma2 * np.linalg.inv(fit.jac.T @ fit.jac))))
    except np.linalg.LinAlgError:
        se = np.full(fit.x.size, np.inf)
    return math.sqrt(sigma2), se


SHAPE_FIELDS = {"2sep": "b_nm_mm", "lugre": "sigma1_nm_s_mm", "elastoplastic": "sigma1_nm_s_mm"}
"""The presliding shape parameter the staircase also fits, per model (2SEP's force lag, the
bristle damping); GMS and Dahl keep their shape at the defaults."""


def identify_contact(
    log: AxisLog, rigid: RigidFit, model: str = "2sep", bearing_friction_nm: float = 0.005
) -> ContactFit:
    """Fit backlash and the initial presliding stiffness k (``FrictionParams.presliding_stiffness``
    of ``model``: 2SEP k, LuGre / elasto-plastic σ0, Dahl σ, GMS Σ α_i·Fc/b_i) to a staircase log
    by simulation (scipy ``least_squares`` with bounds): the model is the default two-mass axis
    with the rigid fit's inertia and viscous damping (split between motor and table as on the
    default axis), the table's Coulomb level = the fit's minus ``bearing_friction_nm``, the
    model's other parameters at their defaults (force levels scaled to that Coulomb level); the
    simulated encoder (unquantized) is compared with the logged one, from
    the starts ``CONTACT_STARTS``, the best kept, then with the model's shape parameter
    (``SHAPE_FIELDS``) fitted too from there.  The standard errors come from the Jacobian with
    independent residuals assumed: a lower bound (quantization errors are correlated)."""
    from scipy.optimize import least_squares

    from .friction import make_friction

    start = float(log.position_mm[0])
    identified_plant(rigid, ContactFit(0.02, 1.0, 0.0, 0.0, 0.0), model, bearing_friction_nm)  # checks the inputs
    x_meas = log.position_mm - start
    quiet = SensorParams(quantize=False)

    shape_field = SHAPE_FIELDS.get(model, "")

    def simulated(theta: np.ndarray) -> np.ndarray:
        with_shape = theta.size > 2
        shape = float(theta[2]) if with_shape else math.nan
        trial = ContactFit(float(theta[0]), float(theta[1]), 0.0, 0.0, 0.0, shape_field if with_shape else "", shape)
        axis, friction = identified_plant(rigid, trial, model, bearing_friction_nm)
        tr = _run_torque(log.torque_nm, axis, friction, quiet, 0, 200.0)
        return tr.x_meas_mm[: x_meas.size] - 200.0

    def residual(theta: np.ndarray) -> np.ndarray:
        return (simulated(np.asarray(theta)) - x_meas) * 1e3  # µm

    fit = None
    for x0 in CONTACT_STARTS:  # a few starts: the staircase's cost has local minima
        trial = least_squares(residual, x0=x0, bounds=([0.0, 0.5], [0.2, 2000.0]), x_scale=[0.01, 10.0],
                              diff_step=[1e-3, 1e-3])  # fmt: skip
        if fit is None or trial.cost < fit.cost:
            fit = trial
    if shape_field:
        d = float(getattr(make_friction(model), shape_field))
        fit = least_squares(residual, x0=[*fit.x, d], bounds=([0.0, 0.5, d / 50], [0.2, 2000.0, d * 50]),
                            x_scale=[0.01, 10.0, d], diff_step=[1e-3, 1e-3, 1e-3])  # fmt: skip
    n_par = fit.x.size
    rms, se = _fit_errors(fit)
    return ContactFit(
        backlash_mm=float(fit.x[0]), k_nm_mm=float(fit.x[1]), backlash_se=float(se[0]), k_se=float(se[1]),
        residual_rms_mm=rms * 1e-3, shape_field=shape_field if n_par > 2 else "",
        shape=float(fit.x[2]) if n_par > 2 else math.nan, shape_se=float(se[2]) if n_par > 2 else math.nan,
    )  # fmt: skip


def identified_plant(
    rigid: RigidFit,
    contact: ContactFit,
    model: str = "2sep",
    bearing_friction_nm: float = 0.005,
    nut: NutFit | None = None,
    stribeck: StribeckFit | None = None,
) -> tuple[AxisParams, Any]:
    """The simulator's plant from the fits: the default two-mass axis with the identified
    inertia and viscous damping (split between motor and table as on the default axis), backlash
    and bearing friction; the friction ``model`` at the identified Coulomb level (less the
    bearings') with its initial presliding stiffness at the identified k, other parameters at
    their defaults; with ``nut``, its screw stiffness, damping and inertia split; with
    ``stribeck``, its Fs and Vs.
    ``simulate(ref, ctrl, *identified_plant(...))`` re-simulates the axis."""
    from .friction import make_friction

    base = AxisParams()
    share = base.motor_inertia / base.total_inertia
    vshare = base.motor_viscous / base.total_viscous
    fc_table = rigid.coulomb_nm - bearing_friction_nm
    if fc_table <= 0.0:
        raise ValueError(
            f"identified_plant: the rigid fit's Coulomb level {rigid.coulomb_nm:g} Nm leaves no table friction"
        )
    nominal = make_friction(model)
    if nominal.presliding_stiffness <= 0.0 or nominal.coulomb_nm <= 0.0:
        raise ValueError(f"identified_plant: model={model!r} has no presliding regime; choose 2sep, lugre, gms, dahl "
                         "or elastoplastic")  # fmt: skip
    friction = nominal.scaled(force_scale=fc_table / nominal.coulomb_nm)
    friction = friction.scaled(stiffness_scale=contact.k_nm_mm / friction.presliding_stiffness)
    if contact.shape_field:
        friction = friction.replace(**{contact.shape_field: contact.shape})
    if stribeck is not None:
        friction = friction.replace(fs_nm=stribeck.fs_nm, vs_mm_s=stribeck.vs_mm_s)
    viscous = max(rigid.viscous, 0.0)
    axis = AxisParams(
        motor_inertia=rigid.inertia * share, table_inertia=rigid.inertia * (1 - share),
        motor_viscous=viscous * vshare, table_viscous=viscous * (1 - vshare),
        backlash_mm=contact.backlash_mm, bearing_friction_nm=bearing_friction_nm,
    )  # fmt: skip
    if nut is not None:
        motor = rigid.inertia * nut.motor_share
        axis = replace(axis, screw_stiffness_nm_mm=nut.screw_stiffness_nm_mm, screw_damping=nut.screw_damping,
                       motor_inertia=motor, table_inertia=rigid.inertia - motor)  # fmt: skip
    return axis, friction


# ---------------------------------------------------------------------------------------
# The nut: screw stiffness and damping from a multisine torque excitation


def multisine(n: int, dt: float, level_nm: float, f_lo_hz: float = 10.0, f_hi_hz: float = 950.0,
              period_s: float = 0.5, seed: int = 0) -> np.ndarray:  # fmt: skip
    """A multisine torque [Nm]: every multiple of 1/period_s in [f_lo_hz, f_hi_hz] with a random
    phase (Schroeder-like crest by chance), scaled to peak ``level_nm``."""
    level = check_range("multisine", "level_nm", level_nm, 0.0, 1.9, low_open=True, unit="Nm")
    t = np.arange(int(n)) * dt
    freqs = np.arange(np.ceil(f_lo_hz * period_s), np.floor(f_hi_hz * period_s) + 1) / period_s
    if freqs.size == 0:
        raise ValueError(f"multisine: no frequency of the 1/{period_s:g} s grid in [{f_lo_hz:g}, {f_hi_hz:g}] Hz")
    phases = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, freqs.size)
    u = np.zeros(t.size)
    for f, ph in zip(freqs, phases, strict=True):
        u += np.sin(2.0 * np.pi * f * t + ph)
    return level * u / np.max(np.abs(u))


def excitation_experiment(
    axis: AxisParams | None = None,
    friction: Any = "2sep",
    sensors: SensorParams | None = None,
    seed: int = 0,
    level_nm: float = 0.03,
    speed_mm_s: float = 20.0,
    distance_mm: float = 30.0,
    start_mm: float = 100.0,
) -> AxisLog:
    """The paper's second experiment on the simulator: the low-gain P-PI of
    :func:`tracking_experiment` moving slowly (the nut pressed on one flank by the friction)
    with a multisine torque of peak ``level_nm`` added; returns the log (applied torque)."""
    from .control import PPI
    from .simulate import simulate

    axis = axis or AxisParams()
    ref = ProfileBuilder(start_mm, axis.control_period_s).move_to(start_mm + distance_mm, speed_mm_s).build()
    d = multisine(ref.n_steps, axis.control_period_s, level_nm, seed=seed)
    tr = simulate(ref, PPI(kp=0.005, ki=0.05, p=50.0), axis, friction, sensors, residual_nm=d, seed=seed)
    return log_of(tr)


def frequency_response(log: AxisLog, segment_s: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """H1 estimate of the frequency response from the logged torque to the encoder velocity
    [mm/s per Nm] (scipy ``csd``/``welch`` over ``segment_s`` segments): (frequencies Hz, G)."""
    from scipy import signal

    dt = log.dt
    v = np.gradient(log.position_mm, dt)
    n = max(16, int(round(segment_s / dt)))
    f, p_uv = signal.csd(log.torque_nm, v, fs=1.0 / dt, nperseg=n, detrend="linear")
    _, p_uu = signal.welch(log.torque_nm, fs=1.0 / dt, nperseg=n, detrend="linear")
    keep = f > 0
    return f[keep], p_uv[keep] / p_uu[keep]


@dataclass(frozen=True)
class NutFit:
    """Screw/nut stiffness and damping, and the motor's share of the inertia, found from an
    excitation log, with standard errors."""

    screw_stiffness_nm_mm: float
    screw_damping: float
    stiffness_se: float
    damping_se: float
    residual_rms_mm: float
    motor_share: float = 0.5
    motor_share_se: float = 0.0

    def to_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in asdict(self).items()}


NUT_STARTS = ((100.0, 3e-3), (300.0, 3e-3))  # (stiffness Nm/mm, damping Nm·s/mm) starts
HIGH_PASS_SAMPLES = 41  # the residual's moving average over this many samples is removed


def identify_nut(log: AxisLog, rigid: RigidFit, contact: ContactFit, model: str = "2sep") -> NutFit:
    """Fit the screw stiffness and damping and the motor's share of the inertia (the resonance
    and anti-resonance set both) to an excitation log by replaying its torque open
    loop on the identified plant (:func:`identified_plant`) and matching the encoder, high-passed
    (the open-loop replay drifts slowly; the nut shows at hundreds of Hz); scipy
    ``least_squares`` from ``NUT_STARTS``, the best kept."""
    from scipy.optimize import least_squares

    axis0, friction = identified_plant(rigid, contact, model)
    start = float(log.position_mm[0])
    quiet = SensorParams(quantize=False)
    kernel = np.ones(HIGH_PASS_SAMPLES) / HIGH_PASS_SAMPLES
    edge = HIGH_PASS_SAMPLES * 5

    total = axis0.total_inertia

    def residual(theta: np.ndarray) -> np.ndarray:
        motor = total * float(theta[2])
        axis = replace(axis0, screw_stiffness_nm_mm=float(theta[0]), screw_damping=float(theta[1]),
                       motor_inertia=motor, table_inertia=total - motor)  # fmt: skip
        tr = _run_torque(log.torque_nm, axis, friction, quiet, 0, start)
        e = tr.x_meas_mm[: log.position_mm.size] - log.position_mm
        e = e - np.convolve(e, kernel, mode="same")
        return e[edge:-edge] * 1e3  # µm

    share0 = axis0.motor_inertia / total
    fit = None
    for x0 in NUT_STARTS:
        trial = least_squares(residual, x0=[*x0, share0], bounds=([10.0, 1e-5, 0.05], [5000.0, 0.5, 0.95]),
                              x_scale=[100.0, 3e-3, 0.1])  # fmt: skip
        if fit is None or trial.cost < fit.cost:
            fit = trial
    rms, se = _fit_errors(fit)
    return NutFit(float(fit.x[0]), float(fit.x[1]), float(se[0]), float(se[1]), rms * 1e-3,
                  motor_share=float(fit.x[2]), motor_share_se=float(se[2]))  # fmt: skip


# ---------------------------------------------------------------------------------------
# The Stribeck curve: slow constant-speed moves under the paper's P-PI, fitted by simulation

STRIBECK_SPEEDS = (0.3, 0.6, 1.0, 2.0, 4.0, 8.0, 16.0, 40.0)  # [mm/s]
TORQUE_AVERAGE_S = 0.05  # the torque residual of the Stribeck fit is averaged over this window


def stribeck_reference(speeds_mm_s: tuple[float, ...] = STRIBECK_SPEEDS, start_mm: float = 200.0) -> Any:
    """Out-and-back moves at each speed (at least 0.5 mm, 0.4 s of motion), with 50 ms holds."""
    b = ProfileBuilder(start_mm).hold(0.05)
    for v in speeds_mm_s:
        dist = max(0.5, 0.4 * v)
        b.move_to(start_mm + dist, v).hold(0.05).move_to(start_mm, v).hold(0.05)
    return b.build()


def stribeck_experiment(
    axis: AxisParams | None = None, friction: Any = "2sep", sensors: SensorParams | None = None, seed: int = 0
) -> AxisLog:
    """The paper's P-PI (default gains) tracking :func:`stribeck_reference` on the simulator."""
    from .simulate import simulate

    tr = simulate(stribeck_reference(), "p-pi", axis, friction, sensors, seed=seed)
    return log_of(tr)


@dataclass(frozen=True)
class StribeckFit:
    """Static friction level Fs (the table's) and Stribeck velocity Vs, with standard errors."""

    fs_nm: float
    vs_mm_s: float
    fs_se: float
    vs_se: float
    residual_rms_nm: float

    def to_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in asdict(self).items()}


def identify_stribeck(
    log: AxisLog, rigid: RigidFit, contact: ContactFit, model: str = "2sep", nut: NutFit | None = None
) -> StribeckFit:
    """Fit the model's Fs and Vs to a :func:`stribeck_experiment` log (the same reference and
    gains run on the axis) by re-running the experiment on the identified plant and matching the
    torque averaged over ``TORQUE_AVERAGE_S`` (scipy ``least_squares`` with bounds).  At these
    speeds the friction under closed-loop ripple and the model's own lag is not the static curve
    S(v), so the curve is fitted through the model rather than read off the mean torques."""
    from scipy.optimize import least_squares

    from .simulate import simulate

    axis, friction0 = identified_plant(rigid, contact, model, nut=nut)
    if not hasattr(friction0, "vs_mm_s"):
        raise ValueError(f"identify_stribeck: model={model!r} has no Stribeck curve; choose 2sep, lugre, gms or "
                         "elastoplastic")  # fmt: skip
    ref = stribeck_reference(start_mm=float(log.position_mm[0]))
    n = min(ref.n_steps, log.torque_nm.size)
    w = max(1, int(round(TORQUE_AVERAGE_S / log.dt)))
    kernel = np.ones(w) / w
    logged = np.convolve(log.torque_nm[:n], kernel, mode="valid")[::w]
    fc = friction0.fc_nm

    def residual(theta: np.ndarray) -> np.ndarray:
        fr = replace(friction0, fs_nm=fc + float(theta[0]), vs_mm_s=float(theta[1]))
        tr = simulate(ref, "p-pi", axis, fr, SensorParams(quantize=False))
        return (np.convolve(tr.torque_nm[:n], kernel, mode="valid")[::w] - logged) * 1e3  # mNm

    fit = least_squares(residual, x0=[0.3 * fc, 2.0], bounds=([0.0, 0.05], [2.0 * fc, 50.0]), x_scale=[0.01, 1.0])
    rms, se = _fit_errors(fit)
    return StribeckFit(fc + float(fit.x[0]), float(fit.x[1]), float(se[0]), float(se[1]), rms * 1e-3)
