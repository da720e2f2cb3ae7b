"""Every shipped model still scores what its evaluation.json recorded: a physics or env
change that silently alters a shipped agent fails here (re-ship or re-train it then)."""

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from agents.compare import zoo_models  # noqa: E402
from agents.model_io import load_agent  # noqa: E402
from presliding_env.benchmark import evaluate, make_suite  # noqa: E402

SETTLE_SAMPLE = 12  # settle scenarios re-run per model (every 9th of the 108)


@pytest.mark.parametrize("model_dir", zoo_models(), ids=lambda p: p.name)
def test_shipped_model_matches_its_recorded_evaluation(model_dir):
    recorded = json.loads((model_dir / "evaluation.json").read_text())
    agent = load_agent(model_dir)
    settle = make_suite("settle", 0)[:: len(make_suite("settle", 0)) // SETTLE_SAMPLE][:SETTLE_SAMPLE]
    # the policy runs in one batch per suite; torch's batched matmuls may round differently
    # for another batch size, so the sample re-runs whole batches where that matters (paper)
    checks = {"settle": settle, "paper": make_suite("paper", 0)}
    for suite, scenarios in checks.items():
        ours = {r["scenario"]: r for r in evaluate(agent, scenarios, seeds=[0], name=agent.name)}
        theirs = {r["scenario"]: r for r in recorded[suite]["records"] if r["controller"] == agent.name}
        assert set(ours) <= set(theirs), f"{suite}: scenarios missing from evaluation.json"
        for name, r in ours.items():
            want = theirs[name]
            if want["settling_time_s"] is None or r["settling_time_s"] is None:
                assert want["settling_time_s"] == r["settling_time_s"], (suite, name)
            else:
                assert abs(r["settling_time_s"] - want["settling_time_s"]) <= 1e-3, (suite, name)  # 2 samples
            assert abs(r["overshoot_mm"] - want["overshoot_mm"]) <= 2e-4, (suite, name)


@pytest.mark.parametrize("model_dir", zoo_models(), ids=lambda p: p.name)
def test_shipped_train_command_still_reproduces_the_run_settings(model_dir):
    """train_command.txt names only the differences to agents/configs/<algo>.yml: after a
    config edit it must still give the shipped run's hyperparameters and env kwargs."""
    import shlex

    from agents.__main__ import build_parser
    from agents.config import load_config

    cfg = json.loads((model_dir / "config.json").read_text())
    line = (model_dir / "train_command.txt").read_text().splitlines()[0]
    argv = shlex.split(line)[3:]  # drop "python -m agents"
    args = build_parser().parse_args(argv)
    run, hp = load_config(args.algo, args.env, args.hyperparams, args.env_kwargs)
    assert (args.algo, args.env, args.seed) == (cfg["algo"], cfg["env_id"], cfg["seed"])
    assert args.timesteps == cfg["run"]["n_timesteps"]
    assert (args.n_envs or run["n_envs"]) == cfg["run"]["n_envs"]
    assert run["env_kwargs"] == cfg["run"]["env_kwargs"]
    # what the model was normalized with (its vecnormalize.npz; release-1 configs saved that as `true`)
    with np.load(model_dir / "vecnormalize.npz", allow_pickle=False) as saved_norm:
        trained_with = {k: bool(saved_norm[k]) for k in ("norm_obs", "norm_reward")}
    norm = run["normalize"]
    assert isinstance(norm, dict) and {k: norm.get(k, True) for k in trained_with} == trained_with
    assert run["zero_init_action"] == cfg["run"].get("zero_init_action", False)  # older runs: off
    saved = dict(cfg["hyperparams"])
    if "policy_kwargs" in saved:  # runs of release 1 saved SB3's in-place use_sde=False
        saved["policy_kwargs"] = {k: v for k, v in saved["policy_kwargs"].items() if (k, v) != ("use_sde", False)}
    assert hp == saved
