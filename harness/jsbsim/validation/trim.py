"""Check 2: JSBSim full trim at 25-40 m/s against the trim solved by hand from Tables 1-2.

The hand solution is straight, wings-level, unaccelerated flight in still air with the
Appendix A coefficient equations: lift + T sin(alpha) = W, T cos(alpha) = drag, Cm = 0,
with the 1976 standard atmosphere and WGS-84 normal gravity, independent of JSBSim.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.optimize import fsolve

from guidance.units import G0_M_S2

from harness.jsbsim.airframe import (DEFAULT_ALT_MSL_M, DEFAULT_LAT_DEG, TrimResult, new_fdm,
                              trim_level)
from harness.jsbsim.validation import appendix_a as ref

#: Thrust law of the model (aircraft/yak54/yak54.xml, README "Propulsion").
THRUST_STATIC_N = 150.0
PITCH_SPEED_M_S = 70.0
TRIM_SPEEDS_M_S = (25.0, 30.0, 35.0, 40.0)

#: docs/thesis-readings.md's reading of Tables 1-2 at 500 m (the thesis prints no trim table):
#: alpha, delta_e in deg, without the thrust pitching terms.
THESIS_MAP_TRIM_DEG = {25.0: (1.9, -0.8), 35.0: (0.0, 0.0)}


def isa_density_kg_m3(alt_m: float) -> float:
    """1976 standard atmosphere density below 11 km (geometric ~ geopotential here)."""
    r_earth = 6356766.0
    h = r_earth * alt_m / (r_earth + alt_m)          # geopotential altitude, m
    t = 288.15 - 0.0065 * h
    p = 101325.0 * (t / 288.15) ** (G0_M_S2 / (0.0065 * 287.05287))
    return p / (287.05287 * t)


def normal_gravity_m_s2(lat_deg: float, alt_m: float) -> float:
    """WGS-84 normal gravity (Somigliana) with the free-air gradient."""
    s2 = math.sin(math.radians(lat_deg)) ** 2
    g0 = 9.7803253359 * (1 + 0.00193185265241 * s2) / math.sqrt(1 - 0.00669437999013 * s2)
    return g0 - 3.086e-6 * alt_m


@dataclass(frozen=True, slots=True)
class HandTrim:
    """Level trim from Tables 1-2: angles rad, thrust N, throttle 0..1."""

    tas_m_s: float
    alpha_rad: float
    elevator_rad: float
    thrust_n: float
    throttle_norm: float


def hand_trim(tas_m_s: float, alt_msl_m: float = DEFAULT_ALT_MSL_M,
              lat_deg: float = DEFAULT_LAT_DEG, thrust_moments: bool = True) -> HandTrim:
    """Solve level trim from the Appendix A equations (Tables 1-2), independent of JSBSim.

    ``thrust_moments=False`` drops CmT and CmT_alpha (as docs/thesis-readings.md's numbers do).
    """
    lo = ref.LONGITUDINAL
    qs = 0.5 * isa_density_kg_m3(alt_msl_m) * tas_m_s ** 2 * ref.S_M2
    weight = ref.MASS_KG * normal_gravity_m_s2(lat_deg, alt_msl_m)
    k_ind = 1.0 / (math.pi * ref.OSWALD_E * ref.ASPECT_RATIO)
    cmt = (lo["CmT"], lo["CmTalpha"]) if thrust_moments else (0.0, 0.0)

    def residual(x):
        a, de, t = x
        u_v = math.cos(a)
        cl = lo["CL0"] + lo["CLalpha"] * a + lo["CLu"] * u_v + lo["CLde"] * de
        cd = lo["CD0"] + lo["CDalpha"] * a + lo["CDu"] * u_v + lo["CDde"] * de + k_ind * cl ** 2
        cm = (lo["Cm0"] + lo["Cmalpha"] * a + lo["Cmu"] * u_v + lo["Cmde"] * de
              + cmt[0] + cmt[1] * a)
        return (cl * qs + t * math.sin(a) - weight, t * math.cos(a) - cd * qs, cm)

    (a, de, t), info, ok, msg = fsolve(residual, (0.0, 0.0, 30.0), full_output=True,
                                       xtol=1e-13)
    if ok != 1:
        raise RuntimeError(f"hand trim at {tas_m_s} m/s did not converge: {msg}")
    throttle = t / (THRUST_STATIC_N * (1.0 - tas_m_s / PITCH_SPEED_M_S))
    return HandTrim(tas_m_s, a, de, t, throttle)


def trim_table(speeds=TRIM_SPEEDS_M_S, dt_s: float = 0.005,
               aircraft_dir=None) -> list[tuple[TrimResult, HandTrim]]:
    """JSBSim full trim (still air, 500 m MSL, heading north) next to the hand solution."""
    rows = []
    for v in speeds:
        rows.append((trim_level(new_fdm(dt_s, aircraft_dir), v, DEFAULT_ALT_MSL_M), hand_trim(v)))
    return rows
