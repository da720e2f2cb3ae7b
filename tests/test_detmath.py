"""presliding_env.detmath: accuracy against the C library over every range the kernels use,
the special values, and the same bits under another CPU's code paths."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from presliding_env import detmath as dm


def _max_ulps(f, g, xs) -> float:
    worst = 0.0
    for x in xs:
        a, b = f(float(x)), g(float(x))
        if a == b:
            continue
        worst = max(worst, abs(a - b) / np.spacing(abs(b)) if b != 0 else math.inf)
    return worst


RNG = np.random.default_rng(0)


def test_exp_within_one_ulp_over_its_whole_range():
    xs = np.concatenate([np.linspace(-745.0, 709.7, 20001), RNG.uniform(-1, 1, 5000), RNG.uniform(-40, 0, 5000)])
    assert _max_ulps(dm.exp, math.exp, xs) <= 1.0
    assert [dm.exp(y) for y in (0.0, -746.0, -1e300, 710.0, math.inf, -math.inf)] == [1.0, 0.0, 0.0, math.inf] + [
        math.inf,
        0.0,
    ]
    assert math.isnan(dm.exp(math.nan))
    assert dm.exp(-745.1) == 5e-324  # the smallest subnormal, rounded once


def test_log_log10_pow_tanh_sin_accuracy():
    near_one = 1 + RNG.normal(0, 1e-7, 500)
    pos = np.concatenate([np.exp(RNG.uniform(-700, 700, 5000)), RNG.uniform(0.5, 2.0, 5000), near_one])
    assert _max_ulps(dm.log, math.log, pos) <= 2.0
    assert _max_ulps(dm.log10, math.log10, pos) <= 2.0
    assert _max_ulps(lambda r: dm.pow_nonneg(r, 0.6), lambda r: r**0.6, RNG.uniform(0, 50, 5000)) <= 4.0
    # exp(y·ln x) carries ln x's rounding times y·ln x: 1.7·ln 50 ≈ 6.7 ulp at most here
    assert _max_ulps(lambda r: dm.pow_nonneg(r, 1.7), lambda r: r**1.7, RNG.uniform(0, 50, 5000)) <= 8.0
    xs = np.concatenate([RNG.uniform(-25, 25, 20000), RNG.uniform(-0.2, 0.2, 5000)])
    assert _max_ulps(dm.tanh, math.tanh, xs) <= 4
    xs = np.concatenate([RNG.uniform(-7, 7, 10000), RNG.uniform(-3000, 3000, 10000)])
    assert max(abs(dm.sin(float(x)) - math.sin(float(x))) for x in xs) <= 2.3e-16
    assert _max_ulps(dm.tan_reduced, math.tan, RNG.uniform(-math.pi / 4, math.pi / 4, 5000)) <= 4.0
    assert dm.log(1.0) == 0.0 and dm.log(0.0) == -math.inf and math.isnan(dm.log(-1.0))
    assert dm.pow_nonneg(0.0, 2.0) == 0.0 and dm.pow_nonneg(0.0, 0.0) == 1.0 and dm.pow_nonneg(3.0, 1.0) == 3.0
    assert dm.tanh(0.0) == 0.0 and dm.tanh(30.0) == 1.0 and dm.tanh(-30.0) == -1.0 and math.isnan(dm.tanh(math.nan))
    assert dm.sin(0.0) == 0.0 and math.isnan(dm.sin(math.inf))


# a CPU without FMA/AVX2/AVX-512 as far as glibc's libm and numba's code generation can tell
OTHER_CPU = {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F,-FMA4", "NUMBA_CPU_NAME": "generic"}


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc tunables")
def test_physics_is_bit_identical_with_another_cpus_code_paths():
    """The reference controllers' digests of every reduced suite, computed with glibc's
    non-FMA libm variants and numba's generic-CPU code, equal the recorded ones, which
    ``tests/test_zoo_drift.py`` holds this process to: nothing in the kernels depends on the
    instruction set (with the C library's exp/tanh/sin they did not)."""
    code = "import json; from presliding_env.fingerprint import reference_digests as d; print(json.dumps(d()))"
    env = {**os.environ, **OTHER_CPU}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    recorded = json.loads((Path(__file__).parent / "data" / "reference_digests.json").read_text())
    assert json.loads(out.stdout.strip().splitlines()[-1]) == recorded
