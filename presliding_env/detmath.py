"""Elementary functions that give the same bits on every machine: exp, log, pow, tanh, sin, tan.

The C library's ``exp``, ``tanh``, ``sin``, ``log10`` and ``pow`` are not the same function
everywhere: glibc picks an FMA or a plain variant by CPU (measured: 200,000 arguments,
different results with and without FMA for each of the five), and other systems ship other
libraries.  A closed loop of a million calls per second turns one such last-bit difference
into a different trajectory.  Every kernel of the package therefore calls these instead:
each is built from IEEE-754 additions, multiplications, divisions, ``floor``, ``frexp`` and
``ldexp`` only, in a fixed order (numba emits no fused multiply-add and no reassociation
without ``fastmath``, which the package never uses), so the results are bit-identical on
any IEEE-754 machine.  Accuracy against the C library (``tests/test_detmath.py``): exp
within 1 ulp, log and log10 within 2, tanh within 4, sin within 2.3e-16 absolute, tan on
[−π/4, π/4] within 4 ulp, and
x^y = exp(y·ln x) within 2 + |y·ln x| ulp.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import kernel

# 2^(j/64), j = 0…63, as exact hexadecimal literals (no run-time pow)
# fmt: off
_EXP2_HEX = (
    "0x1.0000000000000p+0", "0x1.02c9a3e778061p+0", "0x1.059b0d3158574p+0", "0x1.0874518759bc8p+0",
    "0x1.0b5586cf9890fp+0", "0x1.0e3ec32d3d1a2p+0", "0x1.11301d0125b51p+0", "0x1.1429aaea92de0p+0",
    "0x1.172b83c7d517bp+0", "0x1.1a35beb6fcb75p+0", "0x1.1d4873168b9aap+0", "0x1.2063b88628cd6p+0",
    "0x1.2387a6e756238p+0", "0x1.26b4565e27cddp+0", "0x1.29e9df51fdee1p+0", "0x1.2d285a6e4030bp+0",
    "0x1.306fe0a31b715p+0", "0x1.33c08b26416ffp+0", "0x1.371a7373aa9cbp+0", "0x1.3a7db34e59ff7p+0",
    "0x1.3dea64c123422p+0", "0x1.4160a21f72e2ap+0", "0x1.44e086061892dp+0", "0x1.486a2b5c13cd0p+0",
    "0x1.4bfdad5362a27p+0", "0x1.4f9b2769d2ca7p+0", "0x1.5342b569d4f82p+0", "0x1.56f4736b527dap+0",
    "0x1.5ab07dd485429p+0", "0x1.5e76f15ad2148p+0", "0x1.6247eb03a5585p+0", "0x1.6623882552225p+0",
    "0x1.6a09e667f3bcdp+0", "0x1.6dfb23c651a2fp+0", "0x1.71f75e8ec5f74p+0", "0x1.75feb564267c9p+0",
    "0x1.7a11473eb0187p+0", "0x1.7e2f336cf4e62p+0", "0x1.82589994cce13p+0", "0x1.868d99b4492edp+0",
    "0x1.8ace5422aa0dbp+0", "0x1.8f1ae99157736p+0", "0x1.93737b0cdc5e5p+0", "0x1.97d829fde4e50p+0",
    "0x1.9c49182a3f090p+0", "0x1.a0c667b5de565p+0", "0x1.a5503b23e255dp+0", "0x1.a9e6b5579fdbfp+0",
    "0x1.ae89f995ad3adp+0", "0x1.b33a2b84f15fbp+0", "0x1.b7f76f2fb5e47p+0", "0x1.bcc1e904bc1d2p+0",
    "0x1.c199bdd85529cp+0", "0x1.c67f12e57d14bp+0", "0x1.cb720dcef9069p+0", "0x1.d072d4a07897cp+0",
    "0x1.d5818dcfba487p+0", "0x1.da9e603db3285p+0", "0x1.dfc97337b9b5fp+0", "0x1.e502ee78b3ff6p+0",
    "0x1.ea4afa2a490dap+0", "0x1.efa1bee615a27p+0", "0x1.f50765b6e4540p+0", "0x1.fa7c1819e90d8p+0",
)
# fmt: on
_EXP2_TABLE = np.array([float.fromhex(h) for h in _EXP2_HEX])
# 2^m, m = −1080…1025 (0 below the subnormals, inf above): exact powers of two
_POW2_OFFSET = 1080
_POW2_TABLE = np.array([math.ldexp(1.0, m) if m < 1024 else math.inf for m in range(-_POW2_OFFSET, 1026)])

_LN2_HI = 6.93147180369123816490e-01  # ln 2 in two parts: k·_LN2_HI is exact for |k| < 2^11
_LN2_LO = 1.90821492927058770002e-10
_INV_LN2 = 1.44269504088896338700e00
_INV_LN10 = 4.34294481903251816668e-01
_ROUND_SHIFT = 6755399441055744.0  # 1.5·2^52: (x + it) − it rounds x to an integer (|x| < 2^51)
_SQRT_HALF = 7.07106781186547524401e-01
# π/2 in three parts of 33 bits each: n·part is exact for |n| < 2^20 (fdlibm's split)
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_TWO_OVER_PI = 6.36619772367581382433e-01


@kernel
def expm1_reduced(r: float) -> float:
    """exp(r) − 1 for |r| ≤ 0.35: Taylor series to r^14, truncation below 1e-17 relative."""
    p = 1.0 / 87178291200.0
    p = p * r + 1.0 / 6227020800.0
    p = p * r + 1.0 / 479001600.0
    p = p * r + 1.0 / 39916800.0
    p = p * r + 1.0 / 3628800.0
    p = p * r + 1.0 / 362880.0
    p = p * r + 1.0 / 40320.0
    p = p * r + 1.0 / 5040.0
    p = p * r + 1.0 / 720.0
    p = p * r + 1.0 / 120.0
    p = p * r + 1.0 / 24.0
    p = p * r + 1.0 / 6.0
    p = p * r + 0.5
    p = p * r + 1.0
    return p * r


@kernel
def exp(y: float) -> float:
    """e^y: y = (64m + j)·ln 2/64 + r with |r| ≤ ln 2/128, then 2^m · 2^(j/64) · (1 + p(r)),
    p the Taylor series of expm1 to r^5 (truncation below 4e-17 relative); both powers of two
    come from exact tables."""
    if y != y:
        return y
    if y < -746.0:
        return 0.0
    if y > 710.0:
        return math.inf
    kd = (y * (64.0 * _INV_LN2) + _ROUND_SHIFT) - _ROUND_SHIFT  # round to nearest integer
    k = int(kd)
    r = (y - kd * (_LN2_HI / 64.0)) - kd * (_LN2_LO / 64.0)
    r2 = r * r
    p = r + r2 * (0.5 + r * (1.0 / 6.0)) + (r2 * r2) * (1.0 / 24.0 + r * (1.0 / 120.0))  # Estrin's scheme
    t = _EXP2_TABLE[k & 63]
    m = k >> 6
    if m < -1000:  # scale in two steps so that a subnormal result is rounded once
        return ((t + t * p) * _POW2_TABLE[m + 64 + _POW2_OFFSET]) * _POW2_TABLE[_POW2_OFFSET - 64]
    return (t + t * p) * _POW2_TABLE[m + _POW2_OFFSET]


@kernel
def log(x: float) -> float:
    """ln x for x > 0 (−inf at 0, NaN below): x = m·2^e, m in [√½, √2), atanh series in s = (m−1)/(m+1)."""
    if not x > 0.0:
        return -math.inf if x == 0.0 else math.nan
    if x == math.inf:
        return x
    m, e = math.frexp(x)  # m in [0.5, 1)
    if m < _SQRT_HALF:
        m = m * 2.0
        e -= 1
    s = (m - 1.0) / (m + 1.0)
    s2 = s * s
    p = 1.0 / 21.0
    p = p * s2 + 1.0 / 19.0
    p = p * s2 + 1.0 / 17.0
    p = p * s2 + 1.0 / 15.0
    p = p * s2 + 1.0 / 13.0
    p = p * s2 + 1.0 / 11.0
    p = p * s2 + 1.0 / 9.0
    p = p * s2 + 1.0 / 7.0
    p = p * s2 + 1.0 / 5.0
    p = p * s2 + 1.0 / 3.0
    log_m = 2.0 * s + 2.0 * s * s2 * p
    return e * _LN2_HI + (e * _LN2_LO + log_m)


@kernel
def log10(x: float) -> float:
    """log₁₀ x = ln x / ln 10."""
    return log(x) * _INV_LN10


@kernel
def pow_nonneg(x: float, y: float) -> float:
    """x^y for x ≥ 0 and finite y: exp(y·ln x); 0^y is 0 for y > 0, 1 for y = 0."""
    if x == 0.0:
        return 0.0 if y > 0.0 else (1.0 if y == 0.0 else math.inf)
    if y == 1.0:
        return x
    return exp(y * log(x))


@kernel
def tanh(x: float) -> float:
    """tanh x: −expm1(−2|x|)/(2 + expm1(−2|x|)) near 0, (1 − e^−2|x|)/(1 + e^−2|x|) beyond."""
    a = abs(x)
    if a < 0.17:
        em1 = expm1_reduced(-2.0 * a)
        t = -em1 / (2.0 + em1)
    elif a < 22.0:
        e = exp(-2.0 * a)
        t = (1.0 - e) / (1.0 + e)
    elif a == a:
        t = 1.0
    else:
        return x
    return t if x >= 0.0 else -t


@kernel
def _sin_reduced(r: float) -> float:
    """sin r for |r| ≤ π/4: Taylor series to r^19."""
    r2 = r * r
    p = -1.0 / 121645100408832000.0
    p = p * r2 + 1.0 / 355687428096000.0
    p = p * r2 - 1.0 / 1307674368000.0
    p = p * r2 + 1.0 / 6227020800.0
    p = p * r2 - 1.0 / 39916800.0
    p = p * r2 + 1.0 / 362880.0
    p = p * r2 - 1.0 / 5040.0
    p = p * r2 + 1.0 / 120.0
    p = p * r2 - 1.0 / 6.0
    return r + r * r2 * p


@kernel
def _cos_reduced(r: float) -> float:
    """cos r for |r| ≤ π/4: Taylor series to r^20."""
    r2 = r * r
    p = 1.0 / 2432902008176640000.0
    p = p * r2 - 1.0 / 6402373705728000.0
    p = p * r2 + 1.0 / 20922789888000.0
    p = p * r2 - 1.0 / 87178291200.0
    p = p * r2 + 1.0 / 479001600.0
    p = p * r2 - 1.0 / 3628800.0
    p = p * r2 + 1.0 / 40320.0
    p = p * r2 - 1.0 / 720.0
    p = p * r2 + 1.0 / 24.0
    p = p * r2 - 0.5
    return 1.0 + r2 * p


@kernel
def tan_reduced(r: float) -> float:
    """tan r for |r| ≤ π/4, the quotient of the two series."""
    return _sin_reduced(r) / _cos_reduced(r)


@kernel
def sin(x: float) -> float:
    """sin x: x = n·π/2 + r (three-part Cody–Waite, exact for |x| < 1.6e6), then the quadrant's series."""
    if not abs(x) < math.inf:
        return math.nan
    n = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - n * _PIO2_1) - n * _PIO2_2) - n * _PIO2_3
    q = n % 4
    if q == 0:
        return _sin_reduced(r)
    if q == 1:
        return _cos_reduced(r)
    if q == 2:
        return -_sin_reduced(r)
    return -_cos_reduced(r)
