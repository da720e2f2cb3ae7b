"""Compile the package's numba kernels into their cache before the test session spreads over
its workers (tests/conftest.py runs the groups side by side).

A fresh clone, or any edit of the package (the cache key is a hash of its whole source),
leaves the cache cold; every xdist worker, and every subprocess a test starts before the
first compile is written, would otherwise compile the same kernels again, about 20 s each.

    python tests/warm_kernels.py loop|envs
"""

from __future__ import annotations

import sys
import time
from pathlib import Path


def warm_loop() -> None:
    """The closed-loop kernels: one simulated move, and a batch of them."""
    import presliding_env as pe
    from presliding_env.benchmark import evaluate, make_suite

    pe.simulate(pe.settling_move(0.1, hold_s=0.02), "p-pi")
    evaluate("p-pi", make_suite("settle", 0, "reduced")[:2])


def warm_envs() -> None:
    """The environments' kernels (single and vector) and the ILC update."""
    import gymnasium as gym
    import numpy as np

    import presliding_env as pe
    from presliding_env.envs.vector_env import PreslidingAxisVectorEnv
    from presliding_env.ilc import ILC

    env = gym.make("PreslidingAxis-v0")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    vec = PreslidingAxisVectorEnv(num_envs=2)
    vec.reset(seed=0)
    vec.step(vec.action_space.sample())
    ref = pe.settling_move(0.1, hold_s=0.02)
    ILC().update(np.zeros(ref.n_steps), np.zeros(ref.n_steps), ref)


GROUPS = {"loop": warm_loop, "envs": warm_envs}


def marker(group: str) -> Path:
    """The file that says ``group`` is compiled for today's package source: in the cache folder
    next to the sources, so clearing the cache clears it too (an edit changes the stamp).  It
    does not know the CPU or the numba version; after a change of those the workers compile
    for themselves, as without the warm-up."""
    from presliding_env._jit import PACKAGE_DIR, SOURCE_STAMP

    return PACKAGE_DIR / "__pycache__" / f"warmed-{group}-{SOURCE_STAMP[:16]}"


if __name__ == "__main__":
    t0 = time.perf_counter()
    GROUPS[sys.argv[1]]()
    try:
        marker(sys.argv[1]).touch()
    except OSError:  # a read-only package folder: the kernels are cached elsewhere; warm again next time
        pass
    print(f"{sys.argv[1]}: {time.perf_counter() - t0:.1f} s")
