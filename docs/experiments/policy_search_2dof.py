"""Policy search over P-PI-FFFO-AG-2DOF's parameters by CMA-ES on training draws (the
experiment behind docs/agents.md, "Policy search over the hand-designed structure").

    python docs/experiments/policy_search_2dof.py --seed 0 --generations 25 --suites settle,duty,robust

Nine parameters (velocity-loop kp and ki, position gain P, approach gain kv, c and limit,
the trajectory's torque share, the inertia feed-forward's scale, the FFFO's residual
filter), squashed into ranges around the defaults and started at P-PI-FFFO-AG-2DOF's. Each
candidate is scored on the reduced suites of the training seed 1000 (never the benchmark's
seed 0): the sum over suites of median + p90/2 [ms] (a "never" counts as 600 ms), 300 per
unit of unsettled fraction, 20 per rule break, and penalties for median / p90 overshoot above
the P-PI-FFFO's own + 1 µm (the bound issue 22 sets for a learned compensator). Needs the
``limit`` extra (cmaes).
"""

from __future__ import annotations

import argparse
import json

import presliding_env as pe
from agents.policy_search import cma_minimise
from presliding_env.benchmark import evaluate, summarize
from presliding_env.control import PPIFFFOAG2DOF

TRAIN_SEED = 1000
AXIS = pe.AxisParams()
FULL_ACCEL = (AXIS.torque_limit_nm - 0.05) / AXIS.total_inertia  # trajectory share 1 [mm/s²]
SPACE = [  # name, low, high, log scale
    ("kp", 0.004, 0.03, True), ("ki", 0.03, 0.5, True), ("p", 40.0, 400.0, True),
    ("approach_kv", 0.002, 0.06, True), ("approach_c", 80.0, 1500.0, True), ("approach_limit_nm", 0.05, 0.6, True),
    ("share", 0.15, 0.95, False), ("ff_scale", 0.6, 1.2, False), ("residual_filter_s", 0.5e-3, 6e-3, True),
]  # fmt: skip


def controller(d: dict[str, float]) -> PPIFFFOAG2DOF:
    base = PPIFFFOAG2DOF()
    return PPIFFFOAG2DOF(
        kp=d["kp"], ki=d["ki"], p=d["p"], approach_kv=d["approach_kv"], approach_c=d["approach_c"],
        approach_limit_nm=d["approach_limit_nm"], trajectory_accel_mm_s2=d["share"] * FULL_ACCEL,
        ff_inertia=base.ff_inertia * d["ff_scale"], ff_viscous=base.ff_viscous,
        residual_filter_s=d["residual_filter_s"],
    )  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--generations", type=int, default=25)
    ap.add_argument("--suites", default="settle,duty,robust")
    args = ap.parse_args()
    suites = tuple(args.suites.split(","))

    def summaries(ctrl) -> dict:
        return {s: summarize(evaluate(ctrl, s, [TRAIN_SEED], size="reduced"))[0] for s in suites}

    fffo = summaries("p-pi-fffo")
    bound = {s: fffo[s]["median_overshoot_mm"] + 1e-3 for s in suites}
    bound90 = {s: fffo[s]["p90_overshoot_mm"] + 1e-3 for s in suites}

    def cost(summ: dict) -> float:
        j = 0.0
        for s, r in summ.items():
            j += 1e3 * min(r["median_settling_time_s"], 0.6) + 0.5e3 * min(r["p90_settling_time_s"], 0.6)
            j += 300.0 * (1.0 - r["fraction_settled"]) + 20.0 * r["rule_breaks"]
            j += 5e3 * max(0.0, r["median_overshoot_mm"] - bound[s])
            j += 2e3 * max(0.0, r["p90_overshoot_mm"] - bound90[s])
        return j

    def row(summ: dict) -> str:
        return " | ".join(
            f"{s} {r['median_settling_time_s'] * 1e3:.1f}/{r['p90_settling_time_s'] * 1e3:.1f} ms "
            f"{100 * r['fraction_settled']:.0f}% ov {r['median_overshoot_mm'] * 1e3:.1f}"
            f"/{r['p90_overshoot_mm'] * 1e3:.1f} µm"
            for s, r in summ.items()
        )

    for name in ("p-pi-fffo", "p-pi-fffo-ag", "p-pi-fffo-ag-2dof"):
        summ = fffo if name == "p-pi-fffo" else summaries(name)
        print(f"{name:18s} {row(summ)}  cost {cost(summ):.1f}", flush=True)
    d0 = PPIFFFOAG2DOF()
    names = ("kp", "ki", "p", "approach_kv", "approach_c", "approach_limit_nm", "residual_filter_s")
    start = {n: getattr(d0, n) for n in names}
    start.update(share=0.4, ff_scale=1.0)

    def objective(d: dict[str, float]) -> tuple[float, dict]:
        summ = summaries(controller(d))
        return cost(summ), summ

    best = cma_minimise(
        start, SPACE, objective, args.generations, args.seed, population=10, sigma=0.6, portable=False
    )  # the sampling its recorded runs used
    print("best parameters", json.dumps(best[1]))
    print(f"best {row(best[2])}  cost {best[0]:.1f}")


if __name__ == "__main__":
    main()
