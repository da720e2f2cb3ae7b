"""What a perfect delay detector would buy (docs/agents.md, "Hunting on the delayed plants"):
each plant of `robust` and `duty` on the training seeds 1000-1002 (never the benchmark's seed
0) runs a fast controller when it computes without delay and the quietest delay-safe setting
when it computes one period late, as if the drive knew its own delay (privileged here: the
switch reads the drawn delay). Printed per fast controller and suite, for the switched
pair and for the fast controller alone: settled, median / p90 ms, median / p90 overshoot µm,
rule breaks.

    python docs/experiments/delay_switch_ceiling.py

About a minute and a half on two cores.
"""

from __future__ import annotations

import argparse
import math

from presliding_env.benchmark import evaluate, make_suite, summarize

SEEDS = (1000, 1001, 1002)
FAST = ("p-pi-ag-2dof-id", "p-pi-ag-2dof-la")
# the quietest setting on the 54 delayed stops of these seeds (delay_hunting.py, second table)
DELAY_SAFE = {"controller": "p-pi-fffo", "residual_filter_s": 0.05, "kp": 0.008, "p": 70.0}


def _ms(t: float) -> str:
    return "never" if not math.isfinite(t) else f"{t * 1e3:.1f}"


def _cell(records: list[dict]) -> str:
    s = summarize(records)[0]
    return (
        f"{s['fraction_settled'] * 100:.0f} %, {_ms(s['median_settling_time_s'])} / {_ms(s['p90_settling_time_s'])}, "
        f"{s['median_overshoot_mm'] * 1e3:.1f} / {s['p90_overshoot_mm'] * 1e3:.1f}, {s['rule_breaks']}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.parse_args()
    print("| fast controller | suite | switched on the delay (privileged) | fast controller alone |")
    print("|---|---|---|---|")
    for fast in FAST:
        for suite in ("robust", "duty"):
            switched, alone = [], []
            for seed in SEEDS:
                scenarios = make_suite(suite, seed=seed)
                undelayed = [s for s in scenarios if s.sensors.delay_steps == 0]
                delayed = [s for s in scenarios if s.sensors.delay_steps > 0]
                switched += evaluate(fast, undelayed, seeds=[seed], name="switched")
                switched += evaluate(DELAY_SAFE, delayed, seeds=[seed], name="switched")
                alone += evaluate(fast, scenarios, seeds=[seed], name=fast)
            print(f"| {fast} | {suite} | {_cell(switched)} | {_cell(alone)} |", flush=True)


if __name__ == "__main__":
    main()
