"""Per-period cost of the exported drive plug-in against SB3's own predict, side by side.

Run: python bench/bench_drive_policy.py [--model agents/zoo/ppo-duty-ag] [--steps 20000]

* ``DrivePolicy.step`` (presliding_env.drive_policy): observation, normalization, network and
  base controller for one period, numpy + numba only;
* SB3's ``model.predict`` on one normalized observation with torch at one thread (the network
  alone, no observation and no controller).
The target for a 500 µs drive loop is ≤ 50 µs per step.  Compilation is excluded: both run
before their timers start.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=Path, default=Path(__file__).resolve().parents[1] / "agents/zoo/ppo-duty-ag")
    ap.add_argument("--steps", type=int, default=20000)
    args = ap.parse_args()
    import torch

    from agents.export import export
    from agents.model_io import load_agent
    from presliding_env.drive_policy import DrivePolicy

    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        dp = DrivePolicy.load(export(args.model, Path(tmp) / "policy.npz"))
    window = np.full(dp.window, 100.0)
    dp.reset(100.0)
    for k in range(100):
        dp.step(window + 0.001 * k, 100.0)
    t = time.perf_counter()
    for k in range(args.steps):
        dp.step(window, 100.0 + 1e-4 * (k % 7))
    drive_us = (time.perf_counter() - t) / args.steps * 1e6
    agent = load_agent(args.model, numerics="torch")
    obs = agent.normalize_obs(dp._obs.astype(np.float32)).reshape(1, -1)
    for _ in range(100):
        agent.model.predict(obs, deterministic=True)
    n = max(1, args.steps // 4)
    t = time.perf_counter()
    for _ in range(n):
        agent.model.predict(obs, deterministic=True)
    sb3_us = (time.perf_counter() - t) / n * 1e6
    print(f"DrivePolicy.step (obs + network + base controller): {drive_us:8.1f} µs per period (target <= 50)")
    print(f"SB3 predict, torch 1 thread (network only):         {sb3_us:8.1f} µs per call")
    print(f"ratio SB3 / DrivePolicy: {sb3_us / drive_us:.1f}x; budget used of a 500 µs period: {drive_us / 5:.1f} %")


if __name__ == "__main__":
    main()
