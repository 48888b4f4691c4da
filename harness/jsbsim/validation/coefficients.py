"""Check 1: JSBSim's aerodynamic forces and moments, turned back into coefficients, against
the Appendix A coefficient equations with the Table 1-2 derivatives.

JSBSim applies the aerodynamic forces in wind axes (DRAG, SIDE, LIFT) and the moments in
body axes about the CG (= aerodynamic reference point). Here the body-axis aerodynamic
forces JSBSim reports are rotated back into wind axes with JSBSim's own alpha and beta, and
divided by q S (forces), q S b (roll, yaw) or q S cbar (pitch).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from guidance.units import FT_M, LBF_N, PSF_PA
from harness.jsbsim.adapter import SURFACES
from harness.jsbsim.adapter import fcs_property
from harness.jsbsim.airframe import new_fdm
from harness.jsbsim.validation import appendix_a as ref


COEFFICIENTS = ("CL", "CD", "CY", "Cl", "Cm", "Cn")
FACTOR_PROPERTY = {c: f"aero/uncertainty/{c}-factor" for c in COEFFICIENTS}


@dataclass(frozen=True, slots=True)
class AeroState:
    """An aerodynamic state to set on the model (air-relative, body axes, SI).

    ``*_cmd_rad`` are servo commands; the surface positions that result (servo dead zone
    0.1 deg less) are read back from JSBSim before the coefficients are compared.
    """

    tas_m_s: float
    alpha_rad: float
    beta_rad: float
    p_rad_s: float
    q_rad_s: float
    r_rad_s: float
    aileron_cmd_rad: float
    elevator_cmd_rad: float
    rudder_cmd_rad: float
    alt_msl_m: float = 500.0
    cy0: float = 0.0
    factors: tuple[float, float, float, float, float, float] = (1.0,) * 6


@dataclass(frozen=True, slots=True)
class FlownState:
    """What JSBSim flew at an :class:`AeroState`: the inputs of the coefficient equations."""

    tas_m_s: float
    alpha_rad: float
    beta_rad: float
    p_rad_s: float
    q_rad_s: float
    r_rad_s: float
    alphadot_rad_s: float
    aileron_rad: float
    elevator_rad: float
    rudder_rad: float
    qbar_pa: float


def spread_of_states(n: int = 12, seed: int = 54) -> list[AeroState]:
    """``n`` states spread over the flight envelope (alpha -4..8 deg, beta +/-6 deg, rates,
    surface commands up to +/-15 deg, Cy0 and uncertainty factors varied), from ``seed``."""
    rng = np.random.default_rng(seed)
    d = math.radians
    states = []
    for i in range(n):
        u = rng.uniform(-1.0, 1.0, size=8)
        factors = tuple(float(f) for f in rng.uniform(0.7, 1.3, size=6)) if i % 3 == 2 else (1.0,) * 6
        states.append(AeroState(
            tas_m_s=32.5 + 7.5 * u[0], alpha_rad=d(2.0 + 6.0 * u[1]), beta_rad=d(6.0 * u[2]),
            p_rad_s=1.5 * u[3], q_rad_s=0.6 * u[4], r_rad_s=0.6 * u[5],
            aileron_cmd_rad=d(15.0 * u[6]), elevator_cmd_rad=d(15.0 * u[7]),
            rudder_cmd_rad=d(15.0 * float(rng.uniform(-1, 1))),
            cy0=-0.013 if i % 4 == 1 else 0.0, factors=factors))
    return states


def fly_state(fdm, state: AeroState) -> FlownState:
    """Set ``state`` as initial condition on ``fdm``, evaluate the model at it, and return what
    JSBSim flew (including the surface positions and alpha-dot it produced)."""
    fdm["ic/h-sl-ft"] = state.alt_msl_m / FT_M
    fdm["ic/vt-fps"] = state.tas_m_s / FT_M
    fdm["ic/alpha-rad"] = state.alpha_rad
    fdm["ic/beta-rad"] = state.beta_rad
    fdm["ic/p-rad_sec"] = state.p_rad_s
    fdm["ic/q-rad_sec"] = state.q_rad_s
    fdm["ic/r-rad_sec"] = state.r_rad_s
    for s, v in zip(SURFACES, (state.aileron_cmd_rad, state.elevator_cmd_rad,
                               state.rudder_cmd_rad)):
        fdm[fcs_property(s, "cmd-rad")] = v
    fdm["aero/Cy0"] = state.cy0
    for c, f in zip(COEFFICIENTS, state.factors):
        fdm[FACTOR_PROPERTY[c]] = f
    # Trim status on: the servo delay lines take the commanded position at once. Two passes:
    # the second has the accelerations of the first, so alpha-dot is not zero.
    fdm.set_trim_status(True)
    try:
        fdm.run_ic()
        fdm.run_ic()
    finally:
        fdm.set_trim_status(False)
    return FlownState(
        tas_m_s=fdm["velocities/vt-fps"] * FT_M, alpha_rad=fdm["aero/alpha-rad"],
        beta_rad=fdm["aero/beta-rad"], p_rad_s=fdm["velocities/p-aero-rad_sec"],
        q_rad_s=fdm["velocities/q-aero-rad_sec"], r_rad_s=fdm["velocities/r-aero-rad_sec"],
        alphadot_rad_s=fdm["aero/alphadot-rad_sec"],
        aileron_rad=fdm["fcs/aileron-pos-rad"], elevator_rad=fdm["fcs/elevator-pos-rad"],
        rudder_rad=fdm["fcs/rudder-pos-rad"], qbar_pa=fdm["aero/qbar-psf"] * PSF_PA)


def jsbsim_coefficients(fdm, flown: FlownState) -> dict[str, float]:
    """Coefficients recovered from the aerodynamic forces and moments JSBSim applies."""
    fb = np.array([fdm["forces/fbx-aero-lbs"], fdm["forces/fby-aero-lbs"],
                   fdm["forces/fbz-aero-lbs"]]) * LBF_N
    a, b = flown.alpha_rad, flown.beta_rad
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    body_to_wind = np.array([[ca * cb, sb, sa * cb],
                             [-ca * sb, cb, -sa * sb],
                             [-sa, 0.0, ca]])
    fw = body_to_wind @ fb
    qs = flown.qbar_pa * ref.S_M2
    moment = np.array([fdm["moments/l-aero-lbsft"], fdm["moments/m-aero-lbsft"],
                       fdm["moments/n-aero-lbsft"]]) * LBF_N * FT_M
    return {"CD": -fw[0] / qs, "CY": fw[1] / qs, "CL": -fw[2] / qs,
            "Cl": moment[0] / (qs * ref.B_M), "Cm": moment[1] / (qs * ref.CBAR_M),
            "Cn": moment[2] / (qs * ref.B_M)}


def appendix_a_coefficients(flown: FlownState, cy0: float = 0.0,
                            factors=(1.0,) * 6) -> dict[str, float]:
    """The Appendix A coefficient equations with Tables 1-2, as the model reads them.

    ``u/V`` is u_body/V = cos(alpha) cos(beta); the thrust moment terms CmT, CmT_alpha alpha
    and CnT_beta beta are included; induced drag CL^2/(pi e AR) with the acting CL.
    """
    lo, la = ref.LONGITUDINAL, ref.LATERAL
    f = dict(zip(COEFFICIENTS, factors))
    a, b, v = flown.alpha_rad, flown.beta_rad, flown.tas_m_s
    u_v = math.cos(a) * math.cos(b)
    c2v, b2v = ref.CBAR_M / (2 * v), ref.B_M / (2 * v)
    de, da, dr = flown.elevator_rad, flown.aileron_rad, flown.rudder_rad
    p, q, r, adot = flown.p_rad_s, flown.q_rad_s, flown.r_rad_s, flown.alphadot_rad_s
    cl_lift = f["CL"] * (lo["CL0"] + lo["CLalpha"] * a + lo["CLu"] * u_v + lo["CLde"] * de
                         + (lo["CLq"] * q + lo["CLalphadot"] * adot) * c2v)
    cd = f["CD"] * (lo["CD0"] + lo["CDalpha"] * a + lo["CDu"] * u_v + lo["CDde"] * de
                    + cl_lift ** 2 / (math.pi * ref.OSWALD_E * ref.ASPECT_RATIO))
    cy = cy0 + f["CY"] * (la["CYbeta"] * b + la["CYda"] * da + la["CYdr"] * dr
                          + (la["CYp"] * p + la["CYr"] * r) * b2v)
    cl_roll = f["Cl"] * (la["Clbeta"] * b + la["Clda"] * da + la["Cldr"] * dr
                         + (la["Clp"] * p + la["Clr"] * r) * b2v)
    cm = f["Cm"] * (lo["Cm0"] + lo["Cmalpha"] * a + lo["Cmu"] * u_v + lo["Cmde"] * de
                    + (lo["Cmq"] * q + lo["Cmalphadot"] * adot) * c2v
                    + lo["CmT"] + lo["CmTalpha"] * a)
    cn = f["Cn"] * (la["Cnbeta"] * b + la["Cnda"] * da + la["Cndr"] * dr
                    + (la["Cnp"] * p + la["Cnr"] * r) * b2v + la["CnTbeta"] * b)
    return {"CL": cl_lift, "CD": cd, "CY": cy, "Cl": cl_roll, "Cm": cm, "Cn": cn}


def coefficient_check(states: list[AeroState] | None = None, dt_s: float = 0.005,
                      aircraft_dir=None):
    """Fly each state and return rows (state, flown, JSBSim coefficients, Appendix A)."""
    rows = []
    for state in states or spread_of_states():
        fdm = new_fdm(dt_s, aircraft_dir)
        flown = fly_state(fdm, state)
        rows.append((state, flown, jsbsim_coefficients(fdm, flown),
                     appendix_a_coefficients(flown, state.cy0, state.factors)))
    return rows
