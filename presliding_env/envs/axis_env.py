"""Gymnasium environment of the axis with a residual torque on a reference controller."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import layout as L
from .._validate import check_choice, check_range
from ..control import make_controller
from ..friction import make_friction
from ..params import AxisParams, SensorParams, build_params, initial_state
from ..references import Reference, paper_profile, settling_move
from ..simulate import N_REC
from .kernels import (
    BAND_MM,
    EP_CLIPPED,
    EP_END_STEP,
    EP_ERROR,
    EP_IN_BAND_STEPS,
    EP_K,
    EP_N_STEPS,
    EP_PREV_ACTION,
    EP_R_ACTION,
    EP_R_ERROR,
    EP_R_OVERSHOOT,
    EP_R_RATE,
    EP_TORQUE_SCALE,
    EP_U,
    OBS_LIMIT,
    REF_PAD,
    env_step,
    new_episode_array,
    write_obs,
)

OBS_NAMES = (
    "error_scaled",  # (x_ref − x̂)/0.1 mm, clipped to ±10
    "velocity_scaled",  # v̂ / 500 mm/s
    "ref_velocity_scaled",  # reference velocity / 500 mm/s
    "ref_ahead_scaled",  # (x_ref[k+10] − x_ref[k]) / 1 mm: where the reference goes in 5 ms
    "base_torque_scaled",  # base controller output / torque limit
    "previous_action",  # last action in [−1, 1]
    "time_since_stop_scaled",  # min(time since the reference stopped, 0.1 s) / 0.1 s (0 while moving)
)
PRIVILEGED_NAMES = ("friction_scaled", "presliding_state_scaled", "table_minus_motor_scaled")
SUCCESS_HOLD_S = 0.05


class PreslidingAxisEnv(gym.Env):
    """Settle the ball-screw axis into ±0.01 mm with a residual torque.

    ## Description
    A BLDC motor drives a table through a ball screw with presliding friction and backlash
    (see README "Physics").  A reference controller (``base_controller``) runs in the loop; the
    action adds a residual torque Δu to its output (or is the whole torque when
    ``base_controller="none"``).  One step is one 500 µs control period.

    ## Action Space
    ``Box(-1, 1, (1,), float32)``, scaled by ``max_residual_nm`` (by the torque limit when the
    base controller is "none").  Out-of-range actions are clipped and counted in
    ``info["clipped_actions"]``; NaN/inf raises ValueError.

    ## Observation Space
    ``Box(-10, 10, (7,), float32)`` (10 with ``privileged=True``), all clipped to ±10:

    ====  =========================  ============================================
    idx   name                       definition
    ====  =========================  ============================================
    0     error_scaled               (x_ref − x̂) / 0.1 mm (x̂: encoder position)
    1     velocity_scaled            v̂ / 500 mm/s (encoder difference velocity)
    2     ref_velocity_scaled        reference velocity / 500 mm/s
    3     ref_ahead_scaled           (x_ref[k+10] − x_ref[k]) / 1 mm
    4     base_torque_scaled         base controller output / torque limit
    5     previous_action            last action
    6     time_since_stop_scaled     min(time since the reference stopped, 0.1 s) / 0.1 s
    7*    friction_scaled            true table friction / 0.1 Nm  (privileged)
    8*    presliding_state_scaled    first friction state slot after F, v / 0.1
    9*    table_minus_motor_scaled   (x_t − x_m) / backlash scale 0.01 mm
    ====  =========================  ============================================

    ## Rewards
    ``r = r_e − w_action·a² − w_rate·(a − a_prev)² − w_overshoot·min(1, p/0.01 mm)`` with
    p = max(0, encoder position beyond the reference in the direction of the last reference
    motion) — an optional overshoot penalty (default 0) — and
    ``r_e = 1`` if |e| ≤ 0.01 mm else ``max(−1, −0.5·log10(|e|/0.01 mm))`` on the measured
    error e.  Terms in ``info["reward_terms"]``.  An end-stop termination costs the worst
    per-step reward for every remaining step, so it is never cheaper than staying.

    ## Starting State
    At rest at a random position, friction virgin; ``reset(options={"distance_mm": d})``
    fixes the move, ``{"start_mm": x}`` the start, ``{"approach_mm": a}`` a prior move (friction
    history), ``{"params": {...}}`` the plant parameters (as reported in ``info["params"]``).

    ## Episode End
    ``terminated`` when the table hits an end stop; ``truncated`` on the step that uses the
    reference's last sample (the end of the move's hold window, ``hold_s`` after the stop) or
    by ``max_episode_steps`` (TimeLimit, a safety limit).  ``info["is_success"]``: inside the
    band for the last 50 ms.

    ## Arguments
    ``base_controller`` ("p-pi", "pi-pi", "p-pi-fffo", "none"), ``friction`` (name, params or
    dict), ``backlash_mm``, ``max_residual_nm`` (0, 1.9], ``task`` ("settle", "profile"),
    ``randomize`` (None, "mild", "wide" or a dict, see :mod:`presliding_env.envs.randomize`),
    ``privileged`` (bool), ``w_action``, ``w_rate``, ``w_overshoot`` (≥ 0), ``noise_std_mm``, ``quantize``,
    ``hold_s`` (settle window after the move), ``max_distance_mm``, ``render_mode``.

    ## Version History
    * v0: initial version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(
        self,
        base_controller: str = "p-pi",
        friction: Any = "2sep",
        backlash_mm: float = 0.02,
        max_residual_nm: float = 0.2,
        task: str = "settle",
        randomize: Any = None,
        privileged: bool = False,
        w_action: float = 0.05,
        w_rate: float = 0.05,
        w_overshoot: float = 0.0,
        noise_std_mm: float = 0.0,
        quantize: bool = True,
        hold_s: float = 0.3,
        max_distance_mm: float = 50.0,
        render_mode: str | None = None,
    ) -> None:
        from .randomize import make_randomizer

        self.controller = make_controller(base_controller)
        self.friction = make_friction(friction)
        self.axis = AxisParams(backlash_mm=check_range("PreslidingAxisEnv", "backlash_mm", backlash_mm, 0.0, 1.0))
        self.max_residual_nm = check_range(
            "PreslidingAxisEnv", "max_residual_nm", max_residual_nm, 0.0, 1.9, low_open=True, unit="Nm"
        )
        self.task = check_choice("PreslidingAxisEnv", "task", task, ("settle", "profile"))
        self.randomizer = make_randomizer(randomize)
        self.privileged = bool(privileged)
        self.w_action = check_range("PreslidingAxisEnv", "w_action", w_action, 0.0, 100.0)
        self.w_rate = check_range("PreslidingAxisEnv", "w_rate", w_rate, 0.0, 100.0)
        self.w_overshoot = check_range("PreslidingAxisEnv", "w_overshoot", w_overshoot, 0.0, 100.0)
        self.sensors = SensorParams(noise_std_mm=noise_std_mm, quantize=quantize)
        self.hold_s = check_range("PreslidingAxisEnv", "hold_s", hold_s, 0.01, 100.0, unit="s")
        self.max_distance_mm = check_range("PreslidingAxisEnv", "max_distance_mm", max_distance_mm, 0.01, 350.0)
        if render_mode is not None:
            check_choice("PreslidingAxisEnv", "render_mode", render_mode, ("rgb_array",))
        self.render_mode = render_mode
        self.torque_scale = self.axis.torque_limit_nm if self.controller.name == "none" else self.max_residual_nm
        n_obs = len(OBS_NAMES) + (len(PRIVILEGED_NAMES) if self.privileged else 0)
        self.observation_space = spaces.Box(-OBS_LIMIT, OBS_LIMIT, (n_obs,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self._params_info: dict[str, Any] = {}
        self._begin_episode(
            build_params(self.axis, self.friction, self.sensors, self.controller),
            settling_move(1.0, 200.0, hold_s=0.01),
        )

    # -- episode set-up -------------------------------------------------------------------
    def _draw_reference(self, options: dict[str, Any]) -> Reference:
        rng = self.np_random
        if self.task == "profile":
            return paper_profile()
        if "distance_mm" in options:
            d = check_range("reset options", "distance_mm", options["distance_mm"], -350.0, 350.0, unit="mm")
        else:
            d = float(np.exp(rng.uniform(np.log(0.01), np.log(self.max_distance_mm)))) * rng.choice([-1.0, 1.0])
        approach = float(
            options.get("approach_mm", rng.choice([-1.0, 1.0]) * np.exp(rng.uniform(np.log(0.005), np.log(2.0))))
        )
        lo = self.axis.stroke_min_mm + 10 + max(0.0, -d) + max(0.0, approach)
        hi = self.axis.stroke_max_mm - 10 - max(0.0, d) - max(0.0, -approach)
        if lo >= hi:
            raise ValueError(f"reset options: distance_mm={d:g} does not fit the {self.axis.stroke_max_mm:g} mm stroke")
        start = float(options.get("start_mm", rng.uniform(lo, hi)))
        return settling_move(d, start, hold_s=self.hold_s, settle_before_s=0.05, approach_mm=approach)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        if "scenario" in options:  # benchmark harness: exact scenario
            sc = options["scenario"]
            axis, friction, sensors, ref = sc.axis, sc.friction, sc.sensors, sc.reference
            self._params_info = {"axis": axis.to_dict(), "friction": friction.to_dict(), "sensors": sensors.to_dict()}
        else:
            axis, friction, sensors, self._params_info = self.randomizer.draw(
                self.np_random, self.axis, self.friction, self.sensors, options.get("params")
            )
            ref = self._draw_reference(options)
        self._begin_episode(build_params(axis, friction, sensors, self.controller), ref)
        return self._obs.astype(np.float32), {"params": self._params_info, "distance_mm": self._move.distance_mm}

    def _begin_episode(self, p: np.ndarray, ref: Reference) -> None:
        """Arrays of one episode: state, params, padded reference, noise, episode scalars."""
        self._p = p
        self._ref = ref
        self._move = ref.moves[ref.measured[-1]]
        self._x_ref_ext = np.concatenate([ref.x_ref_mm, np.full(REF_PAD, ref.x_ref_mm[-1])])
        self._v_ref = np.concatenate([ref.velocity_mm_s(), np.zeros(REF_PAD)])
        n = ref.n_steps
        self._noise = self.np_random.standard_normal(n + REF_PAD) if p[L.NOISE_STD] > 0 else np.zeros(n + REF_PAD)
        self._s = initial_state(p, ref.start_mm)
        self._ep = new_episode_array(self.torque_scale, self.w_action, self.w_rate, self.privileged, self.w_overshoot)
        self._ep[EP_N_STEPS] = n
        self._ep[EP_END_STEP] = self._move.end_step
        self._obs = np.zeros(len(OBS_NAMES) + (len(PRIVILEGED_NAMES) if self.privileged else 0))
        write_obs(self._s, self._p, self._x_ref_ext, self._v_ref, self._ep, self._obs)
        self._rec = np.empty((n + REF_PAD, N_REC))
        self._n_rec = 0

    # -- stepping ---------------------------------------------------------------------------
    def step(self, action):
        a = action_value(action)
        k = int(self._ep[EP_K])
        i = self._n_rec
        if i == self._rec.shape[0]:  # stepped past the reference: keep recording
            self._rec = np.concatenate([self._rec, np.empty_like(self._rec)])
        reward, terminated, reference_done = env_step(
            self._s, self._p, self._x_ref_ext, self._v_ref, self._noise, self._ep, a, self._obs, self._rec, i
        )
        self._n_rec = i + 1
        return (
            self._obs.astype(np.float32),
            float(reward),
            bool(terminated),
            bool(reference_done and not terminated),
            step_info(self._s, self._p, self._ep, self._x_ref_ext, k),
        )

    def trajectory(self) -> np.ndarray:
        """Recorded rows so far (columns ``presliding_env.simulate.REC_*``)."""
        return self._rec[: self._n_rec].copy()

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from .render import render_episode

        return render_episode(self.trajectory(), self._ref.dt)

    def close(self) -> None:
        self._n_rec = 0


def action_value(action: Any) -> float:
    """The one finite action value, or a ValueError naming the action."""
    try:
        if isinstance(action, np.ndarray) and action.size == 1:
            a = float(action.item())  # fast path: no temporary arrays
        else:
            arr = np.asarray(action, dtype=np.float64).reshape(-1)
            a = float(arr[0]) if arr.size == 1 else math.nan
    except (TypeError, ValueError):
        a = math.nan
    if not math.isfinite(a):
        raise ValueError(f"action must be one finite value in [-1, 1], got {action!r}")
    return a


def step_info(s: np.ndarray, p: np.ndarray, ep: np.ndarray, x_ref: np.ndarray, k: int) -> dict[str, Any]:
    """The per-step info dict (DESIGN.md §5 keys) from a state after :func:`env_step`."""
    sv, ev = s.tolist(), ep.tolist()  # one conversion each instead of one per value
    error = ev[EP_ERROR]
    return {
        "position_mm": sv[L.X_MEAS],
        "table_position_mm": sv[L.X_T],
        "reference_mm": float(x_ref[int(ev[EP_K])]),
        "error_mm": error,
        "torque_nm": ev[EP_U],
        "base_torque_nm": sv[L.U_BASE],
        "residual_nm": ev[EP_PREV_ACTION] * ev[EP_TORQUE_SCALE],
        "friction_nm": sv[L.FRICTION_NM],
        "in_band": abs(error) <= BAND_MM,
        "reward_terms": {
            "error": ev[EP_R_ERROR],
            "action": ev[EP_R_ACTION],
            "overshoot": ev[EP_R_OVERSHOOT],
            "rate": ev[EP_R_RATE],
        },
        "clipped_actions": int(ev[EP_CLIPPED]),
        "is_success": bool(ev[EP_IN_BAND_STEPS] * p[L.TS] >= SUCCESS_HOLD_S and k >= ev[EP_END_STEP]),
    }
