"""Faults a long training run meets: a kill while a checkpoint is written, Ctrl-C / SIGTERM,
damaged files, files that would run code, and bad command lines."""

import base64
import json
import os
import pickle
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import zipfile
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("torch")

from agents.__main__ import main  # noqa: E402
from agents.checkpoints import find_checkpoints, verify  # noqa: E402
from agents.model_io import AgentLoadError, load_agent  # noqa: E402
from agents.train import train  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ZOO = ROOT / "agents" / "zoo" / "sac-ppi"
TINY = ["learning_starts=32", "batch_size=16", "buffer_size=2000", "policy_kwargs={net_arch: [8, 8]}",
        "eval_freq=100000", "checkpoint_freq=100", "train_freq=4"]  # fmt: skip
# train_freq=4: a gradient step every 4th env step (a tiny SAC run took 23 s alone, 8.5 s with it)
TINY_ENV = ["hold_s=0.05", "max_distance_mm=1.0"]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _tiny_run(out: Path, steps: int) -> Path:
    return train("sac", "PreslidingAxis-v0", out, timesteps=steps, n_envs=1, hyperparams=TINY, env_kwargs=TINY_ENV,
                 progress_bar=False)  # fmt: skip


def test_kill_while_writing_a_checkpoint_resumes_from_the_one_before(tmp_path):
    out = tmp_path / "run"
    script = textwrap.dedent(
        f"""
        import os, signal
        import agents.checkpoints as c
        real, calls = c.save_replay_buffer, []
        def dying(buf, path):
            calls.append(path)
            if len(calls) == 2:  # the second checkpoint: half a file, then SIGKILL
                with open(path, "wb") as fh:
                    fh.write(b"PK\\x03\\x04 half a replay buffer")
                os.kill(os.getpid(), signal.SIGKILL)
            real(buf, path)
        c.save_replay_buffer = dying
        from agents.train import train
        train("sac", "PreslidingAxis-v0", {str(out)!r}, timesteps=400, n_envs=1, hyperparams={TINY!r},
              env_kwargs={TINY_ENV!r}, progress_bar=False)
        """
    )
    r = subprocess.run([sys.executable, "-c", script], env=ENV, capture_output=True, text=True)
    assert r.returncode == -signal.SIGKILL
    assert [c.steps for c in find_checkpoints(out)] == [100]
    assert list((out / "checkpoints").glob(".partial-200"))
    code = main(["train", "--out", str(out), "--resume", "--timesteps", "300", "--no-progress"])
    assert code == 0
    assert [c.steps for c in find_checkpoints(out)] == [300, 200, 100]
    assert not list((out / "checkpoints").glob(".partial-*"))


def test_damaged_checkpoints_are_skipped_with_the_reason(tmp_path, capsys):
    out = _tiny_run(tmp_path / "run", 300)
    newest, middle = find_checkpoints(out)[:2]
    with (newest.folder / "model.zip").open("r+b") as fh:  # truncated by a crash of the disk
        fh.truncate(1000)
    # a checkpoint whose files match their checksums but whose model is not a model
    (middle.folder / "model.zip").write_bytes(b"not a zip")
    marker = json.loads((middle.folder / "COMPLETE").read_text())
    import hashlib

    marker["files"]["model.zip"] = {"bytes": 9, "sha256": hashlib.sha256(b"not a zip").hexdigest()}
    (middle.folder / "COMPLETE").write_text(json.dumps(marker))
    assert "checksum" in verify(newest.folder) and verify(middle.folder) is None
    train(None, None, out, timesteps=350, resume=True, progress_bar=False)
    said = capsys.readouterr().out
    assert f"skipping checkpoint {newest.folder}: model.zip does not match its checksum" in said
    assert f"skipping checkpoint {middle.folder}: does not load" in said
    assert "from its checkpoint at 100 steps" in said


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_saves_a_checkpoint_and_says_how_to_resume(tmp_path, sig, code):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "agents", "train", "--out", str(out), "--timesteps", "1000000", "--n-envs", "1",
           "--no-progress", "--hyperparams", *TINY, "--env-kwargs", *TINY_ENV]  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not find_checkpoints(out) and time.time() < deadline:  # training is under way
        time.sleep(0.2)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert "Traceback" not in err
    assert f"resume with: python -m agents train --out {out} --resume" in err
    newest = find_checkpoints(out)[0]
    assert verify(newest.folder) is None and f"stopped at {newest.steps} steps" in err
    assert main(["train", "--out", str(out), "--resume", "--timesteps", str(newest.steps + 50), "--no-progress"]) == 0


def _copy_zoo(tmp_path: Path) -> Path:
    dest = tmp_path / "agent"
    shutil.copytree(ZOO, dest)
    return dest


class _Payload:
    """Unpickling this writes a file: proof that a loader ran code."""

    def __init__(self, flag: Path) -> None:
        self.flag = str(flag)

    def __reduce__(self):
        return (Path(self.flag).write_text, ("ran",))


def _poison(model_zip: Path, key: str, flag: Path) -> None:
    with zipfile.ZipFile(model_zip) as zf:
        members = {n: zf.read(n) for n in zf.namelist()}
    data = json.loads(members["data"])
    data[key] = {":type:": "<class 'object'>", ":serialized:": base64.b64encode(pickle.dumps(_Payload(flag))).decode()}
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(model_zip, "w") as zf:
        for n, b in members.items():
            zf.writestr(n, b)


def test_models_load_without_running_serialized_code(tmp_path):
    flag = tmp_path / "flag"
    agent_dir = _copy_zoo(tmp_path)
    _poison(agent_dir / "model.zip", "policy_class", flag)  # a known key: replaced, never unpickled
    agent = load_agent(agent_dir)
    assert agent.model is not None and not flag.exists()
    _poison(agent_dir / "model.zip", "surprise", flag)  # an unknown serialized entry: refused
    with pytest.raises(AgentLoadError, match="surprise.*refusing"):
        load_agent(agent_dir)
    assert not flag.exists()
    assert not list(ROOT.glob("agents/zoo/*/*.pkl")), "the zoo ships no pickle"


def test_a_legacy_pickle_is_refused_until_converted(tmp_path):
    agent_dir = _copy_zoo(tmp_path)
    from agents.safe_io import ObsNormalizer

    stats = ObsNormalizer.load(agent_dir / "vecnormalize.npz")
    (agent_dir / "vecnormalize.npz").unlink()
    from stable_baselines3.common.vec_env import VecNormalize

    from presliding_env.sb3 import SB3VecEnv

    legacy = VecNormalize(SB3VecEnv("PreslidingAxis-v0", n_envs=1), norm_reward=False)  # what older releases pickled
    legacy.obs_rms.mean, legacy.obs_rms.var = stats.mean, stats.std**2 - 1e-8
    legacy.save(str(agent_dir / "vecnormalize.pkl"))
    with pytest.raises(AgentLoadError, match="is a pickle.*python -m agents convert"):
        load_agent(agent_dir)
    assert main(["convert", str(agent_dir)]) == 0
    converted = load_agent(agent_dir).normalizer
    assert abs(converted.mean - stats.mean).max() < 1e-12 and abs(converted.std - stats.std).max() < 1e-9


@pytest.mark.parametrize(
    "damage,match",
    [
        (lambda d: (d / "vecnormalize.npz").write_bytes(b"\x93NUMPY garbage"), "not a readable"),
        (lambda d: (d / "config.json").write_text("[1, 2]"), "not a valid agent config"),
        (lambda d: (d / "model.zip").write_bytes(b"PK\x03\x04"), "cannot load"),
    ],
)
def test_evaluate_on_damaged_files_is_one_line(tmp_path, capsys, damage, match):
    agent_dir = _copy_zoo(tmp_path)
    damage(agent_dir)
    assert main(["evaluate", "--model", str(agent_dir), "--size", "reduced"]) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "argv,match",
    [
        (["--timesteps", "inf"], "whole number from 1"),
        (["--hyperparams", "bogus_key=1"], "'bogus_key' is not a SAC argument"),
        (["--hyperparams", "learning_rat=0.1"], "did you mean 'learning_rate'"),
        (["--hyperparams", "learning_rate=abc"], "learning_rate='abc' must be a finite number"),
        (["--hyperparams", "normalize=maybe"], "normalize='maybe' must be true, false or a dict"),
        (["--env-kwargs", "frictoin=gms"], "frictoin"),
        (["--env-kwargs", "randomize={backlash_mm: [0, 1.05]}"], "backlash_mm"),
    ],
)
def test_train_refuses_bad_settings_before_making_a_run_folder(tmp_path, capsys, argv, match):
    out = tmp_path / "run"
    code = None
    try:
        code = main(["train", "--out", str(out), "--no-progress", *argv])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    assert code == 2
    assert match in capsys.readouterr().err
    assert not out.exists()


def test_resume_refuses_changed_settings(tmp_path, capsys):
    out = _tiny_run(tmp_path / "run", 100)
    assert main(["train", "--out", str(out), "--resume", "--algo", "td3"]) == 2
    assert "cannot change --algo td3 (the run has sac)" in capsys.readouterr().err
    assert main(["train", "--out", str(out), "--resume", "--hyperparams", "batch_size=8"]) == 2
    assert "--hyperparams" in capsys.readouterr().err


def test_a_resume_without_checkpoints_says_so(tmp_path, capsys):
    out = _tiny_run(tmp_path / "run", 100)
    shutil.rmtree(out / "checkpoints")
    train(None, None, out, timesteps=50, resume=True, progress_bar=False)
    assert "no usable checkpoint" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv,match",
    [
        (["evaluate", "--model", "x", "--seeds", "0-100000000"], "at most 1000"),
        (["evaluate", "--model", "x", "--seeds", "4-2"], "ends before it starts"),
        (["curves", "/nonexistent"], "no training run"),
        (["ship", "--run", "x", "--name", "/some/path"], "plain name"),
        (["ship", "--run", "x", "--name", "sac-ppi"], "pass --force"),
    ],
)
def test_cli_errors_are_one_line(capsys, argv, match):
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err


def test_benchmark_says_what_it_writes(tmp_path):
    target = tmp_path / "new" / "dir" / "x.json"
    cmd = [sys.executable, "-m", "baselines", "benchmark", "--suite", "paper", "--controllers", "p-pi", "--json"]
    r1 = subprocess.run([*cmd, str(target)], cwd=ROOT, capture_output=True, text=True, env=ENV)
    assert r1.returncode == 0 and f"wrote {target} (created folder {tmp_path / 'new'}" in r1.stdout
    r2 = subprocess.run([*cmd, str(target)], cwd=ROOT, capture_output=True, text=True, env=ENV)
    assert f"overwrote {target}" in r2.stdout
