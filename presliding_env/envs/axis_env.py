"""Gymnasium environment of the axis with a residual torque on a reference controller."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import layout as L
from .._validate import check_bool, check_choice, check_int, check_range
from ..control import make_controller
from ..friction import make_friction
from ..moves import DutyCycleDistribution, MoveDistribution
from ..params import AxisParams, SensorParams, build_params
from ..references import DEFAULT_TS, Reference, paper_profile, settling_move
from ..simulate import episode_noise
from .episode import Episode, step_info
from .episode_layout import EP_K
from .kernels import REF_PAD, env_step, new_episode_array
from .observation import (
    MAX_PREVIEW_STEPS,
    OBS_LIMIT,
    OBS_NAMES,
    PREVIEW_NAMES,
    PRIVILEGED_NAMES,
    SYMLOG_NAMES,
    observation_table,
)

RESET_OPTIONS = ("distance_mm", "start_mm", "approach_mm", "params", "scenario", "noise_seed")


REWARD_WHILE = ("always", "holding")  # when the error term of the reward counts


class PreslidingAxisEnv(gym.Env):
    """Settle the ball-screw axis into ±0.01 mm with a residual torque.

        ## Description
        A BLDC motor drives a table through a ball screw with presliding friction and backlash
        (see docs/physics.md).  A reference controller (``base_controller``) runs in the loop; the
        action adds a residual torque Δu to its output (or is the whole torque when
        ``base_controller="none"``).  One step is one 500 µs control period.

        ## Action Space
        ``Box(-1, 1, (1,), float32)``, scaled by ``max_residual_nm`` (by the torque limit when the
        base controller is "none").  Out-of-range actions are clipped and counted in
        ``info["clipped_actions"]``; NaN/inf raises ValueError.

        ## Observation Space
        ``Box(-10, 10, (7,), float32)`` (+3 with ``privileged=True``, entries marked *; +2 with
        ``symlog_obs=True``, entries marked †, after the privileged ones), all clipped to ±10
        (:data:`presliding_env.envs.observation.OBSERVATION`):

    {observation_table}

        ## Rewards
        ``r = r_e − w_action·a² − w_rate·(a − a_prev)² − w_overshoot·min(1, p/0.01 mm)`` with
        p = max(0, encoder position beyond the reference in the direction of the last reference
        motion) — an optional overshoot penalty (default 0) — and
        ``r_e = 1`` if |e| ≤ 0.01 mm else ``max(−1, −0.5·log10(|e|/0.01 mm))`` on the measured
        error e (with ``reward_while="holding"`` 0 while the reference moves).  The terms are
        ``info["reward_error"]``, ``["reward_action"]``, ``["reward_rate"]``,
        ``["reward_overshoot"]``; they add up to the reward.  The info has the same flat keys at
        reset and at every step (:data:`presliding_env.envs.episode.INFO_KEYS`): scalars, plus the
        episode's constant ``distance_mm`` and ``plant_params`` vector.  An end-stop termination costs the worst
        per-step reward for every remaining step, so it is never cheaper than staying.

        ## Starting State
        At rest at a random position, friction virgin; ``reset(options={"distance_mm": d})``
        fixes the move, ``{"start_mm": x}`` the start, ``{"approach_mm": a}`` a prior move (friction
        history), ``{"params": {...}}`` the plant parameters (``env.unwrapped.episode.params_info`` of
        an earlier episode).

        ## Episode End
        ``terminated`` when the table hits an end stop; ``truncated`` on the step that uses the
        reference's last sample (the end of the move's hold window, ``hold_s`` after the stop) or
        by ``max_episode_steps`` (TimeLimit, a safety limit).  ``info["is_success"]``: inside the
        band for the last 50 ms.

        ## Arguments
        ``base_controller`` ("p-pi", "pi-pi", "p-pi-fffo", "p-pi-fffo-ag", "none"), ``friction`` (name, params or
        dict), ``axis`` (an :class:`~presliding_env.AxisParams` or a dict of its fields: a rigid axis, a
        friction map, other inertias; default the paper's axis), ``backlash_mm`` (the default axis' backlash,
        0.02 mm; or set it inside ``axis``), ``max_residual_nm`` (0, 1.9], ``task`` ("settle", "profile", "duty"),
        ``randomize`` (None, "mild", "wide" or a dict, see :mod:`presliding_env.envs.randomize`),
        ``privileged`` (bool), ``symlog_obs`` (bool: append the error and the velocity
        log-scaled, so a policy resolves microns near the target), ``preview_steps`` (0–200: append
        where the reference will be at 5 points over the next H periods, log-scaled; 0 = off),
        ``w_action``, ``w_rate``,
        ``w_overshoot`` (≥ 0), ``reward_while`` ("always"; "holding": r_e is 0 while the reference
        moves, so only the settling window is rewarded, as the benchmark scores it), ``noise_std_mm``,
        ``quantize``, ``hold_s``
        (settle window after the move), ``max_distance_mm``, ``render_mode``.

        ## Version History
        * v0: initial version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(
        self,
        base_controller: str | dict[str, Any] = "p-pi",
        friction: Any = "2sep",
        backlash_mm: float | None = None,
        max_residual_nm: float = 0.2,
        task: str = "settle",
        randomize: Any = None,
        privileged: bool = False,
        symlog_obs: bool = False,
        preview_steps: int = 0,
        w_action: float = 0.05,
        w_rate: float = 0.05,
        w_overshoot: float = 0.0,
        reward_while: str = "always",
        noise_std_mm: float = 0.0,
        quantize: bool = True,
        hold_s: float = 0.3,
        max_distance_mm: float = 50.0,
        render_mode: str | None = None,
        axis: AxisParams | dict[str, Any] | None = None,
    ) -> None:
        from .randomize import make_randomizer

        self.controller = make_controller(base_controller)
        self.friction = make_friction(friction)
        self.axis = _axis_of(axis, backlash_mm)
        self.max_residual_nm = check_range(
            "PreslidingAxisEnv", "max_residual_nm", max_residual_nm, 0.0, 1.9, low_open=True, unit="Nm"
        )
        self.task = check_choice("PreslidingAxisEnv", "task", task, ("settle", "profile", "duty"))
        self.randomizer = make_randomizer(randomize, self.friction, self.axis)
        self.privileged = check_bool("PreslidingAxisEnv", "privileged", privileged)
        self.symlog_obs = check_bool("PreslidingAxisEnv", "symlog_obs", symlog_obs)
        self.preview_steps = check_int("PreslidingAxisEnv", "preview_steps", preview_steps, 0, MAX_PREVIEW_STEPS)
        self.w_action = check_range("PreslidingAxisEnv", "w_action", w_action, 0.0, 100.0)
        self.w_rate = check_range("PreslidingAxisEnv", "w_rate", w_rate, 0.0, 100.0)
        self.w_overshoot = check_range("PreslidingAxisEnv", "w_overshoot", w_overshoot, 0.0, 100.0)
        self.reward_while = check_choice("PreslidingAxisEnv", "reward_while", reward_while, REWARD_WHILE)
        self.sensors = SensorParams(noise_std_mm=noise_std_mm, quantize=quantize)
        self.hold_s = check_range("PreslidingAxisEnv", "hold_s", hold_s, 0.01, 100.0, unit="s")
        self.max_distance_mm = check_range("PreslidingAxisEnv", "max_distance_mm", max_distance_mm, 0.01, 350.0)
        self.moves = MoveDistribution(max_distance_mm=self.max_distance_mm, hold_s=self.hold_s)
        self.duty_cycles = DutyCycleDistribution(max_distance_mm=self.max_distance_mm, hold_s=self.hold_s)
        if render_mode is not None:
            check_choice("PreslidingAxisEnv", "render_mode", render_mode, ("rgb_array",))
        self.render_mode = render_mode
        self.torque_scale = self.axis.torque_limit_nm if self.controller.name == "none" else self.max_residual_nm
        self.n_obs = len(OBS_NAMES) + (len(PRIVILEGED_NAMES) if self.privileged else 0)
        self.symlog_at = self.n_obs if self.symlog_obs else 0
        self.n_obs += len(SYMLOG_NAMES) if self.symlog_obs else 0
        self.preview_at = self.n_obs if self.preview_steps else 0
        self.n_obs += len(PREVIEW_NAMES) if self.preview_steps else 0
        self.observation_space = spaces.Box(-OBS_LIMIT, OBS_LIMIT, (self.n_obs,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self._begin_episode(
            build_params(self.axis, self.friction, self.sensors, self.controller),
            settling_move(1.0, 200.0, hold_s=0.01),
        )

    # -- episode set-up -------------------------------------------------------------------
    def _draw_reference(self, options: dict[str, Any]) -> Reference:
        if self.task == "profile":
            return paper_profile()
        if self.task == "duty":
            unused = sorted(k for k in ("distance_mm", "start_mm", "approach_mm") if k in options)
            if unused:
                raise ValueError(f"reset options {unused} apply to task='settle', not to task='duty'")
            return self.duty_cycles.sample(self.np_random, self.axis)
        move = self.moves.sample(
            self.np_random,
            self.axis,
            distance_mm=options.get("distance_mm"),
            approach_mm=options.get("approach_mm"),
            start_mm=options.get("start_mm"),
        )
        return move.reference

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        noise = None
        unknown = set(options) - set(RESET_OPTIONS)
        if unknown:
            raise ValueError(f"reset options {sorted(unknown)} are unknown; known: {', '.join(RESET_OPTIONS)}")
        if "scenario" in options:  # benchmark harness: exact scenario
            from ..benchmark import Scenario

            sc = options["scenario"]
            if not isinstance(sc, Scenario):
                raise ValueError(
                    f"reset options: scenario must be a presliding_env.benchmark.Scenario, got {type(sc).__name__}"
                )
            others = sorted(set(options) - {"scenario", "noise_seed"})
            if others:
                raise ValueError(
                    f"reset options: scenario fixes the plant and the reference; {others} cannot go with it"
                )
            axis, friction, sensors, ref = sc.axis, sc.friction, sc.sensors, sc.reference
            params_info = {"axis": axis.to_dict(), "friction": friction.to_dict(), "sensors": sensors.to_dict()}
            if "noise_seed" in options:  # the scenario's own noise stream, as the benchmark's batch draws it
                noise = episode_noise(options["noise_seed"], sc.name, ref.n_steps + REF_PAD)
        elif "noise_seed" in options:
            raise ValueError("reset options: noise_seed names a scenario's noise stream; it needs scenario")
        else:
            axis, friction, sensors, params_info = self.randomizer.draw(
                self.np_random, self.axis, self.friction, self.sensors, options.get("params")
            )
            ref = self._draw_reference(options)
        if abs(ref.dt - axis.control_period_s) > 1e-12:
            raise ValueError(
                f"reset options: axis.control_period_s={axis.control_period_s:g} s differs from the reference's "
                f"dt={ref.dt:g} s; the env's references are sampled at {ref.dt:g} s"
            )
        self._begin_episode(build_params(axis, friction, sensors, self.controller), ref, params_info, noise)
        return self.episode.obs.astype(np.float32), self._info(-1)

    def _begin_episode(
        self, p: np.ndarray, ref: Reference, params_info: dict[str, Any] | None = None, noise: np.ndarray | None = None
    ) -> None:
        # the whole-torque action scales by this episode's torque limit (a replayed plant may have its own)
        scale = float(p[L.U_MAX]) if self.controller.name == "none" else self.max_residual_nm
        scalars = new_episode_array(
            scale, self.w_action, self.w_rate, self.privileged, self.w_overshoot, self.symlog_at,
            self.preview_at, self.preview_steps, self.reward_while == "holding",
        )  # fmt: skip
        self.episode = Episode.new(p, ref, self.np_random, self.n_obs, scalars, params_info, self.preview_steps, noise)
        self._distance = float(self.episode.move.distance_mm)
        self._plant_params = p.copy()

    # -- stepping ---------------------------------------------------------------------------
    def step(self, action):
        a = action_value(action)
        e = self.episode
        if e.state[L.END_STOP] != 0.0:
            raise RuntimeError("step() after the episode terminated (end stop): call reset() first")
        k = int(e.scalars[EP_K])
        i = e.record_row()
        reward, terminated, reference_done = env_step(
            e.state, e.params, e.x_ref, e.v_ref, e.noise, e.scalars, a, e.obs, e.record, i
        )
        e.n_recorded = i + 1
        info = self._info(k)
        return e.obs.astype(np.float32), float(reward), bool(terminated), bool(reference_done and not terminated), info

    def _info(self, k: int) -> dict[str, Any]:
        """The info of step ``k`` (−1: reset); keys ``presliding_env.envs.episode.INFO_KEYS``."""
        e = self.episode
        sv, ev = e.state.tolist(), e.scalars.tolist()  # one conversion each instead of one per value
        info = step_info(
            sv, e.params[L.TS].item(), ev, k, e.x_ref[int(ev[EP_K])].item(), self._distance, self._plant_params
        )
        info["in_band"] = bool(info["in_band"])
        info["is_success"] = bool(info["is_success"])
        info["clipped_actions"] = int(info["clipped_actions"])
        info["plant_params"] = self._plant_params.copy()
        return info

    def trajectory(self) -> np.ndarray:
        """Recorded rows so far (columns ``presliding_env.simulate.REC_*``); see also ``episode.trajectory()``."""
        return self.episode.record[: self.episode.n_recorded].copy()

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from .render import EpisodeRenderer

        if getattr(self, "_renderer", None) is None:
            self._renderer = EpisodeRenderer()
        e = self.episode
        return self._renderer.frame(self.trajectory(), e.reference.n_steps, e.reference.dt, e.params[L.U_MAX])

    def close(self) -> None:
        self.episode.n_recorded = 0


def _axis_of(axis: Any, backlash_mm: float | None) -> AxisParams:
    """The env's axis: ``axis`` (an AxisParams or a dict of its fields) or the default axis with
    ``backlash_mm`` (0.02 mm if not given)."""
    if axis is None:
        b = 0.02 if backlash_mm is None else backlash_mm
        return AxisParams(backlash_mm=check_range("PreslidingAxisEnv", "backlash_mm", b, 0.0, 1.0))
    if backlash_mm is not None:
        raise ValueError("PreslidingAxisEnv: give backlash_mm inside axis, not next to it")
    if isinstance(axis, dict):
        try:
            axis = AxisParams(**axis)
        except TypeError as exc:
            raise ValueError(f"PreslidingAxisEnv.axis: {exc}; fields: presliding_env.AxisParams") from None
    if not isinstance(axis, AxisParams):
        raise ValueError(f"PreslidingAxisEnv.axis must be an AxisParams or a dict of its fields, got {axis!r}")
    if abs(axis.control_period_s - DEFAULT_TS) > 1e-12:
        raise ValueError(
            f"PreslidingAxisEnv.axis.control_period_s={axis.control_period_s:g} s; the env's references are "
            f"sampled at {DEFAULT_TS:g} s"
        )
    return axis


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
        raise ValueError(f"action must be one finite value in [-1, 1], got {describe_value(action)}")
    return a


def describe_value(value: Any, width: int = 80) -> str:
    """A one-line description of a value for an error message (arrays by shape and a few entries)."""
    if isinstance(value, np.ndarray):
        head = np.array2string(value.reshape(-1)[:4], separator=", ").replace("\n", "")
        return f"array of shape {value.shape} ({value.dtype}), starting {head}"
    text = " ".join(repr(value).split())
    return text if len(text) <= width else text[: width - 1] + "…"


PreslidingAxisEnv.__doc__ = (PreslidingAxisEnv.__doc__ or "").replace(
    "{observation_table}", "\n".join("    " + line for line in observation_table().splitlines())
)
