"""pyproject.toml covers what the shipped notebook needs."""
from __future__ import annotations

import ast
import json
import re
import sys
import tomllib
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "notebooks" / "analysis.ipynb"
OWN = {"harness", "guidance"}


def _requirement_names(reqs: list[str]) -> set[str]:
    return {re.split(r"[\s<>=!~\[;]", r, maxsplit=1)[0].lower().replace("_", "-") for r in reqs}


def _notebook_imports() -> set[str]:
    nb = json.loads(NOTEBOOK.read_text())
    mods = set()
    for cell in nb["cells"]:
        if cell["cell_type"] != "code":
            continue
        src = "".join(cell["source"])
        # IPython magics are not Python
        src = "\n".join(ln for ln in src.splitlines() if not ln.lstrip().startswith(("%", "!")))
        for node in ast.walk(ast.parse(src)):
            if isinstance(node, ast.Import):
                mods |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                mods.add(node.module.split(".")[0])
    return mods


def test_notebook_extra_covers_the_notebook_imports():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extra = _requirement_names(project["optional-dependencies"]["notebook"])
    assert extra & {"jupyterlab", "notebook"}, "the notebook extra must bring a notebook app"
    assert "ipykernel" in extra
    have = _requirement_names(project["dependencies"]) | extra
    dists = metadata.packages_distributions()
    missing = {}
    for mod in sorted(_notebook_imports() - OWN - set(sys.stdlib_module_names)):
        names = {d.lower().replace("_", "-") for d in dists.get(mod, [mod])}
        if not names & have:
            missing[mod] = sorted(names)
    assert not missing, f"notebook imports not in dependencies or the notebook extra: {missing}"


def test_notebook_imports_are_read():
    # the check above is empty if the parse finds nothing: the notebook imports these
    assert {"numpy", "pandas", "matplotlib", "harness"} <= _notebook_imports()
