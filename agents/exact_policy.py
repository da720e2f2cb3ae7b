"""A trained policy's deterministic action, computed the same on every CPU.

SB3 runs a policy in float32 through torch, whose matrix kernels (MKL, oneDNN, AVX2 or
AVX-512 code paths, the thread count) sum in an order that depends on the machine: the same
model gives actions that differ in the last bit from one CPU to another, and a closed loop
near the edge of the settling band turns that bit into an encoder count or a few samples of
settling time.  :class:`ExactPolicy` evaluates the same network in float64 with a numba
kernel built only of IEEE-754 additions, multiplications, divisions and square roots in a
fixed order (no fused multiply-add, no reassociation, no libm call: ``tanh`` is
:func:`presliding_env.detmath.tanh`), so an observation gives the same action bit for bit on any
machine whose numba follows IEEE-754 — which is every CPU numba supports.  It agrees with
SB3's float32 ``predict`` to about 1e-6 (float32's own rounding).

The network is converted to a short program of operations (:data:`OP_NAMES`): linear
layers, tanh, ReLU, hard tanh, a frozen batch (re)normalization, and the action's output
transform (SB3's clipping for Gaussian policies, tanh squashing and un-scaling for SAC, TQC,
CrossQ and TD3).  A policy with any other module (a CNN, a recurrent or custom extractor)
raises :class:`UnsupportedPolicy`; :class:`agents.model_io.FrozenPolicy` then runs SB3's
own ``predict``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from presliding_env.policy_program import (  # noqa: F401  (the runtime lives in the core package)
    OP_CLAMP,
    OP_CLIP,
    OP_LINEAR,
    OP_NAMES,
    OP_NORM,
    OP_RELU,
    OP_TANH,
    OP_UNSCALE,
    run_program,
)


class UnsupportedPolicy(ValueError):
    """A policy network with a module that :class:`ExactPolicy` cannot express."""


class _Program:
    def __init__(self, n_in: int) -> None:
        self.ops: list[tuple[int, int, int, int]] = []
        self.w: list[np.ndarray] = []
        self.size = 0
        self.width = n_in
        self.max_width = n_in

    def add(self, op: int, n_out: int | None = None, *blocks: np.ndarray) -> None:
        n_out = self.width if n_out is None else n_out
        self.ops.append((op, self.width, n_out, self.size))
        for b in blocks:
            flat = np.asarray(b, dtype=np.float64).ravel()
            self.w.append(flat)
            self.size += flat.size
        self.width = n_out
        self.max_width = max(self.max_width, n_out)


def _tensor(t: Any) -> np.ndarray:
    return t.detach().cpu().double().numpy()


def _add_module(prog: _Program, module: Any, where: str) -> None:
    from torch import nn

    if isinstance(module, nn.Sequential):
        for i, child in enumerate(module):
            _add_module(prog, child, f"{where}[{i}]")
    elif isinstance(module, nn.Linear):
        if module.in_features != prog.width:
            raise UnsupportedPolicy(f"{where}: Linear takes {module.in_features} inputs, gets {prog.width}")
        bias = _tensor(module.bias) if module.bias is not None else np.zeros(module.out_features)
        prog.add(OP_LINEAR, module.out_features, _tensor(module.weight).T, bias)
    elif isinstance(module, nn.Tanh):
        prog.add(OP_TANH)
    elif isinstance(module, nn.ReLU):
        prog.add(OP_RELU)
    elif isinstance(module, nn.Hardtanh):
        prog.add(OP_CLAMP, None, np.full(prog.width, module.min_val), np.full(prog.width, module.max_val))
    elif isinstance(module, (nn.Identity, nn.Flatten)):
        pass
    elif type(module).__name__ in ("BatchRenorm1d", "BatchRenorm", "BatchNorm1d"):
        _add_norm(prog, module, where)
    else:
        raise UnsupportedPolicy(f"{where}: {type(module).__name__} is not one of Linear, Tanh, ReLU, Hardtanh, norm")


def _add_norm(prog: _Program, module: Any, where: str) -> None:
    mean = getattr(module, "ra_mean", getattr(module, "running_mean", None))
    var = getattr(module, "ra_var", getattr(module, "running_var", None))
    if mean is None or var is None:
        raise UnsupportedPolicy(f"{where}: {type(module).__name__} without running statistics")
    n = prog.width
    scale = getattr(module, "scale", getattr(module, "weight", None))
    bias = module.bias if getattr(module, "bias", None) is not None else None
    affine = bool(getattr(module, "affine", scale is not None))
    prog.add(
        OP_NORM,
        None,
        _tensor(mean),
        np.sqrt(_tensor(var) + float(module.eps)),
        _tensor(scale) if affine and scale is not None else np.ones(n),
        _tensor(bias) if affine and bias is not None else np.zeros(n),
    )


def _features_in(policy: Any, extractor: Any) -> int:
    from stable_baselines3.common.torch_layers import FlattenExtractor

    if not isinstance(extractor, FlattenExtractor):
        raise UnsupportedPolicy(f"features extractor {type(extractor).__name__} (only FlattenExtractor)")
    shape = policy.observation_space.shape
    return int(np.prod(shape))


def compile_policy(policy: Any) -> tuple[np.ndarray, np.ndarray, int, int]:
    """(ops, weights, observation width, buffer width) of an SB3 policy's deterministic action."""
    from gymnasium import spaces

    space = policy.action_space
    if not isinstance(space, spaces.Box):
        raise UnsupportedPolicy(f"action space {type(space).__name__} (only Box)")
    low = np.asarray(space.low, dtype=np.float64).ravel()
    high = np.asarray(space.high, dtype=np.float64).ravel()
    if hasattr(policy, "mlp_extractor") and hasattr(policy, "action_net"):  # PPO, A2C: the mean (gSDE too)
        prog = _Program(_features_in(policy, policy.pi_features_extractor))
        _add_module(prog, policy.mlp_extractor.policy_net, "mlp_extractor.policy_net")
        _add_module(prog, policy.action_net, "action_net")
        squash = bool(policy.squash_output)
    elif hasattr(policy, "actor") and hasattr(policy.actor, "mu"):  # SAC, TQC, CrossQ, TD3
        actor = policy.actor
        if not policy.squash_output:
            raise UnsupportedPolicy("an actor policy without squash_output")
        prog = _Program(_features_in(policy, actor.features_extractor))
        if hasattr(actor, "latent_pi"):  # squashed Gaussian: mode = tanh(mu(latent))
            _add_module(prog, actor.latent_pi, "actor.latent_pi")
        _add_module(prog, actor.mu, "actor.mu")  # TD3's mu ends in its own Tanh
        squash = hasattr(actor, "latent_pi")
        if not squash:
            prog.add(OP_UNSCALE, None, low, high)
            return _finish(prog, low.size)
    else:
        raise UnsupportedPolicy(f"policy class {type(policy).__name__}")
    if squash:
        prog.add(OP_TANH)
        prog.add(OP_UNSCALE, None, low, high)
    else:
        prog.add(OP_CLIP, None, low, high)
    return _finish(prog, low.size)


def _finish(prog: _Program, n_act: int) -> tuple[np.ndarray, np.ndarray, int, int]:
    if prog.width != n_act:
        raise UnsupportedPolicy(f"the network gives {prog.width} outputs for {n_act} actions")
    ops = np.array(prog.ops, dtype=np.int64).reshape(-1, 4)
    w = np.concatenate(prog.w) if prog.w else np.zeros(0)
    return ops, w, prog.ops[0][1] if prog.ops else n_act, prog.max_width


class ExactPolicy:
    """An SB3 policy's deterministic action as a float64 numba program (see module doc).

    ``predict(obs)`` takes observations of shape ``(n, obs_dim)`` or ``(obs_dim,)`` and
    returns float32 actions like SB3's ``predict``; the weights are copied at construction,
    so later training of the model does not change this object.
    """

    numerics = "float64-exact"

    def __init__(self, policy: Any) -> None:
        self.ops, self.weights, self.n_obs, self._width = compile_policy(policy)
        self.action_shape = tuple(policy.action_space.shape)

    def action(self, obs: np.ndarray) -> np.ndarray:
        """float64 actions, shape (n, action_dim), for float observations of shape (n, obs_dim)."""
        x = np.ascontiguousarray(obs, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != self.n_obs:
            raise ValueError(f"observations must have shape (n, {self.n_obs}), got {np.shape(obs)}")
        out = np.empty((x.shape[0], int(np.prod(self.action_shape))))
        run_program(x, self.ops, self.weights, out, np.empty(self._width), np.empty(self._width))
        return out

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True):
        x = np.asarray(obs)
        single = x.ndim == 1
        a = self.action(x.reshape(1, -1) if single else x).astype(np.float32)
        a = a.reshape((-1, *self.action_shape))
        return (a[0] if single else a), state
