"""The exported drive plug-in: torch-free, bit for bit the simulator's closed loop, and the
SB3 policy's actions to 1e-6."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from agents.export import ExportError, export  # noqa: E402
from agents.model_io import load_agent  # noqa: E402
from presliding_env import layout as L  # noqa: E402
from presliding_env.benchmark import make_suite  # noqa: E402
from presliding_env.drive_policy import DrivePolicy  # noqa: E402
from presliding_env.envs.episode_layout import EP_PREV_ACTION  # noqa: E402
from presliding_env.envs.rollout import rollout_policy  # noqa: E402
from presliding_env.plant import plant_advance  # noqa: E402
from presliding_env.sensors import quantize  # noqa: E402
from presliding_env.simulate import prepare  # noqa: E402

ZOO = Path(__file__).resolve().parents[1] / "agents" / "zoo" / "ppo-duty-ag"


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    return export(ZOO, tmp_path_factory.mktemp("drive") / "ppo.npz")


def _drive_loop(dp, scenario):
    """The plug-in in a loop of its own around the simulator's plant (no env, no controller
    of the simulator): returns torques, raw observations and actions per period."""
    ref = scenario.reference
    s, p = prepare(ref, "none", scenario.axis, scenario.friction, scenario.sensors)
    xr = np.concatenate([ref.x_ref_mm, np.full(dp.window, ref.x_ref_mm[-1])])
    dp.reset(ref.start_mm)
    torques, observations, actions = [], [], []
    for k in range(ref.n_steps):
        u = dp.step(xr[k : k + dp.window], quantize(s[L.X_M], p[L.ENC_RES]))
        observations.append(dp._obs.copy())
        actions.append(dp.ep[EP_PREV_ACTION])
        plant_advance(s, p, u)
        torques.append(u)
    return np.array(torques), np.array(observations), np.array(actions)


def test_the_plug_in_gives_the_simulators_torques_bit_for_bit_and_sb3s_actions(exported):
    """A duty cycle of several stops: the plug-in's torques equal the env's closed loop with
    the same policy exactly; its actions are SB3's float32 ``predict`` within 1e-6."""
    agent = load_agent(ZOO)
    scenario = next(s for s in make_suite("duty", 0, "reduced") if "delay" not in s.name)
    expected = rollout_policy(agent, [scenario], 0)[0].torque_nm
    torques, observations, actions = _drive_loop(DrivePolicy.load(exported), scenario)
    np.testing.assert_array_equal(torques, expected)
    torch_agent = load_agent(ZOO, numerics="torch")
    sb3, _ = torch_agent.model.predict(torch_agent.normalize_obs(observations.astype(np.float32)), deterministic=True)
    assert np.max(np.abs(np.clip(sb3[:, 0], -1, 1) - actions)) <= 1e-6
    assert np.any(actions != 0.0)


def test_the_plug_in_runs_without_torch(exported):
    """In a process where importing torch fails, the file loads and steps."""
    code = (
        "import sys; sys.modules['torch'] = None; sys.modules['stable_baselines3'] = None\n"
        "import numpy as np\n"
        "from presliding_env.drive_policy import DrivePolicy\n"
        f"dp = DrivePolicy.load({str(exported)!r}); dp.reset(100.0)\n"
        "u = [dp.step(np.full(dp.window, 100.0 + 0.01 * (k > 5)), 100.0) for k in range(20)]\n"
        "assert all(np.isfinite(u)) and 'torch' not in [m for m in sys.modules if sys.modules[m] is not None]\n"
        "print('ok', max(map(abs, u)))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.startswith("ok"), r.stderr[-2000:]


def test_bad_input_to_the_plug_in_is_named(exported, tmp_path):
    dp = DrivePolicy.load(exported)
    dp.reset(10.0)
    with pytest.raises(ValueError, match=f"next {dp.window - 1} samples"):
        dp.step(np.full(3, 10.0), 10.0)
    with pytest.raises(ValueError, match="finite"):
        dp.step(np.full(dp.window, 10.0), float("nan"))
    with pytest.raises(ValueError, match="does not exist"):
        DrivePolicy.load(tmp_path / "none.npz")
    bad = tmp_path / "bad.npz"
    np.savez(bad, meta=np.array('{"format": "other"}'))
    with pytest.raises(ValueError, match="not a 'presliding-env drive policy 1' file"):
        DrivePolicy.load(bad)
    with pytest.raises(ExportError, match=r"must end in \.npz"):
        export(ZOO, tmp_path / "x.onnx")


def test_the_export_cli(tmp_path):
    out = tmp_path / "p.npz"
    r = subprocess.run([sys.executable, "-m", "agents", "export", "--model", str(ZOO), "--out", str(out)],
                       capture_output=True, text=True, timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr[-1000:]
    assert out.exists() and f"wrote {out}" in r.stdout and "DrivePolicy.load" in r.stdout


def test_the_onnx_export_gives_the_plug_ins_actions(exported, tmp_path):
    """The ONNX graph (normalization + network) on the plug-in's own observations gives its
    actions within 1e-6 (onnxruntime; float64 inside, float32 out)."""
    ort = pytest.importorskip("onnxruntime")
    out = export(ZOO, tmp_path / "ppo.onnx", fmt="onnx")
    scenario = next(s for s in make_suite("duty", 0, "reduced") if "delay" not in s.name)
    _, observations, actions = _drive_loop(DrivePolicy.load(exported), scenario)
    session = ort.InferenceSession(str(out), providers=["CPUExecutionProvider"])
    got = session.run(["action"], {"observation": observations.astype(np.float32)})[0][:, 0]
    assert np.max(np.abs(np.clip(got, -1, 1) - actions)) <= 1e-6
    meta = session.get_modelmeta().custom_metadata_map["presliding_env"]
    assert '"torque_scale": 0.2' in meta


def test_the_plug_in_hands_a_previewing_base_controller_its_preview(exported, tmp_path):
    """The same network on P-PI-AG-2DOF (a base whose trajectory reads the reference 10
    periods ahead): the plug-in's torques equal the env's closed loop with that base exactly,
    and its reference window grows with a longer preview."""
    import json

    data = dict(np.load(exported))
    meta = json.loads(str(data["meta"]))
    meta["base_controller"] = {"controller": "p-pi-ag-2dof"}
    data["meta"] = np.array(json.dumps(meta))
    path = tmp_path / "previewing.npz"
    np.savez(path, **data)
    dp = DrivePolicy.load(path)
    assert dp.window == 11  # the observation's 5 ms ahead already holds the base's sample
    meta["base_controller"] = {"controller": "p-pi-ag-2dof", "trajectory_preview_periods": 20}
    np.savez(tmp_path / "longer.npz", **{**data, "meta": np.array(json.dumps(meta))})
    assert DrivePolicy.load(tmp_path / "longer.npz").window == 21

    import copy

    agent = copy.copy(load_agent(ZOO))
    agent.env_kwargs = {**agent.env_kwargs, "base_controller": {"controller": "p-pi-ag-2dof"}}
    scenario = next(s for s in make_suite("duty", 0, "reduced") if "delay" not in s.name)
    expected = rollout_policy(agent, [scenario], 0)[0].torque_nm
    torques, _, _ = _drive_loop(dp, scenario)
    np.testing.assert_array_equal(torques, expected)
