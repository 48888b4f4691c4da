"""Tables 4.1 and 4.2 of the thesis as functions (linear sliding surface, section 4.2), and
the YAK-54 airframe constants the thesis designed with."""
from __future__ import annotations

import math

#: The YAK-54's airframe constants as the thesis designed the vertical laws with them: take-off
#: mass (Table 6.1), S_ref, CLα, CL0 (Appendix A, Table 1). A design input for the guidance
#: package's own tools and tests; a flight takes them from the aircraft model it loads.
YAK54_AIRFRAME = {"mass_kg": 11.0, "s_ref_m2": 1.0126, "cl_alpha_per_rad": 4.5465, "cl0": 0.1470}

#: Thesis Table 4.1: λ1 → half-width of the region of applicability, km.
TABLE_4_1 = {0.0002: 7.854, 0.0004: 3.927, 0.0007: 2.243, 0.001: 1.571}
#: Thesis Table 4.2: φreq in deg, rows χe = kπ/12 (k = 1..6), columns λ1 = 0.001..0.004.
TABLE_4_2_LAMBDAS = (0.001, 0.002, 0.003, 0.004)
TABLE_4_2_CHIE = tuple(k * math.pi / 12 for k in range(1, 7))
TABLE_4_2 = (
    (-3.7750, -7.5175, -11.1966, -14.7847),
    (-7.2641, -14.3019, -20.9268, -27.0155),
    (-10.2187, -19.8257, -28.4043, -35.7938),
    (-12.4500, -23.8242, -33.5179, -41.4482),
    (-13.8336, -26.2199, -36.4547, -44.5666),
    (-14.3019, -27.0155, -37.4087, -45.5597),
)


def region_of_applicability_km(lam_per_m: float) -> float:
    """Half-width π/(2 λ1) of the region |λ1 y_e| ≤ π/2 where the linear surface is stable
    and flies towards WP[i+1] (section 4.2.2, Table 4.1), km."""
    if not lam_per_m > 0:
        raise ValueError(f"lam_per_m must be positive, got {lam_per_m!r}")
    return math.pi / (2 * lam_per_m) / 1000.0


def table_4_1(lams=tuple(TABLE_4_1)) -> dict:
    """Our Table 4.1: λ1 → region half-width, km."""
    return {lam: region_of_applicability_km(lam) for lam in lams}


def phi_req_equivalent_deg(lam_per_m: float, chie_rad: float, v_m_s: float = 50.0,
                           g_m_s2: float = 9.8065) -> float:
    """Equivalent-control roll of (4.3) on a straight path: φ = atan(−λ1 V²/g sin χe), deg
    (Table 4.2 uses V = 50 m/s, g = 9.8065 m/s²)."""
    return math.degrees(math.atan(-lam_per_m * v_m_s ** 2 / g_m_s2 * math.sin(chie_rad)))


def table_4_2(lams=TABLE_4_2_LAMBDAS, chies=TABLE_4_2_CHIE, **kw) -> list[list[float]]:
    """Our Table 4.2: rows χe, columns λ1, φreq in deg."""
    return [[phi_req_equivalent_deg(lam, x, **kw) for lam in lams] for x in chies]
