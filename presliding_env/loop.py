"""One control period of the closed loop — the single kernel every simulator path calls.

Order within period k (t_k = k·Ts): read the encoder, run the controller on the reference
x_ref[k] plus the residual Δu[k], saturate, (optionally) hold one period of computation
delay, then advance the plant over [t_k, t_k+1) with the torque held (ZOH).
"""

from __future__ import annotations

import math

from . import layout as L
from ._jit import kernel
from .control import controller_step
from .plant import plant_advance
from .sensors import sensor_read


@kernel
def closed_loop_step(s, p, x_ref: float, u_residual: float, noise: float) -> float:
    """Advance one control period; returns the torque applied to the plant [Nm].

    A non-finite residual is treated as 0 here (the Python layers reject it earlier); the
    kernel never lets NaN into the plant state.
    """
    if not math.isfinite(u_residual):
        u_residual = 0.0
    sensor_read(s, p, noise)
    u_cmd = controller_step(s, p, x_ref, u_residual)
    if p[L.DELAY] != 0.0:
        u = s[L.U_PENDING]
        s[L.U_PENDING] = u_cmd
    else:
        u = u_cmd
    plant_advance(s, p, u)
    s[L.U_APPLIED] = u
    return u
