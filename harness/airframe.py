"""Where the aircraft lives and how a fresh JSBSim instance of it is made.

This is part of the one place that speaks JSBSim (with :mod:`harness.jsbsim_io`): nothing
past it uses feet, slugs or property strings.
"""
from __future__ import annotations

from pathlib import Path

import jsbsim

#: Repository root (the project is installed in editable mode; see README).
ROOT = Path(__file__).resolve().parents[1]
#: Folder that holds ``aircraft/yak54/yak54.xml``; JSBSim's root directory.
JSBSIM_ROOT = ROOT
AIRCRAFT_NAME = "yak54"

_quiet = False


def quiet_jsbsim() -> None:
    """Silence JSBSim's console output below ERROR level (banner included)."""
    global _quiet
    if not _quiet:
        jsbsim.set_logger(jsbsim.DefaultLogger(jsbsim.LogLevel.ERROR))
        _quiet = True


def new_fdm(dt_s: float) -> jsbsim.FGFDMExec:
    """Return a fresh ``FGFDMExec`` with the YAK-54 loaded at time step ``dt_s``.

    The time step is set before the model loads, because JSBSim discretises its filters
    (Tustin) once at load time.
    """
    if not dt_s > 0.0:
        raise ValueError(f"dt_s must be > 0 s, got {dt_s!r}")
    quiet_jsbsim()
    fdm = jsbsim.FGFDMExec(str(JSBSIM_ROOT / "aircraft"))
    fdm.set_aircraft_path(".")
    fdm.set_dt(dt_s)
    if not fdm.load_model(AIRCRAFT_NAME):
        raise RuntimeError(f"JSBSim could not load aircraft/{AIRCRAFT_NAME}/{AIRCRAFT_NAME}.xml")
    return fdm
