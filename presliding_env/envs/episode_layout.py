"""The per-environment episode array ``ep`` (slots ``EP_*``), declared once with
:class:`~presliding_env.slots.Layout` like the state and params arrays.

Three blocks: the episode's **settings** (fixed at reset), its **progress** (changed by every
step) and the **last step**'s outputs (read by the info builder).  The indices are handed out
in declaration order; ``tests/test_layout.py`` holds the constants equal to the declaration.
"""

from __future__ import annotations

from ..slots import Layout

EPISODE = Layout("episode")
(
    EP_N_STEPS,
    EP_TORQUE_SCALE,
    EP_W_ACTION,
    EP_W_RATE,
    EP_PRIVILEGED,
    EP_W_OVERSHOOT,
    EP_TRACK_STOPS,
    EP_SYMLOG_AT,
    EP_PREVIEW_AT,
    EP_PREVIEW_STEPS,
    EP_REWARD_HOLDING,
) = (  # fmt: skip
    EPISODE.block(
        "settings",
        "EP_N_STEPS",  # steps of the reference
        "EP_TORQUE_SCALE",  # action 1.0 = this many Nm
        "EP_W_ACTION",  # reward weights
        "EP_W_RATE",
        "EP_PRIVILEGED",  # 1.0: the observation carries the privileged entries
        "EP_W_OVERSHOOT",
        "EP_TRACK_STOPS",  # 1.0: EP_END_STEP follows every stop of a multi-move reference (obs 6, is_success)
        "EP_SYMLOG_AT",  # index of the first log-scaled observation (0: none)
        "EP_PREVIEW_AT",  # index of the first reference-preview observation (0: none)
        "EP_PREVIEW_STEPS",  # the preview's horizon H [control periods]
        "EP_REWARD_HOLDING",  # 1.0: the error reward counts only while the reference holds
    )
)
(EP_K, EP_END_STEP, EP_PREV_ACTION, EP_IN_BAND_STEPS, EP_DIRECTION) = EPISODE.block(
    "progress",
    "EP_K",  # the next step's index
    "EP_END_STEP",  # step at which the scored stop starts (n_steps while moving, with EP_TRACK_STOPS)
    "EP_PREV_ACTION",
    "EP_IN_BAND_STEPS",  # consecutive steps inside the settling band
    "EP_DIRECTION",  # sign of the last reference motion
)
(EP_ERROR, EP_U, EP_R_ERROR, EP_R_ACTION, EP_R_RATE, EP_R_OVERSHOOT, EP_CLIPPED) = EPISODE.block(
    "last step",
    "EP_ERROR",  # x_ref − x̂ [mm]
    "EP_U",  # applied torque [Nm]
    "EP_R_ERROR",  # reward terms
    "EP_R_ACTION",
    "EP_R_RATE",
    "EP_R_OVERSHOOT",
    "EP_CLIPPED",  # steps whose observation was clipped
)
N_EP = EPISODE.size
