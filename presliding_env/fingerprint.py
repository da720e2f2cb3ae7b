"""What this machine computes: a digest of the physics and the reference controllers.

Two machines that print the same :func:`reference_digests` simulate every benchmark move of
the reduced suites bit for bit alike (the whole float64 record of every control step and the
final plant state, for each reference controller).  :func:`machine_info` names what such a
comparison depends on (CPU, C library, numba/LLVM, numpy).  ``bench/fingerprint.py`` writes
both, with the shipped agents' evaluations, to a JSON file and compares two such files;
``tests/test_zoo_drift.py`` holds the digests to ``tests/data/reference_digests.json``.
"""

from __future__ import annotations

import hashlib
import platform
from importlib import metadata
from typing import Any

import numpy as np

from .simulate import Trajectory

DIGEST_CONTROLLERS = ("p-pi", "pi-pi", "p-pi-fffo", "p-pi-fffo-ag")
DIGEST_SUITES = ("paper", "settle", "robust", "duty")


def trajectory_digest(trajectories: list[Trajectory]) -> str:
    """SHA-256 over the float64 bytes of every trajectory's record and final state, in order."""
    h = hashlib.sha256()
    for tr in trajectories:
        h.update(np.ascontiguousarray(tr.data, dtype=np.float64).tobytes())
        h.update(np.ascontiguousarray(tr.final_state, dtype=np.float64).tobytes())
    return h.hexdigest()


def reference_digests(
    controllers: tuple[str, ...] = DIGEST_CONTROLLERS, suites: tuple[str, ...] = DIGEST_SUITES, seed: int = 0
) -> dict[str, dict[str, str]]:
    """``{suite: {controller: digest}}`` of the reduced suites (the full ``paper`` profile)."""
    from .benchmark import make_suite, simulate_scenarios
    from .control import make_controller

    out: dict[str, dict[str, str]] = {}
    for suite in suites:
        scenarios = make_suite(suite, seed, "reduced")
        out[suite] = {}
        for c in controllers:
            trs = simulate_scenarios(scenarios, make_controller(c), seed)
            out[suite][c] = trajectory_digest(trs)
    return out


def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo; else what platform knows)."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith(("model name", "Model")):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _cpu_flags() -> list[str]:
    """The instruction-set extensions that change which kernels libraries pick."""
    wanted = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512_vnni", "amx_tile", "asimd", "sve")
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith(("flags", "Features")):
                    have = set(line.split(":", 1)[1].split())
                    return [f for f in wanted if f in have]
    except OSError:
        pass
    return []


def machine_info() -> dict[str, Any]:
    """CPU, OS, C library and the versions of every package whose numerics the results depend on."""
    import numba

    info: dict[str, Any] = {
        "cpu": cpu_model(),
        "cpu_flags": _cpu_flags(),
        "machine": platform.machine(),
        "system": platform.system(),
        "libc": " ".join(platform.libc_ver()),
        "python": platform.python_version(),
        "numba_cpu": numba.config.CPU_NAME or "host",  # type: ignore[attr-defined]
    }
    info.update(
        package_versions(("presliding-env", "numpy", "numba", "llvmlite", "gymnasium", "torch", "stable-baselines3"))
    )
    return info


def package_versions(names: tuple[str, ...]) -> dict[str, str]:
    """Installed versions of the distributions ``names`` (those not installed are left out)."""
    out = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return out
