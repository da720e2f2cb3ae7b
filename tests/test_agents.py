"""agents/: config overrides, a short train → resume → evaluate cycle, shipped models, CLI."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("torch")

from agents.checkpoints import find_checkpoints, verify  # noqa: E402
from agents.compare import zoo_models  # noqa: E402
from agents.config import ConfigError, load_config, parse_override  # noqa: E402
from agents.curves import curves_by_algo, plot_learning_curves  # noqa: E402
from agents.model_io import AgentLoadError, load_agent  # noqa: E402
from agents.train import train  # noqa: E402
from presliding_env.benchmark import Scenario, evaluate, summarize  # noqa: E402
from presliding_env.references import settling_move  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TINY = [
    "learning_starts=64",
    "batch_size=32",
    "buffer_size=5000",
    "policy_kwargs={net_arch: [16, 16]}",
    "eval_freq=200",
    "checkpoint_freq=100",
    "train_freq=4",  # a gradient step every 4th env step: these tests are about the run, not the learning
]
TINY_ENV = ["hold_s=0.05", "max_distance_mm=1.0"]


def test_config_overrides_and_errors():
    run, kw = load_config("sac", "PreslidingAxis-v0", ["learning_rate=1e-3", "n_envs=3"], ["hold_s=0.2"])
    assert kw["learning_rate"] == 1e-3 and run["n_envs"] == 3 and run["env_kwargs"]["hold_s"] == 0.2
    assert parse_override("policy_kwargs={net_arch: [8, 8]}") == ("policy_kwargs", {"net_arch": [8, 8]})
    with pytest.raises(ConfigError, match="key=value"):
        parse_override("learning_rate")
    with pytest.raises(ConfigError, match="no entry for env"):
        load_config("sac", "CartPole-v1")
    with pytest.raises(ConfigError, match="n_envs"):
        load_config("sac", "PreslidingAxis-v0", ["n_envs=0"])


def test_train_resume_evaluate(tmp_path):
    out = tmp_path / "run"
    train("sac", "PreslidingAxis-v0", out, timesteps=200, n_envs=2, hyperparams=TINY, env_kwargs=TINY_ENV,
          progress_bar=False)  # fmt: skip
    for f in ("model.zip", "vecnormalize.npz", "config.json", "best_model.zip", "evaluations.jsonl"):
        assert (out / f).exists(), f
    assert not list(out.rglob("*.pkl")), "no pickles are written"
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["versions"]["stable-baselines3"] and cfg["hyperparams"]["batch_size"] == 32
    cks = find_checkpoints(out)
    assert [c.steps for c in cks] == [200, 100] and cks[0].replay_buffer.exists() and verify(cks[0].folder) is None
    # a damaged newest checkpoint is skipped: the resume falls back to the one before
    (cks[0].folder / "replay_buffer.npz").write_bytes(b"")
    assert "checksum" in verify(cks[0].folder)
    train(None, None, out, timesteps=300, resume=True, progress_bar=False)
    rows = [json.loads(x) for x in (out / "evaluations.jsonl").read_text().splitlines()]
    assert [r["timesteps"] for r in rows] == [200]  # dropped with the lost steps, then redone once
    assert rows[0]["wall_s"] > 0.0 and "suites" not in rows[0]  # one eval suite: no per-suite split
    agent = load_agent(out, prefer_best=False)
    assert agent.model.num_timesteps == 300 and agent.normalizer is not None
    recs = evaluate(agent, [Scenario("s", settling_move(0.5, 100.0, hold_s=0.05))])
    assert len(recs) == 1 and np.isfinite(recs[0]["iae_mm_s"])
    with pytest.raises(FileExistsError):
        train("sac", "PreslidingAxis-v0", out, timesteps=300)
    curves = curves_by_algo([out])
    assert list(curves["sac"]["steps"]) == [200] and curves["sac"]["median_settling_ms"].shape == (1, 1)
    plot_learning_curves([out], tmp_path / "curves.png")
    assert (tmp_path / "curves.png").stat().st_size > 10_000


def test_load_errors(tmp_path):
    with pytest.raises(AgentLoadError, match="does not exist"):
        load_agent(tmp_path / "nope")
    (tmp_path / "model.zip").write_text("not a zip")
    with pytest.raises(AgentLoadError, match="config.json"):
        load_agent(tmp_path)
    (tmp_path / "config.json").write_text(json.dumps({"algo": "sac", "env_id": "PreslidingAxis-v0"}))
    with pytest.raises(AgentLoadError, match="cannot load"):
        load_agent(tmp_path)
    with pytest.raises(AgentLoadError, match="trained on"):
        load_agent(tmp_path, env_id="PreslidingAxisFFFO-v0")


FIXED_MOVES = [
    Scenario(f"m{d}", settling_move(d, 200.0, hold_s=0.4, settle_before_s=0.05, approach_mm=a))
    for d, a in [(0.05, 1.0), (-0.5, 1.0), (2.0, 0.0), (-10.0, -1.0), (40.0, -1.0), (-120.0, 1.0)]
]


@pytest.mark.parametrize("model_dir", zoo_models(), ids=lambda p: p.name)
def test_shipped_model_settles_faster_than_ppi(model_dir):
    agent = load_agent(model_dir)
    ours = summarize(evaluate(agent, FIXED_MOVES, name="agent"))[0]
    ppi = summarize(evaluate("p-pi", FIXED_MOVES))[0]
    assert ours["fraction_settled"] >= ppi["fraction_settled"]
    assert ours["median_settling_time_s"] < 0.5 * ppi["median_settling_time_s"]


def test_zoo_is_not_empty():
    assert zoo_models(), "agents/zoo/ ships no model"


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "agents", *args], capture_output=True, text=True, cwd=ROOT)


def test_cli_help_bad_argument_missing_model(capsys):
    from agents.__main__ import main

    for cmd in ("train", "evaluate", "compare", "curves", "sweep", "search", "ship"):  # in-process: a start-up is 1 s
        with pytest.raises(SystemExit) as exit_:
            main([cmd, "--help"])
        assert exit_.value.code == 0 and "usage" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exit_:
        main(["search", "--margin-um", "12"])
    assert exit_.value.code == 2 and "must be from 0 to 10 µm" in capsys.readouterr().err
    from agents.__main__ import build_parser, search_recipe
    from agents.policy_search import SHIPPED

    recipe = search_recipe(build_parser().parse_args(["search", "--guard", "--margin-um", "5"]))
    assert recipe.guard and recipe.margin_mm == pytest.approx(0.005)
    assert search_recipe(build_parser().parse_args(["search"])) == SHIPPED  # the defaults
    assert SHIPPED.portable and not search_recipe(build_parser().parse_args(["search", "--no-portable"])).portable
    other = search_recipe(build_parser().parse_args(["search", "--no-zoh", "--start", "la"]))
    assert (other.zoh, other.start) == (False, "la")
    other = search_recipe(build_parser().parse_args(["search", "--zoh", "--start", "zoh"]))
    assert (other.zoh, other.start) == (True, "zoh")
    assert SHIPPED.schedule and not search_recipe(build_parser().parse_args(["search", "--no-schedule"])).schedule
    assert search_recipe(build_parser().parse_args(["search", "--validation-sets", "2"])).validation_sets == 2
    assert search_recipe(build_parser().parse_args(["search", "--velocity-ff"])).velocity_ff
    with pytest.raises(SystemExit) as exit_:
        main(["search", "--validation-sets", "5"])
    assert exit_.value.code == 2 and "--validation-sets: invalid choice: 5" in capsys.readouterr().err
    r = _cli("--help")  # and once as the command a user types
    assert r.returncode == 0 and "usage" in r.stdout
    r = _cli("train", "--algo", "dqn")
    assert r.returncode == 2 and "invalid choice" in r.stderr
    r = _cli("train", "--env", "CartPole-v1", "--timesteps", "10")
    assert r.returncode == 2 and "error:" in r.stderr and "Traceback" not in r.stderr
    r = _cli("evaluate", "--model", "no/such/dir")
    assert r.returncode == 2 and "does not exist" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.slow
def test_sac_learns_to_beat_ppi_in_40k_steps(tmp_path):
    """The shipped recipe, shortened: after 40k steps the best checkpoint settles the
    evaluation suite faster than P-PI (about 15 min on 2 cores; `pytest -m slow`)."""
    out = train("sac", "PreslidingAxis-v0", tmp_path / "sac", timesteps=40_000, progress_bar=False)
    agent = load_agent(out)
    ours = summarize(evaluate(agent, "settle", size="reduced", name="agent"))[0]
    ppi = summarize(evaluate("p-pi", "settle", size="reduced"))[0]
    assert ours["fraction_settled"] >= 0.95
    assert ours["median_settling_time_s"] < 0.5 * ppi["median_settling_time_s"]


def test_a_training_time_budget_stops_the_run_and_evaluates_at_its_marks(tmp_path):
    """--minutes stops on training time (evaluations excluded); eval_at_minutes adds evaluations
    at those training times; eval_at_start records the untrained policy, which with
    zero_init_action is exactly the base controller."""
    out = tmp_path / "timed"
    hp = ["n_steps=16", "batch_size=64", "n_epochs=1", "eval_freq=1000000000", "checkpoint_freq=1000000000",
          "policy_kwargs={net_arch: [8, 8]}", "eval_at_start=true", "eval_at_minutes=[0.02]",
          "zero_init_action=true"]  # fmt: skip
    train("ppo", "PreslidingAxis-v0", out, timesteps=10**9, minutes=0.05, n_envs=4, hyperparams=hp,
          env_kwargs=TINY_ENV, progress_bar=False)  # fmt: skip
    rows = [json.loads(x) for x in (out / "evaluations.jsonl").read_text().splitlines()]
    assert [r["timesteps"] > 0 for r in rows] == [False, True, True]
    base = summarize(evaluate("p-pi", "settle", seeds=[1000], size="reduced"))[0]
    assert {k: rows[0]["summary"][k] for k in base if k != "controller"} == {
        k: v for k, v in base.items() if k != "controller"
    }  # the zeroed action head: residual 0, the base's trajectories
    marks = [r["train_s"] for r in rows[1:]]
    assert 1.2 <= marks[0] < 3.0 <= marks[1] < 10.0  # 0.02 min, then the 0.05 min budget
    assert all(r["wall_s"] >= r["train_s"] for r in rows)  # wall time also counts the evaluations
    assert load_agent(out, prefer_best=False).model.num_timesteps < 10**9
    with pytest.raises(ConfigError, match="eval_at_minutes"):
        load_config("ppo", "PreslidingAxis-v0", ["eval_at_minutes=[0]"])
    with pytest.raises(ConfigError, match="max_train_minutes"):
        train("ppo", "PreslidingAxis-v0", tmp_path / "bad", minutes=-1.0)
    with pytest.raises(ConfigError, match="zero_init_action"):
        load_config("ppo", "PreslidingAxis-v0", ["zero_init_action=3"])


@pytest.mark.parametrize("algo", ["sac", "td3", "ppo"])
def test_zero_init_action_makes_the_untrained_residual_exactly_zero(algo):
    from agents.config import algo_class
    from agents.train import zero_action_head
    from presliding_env.sb3 import SB3VecEnv

    env = SB3VecEnv("PreslidingAxis-v0", n_envs=2, hold_s=0.05)
    model = algo_class(algo)("MlpPolicy", env, policy_kwargs={"net_arch": [8, 8]}, seed=0, device="cpu")
    obs = env.reset()
    assert np.any(model.predict(obs, deterministic=True)[0] != 0.0)
    zero_action_head(model)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], 0.0)
    env.close()


def test_the_training_evaluation_scores_every_stop_of_each_suite():
    """Per-suite summaries count every stop of a multi-move duty cycle (records are named
    "<scenario>/move<j>@<target>"), and a zero residual scores exactly its base controller."""
    from agents.callbacks import EVAL_SEED, evaluate_suites
    from presliding_env.benchmark import make_suite

    class ZeroResidual:
        env_kwargs = {"base_controller": "p-pi-fffo-ag"}

        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return np.zeros((obs.shape[0], 1), np.float32), state

    # noisy plants among them: the env draws each scenario's noise from the stream the batch does
    suites = {name: make_suite(name, EVAL_SEED, "reduced")[:6] for name in ("settle", "duty")}
    assert any(sc.sensors.noise_std_mm > 0 for sc in suites["duty"])
    records, per_suite = evaluate_suites(ZeroResidual(), suites, EVAL_SEED)
    base = {name: summarize(evaluate("p-pi-fffo-ag", scs, seeds=[EVAL_SEED]))[0] for name, scs in suites.items()}
    n_stops = sum(len(sc.reference.measured) for sc in suites["duty"])
    assert n_stops > len(suites["duty"])  # multi-stop cycles among them
    assert per_suite["duty"]["moves"] == n_stops and len(records) == n_stops + len(suites["settle"])
    for name in suites:
        assert {k: v for k, v in per_suite[name].items() if k != "controller"} == {
            k: v for k, v in base[name].items() if k != "controller"
        }, name


def test_a_recipe_id_trains_and_evaluates_with_its_registered_observation(tmp_path):
    """On ``PreslidingAxisDutyAGSymlog-v0`` the recipe's settings are the id's registered
    defaults (no env_kwargs): the training evaluation and the loaded agent use the symlog
    observation of the training env, not the plain one."""
    out = tmp_path / "run"
    train("ppo", "PreslidingAxisDutyAGSymlog-v0", out, timesteps=256, n_envs=2,
          hyperparams=["n_steps=64", "batch_size=64", "eval_freq=128"], progress_bar=False)  # fmt: skip
    rows = [json.loads(x) for x in (out / "evaluations.jsonl").read_text().splitlines()]
    assert rows and all(r["summary"]["moves"] > 0 for r in rows)
    agent = load_agent(out, prefer_best=False)
    assert agent.env_kwargs["symlog_obs"] is True and agent.env_kwargs["base_controller"] == "p-pi-fffo-ag"
