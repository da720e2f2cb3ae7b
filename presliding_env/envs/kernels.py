"""numba kernels of one environment step: closed loop, observation, reward, record row.

The single env (``PreslidingAxisEnv``) calls :func:`env_step` for itself; the vector env calls
:func:`vector_step`, which runs :func:`env_step` for every sub-environment in one call.  Both
therefore produce bit-identical observations and rewards for the same episode.

Per-environment episode data lives in a small float64 array ``ep`` (slots ``EP_*`` of
:mod:`.episode_layout`); the reference of an episode is ``x_ref`` (padded with ``REF_PAD``
copies of the last sample) and ``v_ref`` (reference velocity, padded with zeros).
"""

from __future__ import annotations

import numpy as np
from numba import prange

from .. import detmath
from .. import layout as L
from .._jit import kernel, parallel_kernel
from ..control import set_reference_ahead
from ..friction.dispatch import friction_presliding
from ..loop import closed_loop_step
from ..metrics import BAND_MM
from ..record import record_controller, record_plant
from .episode_layout import (
    EP_CLIPPED,
    EP_DIRECTION,
    EP_END_STEP,
    EP_ERROR,
    EP_IN_BAND_STEPS,
    EP_K,
    EP_N_STEPS,
    EP_PREV_ACTION,
    EP_PREVIEW_AT,
    EP_PREVIEW_STEPS,
    EP_PRIVILEGED,
    EP_R_ACTION,
    EP_R_ERROR,
    EP_R_OVERSHOOT,
    EP_R_RATE,
    EP_REWARD_HOLDING,
    EP_SYMLOG_AT,
    EP_TORQUE_SCALE,
    EP_TRACK_STOPS,
    EP_U,
    EP_W_ACTION,
    EP_W_OVERSHOOT,
    EP_W_RATE,
    N_EP,
)
from .observation import OBS_LIMIT, OBSERVATION, PREVIEW_POINTS, SCALE

_I = {e.name: i for i, e in enumerate(OBSERVATION)}
I_ERROR, I_VEL, I_REF_VEL, I_REF_AHEAD = (
    _I["error_scaled"],
    _I["velocity_scaled"],
    _I["ref_velocity_scaled"],
    _I["ref_ahead_scaled"],
)
I_BASE_TORQUE, I_PREV_ACTION, I_T_STOP = _I["base_torque_scaled"], _I["previous_action"], _I["time_since_stop_scaled"]
I_FRICTION, I_PRESLIDING, I_GAP = _I["friction_scaled"], _I["presliding_state_scaled"], _I["table_minus_motor_scaled"]
SC_ERROR, SC_VEL, SC_REF_VEL, SC_REF_AHEAD = (
    SCALE["error_scaled"],
    SCALE["velocity_scaled"],
    SCALE["ref_velocity_scaled"],
    SCALE["ref_ahead_scaled"],
)
SC_ERROR_SYMLOG, SC_VEL_SYMLOG = SCALE["error_symlog"], SCALE["velocity_symlog"]
SC_PREVIEW = SCALE["preview_1_symlog"]
SC_FRICTION, SC_PRESLIDING, SC_GAP = (
    SCALE["friction_scaled"],
    SCALE["presliding_state_scaled"],
    SCALE["table_minus_motor_scaled"],
)
REF_AHEAD_STEPS = 10
REF_PAD = REF_AHEAD_STEPS + 1


TERMINAL_STEP_COST_BASE = 2.0  # worst error term (−1) minus best (+1)
TIME_SINCE_STOP_SCALE_S = SCALE["time_since_stop_scaled"]  # the observation saturates at 1 after this


@kernel
def reward_error_term(abs_error_mm: float) -> float:
    """+1 inside the band; −0.5·log10(|e|/band) outside, floored at −1.

    Monotone in |e|; the unit step at the band edge makes "just outside" clearly worse than
    "inside" (a continuous reward barely separates 9 µm from 12 µm)."""
    if abs_error_mm <= BAND_MM:
        return 1.0
    return max(-1.0, -0.5 * detmath.log10(abs_error_mm / BAND_MM))


@kernel
def _clip(x: float) -> float:
    return min(OBS_LIMIT, max(-OBS_LIMIT, x))


@kernel
def symlog(x: float, scale: float) -> float:
    """sign(x)·log10(1 + |x|/scale)."""
    y = detmath.log10(1.0 + abs(x) / scale)
    return y if x >= 0.0 else -y


@kernel
def write_obs(s, p, x_ref, v_ref, ep, out) -> None:
    """Observation of the current step into ``out`` (:data:`presliding_env.envs.observation.OBSERVATION`)."""
    k = int(ep[EP_K])
    xr = x_ref[k]
    x_hat = s[L.X_MEAS] if s[L.SENSOR_READY] != 0.0 else s[L.X_M]
    t_stop = max(0.0, k - ep[EP_END_STEP]) * p[L.TS]
    out[I_ERROR] = _clip((xr - x_hat) / SC_ERROR)
    out[I_VEL] = _clip(s[L.V_MEAS] / SC_VEL)
    out[I_REF_VEL] = _clip(v_ref[k] / SC_REF_VEL)
    out[I_REF_AHEAD] = _clip((x_ref[k + REF_AHEAD_STEPS] - xr) / SC_REF_AHEAD)
    out[I_BASE_TORQUE] = _clip(s[L.U_BASE] / p[L.U_MAX])
    out[I_PREV_ACTION] = _clip(ep[EP_PREV_ACTION])
    out[I_T_STOP] = min(t_stop, TIME_SINCE_STOP_SCALE_S) / TIME_SINCE_STOP_SCALE_S
    j = int(ep[EP_SYMLOG_AT])
    if j > 0:
        out[j] = _clip(symlog(xr - x_hat, SC_ERROR_SYMLOG))
        out[j + 1] = _clip(symlog(s[L.V_MEAS], SC_VEL_SYMLOG))
    m = int(ep[EP_PREVIEW_AT])
    if m > 0:
        horizon = int(ep[EP_PREVIEW_STEPS])
        for i in range(PREVIEW_POINTS):
            ahead = x_ref[k + (i + 1) * horizon // PREVIEW_POINTS] - xr
            out[m + i] = _clip(symlog(ahead, SC_PREVIEW))
    if ep[EP_PRIVILEGED] != 0.0:
        out[I_FRICTION] = _clip(s[L.FRICTION_NM] / SC_FRICTION)
        out[I_PRESLIDING] = _clip(friction_presliding(s, p) / SC_PRESLIDING)
        out[I_GAP] = _clip((s[L.X_T] - s[L.X_M]) / SC_GAP)


@kernel
def env_step(s, p, x_ref, v_ref, noise, ep, action: float, obs_out, rec, rec_k: int) -> tuple[float, bool, bool]:
    """One env step; returns (reward, terminated, reference_done).  ``reference_done`` is true
    on the step that uses the reference's last sample (the end of the hold window).
    ``rec[rec_k]`` receives the record row (``rec_k = -1``: no recording).  ``action`` is
    finite (checked by the caller)."""
    if action < -1.0 or action > 1.0:
        ep[EP_CLIPPED] += 1.0
        action = min(1.0, max(-1.0, action))
    k = int(ep[EP_K])
    n_steps = int(ep[EP_N_STEPS])
    xr = x_ref[k]
    if rec_k >= 0:
        record_plant(s, rec, rec_k, xr)
    set_reference_ahead(s, p, x_ref, k)
    u = closed_loop_step(s, p, xr, action * ep[EP_TORQUE_SCALE], noise[k])
    if rec_k >= 0:
        record_controller(s, rec, rec_k, u)
    k_next = min(k + 1, n_steps - 1)
    error = x_ref[k_next] - s[L.X_MEAS]
    if abs(error) <= BAND_MM:
        ep[EP_IN_BAND_STEPS] += 1.0
    else:
        ep[EP_IN_BAND_STEPS] = 0.0
    prev = ep[EP_PREV_ACTION]
    if v_ref[k] > 0.0:
        ep[EP_DIRECTION] = 1.0
    elif v_ref[k] < 0.0:
        ep[EP_DIRECTION] = -1.0
    past_target = -ep[EP_DIRECTION] * error  # > 0: the encoder is beyond the reference
    r_os = -ep[EP_W_OVERSHOOT] * min(1.0, max(0.0, past_target) / BAND_MM)
    r_err = reward_error_term(abs(error))
    if ep[EP_REWARD_HOLDING] != 0.0 and v_ref[k_next] != 0.0:
        r_err = 0.0  # reward_while="holding": the settling window is what is scored
    r_act = -ep[EP_W_ACTION] * action * action
    r_rate = -ep[EP_W_RATE] * (action - prev) ** 2
    reward = r_err + r_act + r_rate + r_os
    terminated = s[L.END_STOP] != 0.0
    if terminated:  # never cheaper than staying: pay the worst step for every remaining one
        remaining = max(0, n_steps - 1 - k)
        worst = TERMINAL_STEP_COST_BASE + ep[EP_W_ACTION] + 4.0 * ep[EP_W_RATE] + ep[EP_W_OVERSHOOT]
        reward -= worst * remaining
    reference_done = k == n_steps - 1
    if ep[EP_TRACK_STOPS] != 0.0:
        if v_ref[k_next] != 0.0:
            ep[EP_END_STEP] = n_steps  # moving: no stop yet (time since stop reads 0)
        elif k_next > 0 and v_ref[k_next - 1] != 0.0:
            ep[EP_END_STEP] = k_next  # the reference just stopped: time since stop counts from here
    ep[EP_K] = k_next
    ep[EP_PREV_ACTION] = action
    ep[EP_ERROR] = error
    ep[EP_U] = u
    ep[EP_R_ERROR] = r_err
    ep[EP_R_ACTION] = r_act
    ep[EP_R_RATE] = r_rate
    ep[EP_R_OVERSHOOT] = r_os
    write_obs(s, p, x_ref, v_ref, ep, obs_out)
    return reward, terminated, reference_done


@kernel
def _step_row(b, states, params, x_ref, v_ref, noise, ep, actions, obs, rewards, terminated, ref_done, rec, record):
    rec_k = int(ep[b, EP_K]) if record else -1
    r, t, d = env_step(states[b], params[b], x_ref[b], v_ref[b], noise[b], ep[b], actions[b], obs[b], rec[b], rec_k)
    rewards[b] = r
    terminated[b] = t
    ref_done[b] = d


@parallel_kernel
def vector_step(
    states, params, x_ref, v_ref, noise, ep, actions, active, obs, rewards, terminated, ref_done, rec, record
):
    """:func:`env_step` for every row b with ``active[b]`` (rows in parallel threads);
    ``rec[b, k]`` rows when ``record``."""
    for b in prange(states.shape[0]):
        if active[b]:
            _step_row(
                b, states, params, x_ref, v_ref, noise, ep, actions, obs, rewards, terminated, ref_done, rec, record
            )


@kernel
def vector_step_serial(
    states, params, x_ref, v_ref, noise, ep, actions, active, obs, rewards, terminated, ref_done, rec, record
):
    """:func:`vector_step` in one thread — faster for a few envs, and no idle worker threads
    spinning next to a learner (SB3 with 1–16 envs)."""
    for b in range(states.shape[0]):
        if active[b]:
            _step_row(
                b, states, params, x_ref, v_ref, noise, ep, actions, obs, rewards, terminated, ref_done, rec, record
            )


def new_episode_array(
    torque_scale: float,
    w_action: float,
    w_rate: float,
    privileged: bool,
    w_overshoot: float = 0.0,
    symlog_at: int = 0,
    preview_at: int = 0,
    preview_steps: int = 0,
    reward_holding: bool = False,
) -> np.ndarray:
    """A fresh ``ep`` array; ``symlog_at`` / ``preview_at``: index of the log-scaled / preview
    observations (0: none); ``preview_steps``: the preview's horizon [control periods];
    ``reward_holding``: the error reward only while the reference holds."""
    ep = np.zeros(N_EP)
    ep[EP_SYMLOG_AT] = symlog_at
    ep[EP_PREVIEW_AT], ep[EP_PREVIEW_STEPS] = preview_at, preview_steps
    ep[EP_TORQUE_SCALE], ep[EP_W_ACTION], ep[EP_W_RATE] = torque_scale, w_action, w_rate
    ep[EP_W_OVERSHOOT] = w_overshoot
    ep[EP_PRIVILEGED] = 1.0 if privileged else 0.0
    ep[EP_REWARD_HOLDING] = 1.0 if reward_holding else 0.0
    return ep
