"""How well a drive could tell its own computation delay from its encoder (docs/agents.md,
"Hunting on the delayed plants"): a least-squares test on the `robust` plants of the training
seeds 1000-1002 (never the benchmark's seed 0) under P-PI-AG-2DOF-ID.

    python docs/experiments/delay_detection.py

Over the first N periods of motion the encoder's second difference is fitted to the commanded
torque shifted by d = 0..3 periods (two taps, for the hold), the Coulomb sign and a bias; the
shift with the least squared residual is the estimate. Prints, per window, how many plants
of each true delay got which estimate. The commanded torque is the controller's own output
(on a delayed plant, what is applied one period later), so the test uses nothing a drive
does not have. About 20 s.
"""

from __future__ import annotations

import argparse
import collections

import numpy as np

from presliding_env.benchmark import make_suite
from presliding_env.control import make_controller
from presliding_env.simulate import simulate_batch

SEEDS = (1000, 1001, 1002)
TS = 5e-4
WINDOWS = (20, 40, 80)  # periods of motion
SHIFTS = range(4)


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.parse_args()
    ctrl = make_controller("p-pi-ag-2dof-id")
    tally: collections.Counter = collections.Counter()
    for seed in SEEDS:
        scs = make_suite("robust", seed=seed)
        trs = simulate_batch(
            [s.reference for s in scs], ctrl, [s.axis for s in scs], [s.friction for s in scs],
            [s.sensors for s in scs], seed=seed,
        )  # fmt: skip
        for sc, tr in zip(scs, trs, strict=True):
            u_cmd = tr.torque_nm.copy()  # the applied torque ...
            if sc.sensors.delay_steps:  # ... is the command of one period before
                u_cmd = np.append(u_cmd[1:], u_cmd[-1])
            first = int(np.argmax(np.diff(tr.x_ref_mm) != 0)) + 1 + 4
            for n in WINDOWS:
                estimate = int(np.argmin(residuals_by_shift(tr.x_meas_mm, u_cmd, first, n)))
                tally[(n, sc.sensors.delay_steps, estimate)] += 1
    print("| window | true delay | estimate 0 | 1 | 2 | 3 | right |")
    print("|---|---|---|---|---|---|---|")
    for n in WINDOWS:
        right = sum(tally[(n, d, d)] for d in (0, 1))
        total = sum(tally[(n, d, e)] for d in (0, 1) for e in SHIFTS)
        for d in (0, 1):
            cells = " | ".join(str(tally[(n, d, e)]) for e in SHIFTS)
            print(f"| {n / 2:g} ms | {d} | {cells} | {right / total * 100:.0f} % |")


if __name__ == "__main__":
    main()
