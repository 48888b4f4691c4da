"""Guidance laws, one signature for all: ``fn(errors, motion, params) -> GuidanceCommand``.

Each built-in law is registered in :data:`LAWS` under the name the harness and the scenario
files use, with its parameter dataclass (defaults from the thesis), the axes it commands, the
thesis equation it implements and its sliding surface. A user law is named in a scenario by
import path (``"mymod:my_law"``), by an entry point of :data:`ENTRY_POINT_GROUP`, or added with
:func:`register_law` (:mod:`guidance.laws.registry`; ``docs/extending.md``). Parameters are
data: build them with :func:`make_params`.
"""
from __future__ import annotations

from typing import Any

from ..design.tables import YAK54_AIRFRAME
from . import ardupilot, lateral, vertical
from .params import airframe_fields, build
from .registry import (ENTRY_POINT_GROUP, LAWS, LawSpec, law, register_law,  # noqa: F401
                       resolve_law)
from .surface import SlidingSurface, VerticalSurface

_LAT = frozenset({"lateral"})
_LON = frozenset({"longitudinal"})


def _atan_surface(p) -> SlidingSurface:
    return SlidingSurface(p.c1, p.c2)                                 # (5.1)/(6.1), (7.2)


def _linear_surface(p) -> SlidingSurface:
    return SlidingSurface.linear(p.lam_per_m)                         # (4.1)


def _vertical_surface(p) -> VerticalSurface:
    return VerticalSurface(p.c3, p.c4)                                 # (5.5)


def _piecewise_surface(p) -> SlidingSurface:
    return SlidingSurface.linear(p.lam_per_m, ye_lim_m=p.ye_lim_m,
                                 chie_lim_rad=p.chie_lim_rad)         # (4.7)


for _spec in (
    LawSpec("smc_linear", lateral.SmcLinearParams, lateral.smc_linear, _LAT, "(4.4)",
            _linear_surface),
    LawSpec("smc_piecewise", lateral.SmcPiecewiseParams, lateral.smc_piecewise, _LAT,
            "(4.17)/(4.27)", _piecewise_surface),
    LawSpec("smc_lateral", lateral.SmcLateralParams, lateral.smc_lateral, _LAT,
            "(6.6); (6.34) straight, (6.35) circle", _atan_surface),
    LawSpec("park_l1", lateral.ParkL1Params, lateral.park_l1, _LAT,
            "Park, Deyst & How 2004 (section 6.4.2)"),
    LawSpec("pd_crosstrack", lateral.PdCrosstrackParams, lateral.pd_crosstrack, _LAT,
            "PD baseline"),
    LawSpec("ardupilot_l1", ardupilot.ArduPilotL1Params, ardupilot.ardupilot_l1, _LAT,
            "ArduPilot AP_L1_Control: a = 4 zeta^2 Vg^2/L1 sin(eta), L1 = zeta T Vg/pi; "
            "loiter: capture / radial PD + centripetal", memory=ardupilot.xtrack_memory),
    LawSpec("smc_longitudinal", vertical.SmcLongitudinalParams, vertical.smc_longitudinal, _LON,
            "(5.5) on s2, vertical line of (7.5)", vertical_surface=_vertical_surface),
    LawSpec("smc_3d", vertical.Smc3dParams, vertical.smc_3d, _LAT | _LON, "(7.5)",
            _atan_surface, vertical_surface=_vertical_surface),
):
    register_law(_spec)
#: Names of the laws the package ships (the registry may hold more).
BUILTIN_LAWS = tuple(LAWS)

#: Named thesis parameter sets: (law name, values).
PRESETS: dict[str, tuple[str, dict]] = {
    "straight_6_34": ("smc_lateral", dict(c1=0.9, c2=0.012, k=0.24, eps=0.7,
                                          feedforward=False)),
    "circle_6_35": ("smc_lateral", dict(c1=0.7, c2=0.002, k=0.21, eps=0.7,
                                        feedforward=True)),
    "circle_no_ff": ("smc_lateral", dict(c1=0.7, c2=0.002, k=0.21, eps=0.7,
                                         feedforward=False)),
    # section 6.4.1.4: the roll reference was saturated at 30° for the sharp 135° turn
    "sharp_turn_6_4_1_4": ("smc_lateral", dict(c1=0.9, c2=0.012, k=0.24, eps=0.7,
                                               feedforward=False, phi_max_rad=0.5235987755982988)),
    # section 7.5.1's design, with the YAK-54 airframe constants it was designed for
    "mimo_7_5": ("smc_3d", dict(c1=0.7, c2=0.002, c3=0.17, c4=0.69, k_delta1=0.05,
                                k1=0.02, k_delta2=1.2, k2=0.5, eps1=0.7, eps2=0.4,
                                **YAK54_AIRFRAME)),
    "piecewise_4_27": ("smc_piecewise", dict(lam_per_m=0.0035, ye_lim_m=400.0, chie_lim_rad=1.4,
                                             k_centre=0.6, k_outer=0.75, eps=0.3)),
}


def make_params(name: str | LawSpec, values: dict | None = None, *,
                source: str = "<params>", table: str = "") -> Any:
    """Build the parameter dataclass of law ``name`` (or of a LawSpec) from a mapping.

    Unknown keys, wrong types and out-of-range values raise ValueError naming ``source`` (the
    file), the field (``table.field`` when ``table`` is given, e.g. ``guidance.params``) and
    what was expected, in the format of every other file error. Missing keys take the law's defaults; airframe constants
    (:func:`guidance.laws.params.airframe_param`) have none and must be given.
    """
    spec = name if isinstance(name, LawSpec) else resolve_law(name, source=source)
    return build(spec.params_type, dict(values or {}), source, table)


def get_law(name: str, *, source: str = "<law>") -> LawSpec:
    """The LawSpec of ``name`` (:func:`resolve_law`); ValueError naming ``source`` if none."""
    return resolve_law(name, source=source)


__all__ = ["LawSpec", "LAWS", "BUILTIN_LAWS", "PRESETS", "SlidingSurface", "VerticalSurface",
           "ENTRY_POINT_GROUP",
           "make_params", "get_law", "resolve_law", "register_law", "law", "airframe_fields"]
