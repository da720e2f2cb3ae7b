"""Reliability round 2: kernels never index past their arrays, one writer per run folder,
one-line CLI errors, imports without a writable cache, size limits, converted values."""

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

import presliding_env as pe
from presliding_env.benchmark import evaluate, make_suite, summarize
from presliding_env.envs.axis_env import PreslidingAxisEnv
from presliding_env.envs.vector_env import MAX_NUM_ENVS, PreslidingAxisVectorEnv
from presliding_env.ilc import ILC
from presliding_env.record import N_REC
from presliding_env.references import MAX_REFERENCE_STEPS, ProfileBuilder

ROOT = Path(__file__).resolve().parents[1]


# -- kernels fed mismatched lengths -----------------------------------------------------------
def test_ilc_update_checks_lengths_before_its_kernel():
    ref = pe.settling_move(0.1, hold_s=0.05)
    ilc = ILC()
    n = ref.n_steps
    good = ilc.update(np.zeros(n), np.zeros(n), ref)
    assert good.shape == (n,)
    for u, e, name in ((np.zeros(n + 5), np.zeros(n), "u"), (np.zeros(n), np.zeros(2 * 10**5), "error_mm")):
        with pytest.raises(ValueError, match=rf"{name} must have shape \({n},\)"):
            ilc.update(u, e, ref)
    with pytest.raises(ValueError, match="NaN"):
        ilc.update(np.full(n, np.nan), np.zeros(n), ref)
    with pytest.raises(ValueError, match="Reference"):
        ilc.update(np.zeros(n), np.zeros(n), "ref")


def test_vector_env_record_is_shape_checked_and_step_needs_reset():
    venv = PreslidingAxisVectorEnv(4, hold_s=0.05)
    with pytest.raises(RuntimeError, match="before reset"):
        venv.step(np.zeros((4, 1)))
    venv.reset(seed=0)
    bad = (np.zeros((4, 0, N_REC)), np.zeros((3, 5000, N_REC)), np.zeros((4, 5000, 5)), [[0.0]])
    for record in (*bad, np.zeros((4, 5000, N_REC), np.float32), np.zeros((4, N_REC, 5000)).transpose(0, 2, 1)):
        venv.record = record
        with pytest.raises(ValueError, match="record must be a C-contiguous float64 array"):
            venv.step(np.zeros((4, 1)))
    venv.reset(seed=0)
    venv.record = np.zeros((4, 2, N_REC))  # room for two steps: the third would write past it
    venv.step(np.zeros((4, 1)))
    venv.step(np.zeros((4, 1)))
    with pytest.raises(ValueError, match=r"shape \(4, ≥3, 13\)"):
        venv.step(np.zeros((4, 1)))
    assert np.all(venv.record[:, :2, 0] >= 0) and np.any(venv.record != 0)


# -- converted values ---------------------------------------------------------------------------
def test_validated_values_are_stored_converted():
    ilc = ILC(lead_steps=10.0, gain_nm_mm=1)
    assert type(ilc.lead_steps) is int and type(ilc.gain_nm_mm) is float
    ref = pe.settling_move(0.1, hold_s=0.05)
    ilc.update(np.zeros(ref.n_steps), np.zeros(ref.n_steps), ref)  # no numba TypingError
    with pytest.raises(ValueError, match="ILC.gain_nm_mm must be a real number"):
        ILC(gain_nm_mm="x")
    with pytest.raises(ValueError, match="ILC.base"):
        ILC(base=3)
    m = pe.MoveDistribution(max_distance_mm=np.float32(5), hold_s=1)
    assert type(m.max_distance_mm) is float and type(m.hold_s) is float
    d = pe.DutyCycleDistribution(max_moves=3.0)
    assert type(d.max_moves) is int
    assert type(pe.Reference(np.zeros(3), np.float32(5e-4)).dt) is float


# -- size limits ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "build",
    [
        lambda: pe.settling_move(0.86, speed_mm_s=1.2e-7),
        lambda: pe.paper_profile(speed_mm_s=0.004),
        lambda: ProfileBuilder(0.0).hold(1e4).hold(1e4),
    ],
)
def test_references_past_the_size_limit_are_refused_before_allocating(build):
    with pytest.raises(ValueError, match=f"{MAX_REFERENCE_STEPS:,}"):
        build()


def test_other_size_and_range_limits():
    with pytest.raises(ValueError, match="target_mm must be finite"):
        ProfileBuilder(0.0).move_to(float("inf"))
    with pytest.raises(ValueError, match=f"num_envs={MAX_NUM_ENVS + 1} is out of range"):
        PreslidingAxisVectorEnv(MAX_NUM_ENVS + 1)
    moves = pe.MoveDistribution(margin_mm=60.0)
    with pytest.raises(ValueError, match="approach_mm=8.5e\\+07 is out of range"):
        moves.grid(np.random.default_rng(0), [1.0], approach_mm=8.5e7)
    for size in ("Full", None, 108):
        with pytest.raises(ValueError, match="size=.* is unknown"):
            make_suite("settle", 0, size)
        with pytest.raises(ValueError, match="size=.* is unknown"):
            evaluate("p-pi", "settle", size=size)


def test_grid_keeps_approaches_on_the_stroke():
    axis = pe.AxisParams()
    for m in pe.MoveDistribution(margin_mm=60.0, dwell_s=0.1).grid(
        np.random.default_rng(3), np.geomspace(0.01, 200, 8), approach_mm=60.0
    ):
        x = m.reference.x_ref_mm
        assert axis.stroke_min_mm <= x.min() and x.max() <= axis.stroke_max_mm


# -- reset options ------------------------------------------------------------------------------
def test_reset_params_and_scenario_options_are_checked():
    env = PreslidingAxisEnv(hold_s=0.05)
    env.reset(seed=0)
    params = env.episode.params_info
    params["axis"]["control_period_s"] = 0.01
    with pytest.raises(ValueError, match="control_period_s=0.01 s differs from the reference's dt"):
        env.reset(options={"params": params})
    with pytest.raises(ValueError, match="scenario must be a presliding_env.benchmark.Scenario"):
        env.reset(options={"scenario": 5})
    with pytest.raises(ValueError, match=r"\['distance_mm'\] cannot go with it"):
        env.reset(options={"scenario": make_suite("paper")[0], "distance_mm": 1.0})


def test_whole_torque_action_scales_by_the_replayed_torque_limit():
    env = PreslidingAxisEnv(base_controller="none", hold_s=0.05)
    env.reset(seed=0)
    params = env.episode.params_info
    params["axis"]["torque_limit_nm"] = 10.0
    env.reset(options={"params": params})
    env.step(np.array([1.0], dtype=np.float32))
    assert env.trajectory()[-1, 8] == pytest.approx(10.0)  # REC_U


# -- wrong types --------------------------------------------------------------------------------
def test_wrong_types_are_value_errors_that_say_what_is_expected():
    with pytest.raises(ValueError, match="references must be a list of Reference"):
        pe.simulate_batch("x")
    with pytest.raises(ValueError, match="entry 0 is None"):
        evaluate("p-pi", [None])
    with pytest.raises(ValueError, match=r"record 0 lacks \['overshoot_mm'"):
        summarize([{"controller": "x", "settling_time_s": 0.1, "iae_mm_s": 0, "distance_mm": 1}])
    env = PreslidingAxisEnv(hold_s=0.05)
    env.reset(seed=0)
    with pytest.raises(ValueError) as info:
        env.step(np.zeros((50, 50)))
    assert "\n" not in str(info.value) and "shape (50, 50)" in str(info.value)


def test_bearing_mode_must_be_resolved():
    with pytest.raises(ValueError, match="bearings. presliding mode .* use substeps ≥ 3"):
        pe.AxisParams(kind="rigid", bearing_stiffness=1e5, substeps=1)
    pe.AxisParams(kind="rigid", bearing_stiffness=1e5, substeps=3)


# -- imports without a writable cache ---------------------------------------------------------
def test_the_package_imports_and_runs_without_a_writable_cache_folder(tmp_path):
    """The package folder read-only (every __pycache__ a file), HOME missing and
    NUMBA_CACHE_DIR unwritable: one warning, then a kernel compiled and cached in the temp folder."""
    import shutil

    pkg = tmp_path / "presliding_env"
    shutil.copytree(ROOT / "presliding_env", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    for d in [pkg, *(p for p in pkg.rglob("*") if p.is_dir())]:
        (d / "__pycache__").write_text("not a folder")
    env = {
        "PATH": os.environ.get("PATH", ""),
        "PYTHONPATH": str(tmp_path),
        "HOME": str(tmp_path / "missing"),
        "NUMBA_CACHE_DIR": "/proc/presliding-env-no-such-dir",
        "TMPDIR": str(tmp_path / "tmp"),
    }
    (tmp_path / "tmp").mkdir()
    # one small kernel: compiling the closed loop from nothing would take 17 s, and the cache
    # folder chosen is the same for every kernel
    code = "import presliding_env as pe; from presliding_env import detmath; print(detmath.tanh(0.5))"
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stderr.count("RuntimeWarning") == 1 and "presliding-env-numba-" in out.stderr
    assert any((tmp_path / "tmp").glob("presliding-env-numba-*/*"))


def test_no_cache_at_all_compiles_without_caching(monkeypatch):
    from presliding_env import _jit

    monkeypatch.setattr(_jit, "_writable", lambda path: False)
    with pytest.warns(RuntimeWarning, match="compiled anew in every process"):
        assert _jit.choose_cache() is False


# -- agents: files, folders, command lines --------------------------------------------------------
sb3 = pytest.importorskip("stable_baselines3")

from agents.__main__ import main  # noqa: E402
from agents.run_lock import RunFolderBusy, RunLock  # noqa: E402
from agents.safe_io import MAX_ZIP_DATA_BYTES, UnsafeFileError, read_jsonl, serialized_keys  # noqa: E402

TINY = ["learning_starts=32", "batch_size=16", "buffer_size=2000", "policy_kwargs={net_arch: [8, 8]}",
        "eval_freq=100000", "checkpoint_freq=100", "train_freq=4"]  # fmt: skip
TINY_ENV = ["hold_s=0.05", "max_distance_mm=1.0"]


def _main(argv):
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


def test_a_run_folder_has_one_writer(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    with RunLock(out):
        with pytest.raises(RunFolderBusy, match=f"pid {os.getpid()}"):
            RunLock(out).acquire()
        argv = ["train", "--out", str(out), "--timesteps", "100", "--no-progress", "--hyperparams", *TINY]
        assert _main(argv) == 2
        assert "is being written by a running training" in capsys.readouterr().err
        assert not (out / "config.json").exists()
    RunLock(out).acquire().release()  # released with the holder; the file left behind is free
    code = "import sys; from agents.run_lock import RunLock; RunLock(sys.argv[1]).acquire(); import os; os._exit(9)"
    subprocess.run([sys.executable, "-c", code, str(out)], cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    RunLock(out).acquire().release()  # a holder killed hard leaves no stale lock


def test_resume_skips_damaged_files_and_refuses_a_smaller_budget(tmp_path, capsys):
    from agents.train import train

    out = train("sac", "PreslidingAxis-v0", tmp_path / "run", timesteps=200, n_envs=1, hyperparams=TINY,
                env_kwargs=TINY_ENV, progress_bar=False)  # fmt: skip
    newest = sorted((out / "checkpoints").iterdir())[-1]
    (newest / "COMPLETE").write_text(json.dumps({"files": ["model.zip"]}))  # JSON of the wrong shape
    with (out / "evaluations.jsonl").open("a") as fh:
        fh.write('{"timesteps": 100, "summ')  # a torn last line
    cfg = json.loads((out / "config.json").read_text())
    del cfg["run"]["keep_checkpoints"]
    (out / "config.json").write_text(json.dumps(cfg))
    with pytest.warns(RuntimeWarning, match="evaluations.jsonl:.*skipping a damaged line"):
        train(None, None, out, timesteps=300, resume=True, progress_bar=False)
    said = capsys.readouterr().out
    assert "damaged COMPLETE marker" in said and "lacks run settings ['keep_checkpoints']" in said
    assert all(json.loads(line) for line in (out / "evaluations.jsonl").read_text().splitlines())
    assert _main(["train", "--out", str(out), "--resume", "--timesteps", "100", "--no-progress"]) == 2
    assert "the run is already at 300 steps" in capsys.readouterr().err
    assert json.loads((out / "config.json").read_text())["run"]["n_timesteps"] == 300


@pytest.mark.parametrize(
    "override,match",
    [
        ("device=cuda", "'device' is set by agents train"),
        ("seed=3", "use --seed"),
        ("verbose=1", "use --verbose"),
        ("tensorboard_log=x", "tb/ folder"),
        ("batch_size=1e20", "batch_size=1e\\+20 must be an integer"),
        ("batch_size=0", "batch_size=0 must be an integer"),
        ("train_freq=0", "train_freq=0 must be a positive integer"),
        ("policy_kwargs={net_arch: [-8]}", "net_arch=\\[-8\\]"),
        ("policy_kwargs={activation_fn: Softsign}", "activation_fn='Softsign' must be one of"),
        ("policy=CnnPolicy", "use MlpPolicy"),
        ("replay_buffer_kwargs={bogus: 1}", "unexpected keyword argument 'bogus'"),
        ("action_noise=1", "use noise_type and noise_std"),
        ("gamma=1.5", "gamma=1.5 is out of range"),
    ],
)
def test_every_hyperparameter_value_is_checked_before_a_run_folder(tmp_path, capsys, override, match):
    out = tmp_path / "run"
    assert _main(["train", "--out", str(out), "--timesteps", "100", "--no-progress", "--hyperparams", override]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and __import__("re").search(match, err), err
    assert not out.exists()


def test_activation_by_name_trains(tmp_path):
    argv = ["train", "--out", str(tmp_path / "r"), "--timesteps", "64", "--no-progress", "--hyperparams", *TINY,
            "policy_kwargs={net_arch: [8], activation_fn: ReLU}", "--env-kwargs", *TINY_ENV]  # fmt: skip
    assert _main(argv) == 0


@pytest.mark.parametrize(
    "argv,match,code",
    [
        (["train", "--threads", "1e12"], "from 1 to 1024", 2),
        (["train", "--out", ""], "must name a folder", 2),
        (["sweep", "--algos", "sac", "--env", "bogus", "--out", "SWEEP"], "no entry for env 'bogus'", 2),
        (["sweep", "--algos", "sac", "--hyperparams", "bogus_key=1", "--out", "SWEEP"], "'bogus_key' is not", 2),
        (["sweep", "--algos", "sac", "--hyperparams", "learning_rate=abc", "--out", "SWEEP"], "finite number", 2),
    ],
)
def test_more_cli_errors_are_one_line(tmp_path, capsys, argv, match, code):
    pytest.importorskip("ray")
    argv = [str(tmp_path / "sw") if a == "SWEEP" else a for a in argv]
    assert _main(argv) == code
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err
    assert not (tmp_path / "sw").exists()


def test_io_errors_are_one_line(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code = _main(["evaluate", "--model", str(ROOT / "agents" / "zoo" / "sac-ppi"), "--size", "reduced",
                  "--json", str(blocker / "out.json")])  # fmt: skip
    assert code in (1, 2)  # 1: an OSError; 2: FileExistsError, like every other path mistake
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "Traceback" not in err and len(err.strip().splitlines()) == 1
    too_long = tmp_path / ("x" * 300 + ".json")  # ENAMETOOLONG: an OSError of no narrower kind
    assert _main(["evaluate", "--model", str(ROOT / "agents" / "zoo" / "sac-ppi"), "--size", "reduced",
                  "--json", str(too_long)]) == 1  # fmt: skip
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "Traceback" not in err and len(err.strip().splitlines()) == 1
    run = tmp_path / "r"
    run.mkdir()
    (run / "vecnormalize.pkl").write_bytes(b"\x80\x04garbage")
    assert _main(["convert", str(run)]) == 2
    assert "is not a readable VecNormalize pickle" in capsys.readouterr().err


def test_an_output_that_cannot_be_written_stops_the_cli_before_its_run(tmp_path, capsys):
    """--json / --csv / --plot / --out are checked before the benchmark, ILC or identification
    starts (a run of minutes would otherwise end in the write error); nothing is made."""
    from baselines.__main__ import main as baselines_main
    from baselines.report import check_output

    blocker = tmp_path / "file"
    blocker.write_text("x")
    bad = {
        tmp_path: "is a folder; give a file name",
        blocker / "a" / "r.json": f"{blocker} is a file, not a folder",
        tmp_path / ("x" * 300 + ".json"): "is longer than 255 bytes",
    }
    for path, match in bad.items():
        with pytest.raises(OSError, match=match):
            check_output(path, "--json")
    check_output(tmp_path / "new" / "deeper" / "r.json", "--json")  # a missing folder is made when written
    assert not (tmp_path / "new").exists()
    for argv in (["benchmark", "--csv", str(blocker / "r.csv")], ["ilc", "--plot", str(tmp_path)],
                 ["identify", "--simulate", str(tmp_path / "log.npz"), "--out", str(blocker / "f.json")]):  # fmt: skip
        assert baselines_main(argv) == 2
        out, err = capsys.readouterr()
        assert err.startswith("error: ") and len(err.strip().splitlines()) == 1 and out == "", (argv, out, err)
    assert not (tmp_path / "log.npz").exists()


def test_curves_says_the_file_it_wrote(tmp_path, capsys):
    from agents.train import train

    run = train("sac", "PreslidingAxis-v0", tmp_path / "run", timesteps=64, n_envs=1,
                hyperparams=[*TINY, "eval_freq=32"], env_kwargs=TINY_ENV, progress_bar=False)  # fmt: skip
    assert _main(["curves", str(run), "--out", str(tmp_path / "plot")]) == 0
    assert f"wrote {tmp_path / 'plot.png'}" in capsys.readouterr().out
    assert (tmp_path / "plot.png").exists()


def test_a_model_zip_that_unpacks_past_the_limit_is_refused(tmp_path):
    bomb = tmp_path / "model.zip"
    with zipfile.ZipFile(bomb, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("data", b"{" + b" " * (MAX_ZIP_DATA_BYTES + 1) + b"}")
    assert bomb.stat().st_size < 1_000_000
    with pytest.raises(UnsafeFileError, match="data unpacks to"):
        serialized_keys(bomb)


def test_read_jsonl_skips_damaged_lines(tmp_path):
    log = tmp_path / "e.jsonl"
    log.write_text('{"timesteps": 1, "summary": {}}\n[1, 2]\n{"timesteps": 2}\n{"timesteps": 3, "summary": {}}\n{"tim')
    with pytest.warns(RuntimeWarning) as caught:
        rows = read_jsonl(log, ("timesteps", "summary"))
    assert [r["timesteps"] for r in rows] == [1, 3]
    assert len(caught) == 3 and all(str(log) in str(w.message) for w in caught)


def test_ctrl_c_in_baselines_is_one_line():
    """SIGINT once the benchmark runs (its first progress line is out; a cold numba cache
    first compiles): 'interrupted', exit 130, no traceback."""
    import select
    import signal
    import time

    cmd = [sys.executable, "-m", "baselines", "benchmark", "--suite", "settle", "--seeds", "0-200"]
    # a background job of a non-interactive shell (how CI may start this run) ignores SIGINT, and
    # a child inherits that; the child gets the default disposition back, as a terminal would give
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env={**os.environ, "PYTHONPATH": str(ROOT)},
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # fmt: skip
    seen, deadline = b"", time.monotonic() + 300
    while b"2/201" not in seen and time.monotonic() < deadline and proc.poll() is None:
        ready, _, _ = select.select([proc.stderr], [], [], 1.0)
        if ready:
            seen += os.read(proc.stderr.fileno(), 4096)
    assert b"2/201" in seen, seen[-500:]
    proc.send_signal(signal.SIGINT)
    _, rest = proc.communicate(timeout=120)
    err = (seen + rest).decode(errors="replace")
    assert proc.returncode == 130 and "Traceback" not in err, err[-1000:]
    assert err.rstrip().endswith("interrupted")  # after the progress line, no traceback


def test_a_stopped_run_and_a_checkpoint_folder_are_evaluable(tmp_path, capsys):
    from agents.model_io import AgentLoadError, load_agent
    from agents.train import train

    run = train("sac", "PreslidingAxis-v0", tmp_path / "myrun", timesteps=200, n_envs=1, hyperparams=TINY,
                env_kwargs=TINY_ENV, progress_bar=False)  # fmt: skip
    (run / "model.zip").unlink()  # as if stopped before the end and before any evaluation
    (run / "vecnormalize.npz").unlink()
    agent = load_agent(run)
    newest = max((run / "checkpoints").iterdir(), key=lambda p: int(p.name))
    assert agent.model_file == newest / "model.zip" and agent.name == f"myrun@{newest.name}"
    oldest = min((run / "checkpoints").iterdir(), key=lambda p: int(p.name))
    assert load_agent(oldest).model_file == oldest / "model.zip"
    assert _main(["evaluate", "--model", str(oldest), "--size", "reduced"]) == 0
    assert f"evaluating {oldest / 'model.zip'} as 'myrun@{oldest.name}'" in capsys.readouterr().out
    for ck in (run / "checkpoints").iterdir():
        (ck / "COMPLETE").unlink()
    with pytest.raises(AgentLoadError, match="no model yet .* checkpoints skipped: .*no COMPLETE marker"):
        load_agent(run)
