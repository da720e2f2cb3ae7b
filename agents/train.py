"""Train a residual compensator with SB3 on a presliding-env id (``python -m agents train``).

A run directory holds::

    config.json              algo, env id, run settings, hyperparameters, versions, command
    checkpoints/             rl_model_<steps>_steps.zip (+ _replay_buffer_, _vecnormalize_)
    tb/                      tensorboard logs (SB3 logger, plus eval/* settling metrics)
    evaluations.jsonl        periodic benchmark evaluations (learning curve)
    best_model.zip, best_vecnormalize.pkl    best evaluation so far
    model.zip, vecnormalize.pkl              final model

``resume=True`` continues from the newest complete checkpoint: model, replay buffer and
VecNormalize statistics are restored and only the steps since that checkpoint are redone.
"""

from __future__ import annotations

import copy
import json
import re
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .config import algo_class, load_config
from .model_io import VECNORM_FILE, write_config

CKPT_PREFIX = "rl_model"
OFF_POLICY = ("sac", "td3", "tqc")


@dataclass
class Checkpoint:
    steps: int
    model: Path
    replay_buffer: Path | None
    vecnormalize: Path | None


def find_checkpoint(run_dir: Path, off_policy: bool, normalize: bool) -> Checkpoint | None:
    """Newest checkpoint whose files are all present and whose zip is intact."""
    ck_dir = run_dir / "checkpoints"
    if not ck_dir.exists():
        return None
    found = []
    for f in ck_dir.glob(f"{CKPT_PREFIX}_*_steps.zip"):
        m = re.fullmatch(rf"{CKPT_PREFIX}_(\d+)_steps\.zip", f.name)
        if m:
            found.append((int(m.group(1)), f))
    for steps, f in sorted(found, reverse=True):
        rb = ck_dir / f"{CKPT_PREFIX}_replay_buffer_{steps}_steps.pkl"
        vn = ck_dir / f"{CKPT_PREFIX}_vecnormalize_{steps}_steps.pkl"
        if not zipfile.is_zipfile(f) or (off_policy and not rb.exists()) or (normalize and not vn.exists()):
            continue
        return Checkpoint(steps, f, rb if off_policy else None, vn if normalize else None)
    return None


def _materialize(kwargs: dict[str, Any]) -> dict[str, Any]:
    """YAML-friendly values → SB3 objects (``action_noise: sigma`` → NormalActionNoise)."""
    out = copy.deepcopy(kwargs)  # SB3 edits policy_kwargs in place; keep the config clean
    if isinstance(out.get("action_noise"), (int, float)):
        import numpy as np
        from stable_baselines3.common.noise import NormalActionNoise

        sigma = float(out["action_noise"])
        out["action_noise"] = NormalActionNoise(np.zeros(1), sigma * np.ones(1))
    return out


def _drop_evaluations_after(run_dir: Path, steps: int) -> None:
    """Keep the learning curve consistent with the checkpoint a resumed run restarts from."""
    from .callbacks import EVAL_FILE

    log = run_dir / EVAL_FILE
    if log.exists():
        rows = [ln for ln in log.read_text().splitlines() if ln and json.loads(ln)["timesteps"] <= steps]
        log.write_text("".join(r + "\n" for r in rows))


def make_training_env(env_id: str, n_envs: int, run: dict[str, Any], seed: int, vecnormalize: Path | None = None):
    """Native vector env as an SB3 VecEnv, with VecMonitor and (optionally) VecNormalize."""
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from presliding_env.sb3 import SB3VecEnv

    kwargs = dict(run["env_kwargs"])
    if run.get("max_episode_steps"):
        kwargs["max_episode_steps"] = run["max_episode_steps"]
    venv = VecMonitor(SB3VecEnv(env_id, n_envs=n_envs, **kwargs))
    venv.seed(seed)
    if vecnormalize is not None:
        return VecNormalize.load(str(vecnormalize), venv)
    if run["normalize"]:
        return VecNormalize(venv, norm_obs=True, norm_reward=False, clip_obs=10.0)
    return venv


def train(
    algo: str,
    env_id: str,
    out: Path,
    timesteps: int | None = None,
    seed: int = 0,
    n_envs: int | None = None,
    hyperparams: list[str] | None = None,
    env_kwargs: list[str] | None = None,
    resume: bool = False,
    progress_bar: bool = True,
    eval_suite_size: str = "reduced",
    verbose: int = 0,
) -> Path:
    """Train and save; returns the run directory.  See the module docstring for its layout."""
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback

    from .callbacks import SettlingEvalCallback

    out = Path(out)
    cfg_file = out / "config.json"
    if resume:
        if not cfg_file.exists():
            raise FileNotFoundError(f"--resume: {out} has no config.json to resume from")
        saved = json.loads(cfg_file.read_text())
        algo, env_id, seed = saved["algo"], saved["env_id"], saved["seed"]
        run, algo_kwargs = saved["run"], saved["hyperparams"]
        if timesteps is not None:
            run["n_timesteps"] = timesteps
    else:
        if cfg_file.exists():
            raise FileExistsError(f"{out} already holds a run; use --resume or another --out")
        run, algo_kwargs = load_config(algo, env_id, hyperparams, env_kwargs)
        if timesteps is not None:
            run["n_timesteps"] = timesteps
        if n_envs is not None:
            run["n_envs"] = n_envs
    cls = algo_class(algo)
    out.mkdir(parents=True, exist_ok=True)
    off_policy = algo in OFF_POLICY
    ckpt = find_checkpoint(out, off_policy, run["normalize"]) if resume else None
    if resume:
        _drop_evaluations_after(out, ckpt.steps if ckpt else 0)
    env = make_training_env(
        env_id, run["n_envs"], run, seed + (ckpt.steps if ckpt else 0), ckpt.vecnormalize if ckpt else None
    )
    if ckpt is not None:
        print(f"resuming {out} from its checkpoint at {ckpt.steps} steps")
        model = cls.load(ckpt.model, env=env, device="cpu", tensorboard_log=str(out / "tb"))
        if ckpt.replay_buffer is not None:
            model.load_replay_buffer(ckpt.replay_buffer)
    else:
        model = cls(
            env=env,
            seed=seed,
            device="cpu",
            tensorboard_log=str(out / "tb"),
            verbose=verbose,
            **_materialize(algo_kwargs),
        )
    info = {"algo": algo, "env_id": env_id, "seed": seed, "run": run, "hyperparams": algo_kwargs}
    info.update(normalize=run["normalize"], env_kwargs=run["env_kwargs"], name=out.name)
    write_config(out, info)
    per_env = max(1, run["n_envs"])
    callbacks = CallbackList(
        [
            CheckpointCallback(
                save_freq=max(1, run["checkpoint_freq"] // per_env),
                save_path=str(out / "checkpoints"),
                name_prefix=CKPT_PREFIX,
                save_replay_buffer=off_policy,
                save_vecnormalize=run["normalize"],
            ),
            SettlingEvalCallback(out, run["env_kwargs"], run["eval_freq"], size=eval_suite_size, verbose=verbose),
        ]
    )
    remaining = run["n_timesteps"] - model.num_timesteps
    if remaining > 0:
        model.learn(
            remaining,
            callback=callbacks,
            progress_bar=progress_bar,
            reset_num_timesteps=ckpt is None,
            tb_log_name=algo,
        )
    model.save(out / "model.zip")
    vec_norm = model.get_vec_normalize_env()
    if vec_norm is not None:
        vec_norm.save(str(out / VECNORM_FILE))
    env.close()
    return out
