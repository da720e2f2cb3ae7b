"""Model dispatch for the kernels: one integer id selects the friction model's pair
``tangent(state, params, v_pred, h) -> (a, b)`` (F(v⁺) ≈ a + b·v⁺ over a sub-step) and
``advance(state, params, dx, h) -> F`` (exact state update for displacement dx)."""

from __future__ import annotations

from .._jit import kernel
from ..layout import FP0
from . import coulomb, dahl, gms, lugre, none, twosep


@kernel
def friction_tangent(s, p, v_pred: float, h: float):
    model = int(p[FP0])
    if model == 4:
        return twosep.tangent(s, p, v_pred, h)
    if model == 5:
        return gms.tangent(s, p, v_pred, h)
    if model == 3:
        return lugre.tangent(s, p, v_pred, h)
    if model == 2:
        return dahl.tangent(s, p, v_pred, h)
    if model == 1:
        return coulomb.tangent(s, p, v_pred, h)
    return none.tangent(s, p, v_pred, h)


@kernel
def friction_advance(s, p, dx: float, h: float) -> float:
    model = int(p[FP0])
    if model == 4:
        return twosep.advance(s, p, dx, h)
    if model == 5:
        return gms.advance(s, p, dx, h)
    if model == 3:
        return lugre.advance(s, p, dx, h)
    if model == 2:
        return dahl.advance(s, p, dx, h)
    if model == 1:
        return coulomb.advance(s, p, dx, h)
    return none.advance(s, p, dx, h)
