"""P-PI-AG-2DOF-LA's trajectory share and landing with and without the sampled-exact
trajectory on the nominal plant (docs/agents.md, "The searched compensator `search-la-dd`"),
on training draws only.

    python docs/experiments/zoh_share_scan.py

The full `settle` suite of training seeds 1100 and 1103 pooled, for shares 0.6-0.9 × landings
of 9 µm / 10 ms (P-PI-AG-2DOF-LA's), 4 µm / 15 ms and 2 µm / 10 ms, each with the default and the
sampled-exact trajectory (``trajectory_zoh``): settled, median / p90 [ms], rule breaks,
median / p90 overshoot [µm]. About a minute.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools

from presliding_env.benchmark import evaluate, summarize
from presliding_env.control import PPIAG2DOFLA, two_dof_accel

SEEDS = (1100, 1103)
SHARES = (0.6, 0.7, 0.8, 0.9)
LANDINGS = ((0.009, 0.01), (0.004, 0.015), (0.002, 0.01))  # offset [mm], time constant [s]


def cell(ctrl: PPIAG2DOFLA) -> str:
    r = summarize([rec for sd in SEEDS for rec in evaluate(ctrl, "settle", [sd], size="full")])[0]
    return (f"{r['fraction_settled'] * 100:.0f} %, {r['median_settling_time_s'] * 1e3:.1f} / "
            f"{r['p90_settling_time_s'] * 1e3:.1f}, {r['rule_breaks']}, {r['median_overshoot_mm'] * 1e3:.1f} / "
            f"{r['p90_overshoot_mm'] * 1e3:.1f}")  # fmt: skip


def main() -> None:
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()
    print("| share | landing | default trajectory | sampled-exact |\n|---|---|---|---|")
    for share, (offset, tau) in itertools.product(SHARES, LANDINGS):
        made = [
            dataclasses.replace(
                PPIAG2DOFLA(),
                trajectory_accel_mm_s2=two_dof_accel(share=share),
                landing_offset_mm=offset,
                landing_tau_s=tau,
                trajectory_zoh=zoh,
            )  # fmt: skip
            for zoh in (False, True)
        ]
        print(f"| {share} | {offset * 1e3:g} µm, {tau * 1e3:g} ms | {cell(made[0])} | {cell(made[1])} |", flush=True)


if __name__ == "__main__":
    main()
