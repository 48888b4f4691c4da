"""Every physical constant and unit factor of the project, once, with its source.

Both packages import from here (``guidance`` has no dependency on ``harness``, so the module
lives in ``guidance``). Names say the direction of the conversion: multiply degrees by
:data:`DEG2RAD` to get radians, feet by :data:`FT_M` to get metres. Nothing else in the code
base writes ``math.pi / 180``, ``0.3048`` or ``9.80665`` (``tests/test_boundaries.py``).
"""
from __future__ import annotations

import math

# --- angles -----------------------------------------------------------------------------------
#: Radians per degree.
DEG2RAD = math.pi / 180.0
#: Degrees per radian.
RAD2DEG = 180.0 / math.pi

# --- gravity ----------------------------------------------------------------------------------
#: Standard gravity, m/s² (3rd CGPM, 1901; exact by definition).
G0_M_S2 = 9.80665

# --- US customary units (JSBSim's internal units) ---------------------------------------------
#: Metres per international foot (exact, 1959 agreement).
FT_M = 0.3048
#: Metres per inch (exact).
IN_M = 0.0254
#: Kilograms per pound-mass (exact, 1959 agreement).
LB_KG = 0.45359237
#: Newtons per pound-force (exact: LB_KG × G0_M_S2).
LBF_N = 4.4482216152605
#: Pa per lbf/ft², to the 8 significant digits the JSBSim adapter has always used
#: (LBF_N / FT_M² = 47.88025898…; the difference is 4e-10 relative).
PSF_PA = 47.880259
#: kg/m³ per slug/ft³, 9 significant digits (exact value 515.3788184…).
SLUG_FT3_KG_M3 = 515.378818

# --- WGS-84 (NIMA TR8350.2) -------------------------------------------------------------------
#: Semi-major axis a, m.
WGS84_A_M = 6378137.0
#: Flattening f.
WGS84_F = 1.0 / 298.257223563
#: Semi-minor axis b = a (1 − f), m.
WGS84_B_M = WGS84_A_M * (1.0 - WGS84_F)
#: First eccentricity squared e² = f (2 − f) (thesis, after (2.3)).
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)


def wrap_pi(angle_rad: float) -> float:
    """An angle wrapped to (−π, π], rad (``math.remainder`` is exact; −π maps to +π)."""
    w = math.remainder(angle_rad, 2.0 * math.pi)
    return math.pi if w == -math.pi else w


def wrap_2pi(angle_rad: float) -> float:
    """An angle wrapped to [0, 2π), rad (headings and courses clockwise from north)."""
    w = angle_rad % (2.0 * math.pi)
    return 0.0 if w == 2.0 * math.pi else w
