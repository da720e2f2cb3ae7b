"""How well a drive could tell its own computation delay from its encoder (docs/agents.md,
"Hunting on the delayed plants"): two tests on the plants of the training seeds 1000-1002
(never the benchmark's seed 0) under P-PI-AG-2DOF-ID.

    python docs/experiments/delay_detection.py

1. Least squares, `robust`: over the first N periods of motion the encoder's second
   difference is fitted to the commanded torque shifted by d = 0..3 periods (two taps, for the
   hold), the Coulomb sign and a bias; the shift with the least squared residual is the
   estimate. Printed per window: how many plants of each true delay got which estimate.
2. Torque step from rest, `robust` and `duty`: at the first period whose commanded torque
   steps by at least 0.5 Nm while the encoder has moved at most two counts per period for
   four periods, the change of the encoder's displacement in the next period over what the
   nominal inertia gives, ½·Δu/J·Ts² (about 1 and more without delay, 0 with it: the step
   has not reached the plant yet); at least 0.7 reads as no delay. Printed: per true delay,
   the plants with each verdict and the range of the ratio.

The commanded torque is the controller's own output (on a delayed plant, what is applied one
period later), so neither test uses anything a drive does not have. About 30 s.
"""

from __future__ import annotations

import argparse
import collections

import numpy as np

from presliding_env.benchmark import make_suite, simulate_scenarios
from presliding_env.control import make_controller
from presliding_env.params import AxisParams, SensorParams

SEEDS = (1000, 1001, 1002)
TS = 5e-4
WINDOWS = (20, 40, 80)  # periods of motion
SHIFTS = range(4)
STEP_NM = 0.5
REST_PERIODS = 4
NO_DELAY_RATIO = 0.7


def residuals_by_shift(x: np.ndarray, u_cmd: np.ndarray, first: int, n: int) -> list[float]:
    a = np.zeros_like(x)
    a[1:-1] = (x[2:] - 2 * x[1:-1] + x[:-2]) / TS**2
    v = np.zeros_like(x)
    v[1:] = np.diff(x) / TS
    idx = np.arange(first, min(first + n, x.size - 2))
    out = []
    for d in SHIFTS:
        taps = np.column_stack([u_cmd[idx - d - j] for j in range(2)])
        design = np.column_stack([taps, np.sign(v[idx]), np.ones(idx.size)])
        coef, *_ = np.linalg.lstsq(design, a[idx], rcond=None)
        out.append(float(np.sum((a[idx] - design @ coef) ** 2)))
    return out


def step_ratio(x: np.ndarray, u_cmd: np.ndarray, inertia: float, count_mm: float) -> float | None:
    """The step test's ratio at the first torque step from rest, None if there is none."""
    x = np.concatenate([np.full(REST_PERIODS + 1, x[0]), x])  # at rest before the first period
    u_cmd = np.concatenate([np.zeros(REST_PERIODS + 1), u_cmd])
    dx = np.diff(x, prepend=x[0])
    for k in range(REST_PERIODS + 1, x.size - 1):
        du = u_cmd[k] - u_cmd[k - 1]
        if abs(du) >= STEP_NM and np.all(np.abs(dx[k - REST_PERIODS + 1 : k + 1]) <= 2 * count_mm):
            return float((dx[k + 1] - dx[k]) / (0.5 * du / inertia * TS**2))
    return None


def _runs(suite: str):
    ctrl = make_controller("p-pi-ag-2dof-id")
    for seed in SEEDS:
        scs = make_suite(suite, seed=seed)
        trs = simulate_scenarios(scs, ctrl, seed)
        for sc, tr in zip(scs, trs, strict=True):
            u_cmd = tr.torque_nm.copy()  # the applied torque ...
            if sc.sensors.delay_steps:  # ... is the command of one period before
                u_cmd = np.append(u_cmd[1:], u_cmd[-1])
            yield sc, tr, u_cmd


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.parse_args()
    tally: collections.Counter = collections.Counter()
    for sc, tr, u_cmd in _runs("robust"):
        first = int(np.argmax(np.diff(tr.x_ref_mm) != 0)) + 1 + 4
        for n in WINDOWS:
            estimate = int(np.argmin(residuals_by_shift(tr.x_meas_mm, u_cmd, first, n)))
            tally[(n, sc.sensors.delay_steps, estimate)] += 1
    print("1. least squares, `robust`\n")
    print("| window | true delay | estimate 0 | 1 | 2 | 3 | right |")
    print("|---|---|---|---|---|---|---|")
    for n in WINDOWS:
        right = sum(tally[(n, d, d)] for d in (0, 1))
        total = sum(tally[(n, d, e)] for d in (0, 1) for e in SHIFTS)
        for d in (0, 1):
            cells = " | ".join(str(tally[(n, d, e)]) for e in SHIFTS)
            print(f"| {n / 2:g} ms | {d} | {cells} | {right / total * 100:.0f} % |")
    inertia, count_mm = AxisParams().total_inertia, SensorParams().resolution_mm
    print("\n2. torque step from rest\n")
    print("| suite | true delay | read as no delay | read as delayed | no step from rest | ratio min – max |")
    print("|---|---|---|---|---|---|")
    for suite in ("robust", "duty"):
        ratios: dict[int, list[float]] = {0: [], 1: []}
        none = collections.Counter()
        for sc, tr, u_cmd in _runs(suite):
            r = step_ratio(tr.x_meas_mm, u_cmd, inertia, count_mm)
            if r is None:
                none[sc.sensors.delay_steps] += 1
            else:
                ratios[sc.sensors.delay_steps].append(r)
        for d in (0, 1):
            a = np.array(ratios[d])
            span = f"{a.min():.2f} – {a.max():.2f}" if a.size else "–"
            fast, slow = int(np.sum(a >= NO_DELAY_RATIO)), int(np.sum(a < NO_DELAY_RATIO))
            print(f"| {suite} | {d} | {fast} | {slow} | {none[d]} | {span} |")


if __name__ == "__main__":
    main()
