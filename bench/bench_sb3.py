"""SB3 training throughput: how much of the learner's time the environment costs.

Run: python bench/bench_sb3.py [--steps 3000]

* SAC on PreslidingAxis-v0 vs the same SAC on Pendulum-v1 (both one env, 64x64 networks as
  in agents/configs, one gradient step per env step), interleaved twice in this run: the
  ratio of steps/s is the share of time left to the learner (goal ≥ 0.9: the env costs < 10 %).
* PPO on PreslidingAxis-v0 with the native vector env (presliding_env.sb3.SB3VecEnv) vs PPO
  with DummyVecEnv of single envs, same n_envs and hyperparameters.
Setup, compilation and SB3's first rollout are excluded from the timings.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym

import presliding_env  # noqa: F401


class _Timer:
    def __init__(self) -> None:
        from stable_baselines3.common.callbacks import BaseCallback

        outer = self

        class CB(BaseCallback):
            def _on_training_start(self) -> None:
                outer.t0, outer.n0 = None, 0

            def _on_step(self) -> bool:
                if outer.t0 is None and self.num_timesteps >= outer.warmup:
                    outer.t0, outer.n0 = time.perf_counter(), self.num_timesteps
                return True

            def _on_training_end(self) -> None:
                outer.rate = (self.num_timesteps - outer.n0) / (time.perf_counter() - outer.t0)

        self.callback = CB()
        self.warmup = 0
        self.t0: float | None = None
        self.n0 = 0
        self.rate = float("nan")


def sac_rate(env_id: str, steps: int) -> float:
    from stable_baselines3 import SAC

    timer = _Timer()
    timer.warmup = 300
    env = gym.make(env_id)
    model = SAC("MlpPolicy", env, learning_starts=200, batch_size=256, train_freq=1, gradient_steps=1, seed=0,
                device="cpu", policy_kwargs={"net_arch": [64, 64]})  # fmt: skip
    model.learn(steps + timer.warmup, callback=timer.callback)
    return timer.rate


def ppo_rate(native: bool, n_envs: int, steps: int) -> float:
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from presliding_env.sb3 import SB3VecEnv

    timer = _Timer()
    n_steps = 256
    timer.warmup = n_envs * n_steps
    venv = SB3VecEnv("PreslidingAxis-v0", n_envs=n_envs) if native else make_vec_env("PreslidingAxis-v0", n_envs)
    model = PPO("MlpPolicy", venv, n_steps=n_steps, batch_size=1024, n_epochs=4, seed=0, device="cpu")
    model.learn(steps + timer.warmup, callback=timer.callback)
    return timer.rate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=1500, help="timed SAC steps per run (PPO: 60x)")
    ap.add_argument("--n-envs", type=int, default=32, help="PPO envs")
    ap.add_argument("--threads", type=int, default=1, help="torch threads (default 1, as agents train uses)")
    args = ap.parse_args()
    import torch

    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} thread(s)")
    ours, pend = [], []
    for _ in range(2):  # interleaved, so drifts in machine load hit both alike
        ours.append(sac_rate("PreslidingAxis-v0", args.steps))
        pend.append(sac_rate("Pendulum-v1", args.steps))
    o, q = sum(ours) / 2, sum(pend) / 2
    runs = ", ".join(f"{a:.0f}/{b:.0f}" for a, b in zip(ours, pend, strict=True))
    print(
        f"SAC  PreslidingAxis-v0 {o:8.1f} steps/s | Pendulum-v1 {q:8.1f} steps/s | ratio {o / q:.2f}"
        f" (goal >= 0.9; {runs})"
    )
    native = ppo_rate(True, args.n_envs, 60 * args.steps)
    dummy = ppo_rate(False, args.n_envs, 60 * args.steps)
    print(
        f"PPO  native vector env {native:8.0f} steps/s | DummyVecEnv of {args.n_envs} single envs {dummy:8.0f} "
        f"steps/s | ratio {native / dummy:.2f}"
    )


if __name__ == "__main__":
    main()
