"""Sweeps and tuning on an embedded local Ray Tune: trials write ordinary run folders, an
interrupted sweep finishes when the same command runs again, and Optuna + ASHA tune."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("ray.tune")
pytest.importorskip("optuna")
pytest.importorskip("stable_baselines3")
# one worker runs these one after the other: each starts a local Ray cluster on every core, and
# two side by side took 100 s instead of 45
pytestmark = pytest.mark.xdist_group("ray")

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
TINY = ["learning_starts=32", "batch_size=16", "buffer_size=4000", "policy_kwargs={net_arch: [8, 8]}", "n_envs=1"]


def _sweep(out: Path, timesteps: int, every: int) -> list[str]:
    return [sys.executable, "-m", "agents", "sweep", "--algos", "sac", "--seeds", "0,1", "--timesteps", str(timesteps),
            "--out", str(out), "--hyperparams", *TINY, f"eval_freq={every}", "checkpoint_freq=200",
            "--table-suites", "settle", "--size", "reduced"]  # fmt: skip


def _evaluations(run: Path) -> list[int]:
    return [json.loads(x)["timesteps"] for x in (run / "evaluations.jsonl").read_text().splitlines() if x]


@pytest.mark.slow  # about 45 s alone: Ray, two sweep and two tune trials
def test_a_sweep_and_a_tune_on_one_local_ray_cluster(tmp_path):
    """`agents sweep` (two tiny SAC runs) and then `agents tune` (Optuna + ASHA, two trials) in
    one process, as a script calling both would: the tune reuses the sweep's local Ray cluster
    (one start-up instead of two)."""
    out, tuned = tmp_path / "sweep", tmp_path / "tune"
    fixed = ["learning_starts=32", "buffer_size=2000", "eval_freq=50", "checkpoint_freq=50", "n_envs=1"]
    tune = ["tune", "--algo", "sac", "--trials", "2", "--timesteps", "100", "--out", str(tuned), "--hyperparams",
            *fixed]  # fmt: skip
    code = (
        "import sys\nfrom agents.__main__ import main\n"
        f"rc = main({_sweep(out, 100, 50)[3:]!r})\nprint('sweep exit', rc, flush=True)\n"
        f"sys.exit(rc or main({tune!r}))"
    )
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0 and "sweep exit 0" in r.stdout, r.stderr[-3000:]
    sweep_out, tune_out = r.stdout.split("sweep exit 0")
    for seed in (0, 1):
        run = out / f"sac-seed{seed}"
        assert (run / "model.zip").exists() and _evaluations(run) == [50, 100]
        assert json.loads((run / "config.json").read_text())["seed"] == seed
    assert (out / "learning_curves.png").stat().st_size > 10_000
    assert sweep_out.count("| sac-seed") == 2 and "| IQM of 2 [95 % CI] | settle |" in sweep_out  # per-seed table
    from agents.model_io import load_agent

    final = load_agent(out / "sac-seed1", prefer_best=False)  # a trial's folder is an agents run
    assert final.model.num_timesteps == 100
    best = json.loads((tuned / "best.json").read_text())
    assert best["trials"] == 2 and set(best["best_config"]) >= {"learning_rate", "gamma", "net_width"}
    assert len(list(tuned.glob("trial-*/config.json"))) == 2  # every trial is an agents run folder
    assert list(tuned.glob("trial-*/model.zip"))  # at least the one ASHA let finish saved its model
    assert "best median settling" in tune_out


@pytest.mark.slow  # about 4 min on a 2-core machine: two sweeps of 3000 steps and a Ray restore
def test_an_interrupted_sweep_finishes_when_run_again(tmp_path):
    out = tmp_path / "sweep"
    cmd = _sweep(out, 3000, 1000)
    proc = subprocess.Popen(cmd, cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.time() + 300
    while not (out / "sac-seed0" / "checkpoints" / "400").exists() and time.time() < deadline:
        time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    log, _ = proc.communicate(timeout=300)
    assert "interrupted" in log
    before = {s: max([0] + [int(p.name) for p in (out / f"sac-seed{s}" / "checkpoints").iterdir() if p.name.isdigit()])
              for s in (0, 1)}  # fmt: skip
    assert min(before.values()) < 3000
    r = subprocess.run(cmd, cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "resuming the unfinished trials" in r.stdout
    for s in (0, 1):
        assert _evaluations(out / f"sac-seed{s}") == [1000, 2000, 3000]  # nothing evaluated twice


def test_without_ray_sweep_names_the_extra():
    code = "import sys; sys.modules['ray'] = None; from agents.__main__ import main; sys.exit(main(['sweep']))"
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=ENV, capture_output=True, text=True)
    assert r.returncode == 3
    assert "pip install -e '.[agents,sweep]' torch==2.13.0" in r.stderr and "Traceback" not in r.stderr
