"""Where the project's data files are: the JSBSim aircraft folders and the scenario files.

The repository keeps ``aircraft/`` (JSBSim XML) and ``scenarios/`` (TOML, sweeps in
``scenarios/sweeps/``) at its top level. The two ways of installing find them in two places:

* an editable install (``pip install -e .``) or a checkout on ``sys.path`` imports ``harness``
  from the checkout, and the files are read from the checkout itself, so an edited scenario
  or XML file is flown without reinstalling;
* a wheel (``pip install .``, or ``pip install yak54_smc_harness-*.whl``) carries copies of both
  folders inside the package, as ``harness/_data/aircraft`` and ``harness/_data/scenarios``
  (copied there by ``setup.py`` when the wheel is built), so nothing with a generic name such as
  ``aircraft`` is installed at the top of ``site-packages``.

The installed copy wins when both exist. Paths come from ``__file__`` rather than
:mod:`importlib.resources` because JSBSim needs a real folder to load from, not a resource
that may live in a zip archive.
"""
from __future__ import annotations

from pathlib import Path

#: The ``harness`` package folder.
_PACKAGE = Path(__file__).resolve().parent
#: Where a wheel puts the data folders (see ``setup.py``).
INSTALLED_DATA = _PACKAGE / "_data"
#: Name of this project's distribution (for the installed version in provenance).
DISTRIBUTION = "yak54-smc-harness"


def source_checkout() -> Path | None:
    """The repository root when ``harness`` is imported from a source tree, else ``None``.

    A source tree is recognised by ``aircraft/`` and ``scenarios/`` beside the ``harness``
    package (``pyproject.toml`` is not required: ``benchmarks/same_output.py`` flies a commit's
    four folders alone). A package that carries its own data folder is an installed wheel, and
    never a checkout, whatever else ``site-packages`` holds.
    """
    root = _PACKAGE.parent
    if INSTALLED_DATA.is_dir():
        return None
    if (root / "aircraft").is_dir() and (root / "scenarios").is_dir():
        return root
    return None


def _data_root() -> Path:
    """The folder that holds ``aircraft/`` and ``scenarios/``: installed copy, else checkout."""
    if (INSTALLED_DATA / "aircraft").is_dir() and (INSTALLED_DATA / "scenarios").is_dir():
        return INSTALLED_DATA
    root = source_checkout()
    if root is not None:
        return root
    raise FileNotFoundError(
        f"harness: no aircraft/ and scenarios/ folders in {INSTALLED_DATA} (installed package) "
        f"or in {_PACKAGE.parent} (source checkout); reinstall with 'pip install .' or "
        f"'pip install -e .' from the repository")


def aircraft_root() -> Path:
    """Folder of the aircraft folders (``<it>/yak54/yak54.xml``): JSBSim's root directory.

    ``jsbsim.FGFDMExec(str(aircraft_root()))`` with ``set_aircraft_path(".")`` loads
    ``yak54``.
    """
    return _data_root() / "aircraft"


def scenario_dir() -> Path:
    """Folder of the scenario files shipped with the project (``straight_500m.toml`` …)."""
    return _data_root() / "scenarios"


def sweep_dir() -> Path:
    """Folder of the sweep files shipped with the project (``ci.toml`` …)."""
    return scenario_dir() / "sweeps"


def examples_dir() -> Path:
    """Folder of the worked examples of ``docs/extending.md`` (``mylaw.py`` …), shipped with
    the package as the scenarios are."""
    return _data_root() / "docs" / "examples"


def docs_dir() -> Path:
    """Default parent of the generated documentation (validation dossier, inner-loop figures).

    The checkout's ``docs/`` when run from one; else ``docs`` in the working directory, so an
    installed copy never writes into ``site-packages``.
    """
    root = source_checkout()
    return root / "docs" if root is not None else Path("docs")


def installed_version() -> str:
    """Version of the installed distribution, or ``'unknown'`` when it has no metadata."""
    from importlib import metadata
    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        return "unknown"
