"""Guidance laws, one signature for all: ``fn(errors, motion, params) -> GuidanceCommand``.

Each law is registered in :data:`LAWS` under the name the harness and the scenario files
use, with its parameter dataclass (defaults from the thesis), the axes it commands and the
thesis equation it implements. Parameters are data: build them with :func:`make_params`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from ..messages import GuidanceCommand, MeasuredMotion, PathErrors
from . import lateral, vertical
from .params import build


@dataclass(frozen=True)
class LawSpec:
    """A registered guidance law.

    Attributes
    ----------
    name : str
        Registry key.
    params_type : type
        Frozen dataclass of the law's parameters, with defaults.
    fn : callable
        Pure function ``(PathErrors, MeasuredMotion, params) -> GuidanceCommand``.
    axes : frozenset of str
        ``{"lateral"}``, ``{"longitudinal"}`` or both.
    equation : str
        Thesis equation(s) implemented, e.g. ``"(6.34)"``.
    """

    name: str
    params_type: type
    fn: Callable[[PathErrors, MeasuredMotion, Any], GuidanceCommand]
    axes: frozenset
    equation: str


_LAT = frozenset({"lateral"})
_LON = frozenset({"longitudinal"})

LAWS: dict[str, LawSpec] = {s.name: s for s in (
    LawSpec("smc_linear", lateral.SmcLinearParams, lateral.smc_linear, _LAT, "(4.4)"),
    LawSpec("smc_piecewise", lateral.SmcPiecewiseParams, lateral.smc_piecewise, _LAT,
            "(4.17)/(4.27)"),
    LawSpec("smc_lateral", lateral.SmcLateralParams, lateral.smc_lateral, _LAT,
            "(6.6); (6.34) straight, (6.35) circle"),
    LawSpec("park_l1", lateral.ParkL1Params, lateral.park_l1, _LAT,
            "Park, Deyst & How 2004 (section 6.4.2)"),
    LawSpec("pd_crosstrack", lateral.PdCrosstrackParams, lateral.pd_crosstrack, _LAT,
            "PD baseline"),
    LawSpec("smc_longitudinal", vertical.SmcLongitudinalParams, vertical.smc_longitudinal, _LON,
            "(5.5) on s2, vertical line of (7.5)"),
    LawSpec("smc_3d", vertical.Smc3dParams, vertical.smc_3d, _LAT | _LON, "(7.5)"),
)}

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
    "mimo_7_5": ("smc_3d", dict(c1=0.7, c2=0.002, c3=0.17, c4=0.69, k_delta1=0.05,
                                k1=0.02, k_delta2=1.2, k2=0.5, eps1=0.7, eps2=0.4)),
    "piecewise_4_27": ("smc_piecewise", dict(lam_per_m=0.0035, ye_lim_m=400.0, chie_lim_rad=1.4,
                                             k_centre=0.6, k_outer=0.75, eps=0.3)),
}


def make_params(name: str, values: dict | None = None, *, source: str = "<params>") -> Any:
    """Build the parameter dataclass of law ``name`` from a mapping.

    Unknown keys, wrong types and out-of-range values raise ValueError naming ``source``,
    the field and what was expected. Missing keys take the thesis defaults.
    """
    if name not in LAWS:
        raise ValueError(f"{source}: unknown guidance law {name!r}; expected one of {sorted(LAWS)}")
    return build(LAWS[name].params_type, dict(values or {}), source)


def get_law(name: str, *, source: str = "<law>") -> LawSpec:
    """The LawSpec of ``name``; ValueError naming ``source`` if there is none."""
    if name not in LAWS:
        raise ValueError(f"{source}: unknown guidance law {name!r}; expected one of {sorted(LAWS)}")
    return LAWS[name]


__all__ = ["LawSpec", "LAWS", "PRESETS", "make_params", "get_law"]
