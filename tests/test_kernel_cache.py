"""The numba cache is keyed on the source of the whole package: editing a module that a
cached kernel only calls into (not the kernel's own file) recompiles it."""

import pathlib
import shutil
import subprocess
import sys

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "presliding_env"
PROBE = (
    "from presliding_env.friction import coulomb\n"
    "from presliding_env.params import build_params\n"
    "print(repr(coulomb.static_force(build_params(None, 'coulomb'), 1.0)))\n"
)


def _run(root: pathlib.Path) -> float:
    env = {"PYTHONPATH": str(root)}
    out = subprocess.run([sys.executable, "-c", PROBE], cwd=root, capture_output=True, text=True, check=True, env=env)
    return float(out.stdout.strip())


def test_edit_in_a_called_module_is_picked_up(tmp_path):
    shutil.copytree(PACKAGE, tmp_path / "presliding_env", ignore=shutil.ignore_patterns("__pycache__"))
    first = _run(tmp_path)
    cached = list((tmp_path / "presliding_env" / "friction" / "__pycache__").glob("coulomb.static_force*.nbi"))
    assert cached, "the kernel was not cached"
    assert _run(tmp_path) == first  # unchanged source: same result from the cache
    stribeck = tmp_path / "presliding_env" / "friction" / "stribeck.py"
    text = stribeck.read_text()
    assert "return fc + (fs - fc) * detmath.exp(-e)" in text
    old = "return fc + (fs - fc) * detmath.exp(-e)"
    stribeck.write_text(text.replace(old, "return 2.0 * fc + (fs - fc) * detmath.exp(-e)"))
    second = _run(tmp_path)
    # Coulomb at 1 mm/s: |S|·tanh(v/v_eps); doubling fc adds fc·tanh(20) ≈ 0.05 Nm
    assert abs(second - first - 0.05) < 1e-6
