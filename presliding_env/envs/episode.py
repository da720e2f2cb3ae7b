"""The episode record an environment owns, and the one builder of the per-step info dict.

An :class:`Episode` holds every array the step kernel (:func:`presliding_env.envs.kernels.env_step`)
advances — closed-loop state, parameters, padded reference, noise stream, episode scalars,
observation — plus the reference and the recording.  The single env owns one; the native
vector env stacks the arrays of its sub-envs' episodes into rows and steps them together.
:func:`step_info` builds the info dict from either: 1-D rows (single env) or the transposed
stacked arrays (vector env, one value per sub-env).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import layout as L
from ..params import initial_state
from ..record import N_REC, Trajectory
from ..references import Move, Reference
from .episode_layout import (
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
    EP_TRACK_STOPS,
    EP_U,
)
from .kernels import BAND_MM, REF_PAD, write_obs

SUCCESS_HOLD_S = 0.05  # info["is_success"]: inside the band for this long after the stop

INFO_KEYS = (
    "position_mm",  # encoder position x̂ [mm]
    "table_position_mm",  # true table position [mm]
    "reference_mm",  # position reference of the next step [mm]
    "error_mm",  # x_ref − x̂ after the step [mm]
    "torque_nm",  # torque applied over the step [Nm]
    "base_torque_nm",  # reference controller output [Nm]
    "residual_nm",  # residual torque of the action [Nm]
    "friction_nm",  # true table friction [Nm]
    "in_band",  # |error| ≤ 0.01 mm
    "reward_error",  # reward terms; they add up to the reward
    "reward_action",
    "reward_rate",
    "reward_overshoot",
    "clipped_actions",  # out-of-range actions clipped so far this episode
    "is_success",  # in the band for the last 50 ms, after the scored move's stop
    "distance_mm",  # signed distance of the episode's scored move (constant over the episode)
    "plant_params",  # the episode's packed parameter vector (constant; names: PARAMS_NAMES)
)

PARAMS_NAMES = dict(L.PARAMS.slots)  # slot name -> index into info["plant_params"]


@dataclass
class Episode:
    """Arrays and reference of one episode (see the module docstring)."""

    state: np.ndarray
    params: np.ndarray
    x_ref: np.ndarray  # reference, padded with REF_PAD copies of its last sample
    v_ref: np.ndarray  # reference velocity, padded with zeros
    noise: np.ndarray  # standard-normal encoder noise per step (zeros without noise)
    scalars: np.ndarray  # episode scalars, slots EP_* of episode_layout.py
    obs: np.ndarray
    reference: Reference
    params_info: dict[str, Any] = field(default_factory=dict)
    record: np.ndarray = field(default_factory=lambda: np.empty((0, N_REC)))
    n_recorded: int = 0

    @classmethod
    def new(
        cls,
        params: np.ndarray,
        reference: Reference,
        rng: np.random.Generator,
        n_obs: int,
        scalars: np.ndarray,
        params_info: dict[str, Any] | None = None,
        preview_steps: int = 0,
        noise: np.ndarray | None = None,
    ) -> Episode:
        """A fresh episode at rest at the reference's start; noise drawn from ``rng`` if any
        (``noise``: these standard-normal samples instead, ``reference.n_steps + REF_PAD`` of them)."""
        n = reference.n_steps
        pad = max(REF_PAD, preview_steps + 1)  # the reference (not the noise or record) covers the preview
        if params[L.NOISE_STD] <= 0:
            noise = np.zeros(n + REF_PAD)
        elif noise is None:
            noise = rng.standard_normal(n + REF_PAD)
        elif noise.shape != (n + REF_PAD,):
            raise ValueError(f"Episode.new: noise has shape {noise.shape}, the episode needs ({n + REF_PAD},)")
        scalars[EP_N_STEPS] = n
        scalars[EP_END_STEP] = reference.moves[reference.measured[-1]].end_step
        if len(reference.measured) > 1:  # several scored stops: obs 6 counts from the latest one
            scalars[EP_TRACK_STOPS] = 1.0
            scalars[EP_END_STEP] = n
        scalars[EP_ERROR] = reference.x_ref_mm[0] - reference.start_mm  # at rest on the reference
        ep = cls(
            state=initial_state(params, reference.start_mm),
            params=params,
            x_ref=np.concatenate([reference.x_ref_mm, np.full(pad, reference.x_ref_mm[-1])]),
            v_ref=np.concatenate([reference.velocity_mm_s(), np.zeros(pad)]),
            noise=noise,
            scalars=scalars,
            obs=np.zeros(n_obs),
            reference=reference,
            params_info=dict(params_info or {}),
            record=np.empty((n + REF_PAD, N_REC)),
        )
        write_obs(ep.state, ep.params, ep.x_ref, ep.v_ref, ep.scalars, ep.obs)
        return ep

    def move_into(self, state: np.ndarray, params: np.ndarray, scalars: np.ndarray, obs: np.ndarray) -> None:
        """Copy the stepped arrays into rows of a vector env's stacks and use those rows from now on."""
        state[:], params[:], scalars[:], obs[:] = self.state, self.params, self.scalars, self.obs
        self.state, self.params, self.scalars, self.obs = state, params, scalars, obs

    @property
    def move(self) -> Move:
        """The scored move (the reference's last measured one)."""
        return self.reference.moves[self.reference.measured[-1]]

    @property
    def step_index(self) -> int:
        return int(self.scalars[EP_K])

    def record_row(self) -> int:
        """Index of the next record row, growing the buffer past the reference if needed."""
        i = self.n_recorded
        if i == self.record.shape[0]:
            self.record = np.concatenate([self.record, np.empty_like(self.record)])
        return i

    def trajectory(self) -> Trajectory:
        """The steps recorded so far as a :class:`presliding_env.simulate.Trajectory`."""
        return Trajectory(self.record[: self.n_recorded].copy(), self.reference, self.params.copy(), self.state.copy())


def step_info(
    s: Any, p_ts: Any, ep: Any, step_k: Any, reference_mm: Any, distance_mm: Any, plant_params: Any
) -> dict[str, Any]:
    """The info of step ``step_k`` from the state ``s`` after it, the control period ``p_ts``
    and the episode scalars ``ep``; ``reference_mm`` is the reference of the next step;
    ``distance_mm`` and ``plant_params`` are the episode's constants.  At reset (``step_k``
    −1) the same keys describe the initial state.

    Works on 1-D rows given as lists (``s.tolist()``: Python scalars, the single env) and on
    transposed stacked arrays (``states.T``: one value per sub-env, the vector env).
    """
    error = ep[EP_ERROR]
    return {
        "position_mm": s[L.X_MEAS],
        "table_position_mm": s[L.X_T],
        "reference_mm": reference_mm,
        "error_mm": error,
        "torque_nm": ep[EP_U],
        "base_torque_nm": s[L.U_BASE],
        "residual_nm": ep[EP_PREV_ACTION] * ep[EP_TORQUE_SCALE],
        "friction_nm": s[L.FRICTION_NM],
        "in_band": abs(error) <= BAND_MM,
        "reward_error": ep[EP_R_ERROR],
        "reward_action": ep[EP_R_ACTION],
        "reward_rate": ep[EP_R_RATE],
        "reward_overshoot": ep[EP_R_OVERSHOOT],
        "clipped_actions": ep[EP_CLIPPED],
        "is_success": (ep[EP_IN_BAND_STEPS] * p_ts >= SUCCESS_HOLD_S) & (step_k >= ep[EP_END_STEP]),
        "distance_mm": distance_mm,
        "plant_params": plant_params,
    }


REWARD_KEYS = ("reward_error", "reward_action", "reward_rate", "reward_overshoot")
