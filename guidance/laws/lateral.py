"""Lateral guidance laws: roll-angle reference from cross-track and course errors.

All laws are pure functions ``law(errors, motion, params) -> GuidanceCommand`` of the path
errors (signs in :class:`guidance.messages.PathErrors`: y_e > 0 right of the path, χe > 0
course clockwise of the path), the measured motion and a frozen parameter set. They return
φ_ref (positive right wing down) within ±``phi_max_rad``, and the sliding variable s1 where
the law has one. The model they are designed on is (3.16)/(3.17):
ẏe = Vg sin χe, χ̇e = (g/Vg) Γ⁻¹ tan φ − χ̇p.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..messages import GuidanceCommand, MeasuredMotion, PathErrors
from ..units import DEG2RAD, G0_M_S2
from .params import Checked, param

#: Smallest ground speed the laws divide by, m/s (guards V = 0 on the ground; a flying
#: YAK-54 is never below ~20 m/s).
VG_FLOOR_M_S = 1.0
#: Largest |cross-wind / airspeed| used in the wind term Γ of (6.6); the asin is undefined
#: beyond 1 (a wind stronger than the airspeed), where no law can hold a track anyway.
CROSSWIND_RATIO_MAX = 0.95


def sat(s: float, eps: float) -> float:
    """Boundary-layer approximation of sgn(s): s / (|s| + ε) (section 2.3.4, 6.2.5)."""
    return s / (abs(s) + eps)


def _vg(m: MeasuredMotion) -> float:
    return max(m.vg_m_s, VG_FLOOR_M_S)


def _roll(u: float, phi_max: float) -> float:
    """φ_req = atan(u) (4.4, 6.6), then the roll limit."""
    return max(-phi_max, min(phi_max, math.atan(u)))


def wind_gamma(m: MeasuredMotion) -> float:
    """Wind term Γ of (6.6): 1 / cos(asin((−V̂wn sin χ + V̂we cos χ) / V̂a)).

    Raises ValueError if the airspeed is not a positive number (Γ needs it).
    """
    if not (math.isfinite(m.va_m_s) and m.va_m_s > 0.0):
        raise ValueError(f"wind term Γ (6.6) needs MeasuredMotion.va_m_s > 0, got {m.va_m_s!r}")
    r = (-m.wind_n_m_s * math.sin(m.chi_rad) + m.wind_e_m_s * math.cos(m.chi_rad)) / m.va_m_s
    r = max(-CROSSWIND_RATIO_MAX, min(CROSSWIND_RATIO_MAX, r))
    return 1.0 / math.cos(math.asin(r))


# ----------------------------------------------------------------------------- (4.4)
@dataclass(frozen=True)
class SmcLinearParams(Checked):
    """Linear sliding surface s1 = χe + λ y_e with law (4.4).

    Defaults: λ = 0.003 1/m, k1 = 0.7 as in the runs of section 4.2.1.
    """

    lam_per_m: float = param(0.003, 0.0, 1.0, lo_open=True, doc="λ1, 1/m")
    k: float = param(0.7, 0.0, 10.0, doc="k1 (gain on tan φ)")
    eps: float = param(0.3, 0.0, 10.0, lo_open=True, doc="boundary layer ε")
    feedforward: bool = True
    phi_max_rad: float = param(35 * DEG2RAD, 0.0, 80 * DEG2RAD, lo_open=True)


def smc_linear(e: PathErrors, m: MeasuredMotion, p: SmcLinearParams) -> GuidanceCommand:
    """Linear-surface law (4.4): u = −λ V²/g sin χe + χ̇p V/g − k sat(s1), φ = atan u."""
    v = _vg(m)
    s1 = e.chie_rad + p.lam_per_m * e.ye_m
    u = -p.lam_per_m * v * v / m.g_m_s2 * math.sin(e.chie_rad) - p.k * sat(s1, p.eps)
    if p.feedforward:
        u += e.chipdot_rad_s * v / m.g_m_s2
    return GuidanceCommand(phi_ref_rad=_roll(u, p.phi_max_rad), s1=s1)


# ----------------------------------------------------------------------------- (4.17)/(4.27)
@dataclass(frozen=True)
class SmcPiecewiseParams(Checked):
    """Piece-wise linear surface (4.7) with law (4.17); defaults are the run of (4.26)/(4.27).

    The outer gain differs from the centre one in (4.27) (0.75 against 0.6).
    """

    lam_per_m: float = param(0.0035, 0.0, 1.0, lo_open=True)
    ye_lim_m: float = param(400.0, 0.0, 1e6, lo_open=True)
    chie_lim_rad: float = param(1.4, 0.0, math.pi / 2, lo_open=True, hi_open=True)
    k_centre: float = param(0.6, 0.0, 10.0)
    k_outer: float = param(0.75, 0.0, 10.0)
    eps: float = param(0.3, 0.0, 10.0, lo_open=True)
    feedforward: bool = True
    phi_max_rad: float = param(35 * DEG2RAD, 0.0, 80 * DEG2RAD, lo_open=True)


def smc_piecewise(e: PathErrors, m: MeasuredMotion, p: SmcPiecewiseParams) -> GuidanceCommand:
    """Piece-wise linear surface law (4.17) with the boundary layer of (4.27)."""
    v = _vg(m)
    g = m.g_m_s2
    ff = e.chipdot_rad_s * v / g if p.feedforward else 0.0
    if e.ye_m < -p.ye_lim_m:                                   # (4.7a)
        s1 = e.chie_rad - p.chie_lim_rad
        u = ff - p.k_outer * sat(s1, p.eps)
    elif e.ye_m > p.ye_lim_m:                                  # (4.7c)
        s1 = e.chie_rad + p.chie_lim_rad
        u = ff - p.k_outer * sat(s1, p.eps)
    else:                                                      # (4.7b)
        s1 = e.chie_rad + p.lam_per_m * e.ye_m
        u = -p.lam_per_m * v * v / g * math.sin(e.chie_rad) + ff - p.k_centre * sat(s1, p.eps)
    return GuidanceCommand(phi_ref_rad=_roll(u, p.phi_max_rad), s1=s1)


# ----------------------------------------------------------------------------- (6.6)
@dataclass(frozen=True)
class SmcLateralParams(Checked):
    """Nonlinear sliding surface s1 = χe + c1 atan(c2 y_e) (6.1) with the law (6.6).

    Defaults are the straight-path flight law (6.34): c1 0.9, c2 0.012, k 0.24, ε 0.7,
    no feed-forward. The circle law (6.35) is c1 0.7, c2 0.002, k 0.21, ε 0.7 with
    ``feedforward=True`` (see :data:`PRESETS`). ``use_wind_gamma`` uses Γ of (6.6) from
    the wind estimate in MeasuredMotion (Γ = 1 otherwise, the flown (6.7)).
    """

    c1: float = param(0.9, 0.0, 1.0, lo_open=True, doc="c1, 0 < c1 <= 1 (section 5.2)")
    # c2 (and c4 of the vertical surface) are in 1/m: the names are the thesis symbols
    c2: float = param(0.012, 0.0, 10.0, lo_open=True, doc="c2, 1/m")
    k: float = param(0.24, 0.0, 10.0)
    eps: float = param(0.7, 0.0, 10.0, lo_open=True)
    feedforward: bool = False
    use_wind_gamma: bool = False
    phi_max_rad: float = param(35 * DEG2RAD, 0.0, 80 * DEG2RAD, lo_open=True)


def smc_lateral(e: PathErrors, m: MeasuredMotion, p: SmcLateralParams) -> GuidanceCommand:
    """General nonlinear SMC lateral law (6.6):

    u = Γ (V/g χ̇p − c1 c2 / (1 + c2² y²) V²/g sin χe) − k sat(s1),  φ = atan u,
    with the feed-forward V/g χ̇p only when ``feedforward`` ((6.35) against (6.34)).
    """
    v = _vg(m)
    g = m.g_m_s2
    c1c2 = p.c1 * p.c2
    y = e.ye_m
    s1 = e.chie_rad + p.c1 * math.atan(p.c2 * y)
    eq = -c1c2 / (1.0 + (p.c2 * y) ** 2) * v * v / g * math.sin(e.chie_rad)
    if p.feedforward:
        eq += v / g * e.chipdot_rad_s
    if p.use_wind_gamma:
        eq *= wind_gamma(m)
    u = eq - p.k * sat(s1, p.eps)
    return GuidanceCommand(phi_ref_rad=_roll(u, p.phi_max_rad), s1=s1)


# ----------------------------------------------------------------------------- Park L1
@dataclass(frozen=True)
class ParkL1Params(Checked):
    """Park, Deyst and How (2004) nonlinear law: a = 2 V²/L1 sin η.

    The thesis does not state the L1 it flew (section 6.4.2). Default L1 = 150 m: for a
    straight line the linearised law is ÿe + 2ζωn ẏe + ωn² ye = 0 with ζ = 0.707 and
    ωn = √2 V/L1 = 0.33 rad/s at 35 m/s (a period of ~19 s, well below the roll loop's
    bandwidth), and L1 < 2R holds for the smallest (400 m) loiter circle.
    """

    l1_m: float = param(150.0, 1.0, 1e5)
    phi_max_rad: float = param(35 * DEG2RAD, 0.0, 80 * DEG2RAD, lo_open=True)


def _l1_bearing(e: PathErrors, l1: float) -> float:
    """Bearing of the L1 reference point from the vehicle, relative to the path direction.

    Local frame: x along the path at the nearest point, y to the right; vehicle at (0, y_e).
    On a straight line the point is where a circle of radius L1 about the vehicle cuts the
    line ahead; on an arc/circle, where it cuts the circle ahead. With no intersection the
    vehicle is pointed straight at (or away from) the path.
    """
    y = e.ye_m
    r = e.radius_m
    if e.leg_kind == "straight" or not math.isfinite(r):
        if abs(y) >= l1:
            return -math.copysign(math.pi / 2.0, y)
        return math.atan2(-y, math.sqrt(l1 * l1 - y * y))
    sigma = 1.0 if e.chipdot_rad_s >= 0.0 else -1.0  # clockwise: centre on the right
    cy = sigma * r - y                                 # centre relative to the vehicle, y axis
    dc = abs(cy)
    if dc < 1e-9:
        return 0.0
    p = (l1 * l1 - r * r + dc * dc) / (2.0 * dc)       # along the vehicle→centre line
    p = max(-l1, min(l1, p))
    h = math.sqrt(max(0.0, l1 * l1 - p * p))           # ahead, along the path direction
    return math.atan2(p if cy > 0.0 else -p, h)


def park_l1(e: PathErrors, m: MeasuredMotion, p: ParkL1Params) -> GuidanceCommand:
    """Park's law: η = (bearing of L1 point) − χe, a = 2 Vg²/L1 sin η, φ = atan(a/g)."""
    v = _vg(m)
    eta = _l1_bearing(e, p.l1_m) - e.chie_rad
    eta = math.atan2(math.sin(eta), math.cos(eta))
    a = 2.0 * v * v / p.l1_m * math.sin(eta)
    return GuidanceCommand(phi_ref_rad=_roll(a / m.g_m_s2, p.phi_max_rad))


# ----------------------------------------------------------------------------- PD
@dataclass(frozen=True)
class PdCrosstrackParams(Checked):
    """PD cross-track law φ = −(kp y_e + kd ẏe) (+ feed-forward on arcs), ẏe = Vg sin χe.

    Defaults from the linearised model ÿe ≈ g φ: ωn = √(g kp) = 0.2 rad/s and
    ζ = g kd / (2 ωn) = 0.8, i.e. kp = 0.00408 rad/m and kd = 0.0326 rad s/m.
    """

    kp_rad_per_m: float = param(0.2 ** 2 / G0_M_S2, 0.0, 1.0)
    kd_rad_s_per_m: float = param(2 * 0.8 * 0.2 / G0_M_S2, 0.0, 10.0)
    feedforward: bool = True
    phi_max_rad: float = param(35 * DEG2RAD, 0.0, 80 * DEG2RAD, lo_open=True)


def pd_crosstrack(e: PathErrors, m: MeasuredMotion, p: PdCrosstrackParams) -> GuidanceCommand:
    """PD cross-track baseline; the feed-forward atan(Vg χ̇p / g) holds a circle."""
    v = _vg(m)
    ye_dot = v * math.sin(e.chie_rad)          # (3.15)
    phi = -(p.kp_rad_per_m * e.ye_m + p.kd_rad_s_per_m * ye_dot)
    if p.feedforward:
        phi += math.atan(v * e.chipdot_rad_s / m.g_m_s2)
    return GuidanceCommand(phi_ref_rad=max(-p.phi_max_rad, min(p.phi_max_rad, phi)))
