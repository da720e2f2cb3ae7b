"""What the sampled-exact trajectory (``trajectory_zoh``) changes (docs/benchmark.md,
"Sampled-exact trajectory"), on training draws only.

    python docs/experiments/zoh_trajectory.py

Part 1: single moves on a rigid, frictionless axis whose inertia the feed-forward knows
exactly, with an unquantized encoder, under P-PI-2DOF: the largest distance between the
encoder and the trajectory it tracks, with the default trajectory (position advanced by the
new velocity) and with the sampled-exact one (by the mean of the two velocities, what the
plant does under the held torque). Part 2: P-PI-AG-2DOF-LA with and without it, and with it
at other landing offsets, time constants and look-ahead horizons, on the training draws of
the policy search's recipe seed 0 (``--draws wide``: the full `settle` suite of seed 1100,
the reduced `duty` of 1100-1102, the reduced `robust` of 1100-1101 and `paper` of 1100):
median / p90 [ms], settled, rule breaks, median / p90 overshoot [µm]. About a minute on two
cores.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools

import numpy as np

import presliding_env as pe
from agents.policy_search import row, summaries, training_draws
from presliding_env import layout as L
from presliding_env.control import make_controller

DISTANCES_MM = (0.004, 0.07, 3.8, -25.0)
LANDING_MM = (0.0, 0.004, 0.009)
LANDING_TAU_S = (0.005, 0.015)
LOOK_AHEAD = (40, 20)


def deviation_mm(distance: float, zoh: bool) -> float:
    """Largest |encoder − trajectory| over one move on the exactly known rigid axis."""
    inertia = 3.1e-5
    axis = pe.AxisParams(kind="rigid", motor_inertia=inertia / 2, table_inertia=inertia / 2, table_viscous=0.0,
                         motor_viscous=0.0, bearing_friction_nm=0.0)  # fmt: skip
    ctrl = make_controller({"controller": "p-pi-2dof", "trajectory_zoh": zoh, "ff_inertia": inertia,
                            "ff_viscous": 0.0, "ff_coulomb_nm": 0.0})  # fmt: skip
    ref = pe.settling_move(distance, start_mm=100.0, hold_s=0.05)
    tr = pe.simulate(ref, ctrl, axis=axis, friction="none", sensors=pe.SensorParams(quantize=False))
    b = ctrl.bind(axis)
    rs = []
    for x in ref.x_ref_mm:
        rs.append(b.state[L.TG_R] if b.state[L.TG_READY] else x)
        b.step(float(x), 100.0, 0.0)
    return float(np.max(np.abs(tr.x_meas_mm - np.array(rs))))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.parse_args()
    print("1. encoder − trajectory on the exactly known rigid axis, largest [µm]\n")
    print("| move [mm] | default trajectory | sampled-exact |")
    print("|---|---|---|")
    for d in DISTANCES_MM:
        print(f"| {d:g} | {deviation_mm(d, False) * 1e3:.2f} | {deviation_mm(d, True) * 1e3:.1e} |", flush=True)
    print("\n2. P-PI-AG-2DOF-LA on the training draws of recipe seed 0 (--draws wide)\n")
    draws = training_draws("wide", 0)
    la = make_controller("p-pi-ag-2dof-la")
    print(f"{'P-PI-AG-2DOF-LA':34s} {row(summaries(la, draws))}", flush=True)
    zoh = dataclasses.replace(la, trajectory_zoh=True)
    print(f"{'  sampled-exact':34s} {row(summaries(zoh, draws))}", flush=True)
    for ld, tau, h in itertools.product(LANDING_MM, LANDING_TAU_S, LOOK_AHEAD):
        c = dataclasses.replace(zoh, landing_offset_mm=ld, landing_tau_s=tau, trajectory_preview_periods=h)
        print(f"{f'  landing {ld * 1e3:g} µm, {tau * 1e3:g} ms, H {h}':34s} {row(summaries(c, draws))}", flush=True)


if __name__ == "__main__":
    main()
