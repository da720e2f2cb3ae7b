"""Candidates per second of the policy search (``agents search``): one process with numba's
threads against a pool of worker processes of one thread each, side by side in one run, and
whether both give the same summaries.

Run: python bench/bench_policy_search.py [--candidates 12] [--workers 2]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from agents.policy_search import DEADBAND, PREVIEW_BRAKE, SPACE, Evaluator, controller, decode, training_draws


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--candidates", type=int, default=12, help="controllers per round (one CMA-ES generation: 12)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--rounds", type=int, default=2, help="timed rounds of each, interleaved")
    args = ap.parse_args()
    space = SPACE + [PREVIEW_BRAKE, DEADBAND]
    rng = np.random.default_rng(0)
    points = [decode(rng.normal(0.0, 0.5, len(space)), space) for _ in range(args.candidates)]
    ctrls = [controller(d, brake_plan=True) for d in points]
    draws = training_draws("wide", 0)  # what recipe seed 0 scores every candidate on
    here = Evaluator(1)
    with Evaluator(args.workers) as pool:
        first = here.many(ctrls[:1], draws)  # compile / load caches, and start the workers
        assert pool.many(ctrls[:1], draws) == first
        times: dict[str, list[float]] = {"one process": [], f"{args.workers} workers": []}
        results = {}
        for _ in range(args.rounds):
            for name, ev in (("one process", here), (f"{args.workers} workers", pool)):
                t = time.perf_counter()
                results[name] = ev.many(ctrls, draws)
                times[name].append(time.perf_counter() - t)
    same = results["one process"] == results[f"{args.workers} workers"]
    print(f"{args.candidates} candidates on recipe seed 0's training draws, best of {args.rounds} rounds:")
    base = min(times["one process"])
    for name, ts in times.items():
        per = min(ts) / args.candidates
        print(f"  {name:12s} {min(ts):6.1f} s  ({per:.2f} s per candidate, {base / min(ts):.2f}x)")
    print(f"summaries identical: {same}")


if __name__ == "__main__":
    main()
