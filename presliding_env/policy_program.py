"""A small feed-forward network as a program of float64 operations, run by one numba kernel.

The runtime of an exported policy (:mod:`presliding_env.drive_policy`) and of
``agents.exact_policy.ExactPolicy``, which compiles an SB3 policy into it: linear layers,
tanh, ReLU, clamps, a frozen (batch) normalization and SB3's action un-scaling, evaluated with
IEEE-754 additions, multiplications, divisions and square roots in a fixed order (no fused
multiply-add, no reassociation, no libm call: ``tanh`` is :func:`presliding_env.detmath.tanh`),
so a program gives the same bits on every CPU.  Needs numpy and numba only.
"""

from __future__ import annotations

from . import detmath
from ._jit import kernel

OP_LINEAR, OP_TANH, OP_RELU, OP_CLAMP, OP_NORM, OP_UNSCALE, OP_CLIP = range(7)
OP_NAMES = ("linear", "tanh", "relu", "clamp", "norm", "unscale", "clip")


@kernel
def run_row(x, ops, w, out, buf_a, buf_b) -> None:
    """out = program(x) for one observation x (1-D); ops[i] = (op, n_in, n_out, offset into w);
    buf_a, buf_b: scratch of the program's widest layer."""
    width = x.shape[0]
    for i in range(width):
        buf_a[i] = x[i]
    cur = buf_a
    nxt = buf_b
    for q in range(ops.shape[0]):
        op, n_in, n_out, off = ops[q, 0], ops[q, 1], ops[q, 2], ops[q, 3]
        if op == OP_LINEAR:  # w[off:off+n_in*n_out] = W.T row-major, then the bias
            b_off = off + n_in * n_out
            for j in range(n_out):
                nxt[j] = 0.0
            for i in range(n_in):
                xi = cur[i]
                base = off + i * n_out
                for j in range(n_out):
                    nxt[j] += xi * w[base + j]
            for j in range(n_out):
                nxt[j] += w[b_off + j]
            tmp = cur
            cur = nxt
            nxt = tmp
            width = n_out
        elif op == OP_TANH:
            for j in range(width):
                cur[j] = detmath.tanh(cur[j])
        elif op == OP_RELU:
            for j in range(width):
                if not cur[j] > 0.0:
                    cur[j] = 0.0
        elif op == OP_CLAMP or op == OP_CLIP:  # w[off:off+width] low, then high
            for j in range(width):
                lo = w[off + j]
                hi = w[off + width + j]
                if cur[j] < lo:
                    cur[j] = lo
                elif cur[j] > hi:
                    cur[j] = hi
        elif op == OP_NORM:  # (x − mean) / std · scale + bias, four blocks of width
            for j in range(width):
                z = (cur[j] - w[off + j]) / w[off + width + j]
                cur[j] = z * w[off + 2 * width + j] + w[off + 3 * width + j]
        elif op == OP_UNSCALE:  # SB3's unscale_action: low + 0.5 (a + 1) (high − low)
            for j in range(width):
                lo = w[off + j]
                hi = w[off + width + j]
                cur[j] = lo + (0.5 * (cur[j] + 1.0) * (hi - lo))
    for j in range(width):
        out[j] = cur[j]


@kernel
def run_program(x, ops, w, out, buf_a, buf_b) -> None:
    """out[r] = program(x[r]) for every row of x (2-D)."""
    for row in range(x.shape[0]):
        run_row(x[row], ops, w, out[row], buf_a, buf_b)
