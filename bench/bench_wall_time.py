"""Learned residuals at equal training time: the table of docs/agents.md from finished runs.

Run: python bench/bench_wall_time.py runs/wall-ppo runs/wall-sac [...] [--minutes 0 5 10 20]

Each run was trained with ``python -m agents train ... --minutes 20 --hyperparams
'eval_at_minutes=[5, 10, 20]'``, so its ``evaluations.jsonl`` holds the training evaluation
(reduced settle + duty suites, seed 1000) at those training times (evaluations excluded).
For every run and time mark this prints the last evaluation at or before the mark: steps,
median / p90 settling time, overshoot and the median's ratio to the P-PI-FFFO's; it
evaluates the P-PI-FFFO and P-PI-FFFO-AG on the same suites in this run; and whether the issue's targets hold
(median ≤ 0.7×, p90 ≤ 1.0×, settled ≥, median overshoot ≤ FFFO's + 1 µm, on both suites).
The runs should be trained one at a time on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from agents.callbacks import EVAL_FILE, EVAL_SEED
from agents.safe_io import read_jsonl
from presliding_env.benchmark import evaluate, make_suite, summarize

SUITES = ("settle", "duty")


def references() -> dict[str, dict[str, dict]]:
    out: dict[str, dict[str, dict]] = {}
    for c in ("p-pi-fffo", "p-pi-fffo-ag"):
        out[c] = {s: summarize(evaluate(c, make_suite(s, EVAL_SEED, "reduced"), seeds=[EVAL_SEED]))[0] for s in SUITES}
    return out


def meets(row: dict, ref: dict) -> bool:
    return (
        row["median_settling_time_s"] <= 0.7 * ref["median_settling_time_s"]
        and row["p90_settling_time_s"] <= ref["p90_settling_time_s"]
        and row["fraction_settled"] >= ref["fraction_settled"]
        and row["median_overshoot_mm"] <= ref["median_overshoot_mm"] + 1e-3
    )


def cell(x: dict) -> str:
    return (
        f"{1e3 * x['median_settling_time_s']:.1f} / {1e3 * x['p90_settling_time_s']:.1f} ms, "
        f"{100 * x['fraction_settled']:.0f} %, {1e3 * x['median_overshoot_mm']:.1f} µm"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--minutes", nargs="+", type=float, default=[0.0, 5.0, 10.0, 20.0])
    args = ap.parse_args()
    refs = references()
    fffo = refs["p-pi-fffo"]
    print("| run | train time | steps | settle: median / p90, settled, overshoot | duty: the same | "
          "median × FFFO (settle, duty) | targets |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for name, r in refs.items():
        ratio = ", ".join(f"{r[s]['median_settling_time_s'] / fffo[s]['median_settling_time_s']:.2f}" for s in SUITES)
        ok = all(meets(r[s], fffo[s]) for s in SUITES)
        verdict = "met" if ok else "not met"
        print(f"| {name} (no training) | – | – | {cell(r['settle'])} | {cell(r['duty'])} | {ratio} | {verdict} |")
    for run in args.runs:
        rows = read_jsonl(run / EVAL_FILE, ("timesteps", "summary"))
        algo = json.loads((run / "config.json").read_text())["algo"]
        shown: set[int] = set()
        for m in args.minutes:
            at = [r for r in rows if r.get("train_s", r["wall_s"]) <= 60.0 * m + 1.0]
            if not at or (m > 0 and max(r.get("train_s", r["wall_s"]) for r in rows) < 60.0 * m - 5.0):
                print(f"| {run.name} ({algo}) | {m:g} min | not reached | | | | |")
                continue
            r = at[-1]
            if r["timesteps"] in shown:  # no newer evaluation by this mark
                continue
            shown.add(r["timesteps"])
            s = r["suites"]
            ratio = ", ".join(
                f"{s[k]['median_settling_time_s'] / fffo[k]['median_settling_time_s']:.2f}" for k in SUITES
            )
            ok = all(meets(s[k], fffo[k]) for k in SUITES)
            minutes, steps = r.get("train_s", r["wall_s"]) / 60, r["timesteps"] / 1e6
            print(
                f"| {run.name} ({algo}) | {minutes:.1f} min | {steps:.2f} M | "
                f"{cell(s['settle'])} | {cell(s['duty'])} | {ratio} | {'met' if ok else 'not met'} |"
            )


if __name__ == "__main__":
    main()
