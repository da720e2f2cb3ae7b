"""Why the feedback controllers hunt on plants that compute one control period late (the
experiment behind docs/agents.md, "Hunting on the delayed plants").

    python docs/experiments/delay_hunting.py

Runs each controller setting on the `robust` suite of the training seed 1000 (never the
benchmark's seed 0), split by the drawn computation delay, and on the reduced `settle` suite of
the same seed for the speed a setting costs. Per setting it prints: stops settled without /
with the delay; on the delayed stops the median / p90 settling time, how many still hunt
(torque standard deviation above 0.05 Nm over the last 200 ms of the stop's window), the
median tail torque swing and its dominant frequency; and the `settle` median / p90 and median
overshoot. Then the settings that hunt least on the delayed stops of the training draws
1000-1002. Public API only; about a minute on two cores.
"""

from __future__ import annotations

import argparse

import numpy as np

from presliding_env.benchmark import _records_from_trajectory, evaluate, make_suite, simulate_scenarios, summarize
from presliding_env.control import make_controller

TRAIN_SEED = 1000
TAIL = 400  # the last 200 ms of each stop's window [periods]
HUNT_TORQUE_STD_NM = 0.05

SETTINGS: list[tuple[str, dict]] = [
    ("P-PI", {"controller": "p-pi"}),
    ("P-PI-FFFO", {"controller": "p-pi-fffo"}),
    ("P-PI-FFFO-AG", {"controller": "p-pi-fffo-ag"}),
    ("P-PI-FFFO-AG-2DOF", {"controller": "p-pi-fffo-ag-2dof"}),
    ("P-PI, kp 0.02", {"controller": "p-pi", "kp": 0.02}),
    ("FFFO, kp 0.005", {"controller": "p-pi-fffo", "kp": 0.005}),
    ("FFFO, kp 0.0075", {"controller": "p-pi-fffo", "kp": 0.0075}),
    ("FFFO, kp 0.02", {"controller": "p-pi-fffo", "kp": 0.02}),
    ("FFFO, residual filter 10 ms", {"controller": "p-pi-fffo", "residual_filter_s": 0.01}),
    ("FFFO, residual filter 50 ms", {"controller": "p-pi-fffo", "residual_filter_s": 0.05}),
    ("FFFO, P 200", {"controller": "p-pi-fffo", "p": 200.0}),
    ("AG, c 100 (stiffness ÷4)", {"controller": "p-pi-fffo-ag", "approach_c": 100.0}),
    ("AG, kv 0.008", {"controller": "p-pi-fffo-ag", "approach_kv": 0.008}),
    ("AG, kv 0.004, c 1000", {"controller": "p-pi-fffo-ag", "approach_kv": 0.004, "approach_c": 1000.0}),
    ("AG, limit 0.05 Nm", {"controller": "p-pi-fffo-ag", "approach_limit_nm": 0.05}),
    ("AG on P-PI (no FFFO)", {"controller": "p-pi", "approach_kv": 0.0175, "approach_c": 400.0}),
    (
        "AG, kp 0.005, kv 0.0025, c 800",
        {"controller": "p-pi-fffo-ag", "kp": 0.005, "approach_kv": 0.0025, "approach_c": 800.0},
    ),  # fmt: skip
    (
        "AG, kv 0.002, c 1000, residual filter 50 ms",
        {"controller": "p-pi-fffo-ag", "approach_kv": 0.002, "approach_c": 1000.0, "residual_filter_s": 0.05},
    ),  # fmt: skip
    (
        "AG, kv 0.004, c 500, residual filter 20 ms",
        {"controller": "p-pi-fffo-ag", "approach_kv": 0.004, "approach_c": 500.0, "residual_filter_s": 0.02},
    ),  # fmt: skip
]

DELAY_SAFE: list[tuple[str, dict]] = [
    ("P-PI", {"controller": "p-pi"}),
    ("P-PI-FFFO", {"controller": "p-pi-fffo"}),
    ("FFFO, residual filter 50 ms", {"controller": "p-pi-fffo", "residual_filter_s": 0.05}),
    ("FFFO, residual filter 100 ms", {"controller": "p-pi-fffo", "residual_filter_s": 0.1}),
    ("FFFO, residual filter 50 ms, kp 0.008", {"controller": "p-pi-fffo", "residual_filter_s": 0.05, "kp": 0.008}),
    ("FFFO, residual filter 50 ms, kp 0.008, P 70",
     {"controller": "p-pi-fffo", "residual_filter_s": 0.05, "kp": 0.008, "p": 70.0}),
    ("P-PI-2DOF", {"controller": "p-pi-2dof"}),
    ("FFFO-2DOF, residual filter 50 ms, kp 0.008, P 70",
     {"controller": "p-pi-fffo-2dof", "residual_filter_s": 0.05, "kp": 0.008, "p": 70.0}),
]  # fmt: skip


def _records(name, scenarios, trs, seed: int = TRAIN_SEED) -> list[dict]:
    records = []
    for sc, tr in zip(scenarios, trs, strict=True):
        records += _records_from_trajectory(name, sc, seed, tr)
    return records


def _summary(name, scenarios, trs) -> dict:
    return summarize(_records(name, scenarios, trs))[0]


def _run(spec, scenarios, seed: int = TRAIN_SEED):
    return simulate_scenarios(scenarios, make_controller(spec), seed)


def delay_safe_table() -> None:
    """The settings that hunt least, on the delayed stops of three training draws."""
    seeds = (1000, 1001, 1002)
    delayed = {sd: [sc for sc in make_suite("robust", sd) if sc.sensors.delay_steps == 1] for sd in seeds}
    n = sum(len(v) for v in delayed.values())
    print(f"\ndelayed robust stops of seeds {seeds[0]}-{seeds[-1]}: {n}\n")
    print("| setting | settled | median / p90 ms | overshoot median / p90 µm |")
    print("|---|---|---|---|")
    for label, spec in DELAY_SAFE:
        records = []
        for sd, scs in delayed.items():
            records += _records(label, scs, _run(spec, scs, sd), sd)
        st = summarize(records)[0]
        print(
            f"| {label} | {st['fraction_settled'] * 100:.0f} % "
            f"| {_ms(st['median_settling_time_s'])} / {_ms(st['p90_settling_time_s'])} "
            f"| {st['median_overshoot_mm'] * 1e3:.1f} / {st['p90_overshoot_mm'] * 1e3:.1f} |",
            flush=True,
        )


def _ms(t: float) -> str:
    return "never" if not np.isfinite(t) else f"{t * 1e3:.1f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.parse_args()
    robust = make_suite("robust", TRAIN_SEED)
    groups = {d: [sc for sc in robust if sc.sensors.delay_steps == d] for d in (0, 1)}
    print(f"robust, seed {TRAIN_SEED}: {len(groups[0])} stops without delay, {len(groups[1])} with one period\n")
    print("| setting | settled, no delay | settled, delay | delayed median / p90 ms | hunting | tail torque std Nm "
          "| tail frequency Hz | `settle` median / p90 ms, overshoot µm |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|")
    for label, spec in SETTINGS:
        out = {}
        for d, scs in groups.items():
            trs = _run(spec, scs)
            out[d] = (_summary(label, scs, trs), trs)
        s1, trs1 = out[1]
        tails = [tr.torque_nm[-TAIL:] for tr in trs1]
        std = np.array([t.std() for t in tails])
        hunting = std > HUNT_TORQUE_STD_NM
        freqs = np.fft.rfftfreq(TAIL, 5e-4)
        dom = [freqs[np.abs(np.fft.rfft(t - t.mean())).argmax()] for t, h in zip(tails, hunting, strict=True) if h]
        st = summarize(evaluate(spec, "settle", seeds=[TRAIN_SEED], size="reduced", name=label))[0]
        freq = f"{np.median(dom):.0f}" if dom else "–"
        print(
            f"| {label} | {out[0][0]['fraction_settled'] * 100:.0f} % | {s1['fraction_settled'] * 100:.0f} % "
            f"| {_ms(s1['median_settling_time_s'])} / {_ms(s1['p90_settling_time_s'])} "
            f"| {hunting.sum()} of {len(tails)} | {np.median(std):.3f} | {freq} "
            f"| {_ms(st['median_settling_time_s'])} / {_ms(st['p90_settling_time_s'])}, "
            f"{st['median_overshoot_mm'] * 1e3:.1f} |",
            flush=True,
        )
    delay_safe_table()


if __name__ == "__main__":
    main()
