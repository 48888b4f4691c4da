"""Typed messages that cross the guidance boundary (one message type per signal).

All quantities are SI; angles in radians. Sign conventions follow the thesis, Figures 3.2,
3.3 and 3.7: see each field.
"""
from __future__ import annotations

import math
from .message import message
from .units import G0_M_S2

NAN = math.nan


@message
class PathErrors:
    """Output of the path manager at every guidance step.

    Attributes
    ----------
    ye_m : float
        Cross-track error, m. Positive when the vehicle is to the right of the path
        (looking along the path direction), as in Fig. 3.2 / 3.3.
    chie_rad : float
        Course error (intercept course) χe = χ − χp, rad, wrapped to (−π, π]; continuous
        (unwrapped from the previous step, so beyond ±π after a loop) when the mission sets
        ``continuous_course_error`` (section 4.2.2).
    chip_rad : float
        Desired course χp, rad, clockwise from true north.
    chipdot_rad_s : float
        Rate of the desired course χ̇p, rad/s: 0 on straight legs, ±Vg/R on arcs and circles
        (positive for a clockwise, i.e. right-hand, circle). With the mission's turn
        anticipation (``Mission.turn_lead_s`` > 0) it is the next segment's once the end of
        the active one is less than Vg · lead away.
        The cross-track error y_e of a circle is measured from the circle's nearest point.
    ze_m : float
        Vertical error, m, positive when the vehicle is below the path (chapter 3.3 / 3.4).
    gammae_rad : float
        Flight-path-angle error γe = γ − γp, rad.
    gammap_rad : float
        Desired flight-path angle γp, rad, positive climbing.
    gammapdot_rad_s : float
        Rate of the desired flight-path angle, rad/s.
    leg_index : int
        Index of the active segment in ``PathManager.segments`` (straight legs, turn arcs
        and the loiter circle in flying order; without arcs, leg i joins waypoints i, i+1).
    leg_kind : str
        ``"straight"``, ``"turn"`` or ``"loiter"``.
    radius_m : float
        Radius of the active arc/circle, m; NaN on straight legs.
    distance_to_go_m : float
        Along-path distance to the end of the active leg, m; NaN on a loiter circle.
    leg_switched : bool
        True on the step where the active leg changed.
    mission_complete : bool
        True once the last waypoint has been achieved.
    he_m : float
        Vertical error h − h_ref, m, positive when the vehicle is ABOVE the path (Fig. 3.7:
        h_e and z_e have opposite signs; on a path of slope γp, z_e = −h_e cos γp).
    along_track_m : float
        Distance covered along the active straight leg from its first waypoint, m (negative
        before the waypoint), or along the active arc from its start; NaN on a loiter circle.
    waypoint_achieved : bool
        True on the step where a waypoint was achieved (section 2.2.5: distance covered
        exceeds the leg length on a straight waypoint, bisector crossed on a turning one).

    Notes
    -----
    Sign conventions (thesis Figs. 3.2, 3.3, 3.7), which every law in :mod:`guidance.laws`
    uses: y_e > 0 right of the path so that ẏe = Vg sin χe (3.15); χe > 0 when the course is
    clockwise of the path; z_e > 0 below the path so that że = −Vg sin γe (3.22). On a
    clockwise circle the centre is on the right, so y_e = R − d (d = distance from the
    centre, positive inside, as y0 = R − r0 of section 5.4.1.2) and χ̇p = +Vg/R; on an
    anticlockwise circle y_e = d − R and χ̇p = −Vg/R.
    """

    ye_m: float
    chie_rad: float
    chip_rad: float
    chipdot_rad_s: float = 0.0
    ze_m: float = 0.0
    gammae_rad: float = 0.0
    gammap_rad: float = 0.0
    gammapdot_rad_s: float = 0.0
    leg_index: int = 0
    leg_kind: str = "straight"
    radius_m: float = NAN
    distance_to_go_m: float = NAN
    leg_switched: bool = False
    mission_complete: bool = False
    he_m: float = NAN
    along_track_m: float = NAN
    waypoint_achieved: bool = False


@message
class MeasuredMotion:
    """What the guidance law measures of the vehicle's motion (from the navigation solution).

    Attributes
    ----------
    vg_m_s : float
        Ground speed, m/s.
    chi_rad : float
        Course over ground, rad, clockwise from north.
    gamma_rad : float
        Flight-path angle over ground, rad, positive climbing.
    va_m_s : float
        True airspeed, m/s (used by the wind term Γ of (6.6) and by L = CLα α q̄ S, section 7.5).
    rho_kg_m3 : float
        Air density, kg/m³.
    wind_n_m_s, wind_e_m_s : float
        Wind estimate, m/s, towards north / east (0 when the law is given no wind estimate).
    g_m_s2 : float
        Gravity the law assumes, m/s² (ĝ in the thesis).
    """

    vg_m_s: float
    chi_rad: float = 0.0
    gamma_rad: float = 0.0
    va_m_s: float = NAN
    rho_kg_m3: float = 1.1673  # ISA at 500 m
    wind_n_m_s: float = 0.0
    wind_e_m_s: float = 0.0
    g_m_s2: float = G0_M_S2


@message
class GuidanceCommand:
    """Output of a guidance law.

    Fields a law does not produce are NaN; the harness then keeps its own reference for that
    axis (e.g. an altitude-hold loop gives θ_ref when a lateral-only law is flown). A law that
    commands the lateral axis must give ``phi_ref_rad``: a NaN there stops the run as an
    error naming the law (``harness.sim.runner.LawOutputError``), since no reference can
    stand in for the law being judged.

    Attributes
    ----------
    phi_ref_rad : float
        Roll-angle reference, rad, positive right wing down; already within the law's limit.
    theta_ref_rad : float
        Pitch-angle reference, rad (θ = α + γ, section 7.5), NaN if the law does not give one.
    lift_req_n : float
        Required lift, N (3-D law (7.5)), NaN otherwise.
    load_factor_req : float
        Required load factor n = L / (m g), NaN otherwise.
    nz_ref_g : float
        Load factor the law asks the inner loops to track, g, along −z body (positive: lift
        up; 1 in level flight): n = L_req / (m g) of (5.5) and (7.5), the body normal
        specific force to within cos α. NaN for laws that give no load factor (the harness
        then flies ``theta_ref_rad`` or its own altitude hold).
    s1 : float
        Lateral sliding variable at this step (NaN for laws without one).
    s2 : float
        Vertical sliding variable at this step (NaN for laws without one).
    """

    phi_ref_rad: float = NAN
    theta_ref_rad: float = NAN
    lift_req_n: float = NAN
    load_factor_req: float = NAN
    nz_ref_g: float = NAN
    s1: float = NAN
    s2: float = NAN
