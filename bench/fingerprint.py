"""This machine's evaluation fingerprint, and the comparison of two machines' fingerprints.

    python bench/fingerprint.py --out fp-this.json           # record (about 1 min)
    python bench/fingerprint.py --compare fp-a.json fp-b.json  # what differs
    python bench/fingerprint.py --write-digests tests/data/reference_digests.json  # after a physics change

A fingerprint holds the machine (CPU model and instruction sets, C library, numpy, numba,
llvmlite, torch versions), one SHA-256 per suite and reference controller over every
control step's float64 record (``presliding_env.fingerprint``), and for every shipped agent
per suite the summary and a SHA-256 of its records.  ``--numerics torch`` evaluates the
agents with SB3's float32 ``predict`` instead of the exact float64 path, to see how far that
one drifts between two machines.  With cmaes installed it also holds a SHA-256 of the
candidates a short CMA-ES run draws on a fixed test cost, with the policy search's portable
sampling (which must match) and with the cmaes package's own (which may differ between BLAS
kernels: the limit's refinement and ``agents search --no-portable`` use it).  ``--size full``
runs the full suites.  ``--compare`` exits 1 if anything differs and prints, per agent and
suite, how many records differ and by how much.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path
from typing import Any

from presliding_env.fingerprint import machine_info, reference_digests

SUMMARY_KEYS = ("moves", "fraction_settled", "median_settling_time_s", "p90_settling_time_s", "median_overshoot_mm")


def records_digest(records: list[dict[str, Any]]) -> str:
    return hashlib.sha256(json.dumps(records, sort_keys=True).encode()).hexdigest()


def agent_fingerprint(numerics: str, size: str) -> dict[str, Any]:
    import torch

    from agents.compare import zoo_models
    from agents.model_io import load_agent
    from presliding_env.benchmark import SUITES, evaluate, summarize

    torch.set_num_threads(1)
    out: dict[str, Any] = {}
    for model_dir in zoo_models():
        agent = load_agent(model_dir, numerics=numerics)
        out[agent.name] = {"numerics": agent.numerics, "suites": {}}
        for suite in SUITES:
            recs = evaluate(agent, suite, [0], name=agent.name, size=size)
            summary = {k: summarize(recs)[0][k] for k in SUMMARY_KEYS}
            per_record = {r["scenario"]: [r["settling_time_s"], r["overshoot_mm"]] for r in recs}
            out[agent.name]["suites"][suite] = {
                "summary": summary,
                "sha256": records_digest(recs),
                "records": per_record,
            }
    return out


def cma_fingerprint() -> dict[str, str] | None:
    """SHA-256 of every candidate of 10 CMA-ES generations (15 dimensions, population 12, seed 4)
    on a fixed quantised cost, portable and library sampling; None without cmaes."""
    import numpy as np

    from presliding_env import portable_cma

    try:
        classes = {"portable": portable_cma.portable_cma_class(), "library": portable_cma.cma_class()}
    except ImportError:
        return None
    out = {}
    for name, cls in classes.items():
        rounded = portable_cma.snap if name == "portable" else np.asarray
        opt = cls(mean=rounded(np.linspace(-1.0, 1.0, 15)), sigma=0.5, seed=4, population_size=12)
        drawn = []
        for _ in range(10):
            zs = [rounded(opt.ask()) for _ in range(opt.population_size)]
            opt.tell([(z, float(np.round(np.sum((z - 0.3) ** 2) * 4) / 4)) for z in zs])
            drawn += zs
        out[name] = hashlib.sha256(np.array(drawn).tobytes()).hexdigest()
    return out


def record(args: argparse.Namespace) -> int:
    fp = {
        "machine": machine_info(),
        "size": args.size,
        "reference_digests": reference_digests(),
        "cma": cma_fingerprint(),
        "agents": {} if args.no_agents else agent_fingerprint(args.numerics, args.size),
    }
    text = json.dumps(fp, indent=1)
    if args.out:
        Path(args.out).write_text(text)
        print(f"wrote {args.out}")
    else:
        print(text)
    return 0


def _record_diffs(a: dict[str, list[Any]], b: dict[str, list[Any]]) -> tuple[int, float, float]:
    n, dt, dov = 0, 0.0, 0.0
    for name in a.keys() & b.keys():
        (ta, oa), (tb, ob) = a[name], b[name]
        if (ta, oa) != (tb, ob):
            n += 1
            if ta is None or tb is None:
                dt = float("inf") if ta != tb else dt
            else:
                dt = max(dt, abs(ta - tb))
            dov = max(dov, abs(oa - ob))
    return n, dt, dov


def compare(path_a: str, path_b: str) -> int:
    a, b = (json.loads(Path(p).read_text()) for p in (path_a, path_b))
    same = True
    print("machine:")
    for k in sorted(a["machine"].keys() | b["machine"].keys()):
        va, vb = a["machine"].get(k), b["machine"].get(k)
        print(f"  {k:16s} {va!s:40.40s} {'=' if va == vb else '≠'} {vb!s:.40s}")
    print("physics and reference controllers (SHA-256 of every record):")
    for suite, digests in a["reference_digests"].items():
        for c, d in digests.items():
            other = b["reference_digests"].get(suite, {}).get(c)
            same &= d == other
            print(f"  {suite:7s} {c:14s} {'bit-identical' if d == other else 'DIFFERENT'}")
    ca, cb = a.get("cma"), b.get("cma")
    if ca and cb:
        print("CMA-ES candidates (SHA-256 of a short run on a test cost):")
        same &= ca["portable"] == cb["portable"]
        print(f"  portable (agents search) {'bit-identical' if ca['portable'] == cb['portable'] else 'DIFFERENT'}")
        lib = "bit-identical" if ca["library"] == cb["library"] else "differs (its BLAS kernels differ)"
        print(f"  library (--no-portable, the limit's refinement) {lib}")
    print("shipped agents:")
    for name, fa in a["agents"].items():
        fb = b["agents"].get(name)
        if fb is None:
            print(f"  {name}: missing from {path_b}")
            same = False
            continue
        for suite, sa in fa["suites"].items():
            sb = fb["suites"][suite]
            if sa["sha256"] == sb["sha256"]:
                print(f"  {name:12s} {suite:7s} bit-identical ({fa['numerics']} / {fb['numerics']})")
                continue
            same = False
            n, dt, dov = _record_diffs(sa["records"], sb["records"])
            ka, kb = sa["summary"], sb["summary"]
            dsum = {k: (ka[k], kb[k]) for k in SUMMARY_KEYS if ka[k] != kb[k]}
            print(
                f"  {name:12s} {suite:7s} {n} of {len(sa['records'])} records differ "
                f"(max |Δ settling| {dt * 1e3:.2f} ms, max |Δ overshoot| {dov * 1e3:.3f} µm); summary: {dsum or 'same'}"
            )
    return 0 if same else 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", help="write the fingerprint to this JSON file (default: print it)")
    ap.add_argument("--numerics", choices=("exact", "torch"), default="exact", help="agent inference (default exact)")
    ap.add_argument("--size", choices=("reduced", "full"), default="reduced", help="agent suite size (default reduced)")
    ap.add_argument("--no-agents", action="store_true", help="only the physics and reference controllers")
    ap.add_argument("--compare", nargs=2, metavar=("A", "B"), help="compare two fingerprints; exit 1 if they differ")
    ap.add_argument("--write-digests", metavar="FILE", help="write only the reference digests (what the tests hold)")
    args = ap.parse_args(argv)
    if args.write_digests:
        Path(args.write_digests).write_text(json.dumps(reference_digests(), indent=1) + "\n")
        print(f"wrote {args.write_digests}")
        return 0
    if args.compare:
        return compare(*args.compare)
    return record(args)


if __name__ == "__main__":
    sys.exit(main())
