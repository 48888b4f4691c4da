"""The flight envelope the airframe model is trimmed and validated in: one range for the
scenario schema and for :func:`harness.jsbsim.airframe.trim_level`.

No JSBSim import here, so the scenario schema can use the ranges without loading JSBSim.
"""
from __future__ import annotations

from guidance.units import DEG2RAD

#: True airspeeds for which the model is validated and trimmed, m/s (Appendix A data; the
#: thesis flew 30-40 m/s; docs/validation/report.md trims 25-40 m/s).
TAS_RANGE_M_S = (20.0, 45.0)
#: Largest |flight-path angle| through the air that trim is asked for, rad (15 deg).
GAMMA_TRIM_MAX_RAD = 15.0 * DEG2RAD
#: Altitudes the model is trimmed at, m MSL (the standard atmosphere below 10 km; a scaled
#: aerobatic model flies a few hundred metres up).
ALT_RANGE_M = (-100.0, 10000.0)
