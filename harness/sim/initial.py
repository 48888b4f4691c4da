"""Where a run starts: the scenario's mission as the guidance library's :class:`Mission`, and
the initial pose (position, altitude, course) from the scenario's initial condition, which is
given relative to the first leg (or the loiter circle)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from guidance.geodesy import enu_to_geodetic
from guidance.path_manager import Mission, mission_from_local
from harness.config.scenario import Scenario, initial_course_error_rad


def build_mission(sc: Scenario) -> Mission:
    """The guidance library's Mission from the scenario's local-frame waypoints."""
    m = sc.mission
    kw: dict[str, Any] = {}
    if m.loiter is not None:
        lo = m.loiter
        kw["loiter"] = {"centre_ned_m": (lo.center_north_m, lo.center_east_m, lo.alt_msl_m),
                        "radius_m": lo.radius_m, "clockwise": lo.clockwise}
    if m.leg_switch_distance_m is not None:
        kw["switch_distance_m"] = m.leg_switch_distance_m
    if m.turn_radius_m is not None:
        kw["turn_radius_m"] = m.turn_radius_m
    if m.closed:
        kw["closed"] = True
    if m.continuous_course_error:
        kw["continuous_course_error"] = True
    if m.turn_lead_s:
        kw["turn_lead_s"] = m.turn_lead_s
    pts = [(w.north_m, w.east_m, w.alt_msl_m) for w in m.waypoints]
    try:
        return mission_from_local(m.origin_lat_deg, m.origin_lon_deg, 0.0, pts, **kw)
    except ValueError as exc:
        raise ValueError(f"{sc.source}: field 'mission': {exc}") from None


@dataclass(frozen=True)
class InitialPose:
    """Initial position and course in the local frame (from the scenario's relative IC)."""

    north_m: float
    east_m: float
    alt_msl_m: float
    lat_deg: float
    lon_deg: float
    course_rad: float
    chip_rad: float
    chie_rad: float


def initial_pose(sc: Scenario) -> InitialPose:
    """Place the aircraft ``ye_m`` to the right of the first leg (or the loiter circle),
    ``along_track_m`` along it, flying the course χp + χe(0)."""
    m, ic = sc.mission, sc.initial
    chie = initial_course_error_rad(sc)
    if len(m.waypoints) >= 2:
        a, b = m.waypoints[0], m.waypoints[1]
        dn, de = b.north_m - a.north_m, b.east_m - a.east_m
        length = math.hypot(dn, de)
        un, ue = dn / length, de / length
        # right of the path direction (un, ue) is (−ue, un)  (thesis Fig. 3.2: ye > 0 right)
        n = a.north_m + ic.along_track_m * un - ic.ye_m * ue
        e = a.east_m + ic.along_track_m * ue + ic.ye_m * un
        chip = math.atan2(ue, un)
        frac = ic.along_track_m / length
        path_alt = a.alt_msl_m + (b.alt_msl_m - a.alt_msl_m) * min(max(frac, 0.0), 1.0)
    else:
        lo = m.loiter
        sigma = 1.0 if lo.clockwise else -1.0
        # clockwise: ye = R − d (centre on the right); anticlockwise: ye = d − R
        d = lo.radius_m - sigma * ic.ye_m
        if d <= 0.0:
            raise ValueError(f"{sc.source}: field 'initial.ye_m': the start must be outside the "
                             f"loiter centre (|ye| < radius), got ye = {ic.ye_m} m")
        bearing = ic.along_track_m / lo.radius_m           # along the circle from north
        n = lo.center_north_m + d * math.cos(bearing)
        e = lo.center_east_m + d * math.sin(bearing)
        chip = bearing + sigma * math.pi / 2.0
        path_alt = lo.alt_msl_m
    alt = path_alt if ic.alt_msl_m is None else ic.alt_msl_m
    lat, lon, _ = enu_to_geodetic(e, n, 0.0, m.origin_lat_deg, m.origin_lon_deg, 0.0)
    return InitialPose(n, e, alt, lat, lon, math.remainder(chip + chie, 2 * math.pi),
                       chip, chie)
