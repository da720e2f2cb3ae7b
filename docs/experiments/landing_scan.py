"""The scan that chose P-PI-AG-2DOF's trajectory share and one-sided landing (docs/benchmark.md,
"Preview and one-sided landing"), on training draws only.

    python docs/experiments/landing_scan.py

P-PI with the 2-DOF trajectory and feed-forward, the approach gain of P-PI-FFFO-AG, and the
trajectory stopping ``landing_offset_mm`` short of a holding reference before closing the
rest with time constant ``landing_tau_s``. Every setting runs the reduced `settle`, `duty`,
`paper` and `robust` suites of the training seeds 1000-1002 (never the benchmark's seed 0),
records pooled per suite; printed per suite: median / p90 settling time [ms] and median / p90
overshoot [µm], with P-PI-FFFO, P-PI-FFFO-AG and P-PI-FFFO-AG-2DOF for reference. About four
minutes on two cores.
"""

from __future__ import annotations

import argparse
import itertools
import math

from presliding_env.benchmark import evaluate, summarize
from presliding_env.control import PPIAG2DOF, make_controller, two_dof_accel

SEEDS = (1000, 1001, 1002)
SUITES = ("settle", "duty", "paper", "robust")
SHARES = (0.5, 0.55, 0.6)
OFFSETS_MM = (0.006, 0.008, 0.009)
TAUS_S = (0.01, 0.02)
PREVIEW = 10  # the trajectory's preview [periods]: 5 ms, what the envs' observation shows (not scanned)


def _ms(t: float) -> str:
    return "never" if not math.isfinite(t) else f"{t * 1e3:.1f}"


def row(label: str, ctrl) -> str:
    cells = []
    for suite in SUITES:
        s = summarize(evaluate(ctrl, suite, seeds=SEEDS, size="reduced", name=label))[0]
        cells.append(
            f"{s['fraction_settled'] * 100:.0f} %, {_ms(s['median_settling_time_s'])} / "
            f"{_ms(s['p90_settling_time_s'])}, {s['median_overshoot_mm'] * 1e3:.1f} / {s['p90_overshoot_mm'] * 1e3:.1f}"
        )
    return f"| {label} | " + " | ".join(cells) + " |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.parse_args()
    print("| setting | " + " | ".join(f"`{s}`: settled, ms, µm" for s in SUITES) + " |")
    print("|---|" + "---|" * len(SUITES))
    for name in ("p-pi-fffo", "p-pi-fffo-ag", "p-pi-fffo-ag-2dof"):
        print(row(name, make_controller(name)), flush=True)
    for share, offset, tau in itertools.product(SHARES, OFFSETS_MM, TAUS_S):
        ctrl = PPIAG2DOF(
            trajectory_accel_mm_s2=two_dof_accel(share=share), landing_offset_mm=offset, landing_tau_s=tau,
            trajectory_preview_periods=PREVIEW,
        )  # fmt: skip
        print(row(f"share {share}, offset {offset * 1e3:.0f} µm, τ {tau * 1e3:.0f} ms", ctrl), flush=True)


if __name__ == "__main__":
    main()
