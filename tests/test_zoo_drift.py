"""Shipped results stay what they were: the physics and reference controllers bit for bit,
every shipped model within the tolerances below of its evaluation.json.

A physics, controller, observation or policy change that moves a shipped result fails here;
a different CPU does not (the kernels and the agents' exact inference are the same bits on
every machine: docs/reproducibility.md).  After an intended change: re-record the digests
(``python bench/fingerprint.py --write-digests tests/data/reference_digests.json``) and
re-evaluate or re-train the shipped models (``agents.zoo.write_evaluation``).
"""

import json
from pathlib import Path

import numpy as np
import pytest

from presliding_env.benchmark import evaluate, make_suite, summarize
from presliding_env.fingerprint import reference_digests

DIGESTS = Path(__file__).parent / "data" / "reference_digests.json"

# What a shipped model's re-run may differ by, per record and per summary.  Between CPUs the
# exact float64 inference that every evaluation uses gives the same records bit for bit
# (measured: docs/reproducibility.md), so on an untouched checkout nothing differs at all.
# The bounds leave room for a platform whose numerics still differ (another numpy or numba
# release): a few records may move by up to two samples or one encoder count.  A change of
# the physics, the observation or the policy moves more than that (see the last test).
RECORD_SETTLE_S = 1e-3  # two samples
RECORD_OVERSHOOT_MM = 3.1e-4  # one encoder count
MAX_DIFFERING_FRACTION = 0.1  # of the re-run records, beyond the two bounds above
SUMMARY_S = 1e-3
SUMMARY_OVERSHOOT_MM = 3.1e-4

SETTLE_SAMPLE = 12  # settle scenarios re-run per model (every 9th of the 108)


def test_physics_and_reference_controllers_are_bit_identical_to_the_recorded_digests():
    recorded = json.loads(DIGESTS.read_text())
    ours = reference_digests()
    changed = [f"{s}/{c}" for s in recorded for c in recorded[s] if ours.get(s, {}).get(c) != recorded[s][c]]
    assert not changed, (
        f"trajectories changed for {changed}: if the change is meant, re-record the digests "
        "(python bench/fingerprint.py --write-digests tests/data/reference_digests.json) "
        "and re-evaluate the shipped models"
    )


def _sample_scenarios() -> dict:
    settle = make_suite("settle", 0)
    return {
        "settle": settle[:: len(settle) // SETTLE_SAMPLE][:SETTLE_SAMPLE],
        "paper": make_suite("paper", 0),
        "duty": make_suite("duty", 0)[:4],
    }


def drift(agent, recorded: dict, scenarios: dict) -> list[str]:
    """What differs beyond the tolerances between re-running ``agent`` on ``scenarios`` and
    its recorded evaluation (empty when nothing does)."""
    problems = []
    for suite, scs in scenarios.items():
        ours = evaluate(agent, scs, seeds=[0], name=agent.name)
        theirs_by_name = {r["scenario"]: r for r in recorded[suite]["records"] if r["controller"] == agent.name}
        missing = [r["scenario"] for r in ours if r["scenario"] not in theirs_by_name]
        if missing:
            problems.append(f"{suite}: {missing} missing from evaluation.json")
            continue
        theirs = [theirs_by_name[r["scenario"]] for r in ours]
        differ = []
        for a, b in zip(ours, theirs, strict=True):
            ta, tb = a["settling_time_s"], b["settling_time_s"]
            t_off = (ta is None) != (tb is None) or (ta is not None and abs(ta - tb) > RECORD_SETTLE_S)
            if t_off or abs(a["overshoot_mm"] - b["overshoot_mm"]) > RECORD_OVERSHOOT_MM:
                differ.append(a["scenario"])
        if len(differ) > MAX_DIFFERING_FRACTION * len(ours):
            problems.append(f"{suite}: {len(differ)} of {len(ours)} records moved: {differ[:4]}")
        sa, sb = summarize(ours)[0], summarize(theirs)[0]
        for key, tol in (
            ("fraction_settled", 1e-9),
            ("median_settling_time_s", SUMMARY_S),
            ("p90_settling_time_s", SUMMARY_S),
            ("median_overshoot_mm", SUMMARY_OVERSHOOT_MM),
        ):
            a, b = sa[key], sb[key]
            if not (a == b or (np.isfinite(a) and np.isfinite(b) and abs(a - b) <= tol)):
                problems.append(f"{suite}: {key} {b:g} recorded, {a:g} now")
    return problems


pytest.importorskip("stable_baselines3")

from agents.compare import zoo_models  # noqa: E402
from agents.model_io import load_agent  # noqa: E402


def test_the_drift_check_catches_a_changed_searched_parameter():
    """Not blind for a searched controller either: its position gain 2 % higher, as a changed
    structure or default would make it, moves its records."""
    import dataclasses

    model_dir = next(p for p in zoo_models() if json.loads((p / "config.json").read_text()).get("kind") == "controller")
    recorded = json.loads((model_dir / "evaluation.json").read_text())
    agent = load_agent(model_dir)
    agent.controller = dataclasses.replace(agent.controller, p=agent.controller.p * 1.02)
    assert drift(agent, recorded, _sample_scenarios())


@pytest.mark.parametrize("model_dir", zoo_models(), ids=lambda p: p.name)
def test_shipped_model_matches_its_recorded_evaluation(model_dir):
    recorded = json.loads((model_dir / "evaluation.json").read_text())
    agent = load_agent(model_dir)
    assert agent.numerics == "float64-exact"
    assert drift(agent, recorded, _sample_scenarios()) == []


def test_the_drift_check_catches_an_observation_change():
    """The check above is not blind: a 2 % change of one observation entry (the encoder
    velocity), as an env change would make it, moves the shipped PPO agent's records."""
    model_dir = next(p for p in zoo_models() if p.name.startswith("ppo"))
    recorded = json.loads((model_dir / "evaluation.json").read_text())
    agent = load_agent(model_dir)
    plain = agent.normalize_obs

    def shifted(obs):
        obs = np.array(obs, dtype=np.float32, copy=True)
        obs[:, 1] *= 1.02
        return plain(obs)

    agent.normalize_obs = shifted
    problems = drift(agent, recorded, _sample_scenarios())
    assert problems, "a changed observation went unnoticed"


NETWORKS = [p for p in zoo_models() if (p / "model.zip").exists()]
SEARCHED = [p for p in zoo_models() if not (p / "model.zip").exists()]


@pytest.mark.parametrize("model_dir", NETWORKS, ids=lambda p: p.name)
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


@pytest.mark.parametrize("model_dir", SEARCHED, ids=lambda p: p.name)
def test_shipped_search_command_still_reproduces_the_searched_controller(model_dir):
    """A searched controller's train_command.txt is an ``agents search`` command: its recipe
    (agents.policy_search.SHIPPED with the command's seed and size) is the one in config.json,
    and the parameters recorded there still make the controller shipped beside them."""
    import shlex

    from agents.__main__ import build_parser, search_recipe
    from agents.policy_search import recipe_controller, recorded_recipe
    from presliding_env.control import make_controller

    cfg = json.loads((model_dir / "config.json").read_text())
    line = (model_dir / "train_command.txt").read_text().splitlines()[0]
    args = build_parser().parse_args(shlex.split(line)[3:])
    assert args.command == "search" and args.seeds == [cfg["recipe_seed"]]
    recipe = search_recipe(args)
    # a field the recipe gained after the search ran is at its default there (the default adds nothing),
    # but for one whose default changed what a search does (BEFORE_FIELD: the portable sampling, the start and
    # the schedule)
    assert recorded_recipe(cfg) == recipe._asdict()
    made = recipe_controller(recipe)(cfg["parameters"])
    assert made == make_controller(cfg["controller"])
