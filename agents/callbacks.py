"""Training callbacks: periodic settling-time evaluation on a benchmark suite.

:class:`SettlingEvalCallback` runs :func:`presliding_env.benchmark.evaluate` with the current
deterministic policy (observation normalization frozen at the training statistics) every
``eval_freq`` environment steps, logs ``eval/median_settling_ms``, ``eval/p90_settling_ms``,
``eval/fraction_settled`` and ``eval/median_overshoot_um`` to the SB3 logger (tensorboard),
appends them with the mean training return to ``evaluations.jsonl`` and saves the best model
(highest fraction settled, then lowest median settling time) as ``best_model.zip``.
"""

from __future__ import annotations

import copy
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from presliding_env.benchmark import evaluate, make_suite, summarize

from .model_io import POLICY_ENV_KEYS, VECNORM_FILE, FrozenPolicy
from .safe_io import atomic_write, save_vecnormalize

EVAL_FILE = "evaluations.jsonl"
EVAL_SEED = 1000  # scenario draw of the training evaluation (the benchmark uses seed 0)


def score_key(summary: dict[str, Any]) -> tuple[float, float]:
    """Larger is better: fraction settled first, then a shorter median settling time."""
    t = summary["median_settling_time_s"]
    return (summary["fraction_settled"], -t if math.isfinite(t) else -math.inf)


class SettlingEvalCallback(BaseCallback):
    def __init__(
        self,
        run_dir: Path,
        env_kwargs: dict[str, Any],
        eval_freq: int,
        suites: tuple[str, ...] | list[str] = ("settle",),
        size: str = "reduced",
        seed: int = EVAL_SEED,
        verbose: int = 0,
        on_evaluation: Any = None,
    ) -> None:
        super().__init__(verbose)
        self.on_evaluation = on_evaluation
        self.run_dir = Path(run_dir)
        self.policy_env_kwargs = {k: v for k, v in env_kwargs.items() if k in POLICY_ENV_KEYS}
        self.eval_freq = eval_freq
        self.suites = {name: make_suite(name, seed, size) for name in suites}
        self.scenarios = [sc for scenarios in self.suites.values() for sc in scenarios]
        self._t0 = time.monotonic()
        self.seed = seed
        self.best: tuple[float, float] | None = None
        self._next = 0
        self._last_logged = 0
        log = self.run_dir / EVAL_FILE
        if log.exists():  # resumed run: keep the best score so far
            for line in log.read_text().splitlines():
                row = json.loads(line)
                key = score_key(row["summary"])
                self.best = key if self.best is None or key > self.best else self.best
                self._last_logged = max(self._last_logged, int(row["timesteps"]))

    def _on_training_start(self) -> None:
        self._t0 = time.monotonic()
        self._next = (self.num_timesteps // self.eval_freq + 1) * self.eval_freq
        due = (self.num_timesteps // self.eval_freq) * self.eval_freq
        if due > self._last_logged and due > 0:
            # resumed from a checkpoint saved at an evaluation step whose evaluation never
            # finished (killed in between): do it now, so the curve has no hole
            self.run_evaluation()

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next += self.eval_freq
            self.run_evaluation()
        return True

    def run_evaluation(self) -> dict[str, Any]:
        vec_norm = self.model.get_vec_normalize_env()
        frozen = copy.deepcopy(vec_norm) if vec_norm is not None else None
        if frozen is not None:
            frozen.venv = None  # type: ignore[assignment]
            frozen.training = False
        policy = FrozenPolicy(self.model, frozen, self.policy_env_kwargs, "agent")
        records = evaluate(policy, self.scenarios, seeds=[self.seed])
        summary = summarize(records)[0]
        returns = [ep["r"] for ep in self.model.ep_info_buffer] if self.model.ep_info_buffer else []
        row = {
            "timesteps": int(self.num_timesteps),
            "wall_s": time.monotonic() - self._t0,  # since this process started training
            "summary": summary,
            "train_return_mean": float(np.mean(returns)) if returns else None,
        }
        if len(self.suites) > 1:
            row["suites"] = {
                suite: summarize([r for r in records if r["scenario"] in {sc.name for sc in scs}])[0]
                for suite, scs in self.suites.items()
            }
        self.logger.record("eval/median_settling_ms", 1e3 * summary["median_settling_time_s"])
        self.logger.record("eval/p90_settling_ms", 1e3 * summary["p90_settling_time_s"])
        self.logger.record("eval/fraction_settled", summary["fraction_settled"])
        self.logger.record("eval/median_overshoot_um", 1e3 * summary["median_overshoot_mm"])
        with (self.run_dir / EVAL_FILE).open("a") as fh:
            fh.write(json.dumps(row, default=float) + "\n")
        key = score_key(summary)
        if self.best is None or key > self.best:
            self.best = key
            atomic_write(self.run_dir / "best_model.zip", lambda tmp: self.model.save(tmp))
            if vec_norm is not None:
                save_vecnormalize(vec_norm, self.run_dir / ("best_" + VECNORM_FILE))
        if self.on_evaluation is not None:
            self.on_evaluation(row)
        if self.verbose:
            print(
                f"eval @ {self.num_timesteps}: settled {100 * summary['fraction_settled']:.0f}%, "
                f"median {1e3 * summary['median_settling_time_s']:.1f} ms"
            )
        return row
