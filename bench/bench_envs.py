"""Environment steps per second against gymnasium's CartPole, measured side by side.

Run: python bench/bench_envs.py [--steps 20000] [--num-envs 1024]

* single env through ``gymnasium.make`` (with its wrappers) vs ``CartPole-v1``;
* the native vector env (one numba call per step) vs CartPole's own vectorized env, both
  through ``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``;
* the native vector env vs gymnasium's SyncVectorEnv of the same single envs.
Compilation is excluded: every env is stepped before its timer starts.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import presliding_env


def single_rate(env_id: str, steps: int) -> float:
    env = gym.make(env_id)
    env.reset(seed=0)
    a = env.action_space.sample()
    for _ in range(100):  # warm-up (numba cache load, first calls)
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    env.reset(seed=0)
    t = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t)


def vector_rate(env_id: str, n: int, steps: int, mode: str) -> float:
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode=mode)
    env.reset(seed=0)
    a = env.action_space.sample()
    for _ in range(5):
        env.step(a)
    t = time.perf_counter()
    for _ in range(steps):
        env.step(a)
    return n * steps / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=20000, help="single-env steps per measurement")
    ap.add_argument("--num-envs", type=int, default=1024, help="sub-environments of the vector envs")
    args = ap.parse_args()
    n, vsteps = args.num_envs, max(20, args.steps // 100)
    ours = single_rate("PreslidingAxis-v0", args.steps)
    cart = single_rate("CartPole-v1", args.steps)
    print(
        f"single env via gymnasium.make:  PreslidingAxis-v0 {ours:10,.0f} steps/s | CartPole-v1 {cart:10,.0f} "
        f"steps/s | ratio {ours / cart:.2f}"
    )
    ours_v = vector_rate("PreslidingAxis-v0", n, vsteps, "vector_entry_point")
    cart_v = vector_rate("CartPole-v1", n, vsteps, "vector_entry_point")
    print(
        f"vector env, {n} envs (native):  PreslidingAxis-v0 {ours_v:10,.0f} steps/s | CartPole-v1 {cart_v:10,.0f} "
        f"steps/s | ratio {ours_v / cart_v:.2f}"
    )
    sync = vector_rate("PreslidingAxis-v0", min(n, 64), max(10, vsteps // 4), "sync")
    print(
        f"PreslidingAxis-v0 native vector {ours_v:,.0f} steps/s vs SyncVectorEnv of {min(n, 64)} single envs "
        f"{sync:,.0f} steps/s | ratio {ours_v / sync:.1f}"
    )
    print(f"PreslidingAxis-v0 native vector {ours_v:,.0f} vs single env {ours:,.0f} | ratio {ours_v / ours:.1f}")
    n_sub = presliding_env.AxisParams().substeps
    print(f"(each PreslidingAxis step = one 500 µs control period = {n_sub} plant sub-steps; numpy {np.__version__})")


if __name__ == "__main__":
    main()
