"""Signed Stribeck curve S(v) = sgn(v)·[Fc + (Fs − Fc)·exp(−|v/Vs|^δ)]."""

from __future__ import annotations

from .. import detmath
from .._jit import kernel


@kernel
def stribeck_abs(v: float, fc: float, fs: float, vs: float, delta: float) -> float:
    """|S(v)| [Nm]; strictly positive, equal to Fs at v = 0."""
    r = abs(v / vs)
    if delta == 1.0:
        e = r
    elif delta == 2.0:
        e = r * r
    else:
        e = detmath.pow_nonneg(r, delta)
    return fc + (fs - fc) * detmath.exp(-e)


@kernel
def stribeck(v: float, fc: float, fs: float, vs: float, delta: float) -> float:
    """Signed static friction curve S(v) [Nm]; 0 at v = 0."""
    if v > 0.0:
        return stribeck_abs(v, fc, fs, vs, delta)
    if v < 0.0:
        return -stribeck_abs(v, fc, fs, vs, delta)
    return 0.0


@kernel
def sign(x: float) -> float:
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0
