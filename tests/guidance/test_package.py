"""The guidance package is pure: it never imports JSBSim or the harness."""
import ast
import pathlib

import guidance

FORBIDDEN = ("jsbsim", "harness")


def test_guidance_imports_neither_jsbsim_nor_harness():
    root = pathlib.Path(guidance.__file__).parent
    for f in root.rglob("*.py"):
        tree = ast.parse(f.read_text(), filename=str(f))
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module or ""]
            for n in names:
                assert n.split(".")[0] not in FORBIDDEN, f"{f} imports {n}"
