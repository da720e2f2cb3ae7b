"""bench/fingerprint.py's CMA-ES entry: the portable sampling must match between two machines,
the library's may differ (its BLAS kernels)."""

import importlib.util
import json
from pathlib import Path

import pytest

pytest.importorskip("cmaes")

_CLI = Path(__file__).parents[1] / "bench" / "fingerprint.py"
_SPEC = importlib.util.spec_from_file_location("fingerprint_cli", _CLI)
fingerprint_cli = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(fingerprint_cli)


def _write(path: Path, cma) -> str:
    path.write_text(json.dumps({"machine": {}, "reference_digests": {}, "agents": {}, "cma": cma}))
    return str(path)


def test_the_cma_entry_repeats_and_only_the_portable_one_must_match(tmp_path, capsys):
    here = fingerprint_cli.cma_fingerprint()
    assert here == fingerprint_cli.cma_fingerprint() and set(here) == {"portable", "library"}
    a = _write(tmp_path / "a.json", here)
    assert fingerprint_cli.compare(a, _write(tmp_path / "b.json", {**here, "library": "0" * 64})) == 0
    assert "differs (its BLAS kernels differ)" in capsys.readouterr().out
    assert fingerprint_cli.compare(a, _write(tmp_path / "c.json", {**here, "portable": "0" * 64})) == 1
    assert "portable (agents search) DIFFERENT" in capsys.readouterr().out
    assert fingerprint_cli.compare(a, _write(tmp_path / "d.json", None)) == 0  # a fingerprint from before the entry
