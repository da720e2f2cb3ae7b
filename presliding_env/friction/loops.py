"""Drive any friction model through a displacement path: the presliding hysteresis loops.

``hysteresis(params, path_mm, speed_mm_s)`` moves the contact at constant ``speed_mm_s``
through the turning points ``path_mm`` (positions relative to the start, which is at rest with
virgin friction) and returns the displacement and friction force at every update (the same
kernels the plant uses, ``friction.dispatch.friction_advance``).  Useful for loop shapes,
return-point memory and reversal stiffness of the models.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import layout as L
from .._validate import check_range
from .dispatch import friction_advance
from .registry import make_friction


def hysteresis(
    params: Any, path_mm: Any, speed_mm_s: float = 1.0, step_mm: float = 1e-5
) -> tuple[np.ndarray, np.ndarray]:
    """(displacement [mm], force [Nm]) along the straight segments between the turning points.

    ``params``: a friction model (name, params object or dict); ``path_mm``: turning points
    (the first segment starts at 0); ``step_mm``: displacement per update (at most 1e6 updates).
    """
    fr = make_friction(params)
    points = np.asarray(path_mm, dtype=np.float64).reshape(-1)
    if points.size == 0 or not np.all(np.isfinite(points)):
        raise ValueError("hysteresis: path_mm must be a non-empty list of finite turning points [mm]")
    speed = check_range("hysteresis", "speed_mm_s", speed_mm_s, 0.0, 1e5, low_open=True, unit="mm/s")
    step = check_range("hysteresis", "step_mm", step_mm, 0.0, 1.0, low_open=True, unit="mm")
    total = float(np.sum(np.abs(np.diff(np.r_[0.0, points]))))
    if total / step > 1e6:
        raise ValueError(
            f"hysteresis: the path is {total:g} mm long; use step_mm ≥ {total / 1e6:g} (at most 1e6 updates)"
        )
    p = np.zeros(L.N_PARAMS)
    block = fr.pack()
    p[L.FP0 : L.FP0 + block.size] = block
    s = np.zeros(L.N_STATE)
    xs, fs = [0.0], [0.0]
    x = 0.0
    for target in points:
        n = max(1, int(np.ceil(abs(target - x) / step)))
        dx = (target - x) / n
        h = abs(dx) / speed if dx != 0.0 else step / speed
        for _ in range(n):
            fs.append(friction_advance(s, p, dx, h))
            x += dx
            xs.append(x)
    return np.array(xs), np.array(fs)
