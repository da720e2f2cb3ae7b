"""Model dispatch for the kernels: the model id in ``params[FP0]`` selects the friction model's

* ``tangent(state, params, v_pred, h) -> (a, b)``: F(v⁺) ≈ a + b·v⁺ over a sub-step;
* ``advance(state, params, dx, h) -> F``: exact state update for displacement dx;
* :func:`friction_presliding`: the elastic (presliding) part of the force [Nm].

The ids are the models' own ``MODEL_ID`` (their dataclasses' ``model_id``), never literals.
"""

from __future__ import annotations

from .._jit import kernel
from ..layout import FP0, FT0
from . import coulomb, dahl, gms, lugre, none, twosep
from .base import ST_FORCE


@kernel
def friction_tangent(s, p, v_pred: float, h: float):
    model = int(p[FP0])
    if model == twosep.MODEL_ID:
        return twosep.tangent(s, p, v_pred, h)
    if model == gms.MODEL_ID:
        return gms.tangent(s, p, v_pred, h)
    if model == lugre.MODEL_ID:
        return lugre.tangent(s, p, v_pred, h)
    if model == dahl.MODEL_ID:
        return dahl.tangent(s, p, v_pred, h)
    if model == coulomb.MODEL_ID:
        return coulomb.tangent(s, p, v_pred, h)
    return none.tangent(s, p, v_pred, h)


@kernel
def friction_advance(s, p, dx: float, h: float) -> float:
    model = int(p[FP0])
    if model == twosep.MODEL_ID:
        return twosep.advance(s, p, dx, h)
    if model == gms.MODEL_ID:
        return gms.advance(s, p, dx, h)
    if model == lugre.MODEL_ID:
        return lugre.advance(s, p, dx, h)
    if model == dahl.MODEL_ID:
        return dahl.advance(s, p, dx, h)
    if model == coulomb.MODEL_ID:
        return coulomb.advance(s, p, dx, h)
    return none.advance(s, p, dx, h)


@kernel
def friction_presliding(s, p) -> float:
    """Elastic presliding force [Nm]: 2SEP z1, LuGre σ0·z, Dahl F, GMS Σ of the sticking
    elements' forces; 0 for the models without presliding (Coulomb, none)."""
    model = int(p[FP0])
    if model == twosep.MODEL_ID:
        return s[twosep.S_Z1]
    if model == lugre.MODEL_ID:
        return p[lugre.P_SIGMA0] * s[lugre.S_Z]
    if model == dahl.MODEL_ID:
        return s[FT0 + ST_FORCE]
    if model == gms.MODEL_ID:
        total = 0.0
        for i in range(int(p[gms.P_N])):
            if s[gms.S_M0 + i] == 0.0:
                total += s[gms.S_F0 + i]
        return total
    return 0.0
