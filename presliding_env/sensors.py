"""Position sensor reading (motor encoder or table scale): noise, quantization to counts,
difference velocity with optional filter."""

from __future__ import annotations

import math

from . import layout as L
from ._jit import kernel


@kernel
def quantize(x: float, resolution: float) -> float:
    """Round x to the nearest multiple of resolution (no-op for resolution <= 0)."""
    if resolution <= 0.0:
        return x
    return math.floor(x / resolution + 0.5) * resolution


@kernel
def lowpass(prev: float, x: float, ts: float, tau: float) -> float:
    """One sample of a first-order low-pass with time constant tau (tau ≤ 0: x unfiltered)."""
    if tau > 0.0:
        return prev + ts / (tau + ts) * (x - prev)
    return x


@kernel
def sensor_update(s, p, x: float) -> None:
    """Take the reading ``x`` [mm] as this sample's measurement: previous values shift, the
    difference velocity (optionally low-passed) is updated.  A drive-side loop calls it with
    its own encoder reading (:class:`presliding_env.drive_policy.DrivePolicy`)."""
    ts = p[L.TS]
    if s[L.SENSOR_READY] == 0.0:
        s[L.X_MEAS_PREV] = x
        s[L.V_MEAS] = 0.0
        s[L.V_MEAS_PREV] = 0.0
        s[L.SENSOR_READY] = 1.0
    else:
        s[L.X_MEAS_PREV] = s[L.X_MEAS]
        s[L.V_MEAS_PREV] = s[L.V_MEAS]
    s[L.X_MEAS] = x
    v_raw = (x - s[L.X_MEAS_PREV]) / ts
    s[L.V_MEAS] = lowpass(s[L.V_MEAS_PREV], v_raw, ts, p[L.VEL_TAU])


@kernel
def sensor_read(s, p, noise: float) -> None:
    """Sample the position sensor (motor encoder, or a linear scale on the table); ``noise`` is a
    standard-normal draw scaled by NOISE_STD."""
    x_true = s[L.X_T] if p[L.FEEDBACK_TABLE] != 0.0 else s[L.X_M]
    sensor_update(s, p, quantize(x_true + p[L.NOISE_STD] * noise, p[L.ENC_RES]))
