"""Sweeps and hyperparameter tuning on Ray Tune (``python -m agents sweep`` / ``tune``).

Every trial is one :func:`agents.train.train` run writing the same run folder as
``python -m agents train`` (``<out>/<algo>-seed<seed>`` for a sweep, ``<out>/trial-<id>``
for tuning), so ``curves``, ``evaluate`` and ``ship`` work on it.  Ray runs embedded and local
by default (nothing to start; ``address="auto"`` or ``"HOST:PORT"`` joins a running cluster),
each trial reserving ``cpus_per_trial`` CPUs.  Tune keeps the experiment state in
``<out>/ray``: running the same command again after an interrupt restores it and finishes
the unfinished trials, each of which resumes from its own newest checkpoint.

``tune`` searches hyperparameters with Optuna as Tune's search algorithm and stops weak
trials early with ASHA on the training evaluation's median settling time (reported after
every evaluation).  Needs the ``sweep`` extra (Ray Tune and Optuna).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

SWEEP_EXTRA = "pip install -e '.[agents,sweep]' torch==2.13.0"


def require_ray() -> None:
    try:
        import optuna  # noqa: F401
        import ray  # noqa: F401
        from ray import tune  # noqa: F401
    except ImportError:
        raise ImportError(f"sweep and tune need Ray Tune and Optuna: {SWEEP_EXTRA}") from None


def _init_ray(address: str | None) -> None:
    import ray

    if ray.is_initialized():
        return
    os.environ.setdefault("RAY_DISABLE_IMPORT_WARNING", "1")
    if address:
        ray.init(address=address, log_to_driver=False)
    else:
        ray.init(num_cpus=os.cpu_count(), include_dashboard=False, log_to_driver=False, configure_logging=False)


def _settling_ms(summary: dict[str, Any]) -> float:
    t = summary["median_settling_time_s"]
    return 1e3 * t if t == t and t != float("inf") else 1e6


def _train_trial(config: dict[str, Any]) -> None:
    """Ray Tune function trainable: one agents.train run, reporting every evaluation."""
    import numba
    from ray import tune

    from .safe_io import read_jsonl
    from .train import train

    # the trial's vector env steps in as many numba threads as the trial has CPUs (serial for one)
    numba.set_num_threads(max(1, min(int(config.get("cpus", 1)), numba.config.NUMBA_NUM_THREADS)))  # type: ignore[attr-defined]

    out = Path(config["run_dir"])
    resume = (out / "config.json").exists()

    def report(row: dict[str, Any], final: bool = False) -> None:
        if row["timesteps"] >= config["timesteps"] and not final:
            return  # reported once train() has saved the final model (Tune stops a trial at its budget)
        s = row["summary"]
        tune.report({"median_settling_ms": _settling_ms(s), "fraction_settled": s["fraction_settled"],
                     "timesteps": row["timesteps"]})  # fmt: skip

    train(
        None if resume else config["algo"],
        None if resume else config["env_id"],
        out,
        timesteps=config["timesteps"],
        seed=None if resume else config["seed"],
        hyperparams=None if resume else config.get("hyperparams"),
        resume=resume,
        progress_bar=False,
        on_evaluation=report,
    )
    log = out / "evaluations.jsonl"
    rows = read_jsonl(log, ("timesteps", "summary")) if log.exists() else []
    if rows:
        report(rows[-1], final=True)


def _tuner(trainable: Any, storage: Path, name: str, param_space: dict[str, Any], tune_config: Any, cpus: int) -> Any:
    from ray import tune

    path = storage / name
    resources = tune.with_resources(trainable, {"cpu": cpus})
    if tune.Tuner.can_restore(str(path)):
        print(f"resuming the unfinished trials of {path}")
        return tune.Tuner.restore(str(path), resources, resume_unfinished=True, resume_errored=True)
    run_config = tune.RunConfig(name=name, storage_path=str(storage), verbose=0)
    return tune.Tuner(resources, param_space=param_space, tune_config=tune_config, run_config=run_config)


def run_sweep(
    algos: list[str],
    seeds: list[int],
    env_id: str,
    timesteps: int,
    out: Path,
    hyperparams: list[str] | None = None,
    address: str | None = None,
    cpus_per_trial: int = 1,
) -> list[Path]:
    """Every (algo, seed) as a Ray Tune trial; returns the run folders."""
    require_ray()
    from ray import tune

    for algo in algos:  # every setting checked before Ray starts
        validate_trial_settings(algo, env_id, hyperparams)

    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    _init_ray(address)
    pairs = [(a, s) for a in algos for s in seeds]
    space = {
        "cpus": cpus_per_trial,
        "pair": tune.grid_search([f"{a}:{s}" for a, s in pairs]),
        "env_id": env_id,
        "timesteps": timesteps,
        "hyperparams": list(hyperparams or []),
        "out": str(out),
    }

    def trainable(config: dict[str, Any]) -> None:
        algo, seed = config["pair"].split(":")
        _train_trial(
            {**config, "algo": algo, "seed": int(seed), "run_dir": str(Path(config["out"]) / f"{algo}-seed{seed}")}
        )

    tuner = _tuner(trainable, out / "ray", "sweep", space, tune.TuneConfig(max_concurrent_trials=None), cpus_per_trial)
    results = tuner.fit()
    for r in results:
        if r.error:
            print(f"trial {r.config.get('pair')} failed: {r.error}")
    return [out / f"{a}-seed{s}" for a, s in pairs]


class SweepIncomplete(RuntimeError):
    """A sweep or tune ended without the results it reports (interrupted, or its trials failed)."""


def validate_trial_settings(algo: str, env_id: str, hyperparams: list[str] | None) -> None:
    """What ``agents train`` checks before it makes a run folder, for a trial's settings."""
    from .config import check_buildable, load_config
    from .train import _materialize, check_env_kwargs

    run, algo_kwargs = load_config(algo, env_id, hyperparams)
    check_env_kwargs(env_id, run)
    check_buildable(algo, algo_kwargs, _materialize)


def search_space(algo: str) -> dict[str, Any]:
    """Optuna's search space for ``algo`` (as ``--hyperparams`` overrides)."""
    from ray import tune

    common = {
        "learning_rate": tune.loguniform(1e-4, 3e-3),
        "gamma": tune.choice([0.98, 0.99, 0.995]),
        "net_width": tune.choice([32, 64, 128]),
    }
    if algo == "ppo":
        return {**common, "n_epochs": tune.choice([3, 5, 10]), "clip_range": tune.uniform(0.1, 0.3)}
    return {**common, "batch_size": tune.choice([128, 256, 512]), "tau": tune.loguniform(0.002, 0.05)}


def _as_overrides(config: dict[str, Any]) -> list[str]:
    out = []
    for k, v in config.items():
        if k == "net_width":
            out.append(f"policy_kwargs={{net_arch: [{int(v)}, {int(v)}]}}")
        elif k in ("learning_rate", "gamma", "batch_size", "tau", "n_epochs", "clip_range"):
            out.append(f"{k}={int(v) if k in ('batch_size', 'n_epochs') else float(v)}")
    return out


def run_tune(
    algo: str,
    trials: int,
    env_id: str,
    timesteps: int,
    out: Path,
    address: str | None = None,
    cpus_per_trial: int = 1,
    seed: int = 0,
    grace_steps: int | None = None,
    hyperparams: list[str] | None = None,
) -> dict[str, Any]:
    """Optuna search + ASHA stopping; returns the best trial's config and median settling ms."""
    require_ray()
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler
    from ray.tune.search.optuna import OptunaSearch

    from .config import ConfigError, load_config

    validate_trial_settings(algo, env_id, hyperparams)
    run, _ = load_config(algo, env_id, hyperparams)
    eval_every = run["eval_freq"]
    if timesteps < eval_every:
        raise ConfigError(
            f"--timesteps {timesteps} is below the config's eval_freq {eval_every}: a trial would end before its "
            f"first evaluation, whose median settling time is what tune minimises; use --timesteps ≥ {eval_every} "
            f"or --hyperparams eval_freq=N with N ≤ {timesteps}"
        )
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    _init_ray(address)
    fixed = list(hyperparams or [])
    space = {
        **search_space(algo),
        "algo": algo,
        "env_id": env_id,
        "timesteps": timesteps,
        "out": str(out),
        "seed": seed,
        "cpus": cpus_per_trial,
    }

    def trainable(config: dict[str, Any]) -> None:
        trial_dir = Path(config["out"]) / f"trial-{tune.get_context().get_trial_id()}"
        overrides = fixed + _as_overrides(config)
        _train_trial({**config, "hyperparams": overrides, "run_dir": str(trial_dir)})

    grace = grace_steps or min(timesteps, max(eval_every, timesteps // 4))
    scheduler = ASHAScheduler(time_attr="timesteps", max_t=timesteps, grace_period=grace, reduction_factor=2)
    tune_config = tune.TuneConfig(
        metric="median_settling_ms", mode="min", search_alg=OptunaSearch(seed=seed), scheduler=scheduler,
        num_samples=trials,
    )  # fmt: skip
    tuner = _tuner(trainable, out / "ray", "tune", space, tune_config, cpus_per_trial)
    results = tuner.fit()
    scored = [r for r in results if r.metrics and r.metrics.get("median_settling_ms") is not None]
    if not scored:
        raise SweepIncomplete(
            f"no trial of {out} has reported an evaluation yet (interrupted, or every trial failed: errors above); "
            f"run the same command again to resume the unfinished trials"
        )
    best = results.get_best_result(metric="median_settling_ms", mode="min")
    best_cfg = {k: best.config[k] for k in search_space(algo)}
    summary = {
        "best_config": best_cfg,
        "overrides": _as_overrides(best_cfg),
        "median_settling_ms": best.metrics.get("median_settling_ms"),
        "trials": len(results),
    }
    (out / "best.json").write_text(json.dumps(summary, indent=1, default=float))
    return summary
