"""Native vector env: numba-threaded vs serial stepping, idle and beside a competing job.

Run: python bench/bench_vector_threads.py   (about 1 min; prints env-steps/s and ratios side by side)

For 16–4096 sub-envs it steps the same env with ``parallel=True`` (as many threads as the
process's CPUs) and ``parallel=False``, interleaved, best of 3; then again while a second
process keeps one core busy (the situation of Ray trials side by side, SB3 subprocess
workers or a test run).  The default (``parallel=None``) is threaded from 64 envs when the
process may use more than one CPU.
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np

from presliding_env.envs.vector_env import PreslidingAxisVectorEnv, default_threads

SIZES = (16, 64, 256, 1024, 4096)


def steps_per_s(venv: PreslidingAxisVectorEnv, seconds: float = 0.5) -> float:
    actions = np.zeros((venv.num_envs, 1), np.float32)
    for _ in range(20):
        venv.step(actions)  # compiled and warm
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        venv.step(actions)
        n += 1
    return n * venv.num_envs / (time.perf_counter() - t0)


def measure() -> dict[int, tuple[float, float]]:
    out = {}
    for n in SIZES:
        envs = {flag: PreslidingAxisVectorEnv(n, parallel=flag) for flag in (True, False)}
        for e in envs.values():
            e.reset(seed=0)
        best = dict.fromkeys(envs, 0.0)
        for _ in range(3):
            for flag, e in envs.items():
                best[flag] = max(best[flag], steps_per_s(e))
        out[n] = (best[True], best[False])
    return out


def table(title: str, rows: dict[int, tuple[float, float]]) -> str:
    lines = [title, f"{'envs':>6} {'threaded':>12} {'serial':>12} {'threaded/serial':>16}  default"]
    for n, (par, ser) in rows.items():
        default = "threaded" if PreslidingAxisVectorEnv(n).parallel else "serial"
        lines.append(f"{n:>6} {par:>12,.0f} {ser:>12,.0f} {par / ser:>16.2f}  {default}")
    return "\n".join(lines)


def main() -> None:
    print(f"{default_threads()} usable CPUs; env-steps/s, best of 3 interleaved runs")
    idle = measure()
    print(table("idle:", idle))
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(0.5)
        loaded = measure()
    finally:
        hog.kill()
    print(table("one core busy with another process:", loaded))


if __name__ == "__main__":
    main()
