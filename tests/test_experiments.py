"""The experiment scripts under docs/experiments/ (the scans and measurements the docs'
tables come from) stay runnable and documented: each imports against today's API, has a
``main`` behind an argparse ``--help``, and is named in the doc it feeds."""

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted((ROOT / "docs" / "experiments").glob("*.py"))
DOCS = "\n".join(p.read_text(encoding="utf-8") for p in (ROOT / "docs").glob("*.md"))


def test_there_are_experiment_scripts():
    assert len(SCRIPTS) >= 8


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: p.name)
def test_an_experiment_script_imports_has_help_and_is_named_in_the_docs(path, capsys, monkeypatch):
    monkeypatch.syspath_prepend(str(path.parent))  # as `python docs/experiments/x.py` has it: siblings import
    spec = importlib.util.spec_from_file_location(f"experiment_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # module level: imports and constants only
    assert callable(module.main) and module.__doc__ and f"python docs/experiments/{path.name}" in module.__doc__
    monkeypatch.setattr(sys, "argv", [path.name, "--help"])
    with pytest.raises(SystemExit) as exit_info:
        module.main()
    assert exit_info.value.code == 0 and "usage" in capsys.readouterr().out
    assert f"docs/experiments/{path.name}" in DOCS
