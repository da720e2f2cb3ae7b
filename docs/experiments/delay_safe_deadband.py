"""The delay-safe loop's FFFO deadband (docs/benchmark.md, "The delay-safe loop's FFFO
deadband"), on training draws only.

    python docs/experiments/delay_safe_deadband.py

The delayed plants (one period of computation delay) of the reduced `duty` and `robust`
suites of the training seeds 1100-1105 and 1400-1419 under P-PI-AG-2DOF-ID-DD, which runs its
delay-safe FFFO loop on them, with ``delay_safe_fffo_deadband_mm`` (no FFFO torque while the
reference holds and |error| is below it) from 0 (as shipped) to 20 µm, at the loop's gains
(kp 0.006, P 50) and with 6 µm at a higher position gain. Settled, median / p90 [ms], median /
p90 overshoot [µm], and how many stops never settle with more than ten band crossings
(hunting) or fewer (too slow for the dwell). About a minute.
"""

from __future__ import annotations

from delay_safe_feed_forward import SEEDS, cell, cell_of, start

from presliding_env.benchmark import evaluate

TRAINING = SEEDS + tuple(range(1400, 1420))
SETTINGS = [(db, 0.006, 50.0) for db in (0.0, 0.003, 0.005, 0.006, 0.008, 0.01, 0.02)] + [
    (0.006, 0.006, 75.0), (0.006, 0.006, 100.0), (0.006, 0.008, 75.0),
]  # fmt: skip


def unsettled(records: list[dict]) -> str:
    """Stops that never settle: hunting (more than ten band crossings) / slow."""
    bad = [r for r in records if not r["settled"]]
    hunting = sum(r["zero_crossings"] > 10 for r in bad)
    return f"{hunting} / {len(bad) - hunting}"


def main() -> None:
    delayed = start(__doc__, ("deadband µm", "kp, P", "`duty` never settled: hunting / slow"), TRAINING)
    for db, kp, p in SETTINGS:
        spec = {"controller": "p-pi-ag-2dof-id-dd", "delay_safe_fffo_deadband_mm": db, "delay_safe_kp": kp,
                "delay_safe_p": p}  # fmt: skip
        duty = evaluate(spec, delayed["duty"], seeds=[0])
        cells = [cell_of(duty, breaks=False), cell(spec, delayed["robust"], breaks=False)]
        print(f"| {db * 1e3:g} | {kp}, {p:g} | {unsettled(duty)} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
