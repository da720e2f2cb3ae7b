"""Ship a trained run into ``agents/zoo/<name>/`` (``python -m agents ship``).

A zoo entry holds ``model.zip``, ``vecnormalize.npz`` (if used), ``config.json`` (the run's,
with the chosen checkpoint), ``train_command.txt`` and ``evaluation.json`` — the benchmark
records and summaries of the shipped model next to P-PI and P-PI-FFFO on every suite.  A
searched controller (``agents search``) has no model files: its ``config.json`` holds the
controller, and ``train_command.txt`` the search command.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

from presliding_env.benchmark import SUITES, summarize

from .compare import ZOO_DIR, benchmark_records
from .config import load_config
from .model_io import CONFIG_FILE, CONTROLLER_KIND, VECNORM_FILE, ControllerAgent, find_model_file, load_agent
from .policy_search import SHIPPED, recorded_recipe


def search_command(cfg: dict, name: str) -> str:
    """The ``agents search`` command that reproduces a searched controller's run (its recipe
    seed; the other recipe settings are the shipped recipe's, which :func:`ship` checks)."""
    cmd = f"python -m agents search --seeds {cfg['recipe_seed']}"
    if cfg["generations"] != SHIPPED.generations:
        cmd += f" --generations {cfg['generations']}"
    if cfg["population"] != SHIPPED.population:
        cmd += f" --population {cfg['population']}"
    return cmd + f" --out runs/{name}"


def train_command(cfg: dict, name: str) -> str:
    """The ``agents train`` command that reproduces a run: its differences to the yml config
    become ``--hyperparams`` / ``--env-kwargs``."""
    run0, hp0 = load_config(cfg["algo"], cfg["env_id"])
    run, hp = cfg["run"], dict(cfg["hyperparams"])
    if "policy_kwargs" in hp:  # runs before the fix saved SB3's in-place addition
        hp["policy_kwargs"] = {k: v for k, v in hp["policy_kwargs"].items() if not (k == "use_sde" and v is False)}
    cmd = f"python -m agents train --algo {cfg['algo']} --env {cfg['env_id']} --seed {cfg['seed']}"
    cmd += f" --timesteps {run['n_timesteps']}"
    if run["n_envs"] != run0["n_envs"]:
        cmd += f" --n-envs {run['n_envs']}"
    env_diff = {k: v for k, v in run["env_kwargs"].items() if run0["env_kwargs"].get(k) != v}
    if env_diff:
        cmd += " --env-kwargs " + " ".join(f"{k}={json.dumps(v)}" for k, v in env_diff.items())
    skip = ("n_timesteps", "n_envs", "env_kwargs")
    hp_diff = {k: v for k, v in {**hp, **run}.items() if k not in skip and {**hp0, **run0}.get(k) != v}
    if hp_diff:
        cmd += " --hyperparams " + " ".join(f"'{k}={json.dumps(v)}'" for k, v in hp_diff.items())
    return cmd + f" --out runs/{name}"


NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}")


def check_name(name: str) -> str:
    """A zoo entry name: letters, digits, '.', '_', '-' (no path), at most 64 characters."""
    if not NAME_PATTERN.fullmatch(name) or name in (".", ".."):
        raise ValueError(f"--name {name!r} must be a plain name (letters, digits, '.', '_', '-'), not a path")
    return name


def ship(
    run_dir: Path,
    name: str,
    use_best: bool = True,
    seeds: tuple[int, ...] = (0,),
    zoo: Path = ZOO_DIR,
    force: bool = False,
) -> Path:
    """Copy a run's model into ``zoo/<name>/`` and evaluate it; an existing entry needs ``force``."""
    run_dir = Path(run_dir)
    dest = zoo / check_name(name)
    if dest.exists() and not force:
        raise FileExistsError(f"zoo entry {dest} exists; pass --force to replace it")
    agent = load_agent(run_dir, prefer_best=use_best)  # refuse a broken run before touching the zoo
    if isinstance(agent, ControllerAgent):  # a searched controller: config.json is all there is
        _check_reproducible(run_dir, agent.config)
        model_file = None
        cfg = {**agent.config, "kind": CONTROLLER_KIND, "name": name, "shipped_from": f"{run_dir.name}/{CONFIG_FILE}"}
        command = search_command(cfg, name) + (
            f"\n# then: python -m agents ship --run runs/{name}/search-seed{cfg['recipe_seed']} --name {name}\n"
        )
    else:
        model_file = find_model_file(run_dir, prefer_best=use_best)
        cfg = json.loads((run_dir / CONFIG_FILE).read_text())
        cfg.update(name=name, shipped_from=f"{run_dir.name}/{model_file.name}")
        command = (
            train_command(cfg, name)
            + f"\n# then: python -m agents ship --run runs/{name} --name {name}"
            + f"{' --final' if not model_file.name.startswith('best_') else ''}\n"
        )
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    if model_file is not None:
        shutil.copy(model_file, dest / "model.zip")
        vn = run_dir / (("best_" if model_file.name.startswith("best_") else "") + VECNORM_FILE)
        if vn.exists():
            shutil.copy(vn, dest / VECNORM_FILE)
    (dest / CONFIG_FILE).write_text(json.dumps(cfg, indent=2))
    (dest / "train_command.txt").write_text(command)
    write_evaluation(dest, name, seeds)
    return dest


def _check_reproducible(run_dir: Path, cfg: dict) -> None:
    """A searched controller ships only if ``agents search`` reproduces it: the shipped recipe,
    but for the generations and population its command can set."""
    recorded = recorded_recipe(cfg)
    differs = [k for k, v in SHIPPED._asdict().items() if k not in ("generations", "population") and recorded[k] != v]
    if differs:
        raise ValueError(
            f"{run_dir} was searched with other settings than `agents search` runs ({', '.join(differs)}); "
            "its train_command.txt could not reproduce it"
        )


def write_evaluation(dest: Path, name: str | None = None, seeds: tuple[int, ...] = (0,)) -> dict:
    """(Re-)evaluate a zoo entry on every suite next to P-PI and P-PI-FFFO into evaluation.json.

    The shipped file is what ``tests/test_zoo_drift.py`` holds the model to: re-running this
    is for an intended change of the benchmark (a new suite, a fixed observation), never to
    hide a drift.
    """
    agent = load_agent(dest, name=name or dest.name)
    evaluation = {}
    for suite in SUITES:
        records = benchmark_records([agent], suite, list(seeds))
        evaluation[suite] = {"summary": summarize(records), "records": records}
    (dest / "evaluation.json").write_text(json.dumps(evaluation, indent=1, default=float))
    return evaluation
