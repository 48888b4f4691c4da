"""Check 3: the linear modes at 35 m/s, 500 m.

Three sources, side by side:

* JSBSim's ``FGLinearization`` about the full trim (on a throw-away instance: the
  linearisation leaves the instance with dt = 0);
* an independent small-perturbation model built here from the non-dimensional derivatives
  of Tables 1-2 (stability axes about the hand-solved trim, the same reading of Appendix A
  as the model: ``u/V`` = cos(alpha)cos(beta), induced drag with e = 0.85, the model's thrust
  law); ``thesis_thrust=True`` uses the thesis's CTx, CTxu and CDu, CLu, Cmu as speed
  derivatives instead (how Appendix B's Table 8 reads them);
* the thesis's Appendix B: Table 9 (longitudinal eigenvalues) and the printed lateral A
  matrix (with its Y_beta sign as printed, and corrected).
"""
from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

import jsbsim
import numpy as np

from harness.jsbsim.airframe import DEFAULT_ALT_MSL_M, FT_M, new_fdm, trim_level
from harness.jsbsim.validation import appendix_a as ref
from harness.jsbsim.validation.trim import (PITCH_SPEED_M_S, THRUST_STATIC_N, hand_trim,
                                     isa_density_kg_m3, normal_gravity_m_s2)

MODE_NAMES = ("short period", "phugoid", "roll", "Dutch roll", "spiral")
LON_STATES = ("Vt", "Alpha", "Theta", "Q")
LAT_STATES = ("Beta", "Phi", "P", "R")
MODES_TAS_M_S = 35.0


@dataclass(frozen=True, slots=True)
class Mode:
    """One mode: eigenvalue (1/s; the one with Im >= 0 for a pair), natural frequency rad/s,
    damping ratio, and time constant s (-1/Re, inf for Re = 0; negative if unstable)."""

    name: str
    eigenvalue: complex
    wn_rad_s: float
    zeta: float
    time_constant_s: float


def _mode(name: str, lam: complex) -> Mode:
    lam = complex(lam)
    if lam.imag < 0:
        lam = lam.conjugate()
    wn = abs(lam)
    zeta = -lam.real / wn if wn > 0 else float("nan")
    tau = -1.0 / lam.real if lam.real != 0 else float("inf")
    return Mode(name, lam, wn, zeta, tau)


def classify(lon_eigs, lat_eigs) -> dict[str, Mode]:
    """Name the eigenvalues: longitudinal pairs by frequency (short period, phugoid);
    lateral: the complex pair is the Dutch roll, the fastest real root the roll subsidence,
    the real root nearest zero the spiral."""
    lon = sorted((complex(e) for e in lon_eigs if complex(e).imag >= 0), key=abs)
    if len(lon) != 2 or any(abs(e.imag) < 1e-9 for e in lon):
        raise ValueError(f"expected two oscillatory longitudinal pairs, got {list(lon_eigs)}")
    lat = [complex(e) for e in lat_eigs]
    pairs = [e for e in lat if e.imag > 1e-9]
    reals = sorted((e for e in lat if abs(e.imag) <= 1e-9), key=lambda e: e.real)
    if len(pairs) != 1 or len(reals) != 2:
        raise ValueError(f"expected one lateral pair and two real roots, got {lat}")
    return {"short period": _mode("short period", lon[1]),
            "phugoid": _mode("phugoid", lon[0]),
            "roll": _mode("roll", reals[0]),
            "Dutch roll": _mode("Dutch roll", pairs[0]),
            "spiral": _mode("spiral", reals[1])}


def jsbsim_state_space(tas_m_s: float = MODES_TAS_M_S, alt_msl_m: float = DEFAULT_ALT_MSL_M,
                       dt_s: float = 0.005, aircraft_dir=None):
    """FGLinearization about the full trim on a fresh, throw-away instance.

    Returns (A, state names, TrimResult). JSBSim's units: Vt ft/s, angles rad, Alt ft.
    """
    fdm = new_fdm(dt_s, aircraft_dir)
    trim = trim_level(fdm, tas_m_s, alt_msl_m)
    lin = jsbsim.FGLinearization(fdm)
    a, _b, _c, _d = lin.state_space
    return np.array(a), tuple(lin.x_names), trim


def jsbsim_modes(tas_m_s: float = MODES_TAS_M_S, alt_msl_m: float = DEFAULT_ALT_MSL_M,
                 aircraft_dir=None):
    """Modes of JSBSim's linearisation: eigenvalues of its longitudinal (Vt, alpha, theta, q)
    and lateral (beta, phi, p, r) blocks. Also returns the largest coupling entry between
    the blocks, scaled to 1/s, to show the split is sound."""
    a, names, _trim = jsbsim_state_space(tas_m_s, alt_msl_m, aircraft_dir=aircraft_dir)
    lon = [names.index(n) for n in LON_STATES]
    lat = [names.index(n) for n in LAT_STATES]
    a_lon, a_lat = a[np.ix_(lon, lon)], a[np.ix_(lat, lat)]
    coupling = max(np.abs(a[np.ix_(lon, lat)]).max(), np.abs(a[np.ix_(lat, lon)]).max())
    return classify(np.linalg.eigvals(a_lon), np.linalg.eigvals(a_lat)), coupling


def derivative_model(tas_m_s: float = MODES_TAS_M_S, alt_msl_m: float = DEFAULT_ALT_MSL_M,
                     thesis_thrust: bool = False, z_alphadot_implicit: bool = True):
    """Independent linear model from Tables 1-2 about the hand-solved level trim.

    Returns (A_lon over [u m/s, alpha, q, theta], A_lat over [beta, p, r, phi]).
    ``z_alphadot_implicit=False`` drops Z_alphadot from the (m V - Z_alphadot) factor of the
    alpha equation, which is what JSBSim's FGLinearization effectively does (see
    :data:`ALPHADOT_NOTE`).
    """
    lo, la = ref.LONGITUDINAL, ref.LATERAL
    trim = hand_trim(tas_m_s, alt_msl_m)
    v, a0, de0 = tas_m_s, trim.alpha_rad, trim.elevator_rad
    m, g = ref.MASS_KG, normal_gravity_m_s2(33.6, alt_msl_m)
    qs = 0.5 * isa_density_kg_m3(alt_msl_m) * v ** 2 * ref.S_M2
    qsc, qsb = qs * ref.CBAR_M, qs * ref.B_M
    c2v, b2v = ref.CBAR_M / (2 * v), ref.B_M / (2 * v)
    k_ind = 1.0 / (math.pi * ref.OSWALD_E * ref.ASPECT_RATIO)

    cl = lo["CL0"] + lo["CLalpha"] * a0 + lo["CLu"] * math.cos(a0) + lo["CLde"] * de0
    cd = (lo["CD0"] + lo["CDalpha"] * a0 + lo["CDu"] * math.cos(a0) + lo["CDde"] * de0
          + k_ind * cl ** 2)
    # d(u/V)/d(alpha) = -sin(alpha0) under the literal reading
    cl_a = lo["CLalpha"] - lo["CLu"] * math.sin(a0)
    cd_a = lo["CDalpha"] - lo["CDu"] * math.sin(a0) + 2 * k_ind * cl * cl_a
    cm_a = lo["Cmalpha"] - lo["Cmu"] * math.sin(a0) + lo["CmTalpha"]
    if thesis_thrust:
        # Table 8: X_Tu = qS (CTxu + 2 CTx)/(m U); CDu, CLu, Cmu as d()/d(u/U1)
        t_v = qs * (lo["CTxu"] + 2 * lo["CTx"]) / v
        cd_u, cl_u, cm_u = lo["CDu"], lo["CLu"], lo["Cmu"]
    else:
        t_v = -trim.throttle_norm * THRUST_STATIC_N / PITCH_SPEED_M_S
        cd_u = cl_u = cm_u = 0.0
    x_u = t_v * math.cos(a0) - qs * (2 * cd + cd_u) / v
    z_u = -t_v * math.sin(a0) - qs * (2 * cl + cl_u) / v
    m_u = qsc * cm_u / v
    x_a, z_a, m_a = qs * (cl - cd_a), -qs * (cl_a + cd), qsc * cm_a
    x_q = -qs * 2 * k_ind * cl * lo["CLq"] * c2v
    z_q = -qs * lo["CLq"] * c2v
    m_q = qsc * lo["Cmq"] * c2v
    x_ad = -qs * 2 * k_ind * cl * lo["CLalphadot"] * c2v
    z_ad = -qs * lo["CLalphadot"] * c2v
    m_ad = qsc * lo["Cmalphadot"] * c2v
    z_ad_lhs = z_ad if z_alphadot_implicit else 0.0
    e_lon = np.array([[m, -x_ad, 0, 0], [0, m * v - z_ad_lhs, 0, 0], [0, -m_ad, ref.IYY_KG_M2, 0],
                      [0, 0, 0, 1]])
    a_lon = np.array([[x_u, x_a, x_q, -m * g], [z_u, z_a, z_q + m * v, 0.0],
                      [m_u, m_a, m_q, 0.0], [0.0, 0.0, 1.0, 0.0]])

    y_b, y_p, y_r = qs * (la["CYbeta"] - cd), qs * la["CYp"] * b2v, qs * la["CYr"] * b2v
    l_b, l_p, l_r = qsb * la["Clbeta"], qsb * la["Clp"] * b2v, qsb * la["Clr"] * b2v
    n_b = qsb * (la["Cnbeta"] + la["CnTbeta"])
    n_p, n_r = qsb * la["Cnp"] * b2v, qsb * la["Cnr"] * b2v
    e_lat = np.diag([m * v, ref.IXX_KG_M2, ref.IZZ_KG_M2, 1.0])
    a_lat = np.array([[y_b, y_p, y_r - m * v, m * g * math.cos(a0)],
                      [l_b, l_p, l_r, 0.0], [n_b, n_p, n_r, 0.0],
                      [0.0, 1.0, math.tan(a0), 0.0]])
    return np.linalg.solve(e_lon, a_lon), np.linalg.solve(e_lat, a_lat)


def derivative_modes(tas_m_s: float = MODES_TAS_M_S, alt_msl_m: float = DEFAULT_ALT_MSL_M,
                     thesis_thrust: bool = False,
                     z_alphadot_implicit: bool = True) -> dict[str, Mode]:
    """Modes of :func:`derivative_model`."""
    a_lon, a_lat = derivative_model(tas_m_s, alt_msl_m, thesis_thrust, z_alphadot_implicit)
    return classify(np.linalg.eigvals(a_lon), np.linalg.eigvals(a_lat))


def thesis_modes(y_beta_sign_corrected: bool = False) -> dict[str, Mode]:
    """Appendix B: Table 9 (longitudinal) and the printed lateral A matrix.

    With ``y_beta_sign_corrected`` the beta-row entry Y_beta/U1 gets the sign of
    CY_beta = -0.2707 (Table 10 prints Y_beta = +354.8)."""
    a_lat = np.array(ref.THESIS_LATERAL_A)
    if y_beta_sign_corrected:
        a_lat[2, 2] = -a_lat[2, 2]
    lat = np.linalg.eigvals(a_lat)
    lon = [ref.THESIS_SHORT_PERIOD, ref.THESIS_SHORT_PERIOD.conjugate(), ref.THESIS_PHUGOID,
           ref.THESIS_PHUGOID.conjugate()]
    return classify(lon, lat)


def thesis_lateral_denominator_roots():
    """Roots of the printed phi/delta_a denominator (should equal the printed A's)."""
    return np.roots(ref.THESIS_LATERAL_DENOMINATOR)


#: docs/thesis-readings.md's expectation from the non-dimensional tables at 35 m/s, 500 m.
THESIS_MAP_EXPECTED = {"roll": "about -26 /s", "Dutch roll": "wn about 6.9 rad/s, zeta about 0.35",
                       "spiral": "about +0.006 /s",
                       "short period": "near Table 9 (-11.5 +/- 2.08i)",
                       "phugoid": "near Table 9 (-0.118 +/- 0.187i), thrust-model dependent"}


ALPHADOT_NOTE = (
    "JSBSim's linearisation has a short period about 1 % faster-decaying than the independent "
    "model. Dropping Z_alphadot from the (m V - Z_alphadot) factor of the independent model's "
    "alpha equation (Z_alphadot / m V = 2.3 % at 35 m/s) reproduces JSBSim's eigenvalues to "
    "0.01 %: JSBSim takes aero/alphadot-rad_sec from the previous frame's accelerations, which "
    "closes the lift/alpha-dot loop over time steps but not in FGLinearization's one-shot "
    "perturbations. The time-stepped model carries the full term as dt -> 0.")
