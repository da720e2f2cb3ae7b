"""The paper's analytic presliding gradient for its reduced-model simulations (Sect. 2.4).

The paper assumes ∂F/∂z ∝ 1/z: very large right after a reversal, falling quickly as the
presliding distance z grows.  We regularize the singularity at z = 0 with a length z0::

    ∂F/∂z (z) = k0·z0/(|z| + z0)

so ∂F/∂z(0) = k0 and ∂F/∂z ≈ k0·z0/|z| for |z| ≫ z0.  This is not a force model: it is the
coefficient the reduced closed-loop equation (the paper's eq. 16) needs.
"""

from __future__ import annotations

from .._jit import kernel


@kernel
def presliding_gradient(z: float, k0: float, z0: float) -> float:
    """∂F/∂z at presliding distance z [same units as k0]."""
    return k0 * z0 / (abs(z) + z0)
