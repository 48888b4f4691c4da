"""Check 1: JSBSim's aerodynamic forces and moments, as coefficients, equal the Appendix A
equations (Tables 1-2) computed here independently of the model XML and of
harness.jsbsim.validation's own copy of the formulas.
"""
import math

import pytest

from harness.jsbsim.airframe import new_fdm
from harness.jsbsim.validation.coefficients import (COEFFICIENTS, fly_state, jsbsim_coefficients,
                                             spread_of_states)

#: JSBSim converts SI inputs with a rounded metre-to-foot factor (3.2808399 ft/m, 1.5e-9
#: relative), entering up to the third power (S b): coefficients agree to ~5e-9 relative.
REL_TOL = 2e-8
ABS_TOL = 1e-10

# Table 1 / Table 2 of the thesis, typed again here (per rad)
T1 = dict(CL0=0.1470, CLa=4.5465, CLu=0.0017, CLde=0.3792, CLq=5.5046, CLad=1.8918,
          CD0=0.0422, CDa=0.0863, CDu=0.0011, CDde=0.0,
          Cm0=0.0001, Cma=-0.3937, Cmu=0.0002, Cmde=-0.8778, Cmq=-16.1064, Cmad=-4.3787,
          CmT=0.0009, CmTa=0.0275)
T2 = dict(CYb=-0.2707, CYp=0.0194, CYr=0.2531, CYda=0.0, CYdr=0.2228,
          Clb=-0.0220, Clp=-0.5858, Clr=0.0743, Clda=0.3707, Cldr=0.0219,
          Cnb=0.1052, Cnp=-0.0387, Cnr=-0.2890, Cnda=-0.0088, Cndr=-0.1003, CnTb=-0.0045)
B, CBAR, S, E = 2.4162, 0.4408, 1.0126, 0.85     # Appendix A geometry; e chosen (README)


def appendix_a(fl, cy0, k):
    """Appendix A equations; k = uncertainty factors (CL, CD, CY, Cl, Cm, Cn)."""
    a, b, V = fl.alpha_rad, fl.beta_rad, fl.tas_m_s
    uV = math.cos(a) * math.cos(b)                  # u/V_inf read as u_body/V
    qh, ph, rh = fl.q_rad_s * CBAR / (2 * V), fl.p_rad_s * B / (2 * V), fl.r_rad_s * B / (2 * V)
    adh = fl.alphadot_rad_s * CBAR / (2 * V)
    de, da, dr = fl.elevator_rad, fl.aileron_rad, fl.rudder_rad
    CL = k[0] * (T1["CL0"] + T1["CLa"] * a + T1["CLu"] * uV + T1["CLde"] * de
                 + T1["CLq"] * qh + T1["CLad"] * adh)
    CD = k[1] * (T1["CD0"] + T1["CDa"] * a + T1["CDu"] * uV + T1["CDde"] * de
                 + CL ** 2 / (math.pi * E * B ** 2 / S))
    CY = cy0 + k[2] * (T2["CYb"] * b + T2["CYda"] * da + T2["CYdr"] * dr
                       + T2["CYp"] * ph + T2["CYr"] * rh)
    Cl = k[3] * (T2["Clb"] * b + T2["Clda"] * da + T2["Cldr"] * dr + T2["Clp"] * ph
                 + T2["Clr"] * rh)
    Cm = k[4] * (T1["Cm0"] + T1["Cma"] * a + T1["Cmu"] * uV + T1["Cmde"] * de + T1["Cmq"] * qh
                 + T1["Cmad"] * adh + T1["CmT"] + T1["CmTa"] * a)
    Cn = k[5] * (T2["Cnb"] * b + T2["Cnda"] * da + T2["Cndr"] * dr + T2["Cnp"] * ph
                 + T2["Cnr"] * rh + T2["CnTb"] * b)
    return dict(CL=CL, CD=CD, CY=CY, Cl=Cl, Cm=Cm, Cn=Cn)


STATES = spread_of_states(12, seed=54)


@pytest.mark.parametrize("state", STATES, ids=[f"state{i}" for i in range(len(STATES))])
def test_jsbsim_coefficients_equal_appendix_a(state):
    fdm = new_fdm(0.005)
    flown = fly_state(fdm, state)
    # the state was really flown (so every term is exercised)
    assert flown.alpha_rad == pytest.approx(state.alpha_rad, abs=1e-9)
    assert flown.beta_rad == pytest.approx(state.beta_rad, abs=1e-9)
    assert flown.alphadot_rad_s != 0.0
    got = jsbsim_coefficients(fdm, flown)
    want = appendix_a(flown, state.cy0, state.factors)
    for c in COEFFICIENTS:
        assert got[c] == pytest.approx(want[c], rel=REL_TOL, abs=ABS_TOL), c


def test_each_surface_and_offset_moves_its_coefficients():
    """Guard against a term silently missing from both sides: the surfaces really deflect,
    and Cy0 = -0.013 (section 6.5) shifts CY by exactly -0.013."""
    base = STATES[0]
    fdm = new_fdm(0.005)
    flown = fly_state(fdm, base)
    assert abs(flown.elevator_rad) > math.radians(1) and abs(flown.aileron_rad) > math.radians(1)
    assert abs(flown.rudder_rad) > math.radians(1)
    cy_a = jsbsim_coefficients(fdm, flown)["CY"]
    fdm2 = new_fdm(0.005)
    shifted = type(base)(**{**{f: getattr(base, f) for f in base.__slots__}, "cy0": -0.013})
    flown2 = fly_state(fdm2, shifted)
    cy_b = jsbsim_coefficients(fdm2, flown2)["CY"]
    assert cy_b - cy_a == pytest.approx(-0.013, abs=1e-9)
