"""Session set-up shared by every test module."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
# torch on one thread in every worker and the processes the tests start, as the agents CLI
# runs it (--threads 1): each xdist worker already has a core, and the tests' in-process
# trainings spent a third of their time in a second torch thread (a tiny SAC run, 22 -> 16 s).
# Read by torch when it is first imported; numba keeps its own thread count.
os.environ.setdefault("OMP_NUM_THREADS", "1")
# numba likewise: in an xdist worker, its share of the cores (one on a 2-core machine), for
# this process and every process it starts.  Two workers of two numba threads each on two
# cores oversubscribe them (docs/testing.md: the suite 228.6 -> 210.9 s, the training-resume
# test 24.8 -> 8.4 s).  Set before numba is first imported.
_workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
if _workers > 1:
    _cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    os.environ.setdefault("NUMBA_NUM_THREADS", str(max(1, _cpus // _workers)))
sys.path.insert(0, str(HERE))  # pytest puts it there only after the session start
from warm_kernels import GROUPS, marker  # noqa: E402


def pytest_sessionstart(session):
    """Before the workers start (xdist's own set-up runs after this hook): compile the numba
    kernels once, their two groups side by side (tests/warm_kernels.py), each unless its
    marker says it is compiled for today's source.  Skipped in the workers, which then find the
    cache warm, and when only collecting."""
    config = session.config
    if hasattr(config, "workerinput") or config.getoption("collectonly", False):
        return
    t0 = time.perf_counter()
    todo = [g for g in GROUPS if not marker(g).exists()]  # compiled for today's source: nothing to do
    procs = [subprocess.Popen([sys.executable, str(HERE / "warm_kernels.py"), g], cwd=HERE.parent,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
             for g in todo]  # fmt: skip
    failed = [out for p in procs if (out := p.communicate()[0]) and p.returncode]
    reporter = config.pluginmanager.get_plugin("terminalreporter")
    if reporter is not None:
        note = f"numba kernels warmed in {time.perf_counter() - t0:.1f} s" if todo else "numba kernels warm"
        if failed:
            note += f"; a group failed (its tests will say why):\n{failed[0][-2000:]}"
        reporter.write_line(note)
