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
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from presliding_env.benchmark import evaluate, make_suite, summarize

from .model_io import POLICY_ENV_KEYS, VECNORM_FILE, FrozenPolicy
from .safe_io import append_jsonl, atomic_write, read_jsonl, save_vecnormalize

EVAL_FILE = "evaluations.jsonl"
EVAL_SEED = 1000  # scenario draw of the training evaluation (the benchmark uses seed 0)


def evaluate_suites(
    policy: Any, suites: dict[str, list[Any]], seed: int
) -> tuple[list[dict[str, Any]], dict[str, dict[str, Any]]]:
    """All records and one summary per suite, each suite run on its own (as ``evaluate`` of
    that suite alone: a multi-stop scenario gives one record per stop)."""
    records: list[dict[str, Any]] = []
    per_suite = {}
    for name, scenarios in suites.items():
        recs = evaluate(policy, scenarios, seeds=[seed])
        per_suite[name] = summarize(recs)[0]
        records += recs
    return records, per_suite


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
        evaluate_at_start: bool = False,
        eval_at_minutes: tuple[float, ...] | list[float] = (),
        max_train_minutes: float | None = None,
    ) -> None:
        super().__init__(verbose)
        self.on_evaluation = on_evaluation
        self.evaluate_at_start = evaluate_at_start  # record the untrained policy (the base controller's level)
        # training time marks [s]: evaluate when the training time (wall time minus the time spent
        # in these evaluations) passes each; stop after max_train_minutes (evaluating there too)
        self.max_train_s = None if max_train_minutes is None else 60.0 * max_train_minutes
        marks = {60.0 * m for m in eval_at_minutes} | ({self.max_train_s} if self.max_train_s else set())
        self._marks = sorted(m for m in marks if self.max_train_s is None or m <= self.max_train_s)
        self._eval_s = 0.0
        self.run_dir = Path(run_dir)
        self.policy_env_kwargs = {k: v for k, v in env_kwargs.items() if k in POLICY_ENV_KEYS}
        self.eval_freq = eval_freq
        self.suites = {name: make_suite(name, seed, size) for name in suites}
        self._t0 = time.monotonic()
        self.seed = seed
        self.best: tuple[float, float] | None = None
        self._next = 0
        self._last_logged = 0
        log = self.run_dir / EVAL_FILE
        if log.exists():  # resumed run: keep the best score so far
            for row in read_jsonl(log, ("timesteps", "summary")):
                if int(row["timesteps"]) == 0:
                    continue  # the untrained policy's row is no candidate
                key = score_key(row["summary"])
                self.best = key if self.best is None or key > self.best else self.best
                self._last_logged = max(self._last_logged, int(row["timesteps"]))

    def _on_training_start(self) -> None:
        self._t0 = time.monotonic()
        self._next = (self.num_timesteps // self.eval_freq + 1) * self.eval_freq
        due = (self.num_timesteps // self.eval_freq) * self.eval_freq
        if self.evaluate_at_start and self.num_timesteps == 0 and not self._last_logged:
            self.run_evaluation(candidate=False)
        elif due > self._last_logged and due > 0:
            # resumed from a checkpoint saved at an evaluation step whose evaluation never
            # finished (killed in between): do it now, so the curve has no hole
            self.run_evaluation()

    def train_s(self, now: float | None = None) -> float:
        """Seconds of training since this process started it, evaluations excluded."""
        return (time.monotonic() if now is None else now) - self._t0 - self._eval_s

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next += self.eval_freq
            self.run_evaluation()
        elif self._marks and (t := self.train_s()) >= self._marks[0]:
            self._marks = [m for m in self._marks if m > t]
            self.run_evaluation()
        return self.max_train_s is None or self.train_s() < self.max_train_s

    def run_evaluation(self, candidate: bool = True) -> dict[str, Any]:
        """Evaluate now; ``candidate=False`` (the untrained policy) records the row but never
        becomes ``best_model.zip``: a residual net at its initialization is not a trained model."""
        t_start = time.monotonic()
        train_s = self.train_s(t_start)
        vec_norm = self.model.get_vec_normalize_env()
        frozen = copy.deepcopy(vec_norm) if vec_norm is not None else None
        if frozen is not None:
            frozen.venv = None  # type: ignore[assignment]
            frozen.training = False
        policy = FrozenPolicy(self.model, frozen, self.policy_env_kwargs, "agent", torch_threads=None)
        records, per_suite = evaluate_suites(policy, self.suites, self.seed)
        summary = summarize(records)[0]
        episodes = list(self.model.ep_info_buffer or [])
        returns = [ep["r"] for ep in episodes]
        row = {
            "timesteps": int(self.num_timesteps),
            "wall_s": t_start - self._t0,  # since this process started training
            "train_s": train_s,  # the same without the time spent in these evaluations
            "summary": summary,
            "train_return_mean": float(np.mean(returns)) if returns else None,
            # per step: early in training only short episodes have ended, which biases the mean return
            "train_return_per_step": float(np.mean([ep["r"] / ep["l"] for ep in episodes])) if episodes else None,
        }
        if len(self.suites) > 1:
            row["suites"] = per_suite
        self.logger.record("eval/median_settling_ms", 1e3 * summary["median_settling_time_s"])
        self.logger.record("eval/p90_settling_ms", 1e3 * summary["p90_settling_time_s"])
        self.logger.record("eval/fraction_settled", summary["fraction_settled"])
        self.logger.record("eval/median_overshoot_um", 1e3 * summary["median_overshoot_mm"])
        append_jsonl(self.run_dir / EVAL_FILE, row)
        key = score_key(summary)
        if candidate and (self.best is None or key > self.best):
            self.best = key
            atomic_write(self.run_dir / "best_model.zip", lambda tmp: self.model.save(tmp))
            if vec_norm is not None:
                save_vecnormalize(vec_norm, self.run_dir / ("best_" + VECNORM_FILE))
        self._eval_s += time.monotonic() - t_start
        if self.on_evaluation is not None:
            self.on_evaluation(row)
        if self.verbose:
            print(
                f"eval @ {self.num_timesteps}: settled {100 * summary['fraction_settled']:.0f}%, "
                f"median {1e3 * summary['median_settling_time_s']:.1f} ms"
            )
        return row
