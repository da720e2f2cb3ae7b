"""Dependency rule (DESIGN.md §2): the core imports neither agents, baselines, torch nor SB3."""

import ast
import pathlib

CORE = pathlib.Path(__file__).resolve().parents[1] / "presliding_env"
FORBIDDEN = {"agents", "baselines", "torch", "stable_baselines3"}


def test_core_does_not_import_agents_baselines_or_torch():
    for path in CORE.rglob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            for n in names:
                assert n.split(".")[0] not in FORBIDDEN, f"{path.name} imports {n}"
