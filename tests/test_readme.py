"""The README's Python examples run as written (the SB3 training snippet with fewer steps)."""

import pathlib
import re

import pytest

README = pathlib.Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_python_block_runs(index):
    code = BLOCKS[index]
    if "stable_baselines3" in code:
        pytest.importorskip("stable_baselines3")
        code = code.replace("100_000", "8192")
    exec(compile(code, f"README block {index}", "exec"), {})


def test_ci_runs_the_readme_test_command_verbatim():
    quickstart = re.search(r"## Quickstart\n\n```bash\n(.*?)```", README.read_text(), flags=re.S).group(1).splitlines()
    assert len(quickstart) == 2
    ci = (README.parent / ".ci" / "run").read_text().strip().splitlines()[-1]
    assert ci == quickstart[1]
    assert "-n auto" in ci  # both cores (pytest-xdist)
