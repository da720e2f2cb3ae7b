"""Ship a trained run into ``agents/zoo/<name>/`` (``python -m agents ship``).

A zoo entry holds ``model.zip``, ``vecnormalize.pkl`` (if used), ``config.json`` (the run's,
with the chosen checkpoint), ``train_command.txt`` and ``evaluation.json`` — the benchmark
records and summaries of the shipped model next to P-PI and P-PI-FFFO on every suite.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from presliding_env.benchmark import SUITES, summarize

from .compare import ZOO_DIR, benchmark_records
from .model_io import CONFIG_FILE, VECNORM_FILE, find_model_file, load_agent


def ship(run_dir: Path, name: str, use_best: bool = True, seeds: tuple[int, ...] = (0,), zoo: Path = ZOO_DIR) -> Path:
    run_dir = Path(run_dir)
    model_file = find_model_file(run_dir, prefer_best=use_best)
    dest = zoo / name
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy(model_file, dest / "model.zip")
    vn = run_dir / (("best_" if model_file.name.startswith("best_") else "") + VECNORM_FILE)
    if vn.exists():
        shutil.copy(vn, dest / VECNORM_FILE)
    cfg = json.loads((run_dir / CONFIG_FILE).read_text())
    cfg.update(name=name, shipped_from=f"{run_dir.name}/{model_file.name}")
    (dest / CONFIG_FILE).write_text(json.dumps(cfg, indent=2))
    (dest / "train_command.txt").write_text(
        f"python -m agents train --algo {cfg['algo']} --env {cfg['env_id']} --seed {cfg['seed']}"
        f" --timesteps {cfg['run']['n_timesteps']} --out runs/{name}\n"
        f"# then: python -m agents ship --run runs/{name} --name {name}"
        f"{' --final' if not model_file.name.startswith('best_') else ''}\n"
    )
    agent = load_agent(dest, name=name)
    evaluation = {}
    for suite in SUITES:
        records = benchmark_records([agent], suite, list(seeds))
        evaluation[suite] = {"summary": summarize(records), "records": records}
    (dest / "evaluation.json").write_text(json.dumps(evaluation, indent=1, default=float))
    return dest
