"""Build step that ships the top-level data folders inside the ``harness`` package.

All metadata is in ``pyproject.toml``; this file only extends ``build_py``. A wheel gets copies of
``aircraft/``, ``scenarios/`` (sweeps included) and ``docs/examples/`` (the worked examples of
``docs/extending.md``) as ``harness/_data/aircraft``, ``harness/_data/scenarios`` and
``harness/_data/docs/examples``, where :mod:`harness.resources` looks first. An editable install
copies nothing: it reads the checkout's own folders. ``MANIFEST.in`` puts both folders in the
sdist, so a wheel built from the sdist (``python -m build``) has them too.
"""
import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

DATA_FOLDERS = ("aircraft", "scenarios", "docs/examples")
TARGET = Path("harness") / "_data"


def _data_files(root: Path):
    for folder in DATA_FOLDERS:
        base = root / folder
        if not base.is_dir():
            raise FileNotFoundError(f"setup.py: {base} is missing; it must ship with the package")
        for src in sorted(base.rglob("*")):
            rel = src.relative_to(root)
            if (src.is_file() and "__pycache__" not in rel.parts
                    and not any(p.startswith(".") for p in rel.parts)):
                yield src, rel


class BuildPyWithData(build_py):
    """``build_py`` that also copies the data folders into the built ``harness`` package."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return                      # harness.resources reads the checkout
        root = Path(__file__).resolve().parent
        # a build/ left by an earlier build may hold a file deleted since: start afresh
        shutil.rmtree(Path(self.build_lib) / TARGET, ignore_errors=True)
        for src, rel in _data_files(root):
            dest = Path(self.build_lib) / TARGET / rel
            self.mkpath(str(dest.parent))
            self.copy_file(str(src), str(dest))

    def get_outputs(self, include_bytecode=True):
        out = super().get_outputs(include_bytecode)
        if getattr(self, "editable_mode", False):
            return out
        root = Path(__file__).resolve().parent
        return out + [str(Path(self.build_lib) / TARGET / rel) for _, rel in _data_files(root)]


setup(cmdclass={"build_py": BuildPyWithData})
