"""``python -m agents export``: a trained policy as a torch-free drive plug-in file.

* ``npz`` (no pickle): what :class:`presliding_env.drive_policy.DrivePolicy` loads with numpy
  and numba only: the network as a :mod:`presliding_env.policy_program` program (compiled by
  :class:`agents.exact_policy.ExactPolicy`), the frozen observation normalization and, as
  JSON, the base controller, axis, sensor and observation options of the policy's env.
* ``onnx`` (the ``onnx`` extra): the normalization and the network as one ONNX graph in
  float64, input ``observation`` (float32, ``(n, obs_dim)``: the env's observation vector),
  output ``action`` (float32, ``(n, 1)``, in [−1, 1]; times ``torque_scale`` it is the residual
  torque added to the base controller's).  The same JSON is in the model's metadata
  (``presliding_env``); observation and base controller are the caller's.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from presliding_env.drive_policy import FORMAT
from presliding_env.envs.axis_env import PreslidingAxisEnv
from presliding_env.policy_program import OP_CLAMP, OP_CLIP, OP_LINEAR, OP_NORM, OP_RELU, OP_TANH, OP_UNSCALE

FORMATS = ("npz", "onnx")


class ExportError(ValueError):
    """A policy that cannot run as a drive plug-in."""


def export_arrays(agent: Any) -> dict[str, np.ndarray]:
    """The arrays of the export file of a loaded agent (:func:`agents.model_io.load_agent`)."""
    from .exact_policy import ExactPolicy, UnsupportedPolicy

    try:
        exact = ExactPolicy(agent.model.policy)
    except UnsupportedPolicy as exc:
        raise ExportError(f"{agent.name}: {exc}") from None
    kwargs = dict(agent.env_kwargs)
    kwargs.pop("randomize", None)
    env = PreslidingAxisEnv(**kwargs)
    if env.privileged:
        raise ExportError(f"{agent.name} observes privileged state (privileged=True), which no drive measures")
    n_obs = env.observation_space.shape[0]
    if agent.normalizer is not None:
        mean, std, clip = agent.normalizer.mean, agent.normalizer.std, agent.normalizer.clip
    else:
        mean, std, clip = np.zeros(n_obs), np.ones(n_obs), 1e30
    meta = {
        "format": FORMAT,
        "name": agent.name,
        "env_id": agent.env_id,
        "base_controller": env.controller.to_dict(),
        "axis": env.axis.to_dict(),
        "sensors": env.sensors.to_dict(),
        "torque_scale": float(env.torque_scale),
        "symlog_at": int(env.symlog_at),
        "preview_at": int(env.preview_at),
        "preview_steps": int(env.preview_steps),
        "obs_clip": float(clip),
        "width": int(exact._width),
        "n_actions": int(np.prod(exact.action_shape)),
    }
    return {
        "meta": np.array(json.dumps(meta)),
        "ops": np.asarray(exact.ops, dtype=np.int64),
        "weights": np.asarray(exact.weights, dtype=np.float64),
        "obs_mean": np.asarray(mean, dtype=np.float64),
        "obs_std": np.asarray(std, dtype=np.float64),
    }


def export(model_dir: str | Path, out: str | Path, fmt: str = "npz") -> Path:
    """Export the agent in ``model_dir`` (run, checkpoint or zoo folder) to ``out``."""
    from .model_io import ControllerAgent, load_agent

    if fmt not in FORMATS:
        raise ExportError(f"--format {fmt!r} is not supported; choose one of {', '.join(FORMATS)}")
    out = Path(out)
    if out.suffix != f".{fmt}":
        raise ExportError(f"--out {out}: the file name must end in .{fmt} for --format {fmt}")
    agent = load_agent(model_dir)
    if isinstance(agent, ControllerAgent):
        raise ExportError(
            f"{model_dir} is a searched controller, not a network: a drive runs it as the controller of its "
            "config.json (presliding_env.control.make_controller), no export needed"
        )
    arrays = export_arrays(agent)
    out.parent.mkdir(parents=True, exist_ok=True)
    if fmt == "npz":
        np.savez(out, **arrays)
    else:
        out.write_bytes(onnx_model(arrays).SerializeToString())
    return out


def onnx_model(arrays: dict[str, np.ndarray]) -> Any:
    """The ONNX graph of an export: float32 observation → float64 normalization (rounded to
    float32 as the env's wrappers do) → the program → float32 action."""
    try:
        import onnx
        from onnx import TensorProto, helper, numpy_helper
    except ImportError:
        raise ExportError("--format onnx needs the onnx package: pip install 'presliding-env[onnx]'") from None
    meta = json.loads(str(arrays["meta"]))
    w = arrays["weights"]
    nodes: list[Any] = []
    inits: list[Any] = []
    count = [0]

    def const(value: np.ndarray) -> str:
        name = f"c{len(inits)}"
        inits.append(numpy_helper.from_array(np.asarray(value, dtype=np.float64), name))
        return name

    def node(op: str, *inputs: str, **attrs: Any) -> str:
        count[0] += 1
        out = f"t{count[0]}"
        nodes.append(helper.make_node(op, list(inputs), [out], **attrs))
        return out

    x = node("Cast", "observation", to=TensorProto.DOUBLE)
    x = node("Div", node("Sub", x, const(arrays["obs_mean"])), const(arrays["obs_std"]))
    clip = float(meta["obs_clip"])
    x = node("Max", node("Min", x, const(np.array(clip))), const(np.array(-clip)))
    x = node("Cast", node("Cast", x, to=TensorProto.FLOAT), to=TensorProto.DOUBLE)
    for op, n_in, n_out, off in arrays["ops"]:
        if op == OP_LINEAR:
            mat = w[off : off + n_in * n_out].reshape(n_in, n_out)
            x = node("Add", node("MatMul", x, const(mat)), const(w[off + n_in * n_out : off + n_in * n_out + n_out]))
        elif op == OP_TANH:
            x = node("Tanh", x)
        elif op == OP_RELU:
            x = node("Relu", x)
        elif op in (OP_CLAMP, OP_CLIP):
            x = node("Max", node("Min", x, const(w[off + n_in : off + 2 * n_in])), const(w[off : off + n_in]))
        elif op == OP_NORM:
            z = node("Div", node("Sub", x, const(w[off : off + n_in])), const(w[off + n_in : off + 2 * n_in]))
            x = node(
                "Add",
                node("Mul", z, const(w[off + 2 * n_in : off + 3 * n_in])),
                const(w[off + 3 * n_in : off + 4 * n_in]),
            )
        elif op == OP_UNSCALE:
            lo, hi = w[off : off + n_in], w[off + n_in : off + 2 * n_in]
            half = node("Mul", node("Add", x, const(np.array(1.0))), const(np.array(0.5)))
            x = node("Add", const(lo), node("Mul", half, const(hi - lo)))
        else:
            raise ExportError(f"program op {op} has no ONNX form")
    nodes.append(helper.make_node("Cast", [x], ["action"], to=TensorProto.FLOAT))
    n_obs = int(arrays["obs_mean"].size)
    graph = helper.make_graph(
        nodes, "presliding_env_policy",
        [helper.make_tensor_value_info("observation", TensorProto.FLOAT, ["n", n_obs])],
        [helper.make_tensor_value_info("action", TensorProto.FLOAT, ["n", int(meta["n_actions"])])],
        inits,
    )  # fmt: skip
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)], producer_name="presliding-env")
    helper.set_model_props(model, {"presliding_env": json.dumps(meta)})
    onnx.checker.check_model(model)
    return model
