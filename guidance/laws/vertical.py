"""Longitudinal (5.5 on s2) and 3-D MIMO (7.5) sliding-mode guidance laws.

Signs (Fig. 3.7, :class:`guidance.messages.PathErrors`): z_e > 0 below the path, γe = γ − γp.
The vertical surface is s2 = γe − c3 atan(c4 z_e) (5.5, 7.2): below the path the vehicle is
asked to climb. Design model (3.25)/(3.32): że = −Vg sin γe,
γ̇e = (g/Vg)(L cos φ/(m g) − cos γ) − γ̇p, χ̇e = L sin φ/(m Vg cos γ) − χ̇p.

The required lift is turned into a pitch reference as in section 7.5: α from
L = (CL0 + CLα α) q̄ S with q̄ = ½ ρ Va², then θ_ref = α + γa, with γa the measured
flight-path angle relative to the air, sin γa = ḣ / Va (:func:`air_path_angle_rad`; the ground
angle γ in a wind would bias α by several degrees).
The airframe constants (m, S, CLα, CL0) have no default: the harness fills them from the
aircraft model it flies (for the YAK-54, Appendix A: CLα = 4.5465 /rad, CL0 = 0.1470
(Table 1), S_ref = 1.0126 m², take-off mass 11 kg (Table 6.1)); a direct caller gives them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..messages import GuidanceCommand, MeasuredMotion, PathErrors
from .lateral import VG_FLOOR_M_S, sat
from ..units import DEG2RAD
from .params import Checked, airframe_param, param

#: Vertical acceleration floor (per unit weight) used only to define φ = atan2(a_lat, a_vert)
#: when the vertical demand is zero or negative: a bank angle needs positive lift.
A_VERT_FLOOR_G = 0.05


def _qbar(m: MeasuredMotion) -> float:
    va = m.va_m_s if (math.isfinite(m.va_m_s) and m.va_m_s > 0.0) else m.vg_m_s  # no-wind fallback
    return 0.5 * m.rho_kg_m3 * max(va, VG_FLOOR_M_S) ** 2


def air_path_angle_rad(m: MeasuredMotion) -> float:
    """Flight-path angle relative to the air, rad, positive climbing: sin γa = ḣ / Va.

    θ = α + γ (section 7.5) holds for the angle of the velocity relative to the air; with a
    horizontal wind the ground angle γ of MeasuredMotion differs from it (a 4 m/s head wind
    on a 20° climb at 35 m/s adds 2.5°). The climb rate ḣ = Vg tan γ (Vg horizontal) is the
    same in both frames without vertical wind. Without a usable airspeed, γ is returned.
    """
    va = m.va_m_s
    if not (math.isfinite(va) and va > VG_FLOOR_M_S):
        return m.gamma_rad
    climb = m.vg_m_s * math.tan(m.gamma_rad)
    return math.asin(max(-1.0, min(1.0, climb / va)))


def _theta_ref(lift_n, m: MeasuredMotion, mass, s_ref, cla, cl0, th_min, th_max):
    alpha = (lift_n / (_qbar(m) * s_ref) - cl0) / cla          # L = (CL0 + CLα α) q̄ S
    # θ = α + γ (section 7.5), γ relative to the air (the angle α is measured from)
    return max(th_min, min(th_max, alpha + air_path_angle_rad(m)))


# ----------------------------------------------------------------------------- lift → θ_ref
@dataclass(frozen=True, kw_only=True)
class LiftToPitchParams(Checked):
    """What the vertical laws need to turn required lift into θ_ref (section 7.5).

    Load factor within [n_min, n_max] (the 2 g structural limit of section 7.3.1), θ_ref
    within [theta_min_rad, theta_max_rad], and the airframe's lift curve
    L = (CL0 + CLα α) q̄ S with its mass m: airframe constants without a default, filled by
    the harness from the loaded aircraft model (the YAK-54: m 11 kg (Table 6.1), S 1.0126 m²,
    CLα 4.5465 /rad, CL0 0.147 (Appendix A, Table 1)). The θ_ref defaults (−25°, +30°) are
    the law's own; a scenario with ``autopilot.loops.theta_ref_limits = "envelope"`` sets both
    to the autopilot's envelope limits (γmin + α(n_min), γmax + α(n_max), section 7.3.1,
    :func:`guidance.design.longitudinal.theta_ref_limits`), so the two agree.
    """

    n_min: float = param(0.0, -3.0, 1.0)
    n_max: float = param(2.0, 1.0, 10.0)
    theta_min_rad: float = param(-25 * DEG2RAD, -90 * DEG2RAD, 0.0)
    theta_max_rad: float = param(30 * DEG2RAD, 0.0, 90 * DEG2RAD)
    mass_kg: float = airframe_param("mass_kg", 0.0, 1e4, lo_open=True)
    s_ref_m2: float = airframe_param("s_ref_m2", 0.0, 1e3, lo_open=True)
    cl_alpha_per_rad: float = airframe_param("cl_alpha_per_rad", 0.0, 20.0, lo_open=True)
    cl0: float = airframe_param("cl0", -2.0, 2.0)


# ----------------------------------------------------------------------------- (5.5)
@dataclass(frozen=True, kw_only=True)
class SmcLongitudinalParams(LiftToPitchParams):
    """Vertical-plane SMC on s2 = γe − c3 atan(c4 z_e) (5.5).

    Defaults are the vertical half of the 3-D design of section 7.5: c3 0.17, c4 0.69
    (Table 7.1's chosen pair), kΔ2 1.2, k2 0.5, ε 0.4; load factor within [0, 2] (the 2 g
    structural limit of section 7.3.1).
    """

    c3: float = param(0.17, 0.0, 1.0, lo_open=True)
    c4: float = param(0.69, 0.0, 100.0, lo_open=True)
    k_delta: float = param(1.2, 0.0, 100.0)
    k_prop: float = param(0.5, 0.0, 100.0)
    eps: float = param(0.4, 0.0, 10.0, lo_open=True)


def smc_longitudinal(e: PathErrors, m: MeasuredMotion, p: SmcLongitudinalParams) -> GuidanceCommand:
    """Longitudinal SMC: from ṡ2 = −kΔ sat(s2) − k s2 on the model (3.25),

    L/m = g cos γ − c3 c4/(1 + c4² z²) V² sin γe + V γ̇p − V (kΔ sat(s2) + k s2)
    (the vertical line of (7.5) with φ = 0); n = L/(m g) within [n_min, n_max].
    """
    v = max(m.vg_m_s, VG_FLOOR_M_S)
    g = m.g_m_s2
    z = e.ze_m
    s2 = e.gammae_rad - p.c3 * math.atan(p.c4 * z)
    a_vert = (g * math.cos(m.gamma_rad)
              - p.c3 * p.c4 / (1.0 + (p.c4 * z) ** 2) * v * v * math.sin(e.gammae_rad)
              + v * e.gammapdot_rad_s
              - v * (p.k_delta * sat(s2, p.eps) + p.k_prop * s2))
    n = max(p.n_min, min(p.n_max, a_vert / g))
    lift = n * p.mass_kg * g
    theta = _theta_ref(lift, m, p.mass_kg, p.s_ref_m2, p.cl_alpha_per_rad, p.cl0,
                       p.theta_min_rad, p.theta_max_rad)
    return GuidanceCommand(theta_ref_rad=theta, lift_req_n=lift, load_factor_req=n, nz_ref_g=n,
                           s2=s2)


# ----------------------------------------------------------------------------- (7.5)
@dataclass(frozen=True, kw_only=True)
class Smc3dParams(LiftToPitchParams):
    """3-D MIMO SMC (7.5) with constant-plus-proportional reaching (7.3).

    Defaults are section 7.5.1: c1 0.7, c2 0.002, c3 0.17, c4 0.69, kΔ1 0.05, k1 0.02,
    kΔ2 1.2, k2 0.5, ε 0.7 (lateral) and 0.4 (vertical); roll within 35°, load factor
    within [0, 2]. c2 and c4 are in 1/m, kΔ and k in rad/s (ṡ = −kΔ sat(s) − k s, (7.3)).
    """

    c1: float = param(0.7, 0.0, 1.0, lo_open=True)
    c2: float = param(0.002, 0.0, 10.0, lo_open=True)
    c3: float = param(0.17, 0.0, 1.0, lo_open=True)
    c4: float = param(0.69, 0.0, 100.0, lo_open=True)
    k_delta1: float = param(0.05, 0.0, 100.0)
    k1: float = param(0.02, 0.0, 100.0)
    k_delta2: float = param(1.2, 0.0, 100.0)
    k2: float = param(0.5, 0.0, 100.0)
    eps1: float = param(0.7, 0.0, 10.0, lo_open=True)
    eps2: float = param(0.4, 0.0, 10.0, lo_open=True)
    phi_max_rad: float = param(35 * DEG2RAD, 0.0, 80 * DEG2RAD, lo_open=True)
    #: How F_lat and F_vert of (7.5) become φ_req. False: φ_req = atan2(F_lat, F_vert), the
    #: direction of the required force. True: φ_req = atan(F_lat / (m g cos γ)), the lateral
    #: demand against the weight-balancing lift of non-accelerating longitudinal motion, the
    #: assumption L cos φ = m g cos γ the thesis makes for the lateral channel (7.19); the two
    #: agree on s2 = 0 (where F_vert = m g cos γ up to the small c3c4 V² sin γe and γ̇p terms),
    #: and the second keeps a vertical transient the pitch loop cannot follow out of φ_req.
    #: Either way L_req = F_vert / cos φ_req (the vertical demand is kept).
    roll_on_weight: bool = False


def smc_3d(e: PathErrors, m: MeasuredMotion, p: Smc3dParams) -> GuidanceCommand:
    """3-D law (7.5): required lateral and vertical force per unit mass,

    a_lat  = V cos γ (−c1c2/(1+c2²y²) V cos γ sin χe + χ̇p − kΔ1 sat(s1) − k1 s1)
    a_vert = V (g cos γ / V − c3c4/(1+c4²z²) V sin γe + γ̇p − kΔ2 sat(s2) − k2 s2)

    then φ_req = atan2(a_lat, a_vert) (or atan(a_lat / (g cos γ)) with ``roll_on_weight``,
    (7.19)) within ±φmax, and L_req = m a_vert / cos φ_req (the vertical demand is kept when
    the roll limit is reached), n within [n_min, n_max].
    """
    v = max(m.vg_m_s, VG_FLOOR_M_S)
    g = m.g_m_s2
    cg = math.cos(m.gamma_rad)
    y, z = e.ye_m, e.ze_m
    s1 = e.chie_rad + p.c1 * math.atan(p.c2 * y)
    s2 = e.gammae_rad - p.c3 * math.atan(p.c4 * z)
    a_lat = v * cg * (-p.c1 * p.c2 / (1.0 + (p.c2 * y) ** 2) * v * cg * math.sin(e.chie_rad)
                      + e.chipdot_rad_s - p.k_delta1 * sat(s1, p.eps1) - p.k1 * s1)
    a_vert = v * (g * cg / v
                  - p.c3 * p.c4 / (1.0 + (p.c4 * z) ** 2) * v * math.sin(e.gammae_rad)
                  + e.gammapdot_rad_s - p.k_delta2 * sat(s2, p.eps2) - p.k2 * s2)
    if p.roll_on_weight:
        phi = math.atan2(a_lat, g * cg)                        # L cos φ = m g cos γ (7.19)
    else:
        phi = math.atan2(a_lat, max(a_vert, A_VERT_FLOOR_G * g))
    phi = max(-p.phi_max_rad, min(p.phi_max_rad, phi))
    n = max(p.n_min, min(p.n_max, a_vert / (g * math.cos(phi))))
    lift = n * p.mass_kg * g
    theta = _theta_ref(lift, m, p.mass_kg, p.s_ref_m2, p.cl_alpha_per_rad, p.cl0,
                       p.theta_min_rad, p.theta_max_rad)
    return GuidanceCommand(phi_ref_rad=phi, theta_ref_rad=theta, lift_req_n=lift,
                           load_factor_req=n, nz_ref_g=n, s1=s1, s2=s2)
