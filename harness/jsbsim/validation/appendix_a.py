"""The thesis's numbers, typed here independently of the JSBSim XML.

Appendix A (Table 6.1, Tables 1-2, the HS-5645MG servo) and Appendix B (Tables 9-10, the
printed lateral A matrix) of the thesis. The validation compares the JSBSim model against
these, so a typing error in either place shows up as a failed check.
All values SI; aerodynamic derivatives per radian, rate derivatives against p b/2V, q c/2V.
"""
from __future__ import annotations

import math

# --- Table 6.1 and Appendix A geometry --------------------------------------------------------
MASS_KG = 11.0
IXX_KG_M2 = 1.36
IYY_KG_M2 = 2.848
IZZ_KG_M2 = 4.07
IXZ_KG_M2 = 0.0               # Appendix B: "cross inertial terms are 0"
S_M2 = 1.0126                 # Appendix A reference area (Table 6.1 lists 0.9439 m^2 wing area)
B_M = 2.4162                  # Appendix A span (Table 6.1 lists 2.235 m)
CBAR_M = 0.4408
ASPECT_RATIO = B_M ** 2 / S_M2
#: Oswald efficiency chosen for the induced-drag term CL^2/(pi e AR); the thesis gives none.
#: Table 1's CD_alpha equals the induced-drag slope 2 CL CL_alpha/(pi e AR) at the 35 m/s trim
#: lift coefficient (CL ~ 0.149) for e = 0.855; Raymer's straight-wing estimate
#: 1.78 (1 - 0.045 AR^0.68) - 0.64 gives 0.88 at AR = 5.77. We use e = 0.85.
OSWALD_E = 0.85

# --- Table 1 (longitudinal) and Table 2 (lateral-directional) ---------------------------------
LONGITUDINAL = {
    "CTxu": -0.1546, "CDu": 0.0011, "CDalpha": 0.0863,
    "CLu": 0.0017, "CLalpha": 4.5465, "CLalphadot": 1.8918,
    "CLq": 5.5046, "Cmu": 0.0002, "Cmalpha": -0.3937,
    "Cmalphadot": -4.3787, "CmTu": 0.0, "CmT": 0.0009,
    "Cmq": -16.1064, "CmTalpha": 0.0275, "CDde": 0.0,
    "CLde": 0.3792, "Cmde": -0.8778, "CL0": 0.1470,
    "CD0": 0.0422, "Cm0": 0.0001, "CTx": 0.0515,
}
LATERAL = {
    "CYbeta": -0.2707, "CYp": 0.0194, "CYr": 0.2531,
    "Clbeta": -0.0220, "Clp": -0.5858, "Clr": 0.0743,
    "Cnbeta": 0.1052, "Cnp": -0.0387, "Cnr": -0.2890,
    "CYda": 0.0, "CYdr": 0.2228, "Clda": 0.3707,
    "Cldr": 0.0219, "Cnda": -0.0088, "Cndr": -0.1003,
    "CnTbeta": -0.0045,
}

# --- HS-5645MG servo (Appendix A) -------------------------------------------------------------
SERVO_WN_RAD_S = 27.0                     # 729 = 27^2
SERVO_ZETA = 48.0 / (2.0 * 27.0)          # 48 = 2 zeta wn -> 0.889
SERVO_NUM = (729.0,)
SERVO_DEN = (1.0, 48.0, 729.0)
SERVO_DELAY_S = 0.023
SERVO_DEAD_ZONE_RAD = math.radians(0.1)   # +/-0.1 deg
SERVO_RATE_LIMIT_RAD_S = math.radians(500.0)
SERVO_SATURATION_RAD = math.radians(50.0)

# --- Appendix B: printed linear models and eigenvalues -----------------------------------------
#: Table 9, eigenvalues of theta/delta_e (longitudinal, ~35 m/s).
THESIS_SHORT_PERIOD = complex(-11.5, 2.08)
THESIS_PHUGOID = complex(-0.118, 0.187)
#: Printed lateral A matrix, x = [p, phi, beta, r] (Appendix B; Y_beta printed as +354.8).
THESIS_LATERAL_A = (
    (-25.6040, 0.0, -28.6271, 3.2475),
    (1.0, 0.0, 0.0, 0.0),
    (0.0011, 0.2718, 3.0069, -0.9852),
    (-0.6061, 0.0, 46.9502, -4.5259),
)
#: Denominator of the printed phi/delta_a transfer function.
THESIS_LATERAL_DENOMINATOR = (1.0, 27.12, 73.54, 854.8, -6.226)
