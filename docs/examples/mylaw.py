"""A guidance law that lives outside the project: the worked example of docs/extending.md.

A scenario flies it with ``guidance.law = "mylaw:tanh_smc"`` when this file's folder is on
``PYTHONPATH``. The law is the sliding surface (5.1), s1 = χe + c1 atan(c2 ye), with a
smooth reaching law and no equivalent-control term: φ_ref = atan(−k tanh(s1 / ε)).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from guidance.laws import SlidingSurface, law
from guidance.laws.params import Checked, param
from guidance.messages import GuidanceCommand, MeasuredMotion, PathErrors


@dataclass(frozen=True)
class TanhSmcParams(Checked):
    """Parameters, each with its range (checked when a scenario is loaded)."""

    c1: float = param(0.9, 0.0, 1.0, lo_open=True, doc="c1 of (5.1)")
    c2_per_m: float = param(0.012, 0.0, 10.0, lo_open=True, doc="c2 of (5.1), 1/m")
    k: float = param(0.4, 0.0, 10.0, doc="reaching gain on tan φ")
    eps: float = param(0.5, 0.0, 10.0, lo_open=True, doc="tanh width, rad")
    phi_max_rad: float = param(math.radians(35.0), 0.0, math.radians(80.0), lo_open=True)


def tanh_surface(p: TanhSmcParams) -> SlidingSurface:
    """The surface this law slides on, declared for the harness (initial state, plots)."""
    return SlidingSurface(p.c1, p.c2_per_m)


@law(TanhSmcParams, axes={"lateral"}, surface=tanh_surface,
     equation="s1 = chi_e + c1 atan(c2 y_e) (5.1); phi_ref = atan(-k tanh(s1 / eps))")
def tanh_smc(e: PathErrors, m: MeasuredMotion, p: TanhSmcParams) -> GuidanceCommand:
    """φ_ref = atan(−k tanh(s1/ε)) within ±φmax, on s1 = χe + c1 atan(c2 ye)."""
    s1 = e.chie_rad + p.c1 * math.atan(p.c2_per_m * e.ye_m)
    phi = math.atan(-p.k * math.tanh(s1 / p.eps))
    return GuidanceCommand(phi_ref_rad=max(-p.phi_max_rad, min(p.phi_max_rad, phi)), s1=s1)
