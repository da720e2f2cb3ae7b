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
