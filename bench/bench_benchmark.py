"""Time of the whole `settle` suite for the three reference controllers, after compilation.

Run: python bench/bench_benchmark.py
"""

from __future__ import annotations

import time

from presliding_env.benchmark import evaluate, make_suite


def main() -> None:
    evaluate("p-pi", make_suite("settle", 0)[:2])  # compile
    t0 = time.perf_counter()
    n = 0
    for c in ("p-pi", "pi-pi", "p-pi-fffo"):
        n += len(evaluate(c, "settle"))
    dt = time.perf_counter() - t0
    print(f"settle suite: {n} moves for 3 controllers in {dt:.2f} s after compilation (goal < 10 s)")


if __name__ == "__main__":
    main()
