import numpy as np

from presliding_env import layout as L
from presliding_env.friction import make_friction
from presliding_env.friction.dispatch import friction_advance


def drive_friction(spec, path_mm, dt=1e-4):
    """Force along a prescribed displacement path (open loop), via the kernel dispatch."""
    p = np.zeros(L.N_PARAMS)
    block = make_friction(spec).pack()
    p[L.FP0 : L.FP0 + block.size] = block
    s = np.zeros(L.N_STATE)
    out = np.empty(len(path_mm) - 1)
    for i in range(len(path_mm) - 1):
        out[i] = friction_advance(s, p, float(path_mm[i + 1] - path_mm[i]), dt)
    return out
