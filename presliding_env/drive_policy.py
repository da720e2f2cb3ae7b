"""A trained residual policy as a drive plug-in: numpy + numba only, one call per period.

``agents export`` writes a policy (its network as a :mod:`presliding_env.policy_program`
program, its observation normalization, its base controller and observation options) to an
``.npz`` file.  :class:`DrivePolicy` loads it without torch or SB3 and runs, in one numba
kernel per control period, what the environment does around the policy: the observation from
the last encoder reading and the reference window, the normalization, the network, then the
base controller (P-PI, FFFO, approach gain, 2-DOF) on the new reading with the residual added.
It gives the torque the simulator's closed loop computes with the same policy, bit for bit
(``tests/test_drive_policy.py``).

Order within period k, as in the environment: the observation uses the encoder reading of
period k−1 (the policy acts on what was known when its computation started), the base
controller the reading of period k.  The reference window ``x_ref_mm[0]`` is the reference now,
``x_ref_mm[1:]`` the next samples; it needs ``1 + max(10, preview_steps)`` samples (a holding
reference repeats its last value).  "Time since the reference stopped" counts from the last
stop after motion (what the duty-cycle training sees).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from . import layout as L
from ._jit import kernel
from .control import controller_step, make_controller, set_reference_ahead
from .envs.episode_layout import EP_END_STEP, EP_K, EP_PREV_ACTION, EP_TORQUE_SCALE, EP_TRACK_STOPS
from .envs.kernels import REF_AHEAD_STEPS, new_episode_array, write_obs
from .params import AxisParams, SensorParams, build_params
from .policy_program import run_row
from .sensors import sensor_update

FORMAT = "presliding-env drive policy 1"
NOT_STOPPED = 1e18  # EP_END_STEP while the reference has not stopped after motion: time since stop reads 0


@kernel
def drive_step(
    s, p, ep, x_ref, v_ref, x_meas: float, mean, std, clip: float, ops, w, obs, z, act, buf_a, buf_b
) -> float:
    """One period: observation (write_obs on the window, k = 0), normalization in float32 as
    the environment's wrappers do it, the network, then the base controller on ``x_meas``."""
    write_obs(s, p, x_ref, v_ref, ep, obs)
    for i in range(obs.size):
        o = np.float64(np.float32(obs[i]))
        y = (o - mean[i]) / std[i]
        if y < -clip:
            y = -clip
        elif y > clip:
            y = clip
        z[i] = np.float64(np.float32(y))
    run_row(z, ops, w, act, buf_a, buf_b)
    a = np.float64(np.float32(act[0]))
    if a < -1.0:
        a = -1.0
    elif a > 1.0:
        a = 1.0
    sensor_update(s, p, x_meas)
    set_reference_ahead(s, p, x_ref, 0)
    u = controller_step(s, p, x_ref[0], a * ep[EP_TORQUE_SCALE])
    s[L.U_APPLIED] = u
    ep[EP_PREV_ACTION] = a
    return u


class DrivePolicy:
    """An exported residual policy with its base controller, for a drive's 500 µs loop.

    ``step(x_ref_mm, x_meas_mm)`` → torque command [Nm]; ``reset(x_meas_mm)`` before the first
    step (the axis at rest where the encoder reads).  :attr:`window` is the number of reference
    samples ``step`` needs.  Load with :meth:`load` (an ``agents export`` file).
    """

    def __init__(self, data: dict[str, Any]) -> None:
        meta = json.loads(str(data["meta"]))
        if meta.get("format") != FORMAT:
            raise ValueError(f"not a {FORMAT!r} file (format {meta.get('format')!r})")
        self.meta = meta
        self.ops = np.ascontiguousarray(data["ops"], dtype=np.int64)
        self.weights = np.ascontiguousarray(data["weights"], dtype=np.float64)
        self.mean = np.ascontiguousarray(data["obs_mean"], dtype=np.float64)
        self.std = np.ascontiguousarray(data["obs_std"], dtype=np.float64)
        self.clip = float(meta["obs_clip"])
        self.controller = make_controller(meta["base_controller"])
        self.axis = AxisParams(**meta["axis"])
        self.sensors = SensorParams(**meta["sensors"])
        self.preview_steps = int(meta["preview_steps"])
        self.window = 1 + max(REF_AHEAD_STEPS, self.preview_steps, self.controller.trajectory_preview_periods)
        n_obs = self.mean.size
        self.p = build_params(self.axis, "none", self.sensors, self.controller)
        self.ep = new_episode_array(
            float(meta["torque_scale"]), 0.0, 0.0, False, 0.0, int(meta["symlog_at"]), int(meta["preview_at"]),
            self.preview_steps,
        )  # fmt: skip
        width = int(meta["width"])
        self._obs, self._z, self._act = np.zeros(n_obs), np.zeros(n_obs), np.zeros(int(meta["n_actions"]))
        self._a, self._b = np.zeros(width), np.zeros(width)
        self._v = np.zeros(1)
        self.s = np.zeros(L.N_STATE)
        self.reset()

    @classmethod
    def load(cls, path: str | Path) -> DrivePolicy:
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"{path} does not exist; write one with python -m agents export --model DIR --out FILE")
        with np.load(path, allow_pickle=False) as z:
            return cls({k: z[k] for k in z.files})

    def reset(self, x_meas_mm: float | None = None) -> None:
        """Clear the controller, sensor and policy state; the next step starts at rest at
        ``x_meas_mm`` (the first observation's position; default: the first step's reading)."""
        self.s[:] = 0.0
        self.ep[EP_K], self.ep[EP_PREV_ACTION], self.ep[EP_TRACK_STOPS] = 0.0, 0.0, 1.0
        self.ep[EP_END_STEP] = NOT_STOPPED
        self._start = x_meas_mm
        self._x_prev_ref: float | None = None
        self._v_prev = 0.0
        self._since = -1

    def step(self, x_ref_mm: Any, x_meas_mm: float) -> float:
        """The torque command for this period [Nm]: ``x_ref_mm`` the reference now and the next
        ``window − 1`` samples [mm], ``x_meas_mm`` this period's encoder reading [mm]."""
        xr = np.asarray(x_ref_mm, dtype=np.float64)
        if xr.ndim != 1 or xr.size < self.window:
            raise ValueError(f"x_ref_mm must hold the reference now and the next {self.window - 1} samples "
                             f"({self.window} values), got shape {xr.shape}")  # fmt: skip
        x_meas_mm = float(x_meas_mm)
        if not (math.isfinite(x_meas_mm) and np.all(np.isfinite(xr[: self.window]))):
            raise ValueError("DrivePolicy.step: x_ref_mm and x_meas_mm must be finite")
        if self._x_prev_ref is None:  # first period: at rest on the reference
            self.s[L.X_M] = x_meas_mm if self._start is None else float(self._start)
            self._x_prev_ref = float(xr[0])
        v = (float(xr[0]) - self._x_prev_ref) / self.p[L.TS]
        if v != 0.0:
            self._since = -1
        elif self._v_prev != 0.0:
            self._since = 0
        elif self._since >= 0:
            self._since += 1
        self.ep[EP_END_STEP] = -float(self._since) if self._since >= 0 else NOT_STOPPED
        self._v[0] = v
        u = drive_step(
            self.s, self.p, self.ep, np.ascontiguousarray(xr[: self.window]), self._v, x_meas_mm, self.mean,
            self.std, self.clip, self.ops, self.weights, self._obs, self._z, self._act, self._a, self._b,
        )  # fmt: skip
        self._x_prev_ref, self._v_prev = float(xr[0]), v
        return float(u)
