"""The limit: a privileged planner that knows the exact plant and the whole reference.

For every move of a reference, in order, :func:`plan_scenario` plans the motor torque from
the plant's exact state at the move's start (the drawn plant of ``robust``/``duty``, its
friction state, nut gap, friction map, encoder noise and computation delay included):

1. full torque toward the target until a switch instant t1 (a fraction of a period: the
   switching period gets the mean of the two torques), holding the axis' speed limit
   (``AxisParams.max_speed_mm_s``) once the motor reaches it;
2. full braking until the axis' momentum (motor + table) would change sign, and in that
   period the one torque that ends it at zero (found by bisection through the simulator);
3. a small holding torque (``HOLDS``) or none: friction holds the axis where it stopped.

t1 is found by bisection so that the motor comes to rest at an aim point; the aim is tried
at a few points across the band (``AIMS``: stopping past the target, still inside the band,
enters the band sooner) and the one that settles first on the simulator is kept.  Nothing
moves before a reference starts (rule 1 of the benchmark); with a computation delay the
plan starts one period later, since a command issued at the start acts one period later.

This is bang-bang minimum-time control tracked through the simulator itself, so its
settling times are what the torque limit allows given the reference: a move shorter than
about 19 mm cannot finish within its own ramp; longer moves arrive before the ramp ends.  A
plan that would hit an end stop is rejected.  Around the end of the braking, CMA-ES (the
``cmaes`` package, the ``limit`` extra) then improves the torques of the scored moves on the
simulator (:func:`_refine`): the nut's resonance and backlash make pure bang-bang ring.
It is *privileged* (it reads the plant state and the future reference) and never a
competitor; the benchmark uses it to normalise scores: (T_FFFO − T) / (T_FFFO − T_limit).
Any plan is an upper bound of the true minimum, so these are the limit as found.

The planned torques are replayed through :func:`presliding_env.simulate.simulate_batch` with
controller ``"none"`` (the residual is then the whole torque), so the scored trajectory is
the simulator's, bit for bit.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import layout as L
from ._jit import kernel
from .loop import closed_loop_step
from .metrics import BAND_MM, MIN_HOLD_S

AIMS = (0.0, 0.3, 0.6, 0.8, -0.3)  # aim points past the target, in bands (tried in this order)
HOLDS = (0.0, 0.02)  # holding torques [Nm] tried after the stop
BISECTIONS = 32  # of the switch instant (resolution 2^-40 of its bracket)
TORQUE_BISECTIONS = 40  # of the last braking period's torque
OVERRUN_BANDS = 0.9  # the plans stay this far inside rule 2 (no passing the target while the reference moves)
CHECK_S = 0.04  # the plan's settled stretch must hold this long (zero torque) on the simulator


@kernel
def _copy(dst, src) -> None:
    for i in range(src.size):
        dst[i] = src[i]


@kernel
def _momentum(s, p) -> float:
    return p[L.M_MOTOR] * s[L.V_M] + p[L.M_TABLE] * s[L.V_T]


@kernel
def bang_bang(s, p, x_ref, noise, k0: int, t1: float, d: float, u_hold: float, n: int, u_out, x_out, work) -> None:
    """n periods from state s (modified): k0 periods of zero torque; drive toward the target
    for t1 periods at full torque d·U_MAX, or at the torque that holds the axis' speed limit
    once the motor reaches it; full braking until the momentum would change sign, the torque
    that ends that period at zero momentum, then −d·u_hold (holding the motor on the braking
    flank of the nut, below the table's breakaway).  u_out[k]: applied torque; x_out[k]: encoder."""
    u_max, v_cap, ts = p[L.U_MAX], p[L.V_MAX], p[L.TS]
    m = p[L.M_MOTOR] + p[L.M_TABLE]
    phase = 0
    v_prev, u_prev = s[L.V_M], 0.0
    for k in range(n):
        j = k - k0
        u = -d * u_hold if phase == 2 else 0.0
        if j >= 0 and phase == 0:
            v = s[L.V_M]
            f_est = u_prev - m * (v - v_prev) / ts if j > 0 else 0.0  # the load of the last period
            drive = d * u_max
            if d * (v + (drive - f_est) * ts / m) > v_cap:  # at the speed limit: hold it
                drive = min(u_max, max(-u_max, f_est + m * (d * v_cap - v) / ts))
            if j + 1.0 <= t1:
                u = drive
            else:
                f = max(0.0, t1 - j)
                u = f * drive - (1.0 - f) * d * u_max
                phase = 1
            v_prev = v
        elif j >= 0 and phase == 1:
            _copy(work, s)
            closed_loop_step(work, p, x_ref[k], -d * u_max, noise[k])
            if d * _momentum(work, p) > 0.0:
                u = -d * u_max
            else:
                lo, hi = -u_max, u_max  # d·momentum after the period rises with w
                for _ in range(TORQUE_BISECTIONS):
                    w = 0.5 * (lo + hi)
                    _copy(work, s)
                    closed_loop_step(work, p, x_ref[k], d * w, noise[k])
                    if d * _momentum(work, p) > 0.0:
                        hi = w
                    else:
                        lo = w
                u = d * lo
                phase = 2
        closed_loop_step(s, p, x_ref[k], u, noise[k])
        u_prev = u
        u_out[k] = u
        x_out[k] = s[L.X_MEAS]


@kernel
def _final_position(s0, p, x_ref, noise, k0, t1, d, u_hold, n, u_out, x_out, trial, work) -> float:
    _copy(trial, s0)
    bang_bang(trial, p, x_ref, noise, k0, t1, d, u_hold, n, u_out, x_out, work)
    if trial[L.END_STOP] > s0[L.END_STOP]:
        return s0[L.X_M] + d * 1e9  # a plan that hits an end stop counts as too far
    return trial[L.X_M]


@kernel
def _settle_samples(x_ref, x_out, n: int, k_end: int, hold: int, target: float, d: float) -> int:
    """Periods from k_end until the encoder stays in the band to n (a large number if it does
    not stay for ``hold`` periods at the end, or passes the target by more than
    ``OVERRUN_BANDS`` of the band before k_end: rule 2 of the benchmark)."""
    for k in range(min(k_end, n)):
        if d * (x_out[k] - target) > OVERRUN_BANDS * BAND_MM:
            return 1 << 30
    last = -1
    for k in range(k_end, n):
        if abs(x_ref[k] - x_out[k]) > BAND_MM:
            last = k
    if n - 1 - last < hold:
        return 1 << 30
    return max(0, last + 1 - k_end)


@kernel
def plan_move(s0, p, x_ref, noise, k0, target, k_end, n, u_out, x_out, trial, work) -> int:
    """Plan one move from state s0 over x_ref[0:n] (the move starts at 0, its ramp ends at
    k_end); writes the best plan's torques to u_out[0:n]; returns its settling periods."""
    d = 1.0 if target > s0[L.X_M] else -1.0
    hold = int(math.ceil(MIN_HOLD_S / p[L.TS]))
    best, best_t1, best_hold = 1 << 31, -1.0, 0.0
    t_prev = -1.0
    for h in range(len(HOLDS)):
        u_hold = HOLDS[h]
        for a in range(len(AIMS)):
            aim = target + d * AIMS[a] * BAND_MM
            lo, hi, iters = 0.0, 1.0, BISECTIONS
            if t_prev > 0.0:  # the next aim is microns away: bracket near the last switch instant
                lo, hi, iters = max(0.0, t_prev - 0.25), t_prev + 0.25, BISECTIONS - 8
                f_lo = _final_position(s0, p, x_ref, noise, k0, lo, d, u_hold, n, u_out, x_out, trial, work)
                f_hi = _final_position(s0, p, x_ref, noise, k0, hi, d, u_hold, n, u_out, x_out, trial, work)
                if not (d * (f_lo - aim) < 0.0 <= d * (f_hi - aim)):
                    lo, hi, iters = 0.0, 1.0, BISECTIONS
            if iters == BISECTIONS:
                while (
                    d * (_final_position(s0, p, x_ref, noise, k0, hi, d, u_hold, n, u_out, x_out, trial, work) - aim)
                    < 0.0
                ):
                    lo = hi
                    hi *= 2.0
                    if hi > n:
                        break
            for _ in range(iters):
                mid = 0.5 * (lo + hi)
                if (
                    d * (_final_position(s0, p, x_ref, noise, k0, mid, d, u_hold, n, u_out, x_out, trial, work) - aim)
                    < 0.0
                ):
                    lo = mid
                else:
                    hi = mid
            t1 = lo if lo > 0.0 else hi
            t_prev = t1
            _final_position(s0, p, x_ref, noise, k0, t1, d, u_hold, n, u_out, x_out, trial, work)
            k = _settle_samples(x_ref, x_out, n, k_end, hold, target, d)
            if k < best:
                best, best_t1, best_hold = k, t1, u_hold
    _final_position(s0, p, x_ref, noise, k0, best_t1, d, best_hold, n, u_out, x_out, trial, work)
    return best


@kernel
def rollout(s, p, x_ref, noise, u, x_out) -> None:
    """len(u) periods of applied torque u from state s (modified); x_out[k]: encoder."""
    for k in range(u.size):
        closed_loop_step(s, p, x_ref[k], u[k], noise[k])
        x_out[k] = s[L.X_MEAS]


def _last_out(x_ref: np.ndarray, x: np.ndarray) -> int:
    out = np.nonzero(np.abs(x_ref - x) > BAND_MM)[0]
    return int(out[-1]) if out.size else -1


def _refine(st, p, x_ref, noise, seg, k_end, k0, target: float, generations: int, seed: int) -> None:
    """Improve the plan ``seg`` (applied torques from the move's start, in place) around the
    end of its braking with CMA-ES (the ``cmaes`` package) on the simulator; the objective is
    the settling periods, ties broken by the mean excursion beyond half the band."""
    from cmaes import CMA

    n = seg.size
    nz = np.nonzero(seg)[0]
    if nz.size == 0:
        return
    u_max = p[L.U_MAX]
    d = 1.0 if target > st[L.X_M] else -1.0
    hold = int(math.ceil(MIN_HOLD_S / p[L.TS]))
    kb = int(nz[-1])  # the braking's last period
    ks = int(np.nonzero(seg[k0:] * seg[k0] <= 0.0)[0][0]) + k0 if np.any(seg[k0:] * seg[k0] <= 0.0) else kb
    if kb - k0 <= REFINE_WHOLE:
        idx = np.arange(k0, min(n - hold, kb + REFINE_AFTER))
    else:  # the switch to braking and the braking's end
        idx = np.unique(
            np.r_[np.arange(ks - 3, ks + 3), np.arange(kb - REFINE_BEFORE, min(n - hold, kb + REFINE_AFTER))]
        )
    idx = idx[idx >= k0]
    if idx.size == 0:
        return
    w0, w1 = int(idx[0]), int(idx[-1]) + 1
    idx = idx - w0
    s_w = st.copy()
    x_pre = np.empty(w0)
    rollout(s_w, p, x_ref[:w0], noise[:w0], seg[:w0], x_pre)
    fixed_last = _last_out(x_ref[k_end:w0], x_pre[k_end:]) + k_end if w0 > k_end else -1
    xr, nw, tail = x_ref[w0:n], noise[w0:n], seg[w0:n].copy()
    x_buf, s_buf = np.empty(n - w0), np.empty_like(st)
    lo_eval = max(0, k_end - w0)

    def cost(v: np.ndarray) -> float:
        tail[idx] = v
        s_buf[:] = s_w
        rollout(s_buf, p, xr, nw, tail, x_buf)
        if lo_eval > 0 and np.max(d * (x_buf[:lo_eval] - target)) > OVERRUN_BANDS * BAND_MM:
            return 1e6
        last = _last_out(xr, x_buf)
        if last >= 0 and x_buf.size - 1 - last < hold:
            return 1e6
        k = max(fixed_last, last + w0 if last >= 0 else -1) + 1 - k_end
        excess = np.mean(np.maximum(0.0, np.abs(xr[lo_eval:] - x_buf[lo_eval:]) - 0.5 * BAND_MM)) / BAND_MM
        return max(0, k) + float(excess)

    x0 = seg[w0:w1][idx].copy()
    best_f, best_v = cost(x0), x0
    bounds = np.array([[-u_max, u_max]] * idx.size)
    for r, sigma in enumerate(SIGMAS):  # independent restarts from the bang-bang plan
        if best_f < 1.0:
            break
        opt = CMA(mean=np.clip(x0, -0.99 * u_max, 0.99 * u_max), sigma=sigma * u_max, bounds=bounds,
                  seed=seed + r, population_size=max(REFINE_POPULATION, 4 + int(3 * math.log(idx.size))))  # fmt: skip
        stale = 0
        for _ in range(generations):
            told = []
            improved = False
            for _ in range(opt.population_size):
                v = opt.ask()
                f = cost(v)
                told.append((v, f))
                if f < best_f - 1e-12:
                    best_f, best_v, improved = f, v.copy(), True
            opt.tell(told)
            stale = 0 if improved else stale + 1
            if stale >= REFINE_PATIENCE or best_f < 1.0:
                break
    seg[w0 + idx] = best_v


REFINE_BEFORE, REFINE_AFTER = 5, 7  # CMA-ES refines the periods around the braking end
SIGMAS = (0.05, 0.15, 0.4)  # CMA-ES initial steps of its restarts, in torque limits
REFINE_WHOLE = 24  # plans up to this many periods are refined whole
REFINE_POPULATION, REFINE_PATIENCE = 12, 40


def plan_scenario(
    scenario, noise: np.ndarray, refine: bool = True, generations: int = 200, seed: int = 0
) -> np.ndarray:
    """The limit's torque commands for one :class:`presliding_env.benchmark.Scenario`, for
    controller ``"none"``; ``noise``: the encoder-noise samples its replay will draw
    (:func:`presliding_env.simulate.episode_noise`).  ``refine=False``: bang-bang only."""
    from .simulate import prepare

    ref = scenario.reference
    st, p = prepare(ref, "none", scenario.axis, scenario.friction, scenario.sensors)
    k0 = int(p[L.DELAY])
    p[L.DELAY] = 0.0  # planned as applied torque; the commands are shifted at the end
    x_ref, n_total = ref.x_ref_mm, ref.n_steps
    u = np.zeros(n_total)
    x_out, trial, work = np.empty(n_total), np.empty_like(st), np.empty_like(st)
    check = int(math.ceil(CHECK_S / p[L.TS]))
    k = 0
    for i, m in enumerate(ref.moves):
        rollout(st, p, x_ref[k : m.start_step], noise[k : m.start_step], u[k : m.start_step], x_out)
        k = a = m.start_step
        reach = 2.0 * math.sqrt(abs(m.target_mm - st[L.X_M]) * (p[L.M_MOTOR] + p[L.M_TABLE]) / p[L.U_MAX]) / p[L.TS]
        n = min(max(int(1.5 * reach) + k0 + check, m.end_step - a + check), m.hold_end_step - a, n_total - a)
        seg = u[a : a + n]
        settle = plan_move(st, p, x_ref[a:], noise[a:], k0, m.target_mm, m.end_step - a, n, seg, x_out, trial, work)
        if refine and i in ref.measured and settle > 0:
            _refine(st, p, x_ref[a : a + n], noise[a : a + n], seg, m.end_step - a, k0, m.target_mm, generations, seed)
    cmd = np.zeros(n_total)
    cmd[: n_total - k0] = u[k0:]  # a command acts k0 periods after it is issued
    return cmd


def limit_torques(scenarios, seed: int, refine: bool = True, n_workers: int = 1) -> list[np.ndarray]:
    """:func:`plan_scenario` for each scenario, with the noise its benchmark replay at ``seed``
    draws (its own stream: :func:`presliding_env.simulate.episode_noise` of its name);
    ``n_workers`` processes."""
    from .simulate import batch_noise, prepare

    params = np.array([prepare(sc.reference, "none", sc.axis, sc.friction, sc.sensors)[1] for sc in scenarios])
    lengths = [sc.reference.n_steps for sc in scenarios]
    noise = batch_noise(params, lengths, seed, [sc.name for sc in scenarios])
    jobs = [(sc, noise[b, :n], refine) for b, (sc, n) in enumerate(zip(scenarios, lengths, strict=True))]
    if n_workers <= 1:
        return [plan_scenario(*j) for j in jobs]
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(n_workers) as pool:
        return list(pool.map(_plan_job, jobs, chunksize=1))


def _plan_job(job):
    return plan_scenario(*job)


# ---------------------------------------------------------------------------------------
# Stored plans: the limit of the benchmark suites at seed 0, planned once and replayed

PLANS_FILE = Path(__file__).resolve().parent / "data" / "limit_plans.npz"


def plans_key(suite: str, seed: int, size: str, version: str) -> str:
    return f"v{version}/{suite}/{size}/seed{seed}"


def pack_plans(names: list[str], commands: list[np.ndarray]) -> dict[str, np.ndarray]:
    """Sparse form of a suite's plans: scenario names, and (index, torque) of every nonzero command."""
    idx = [np.nonzero(c)[0] for c in commands]
    return {
        "names": np.array(names),
        "lengths": np.array([c.size for c in commands], dtype=np.int64),
        "counts": np.array([i.size for i in idx], dtype=np.int64),
        "index": np.concatenate(idx).astype(np.int64),
        "torque": np.concatenate([c[i] for c, i in zip(commands, idx, strict=True)]),
    }


def unpack_plans(packed: dict[str, np.ndarray]) -> tuple[list[str], list[np.ndarray]]:
    out = []
    at = 0
    for n, c in zip(packed["lengths"], packed["counts"], strict=True):
        u = np.zeros(int(n))
        u[packed["index"][at : at + c]] = packed["torque"][at : at + c]
        out.append(u)
        at += int(c)
    return [str(x) for x in packed["names"]], out


def stored_plans(key: str, path: Path = PLANS_FILE) -> tuple[list[str], list[np.ndarray]] | None:
    """The stored plans under ``key`` (:func:`plans_key`), or None."""
    if not path.exists():
        return None
    with np.load(path) as z:
        fields = {k.split("|", 1)[1]: z[k] for k in z.files if k.split("|", 1)[0] == key}
    return unpack_plans(fields) if fields else None


def write_plans(entries: dict[str, tuple[list[str], list[np.ndarray]]], path: Path = PLANS_FILE) -> None:
    """Add or replace the plans under each key of ``entries`` in the store."""
    data: dict[str, np.ndarray] = {}
    if path.exists():
        with np.load(path) as z:
            data = {k: z[k] for k in z.files if k.split("|", 1)[0] not in entries}
    for key, (names, commands) in entries.items():
        for f, v in pack_plans(names, commands).items():
            data[f"{key}|{f}"] = v
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **data)


def suite_plans(suite: str | None, scenarios, seed: int, size: str) -> list[np.ndarray]:
    """The limit's commands for ``scenarios``: the stored plans when ``suite`` at ``seed`` and
    ``size`` is in the store with the same scenario names, planned here otherwise."""
    from .benchmark import SUITE_VERSION

    if suite is not None:
        stored = stored_plans(plans_key(suite, seed, size, SUITE_VERSION))
        if stored is not None and stored[0] == [sc.name for sc in scenarios]:
            return stored[1]
    return limit_torques(scenarios, seed, n_workers=2)


def has_stored_plans(suite: str, seed: int, size: str = "full") -> bool:
    """Whether the store holds the limit of ``suite`` at ``seed`` and ``size``."""
    from .benchmark import SUITE_VERSION

    if not PLANS_FILE.exists():
        return False
    key = plans_key(suite, seed, size, SUITE_VERSION)
    with np.load(PLANS_FILE) as z:  # the names only: no array is read
        return f"{key}|names" in z.files
