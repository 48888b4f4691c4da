"""ArduPilot's L1 navigation controller (``AP_L1_Control``) as a baseline guidance law.

Written from the published algorithm (Park, Deyst & How, "A new nonlinear guidance logic for
trajectory tracking", AIAA GNC 2004; ArduPilot's L1 documentation), with ArduPilot's own
parameterisation, so that a law of the thesis can be compared with what a small autopilot
actually flies:

- ``NAVL1_PERIOD`` T (default 17 s) and ``NAVL1_DAMPING`` ζ (default 0.75) set the L1
  distance L1 = ζ T Vg / π and the gain K_L1 = 4 ζ²; the lateral acceleration is
  a = K_L1 Vg² / L1 · sin η. On a straight line and small errors this is
  ÿe + 2ζω ẏe + ω² ye = 0 with ω = 2π / T: the period and damping of the track response.
- Straight legs: η = η1 + η2 with η2 = −χe (velocity against the track) and
  η1 = asin(−ye / L1), |sin η1| ≤ √2/2 (ArduPilot limits the L1 point's angle to 45°); behind
  a ±135° arc about the leg's first waypoint and further than L1 from it, the vehicle points
  at the waypoint instead. |η| ≤ π/2.
- The cross-track integrator ``NAVL1_XTRACK_I`` k_i (default 0.02): while |η1| < 5°,
  i ← i + k_i η1 dt, |i| ≤ 0.1 rad, and η1 + i is flown. Its value is carried between calls
  in the parameter field ``xtrack_i_rad`` (the law itself stays a pure function):
  :func:`xtrack_memory` is the update the harness applies after each lateral step.
- Loiter circles (and the harness's turn arcs): ArduPilot's loiter mode. A capture law aims
  at the centre with the L1 law, a_cap = K_L1 Vg² / L1 · sin η_c; the circle law is the radial
  PD with centripetal feed-forward, a_circ = ±(Kx Δr + Kv ṙ + V_t² / max(R/2, R + Δr)) with
  Kx = ω², Kv = 2ζω; the capture law is flown only outside the circle and until the two
  demands cross (the seamless switch-over).

φ_ref = atan(a / g) (ArduPilot also multiplies by cos θ; the harness's level flight drops it),
then the roll limit. Not modelled: ArduPilot's indecision guard (it keeps the sign of η when
flying directly away from the target, |η| > 162°, which needs the previous step's η), the
minimum L1 distance on a short first leg, and the loiter radius's scaling with EAS/TAS and
with the bank limit (``NAVL1_LIM_BANK``, off by default).

Signs as every law in :mod:`guidance.laws`: ye > 0 right of the path, χe > 0 clockwise of it,
a > 0 and φ > 0 turn right.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ..messages import GuidanceCommand, MeasuredMotion, PathErrors
from ..units import DEG2RAD
from .lateral import VG_FLOOR_M_S
from .params import Checked, param

#: ArduPilot limits sin η1 (the L1 point's angle off the track) to this: 45°.
SIN_ETA1_MAX = math.sqrt(0.5)
#: The cross-track integrator runs only while |η1| is below this, rad (5°).
XTRACK_I_BAND_RAD = 5.0 * DEG2RAD
#: Clamp of the cross-track integrator, rad (ArduPilot: "an AHRS trim of 0.1 rad is the worst
#: case").
XTRACK_I_LIMIT_RAD = 0.1
#: Behind this cosine of the angle about the first waypoint (±135°) the law points at it.
BEHIND_COS = -math.sqrt(0.5)


@dataclass(frozen=True)
class ArduPilotL1Params(Checked):
    """ArduPilot's ``NAVL1_*`` parameters (defaults: ArduPilot's).

    Attributes
    ----------
    period_s : float
        ``NAVL1_PERIOD`` T, s: the period of the track response (17 s default; 20 s and less
        on small aircraft in practice). L1 = ζ T Vg / π.
    damping : float
        ``NAVL1_DAMPING`` ζ (0.75 default); K_L1 = 4 ζ².
    xtrack_i_gain : float
        ``NAVL1_XTRACK_I`` k_i, 1/s (0.02 default, ArduPilot's range 0–0.1); 0 disables.
    xtrack_i_rad : float
        The cross-track integrator's value, rad (0 at the start of a run; the harness carries
        it between steps with :func:`xtrack_memory`).
    phi_max_rad : float
        Roll limit, rad.
    """

    period_s: float = param(17.0, 1.0, 60.0, doc="NAVL1_PERIOD, s")
    damping: float = param(0.75, 0.6, 1.0, doc="NAVL1_DAMPING")
    xtrack_i_gain: float = param(0.02, 0.0, 0.1, doc="NAVL1_XTRACK_I, 1/s")
    xtrack_i_rad: float = param(0.0, -XTRACK_I_LIMIT_RAD, XTRACK_I_LIMIT_RAD,
                                doc="cross-track integrator state, rad")
    phi_max_rad: float = param(35 * DEG2RAD, 0.0, 80 * DEG2RAD, lo_open=True)


def l1_distance_m(p: ArduPilotL1Params, vg_m_s: float) -> float:
    """L1 = ζ T Vg / π, m (ArduPilot: 0.3183099 · damping · period · groundspeed)."""
    return p.damping * p.period_s * max(vg_m_s, VG_FLOOR_M_S) / math.pi


def _eta1(e: PathErrors, l1: float) -> float:
    """Angle of the L1 point off the track, rad: asin(−ye / L1), limited to ±45°."""
    s = max(-SIN_ETA1_MAX, min(SIN_ETA1_MAX, -e.ye_m / l1))
    return math.asin(s)


def _straight_eta(e: PathErrors, p: ArduPilotL1Params, l1: float) -> float:
    ye, chie = e.ye_m, e.chie_rad
    along = e.along_track_m
    if math.isfinite(along):
        dist = math.hypot(along, ye)
        if dist > l1 and along / max(dist, 1.0) < BEHIND_COS:
            # point at the leg's first waypoint: its bearing off the track is atan2(−ye, −along)
            eta = math.atan2(-ye, -along) - chie
            return math.atan2(math.sin(eta), math.cos(eta))
    eta = _eta1(e, l1) + p.xtrack_i_rad - chie
    return math.atan2(math.sin(eta), math.cos(eta))


def _loiter_accel(e: PathErrors, vg: float, p: ArduPilotL1Params, l1: float) -> float:
    """ArduPilot's loiter: capture (L1 on the centre) or circle (radial PD + centripetal)."""
    sigma = 1.0 if e.chipdot_rad_s >= 0.0 else -1.0   # loiter direction, +1 clockwise
    r = e.radius_m
    dr = -sigma * e.ye_m                              # distance from the centre − R, m
    s, c = math.sin(e.chie_rad), math.cos(e.chie_rad)
    v_across = sigma * vg * c                         # velocity across the radius, m/s
    v_in = sigma * vg * s                             # velocity towards the centre, m/s
    omega = 2.0 * math.pi / p.period_s
    kx, kv = omega * omega, 2.0 * p.damping * omega
    k_l1 = 4.0 * p.damping * p.damping
    eta_c = max(-math.pi / 2, min(math.pi / 2, math.atan2(v_across, v_in)))
    a_cap = k_l1 * vg * vg / l1 * math.sin(eta_c)
    a_pd = dr * kx - v_in * kv                        # radial error and outward velocity
    v_tangent = v_across * sigma
    if v_in < 0.0 and v_tangent < 0.0:                # flying the wrong way: never turn away
        a_pd = max(a_pd, 0.0)
    a_ctr = v_tangent * v_tangent / max(0.5 * r, r + dr)
    a_circ = sigma * (a_pd + a_ctr)
    if dr > 0.0 and sigma * a_cap < sigma * a_circ:
        return a_cap
    return a_circ


def ardupilot_l1(e: PathErrors, m: MeasuredMotion, p: ArduPilotL1Params) -> GuidanceCommand:
    """ArduPilot's L1 law: a = K_L1 Vg²/L1 sin η (straight) or its loiter law, φ = atan(a/g)."""
    vg = max(m.vg_m_s, VG_FLOOR_M_S)
    l1 = l1_distance_m(p, vg)
    if e.leg_kind != "straight" and math.isfinite(e.radius_m) and e.radius_m > 0.0:
        a = _loiter_accel(e, vg, p, l1)
    else:
        eta = max(-math.pi / 2, min(math.pi / 2, _straight_eta(e, p, l1)))
        a = 4.0 * p.damping * p.damping * vg * vg / l1 * math.sin(eta)
    phi = math.atan(a / m.g_m_s2)
    return GuidanceCommand(phi_ref_rad=max(-p.phi_max_rad, min(p.phi_max_rad, phi)))


def xtrack_memory(e: PathErrors, m: MeasuredMotion, p: ArduPilotL1Params,
                  dt_s: float) -> ArduPilotL1Params:
    """The parameter set for the next step: the cross-track integrator advanced by ``dt_s``.

    ArduPilot: on straight legs, while |η1| < 5°, i ← clamp(i + k_i η1 dt, ±0.1 rad); a zero
    gain holds i at 0. Loiters leave it unchanged (ArduPilot's loiter does not use it).
    """
    if p.xtrack_i_gain <= 0.0:
        return p if p.xtrack_i_rad == 0.0 else dataclasses.replace(p, xtrack_i_rad=0.0)
    if e.leg_kind != "straight" or not (dt_s > 0.0):
        return p
    eta1 = _eta1(e, l1_distance_m(p, m.vg_m_s))
    if abs(eta1) >= XTRACK_I_BAND_RAD:
        return p
    i = p.xtrack_i_rad + eta1 * p.xtrack_i_gain * dt_s
    i = max(-XTRACK_I_LIMIT_RAD, min(XTRACK_I_LIMIT_RAD, i))
    return dataclasses.replace(p, xtrack_i_rad=i)
