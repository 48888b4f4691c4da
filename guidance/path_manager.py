"""Path manager: missions of 3-D waypoints, straight legs, turn arcs and loiter circles.

Thesis section 2.2.4-2.2.5 (the geometry), chapter 3 (the errors and their signs) and
section 6.4.1.3 (leg switching by distance to go). The geometry is done on the WGS-84
ellipsoid with :mod:`guidance.geodesy`:

* straight legs in ECEF, on the plane through WP[i], WP[i+1] and the earth's centre
  (distance covered, cross-track ``−r_M · r̂_N``, desired course, waypoint achieved);
* turns and loiter circles in the tangent (ENU) frame at the turning waypoint or the circle
  centre (turn centre, turn start/stop, turn cross-track, course). The thesis's (2.3)-(2.4)
  are the first-order form of this tangent frame; the exact frame is used here.

Heights are linear in the distance covered between consecutive waypoints; the vertical
errors h_e, z_e and the flight-path angle error follow Fig. 3.7 (see
:class:`guidance.messages.PathErrors` for every sign).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from . import geodesy as geo
from .messages import MeasuredMotion, PathErrors

NAN = math.nan
#: Turn angle (heading change) above which a waypoint is a turning waypoint (section 2.2.5).
TURN_ANGLE_MIN_RAD = math.radians(5.0)
#: Largest turn anticipation accepted, s (``Mission.turn_lead_s``): past any roll loop's lag.
MAX_TURN_LEAD_S = 5.0


@dataclass(frozen=True, slots=True)
class Waypoint:
    """A mission waypoint: geodetic latitude/longitude (WGS-84), deg, and altitude, m."""

    lat_deg: float
    lon_deg: float
    alt_msl_m: float

    def __post_init__(self):
        geo.check_lat_lon(self.lat_deg, self.lon_deg, "Waypoint")
        if not math.isfinite(self.alt_msl_m):
            raise ValueError(f"Waypoint: alt_msl_m must be finite, got {self.alt_msl_m!r}")


@dataclass(frozen=True, slots=True)
class Loiter:
    """A loiter circle: centre (its altitude is the loiter altitude), radius, m, direction.

    ``clockwise=True`` is a right-hand circle seen from above (course increasing).
    """

    centre: Waypoint
    radius_m: float
    clockwise: bool = True

    def __post_init__(self):
        if not isinstance(self.centre, Waypoint):
            raise ValueError(f"Loiter: centre must be a Waypoint, got {type(self.centre).__name__}")
        if not (math.isfinite(self.radius_m) and self.radius_m > 0.0):
            raise ValueError(f"Loiter: radius_m must be a positive number, got {self.radius_m!r}")
        if not isinstance(self.clockwise, bool):
            raise ValueError(f"Loiter: clockwise must be a bool, got {self.clockwise!r}")


@dataclass(frozen=True, slots=True)
class Mission:
    """A mission: waypoints joined by straight legs, optional arcs, optional loiter.

    Attributes
    ----------
    waypoints : tuple of Waypoint
        Flown in order. May be empty when the mission is only a loiter circle.
    loiter : Loiter or None
        Circle flown after the last waypoint (or from the start if there are no waypoints).
    turn_radius_m : float
        Radius of the arcs inserted at turning waypoints (turn angle > 5°, section 2.2.5.2).
        NaN: no arcs; the leg shifts when the distance to go drops below
        ``switch_distance_m`` (section 6.4.1.3).
    switch_distance_m : float
        Leg-shift distance, m (300 m in section 6.4.1.3). Used only without arcs.
    closed : bool
        Closed pattern: after the last waypoint go back to the first, forever.
    continuous_course_error : bool
        Report χe = χ − χp continuous (unwrapped) instead of wrapped to (−π, π]. Default
        False. Section 4.2.2's simulation integrated χ, so its χe is continuous: the
        −1500 m run reaches the linear surface at χe ≈ 209° and then slides unstably
        ((4.5): λ |ye| > π), which a wrapped χe (209° read as −151°, s1 jumping by −2π)
        hides. When set, each update unwraps χe from the previous update's value,
        χe(k) = χe(k−1) + wrap(χ(k) − χp(k) − χe(k−1)), so the sign convention is the
        usual one (positive clockwise of the path) and every full clockwise (right-hand)
        loop adds +2π, every anticlockwise one −2π. The first update, and the update on
        which the active segment changes, start again from the wrapped value (a new
        leg's course error is measured afresh). Needs updates less than π of χe apart,
        which any guidance rate gives (a 35° bank turns 0.2 rad/s at 35 m/s).
    turn_lead_s : float
        Turn anticipation of the course-rate feed-forward, s. Default 0 (the thesis: χ̇p is
        the active segment's). When > 0, ``PathErrors.chipdot_rad_s`` is the *next*
        segment's χ̇p once the along-path distance to the end of the active one is below
        Vg · ``turn_lead_s``: the law's feed-forward starts rolling into an arc (and out of
        it) that long before the arc starts (ends), so that the roll loop's lag does not
        leave a course error that the slow sliding dynamics near the path take out over tens
        of seconds. Only the feed-forward is previewed; ye, χe, χp, the heights and the leg
        switching stay those of the active segment. At most 5 s.
    """

    waypoints: tuple[Waypoint, ...] = ()
    loiter: Loiter | None = None
    turn_radius_m: float = NAN
    switch_distance_m: float = 300.0
    closed: bool = False
    continuous_course_error: bool = False
    turn_lead_s: float = 0.0

    def __post_init__(self):
        wps = tuple(self.waypoints)
        object.__setattr__(self, "waypoints", wps)
        for i, w in enumerate(wps):
            if not isinstance(w, Waypoint):
                raise ValueError(f"Mission: waypoints[{i}] must be a Waypoint, got {type(w).__name__}")
        if self.loiter is not None and not isinstance(self.loiter, Loiter):
            raise ValueError("Mission: loiter must be a Loiter or None")
        if len(wps) == 1 or (len(wps) == 0 and self.loiter is None):
            raise ValueError("Mission: give at least two waypoints, or a loiter circle")
        if self.closed and len(wps) < 3:
            raise ValueError("Mission: a closed pattern needs at least three waypoints")
        if self.closed and self.loiter is not None:
            raise ValueError("Mission: a closed pattern never ends, so it cannot have a loiter")
        if not (math.isnan(self.turn_radius_m) or self.turn_radius_m > 0.0):
            raise ValueError(f"Mission: turn_radius_m must be NaN (no arcs) or > 0, got {self.turn_radius_m!r}")
        if not (math.isfinite(self.switch_distance_m) and self.switch_distance_m >= 0.0):
            raise ValueError(f"Mission: switch_distance_m must be >= 0, got {self.switch_distance_m!r}")
        if not isinstance(self.continuous_course_error, bool):
            raise ValueError("Mission: continuous_course_error must be a bool, got "
                             f"{self.continuous_course_error!r}")
        lead = self.turn_lead_s
        if isinstance(lead, bool) or not (isinstance(lead, (int, float))
                                          and 0.0 <= lead <= MAX_TURN_LEAD_S):
            raise ValueError(f"Mission: turn_lead_s must be within [0, {MAX_TURN_LEAD_S:g}] s, "
                             f"got {lead!r}")


def mission_from_local(origin_lat_deg: float, origin_lon_deg: float, origin_alt_msl_m: float,
                       points_ned_m, **kw) -> Mission:
    """Build a Mission from points given in the tangent plane at an origin.

    Parameters
    ----------
    origin_lat_deg, origin_lon_deg, origin_alt_msl_m : float
        Origin of the local north-east tangent plane (the frame of ``Truth.north_m``).
    points_ned_m : iterable of (north_m, east_m, alt_msl_m)
        Horizontal position in the tangent plane at the origin's altitude, m, and the
        waypoint altitude, m. The horizontal point is converted exactly (WGS-84) and then
        given ``alt_msl_m``.
    **kw
        Passed to :class:`Mission` (``loiter``, ``turn_radius_m``, ``switch_distance_m``,
        ``closed``, ``continuous_course_error``). A ``loiter`` may be given as a Loiter, or as a dict
        ``{"centre_ned_m": (n, e, alt), "radius_m": R, "clockwise": bool}``.
    """
    geo.check_lat_lon(origin_lat_deg, origin_lon_deg, "mission_from_local origin")

    def convert(p, what):
        try:
            n, e, alt = (float(v) for v in p)
        except (TypeError, ValueError):
            raise ValueError(f"mission_from_local: {what} must be (north_m, east_m, alt_msl_m), got {p!r}") from None
        lat, lon, _ = geo.enu_to_geodetic(e, n, 0.0, origin_lat_deg, origin_lon_deg, origin_alt_msl_m)
        return Waypoint(lat, lon, alt)

    wps = tuple(convert(p, f"points_ned_m[{i}]") for i, p in enumerate(points_ned_m))
    loiter = kw.pop("loiter", None)
    if isinstance(loiter, dict):
        unknown = set(loiter) - {"centre_ned_m", "radius_m", "clockwise"}
        if unknown or "centre_ned_m" not in loiter or "radius_m" not in loiter:
            raise ValueError("mission_from_local: loiter dict needs centre_ned_m and radius_m "
                             f"(and optionally clockwise); got keys {sorted(loiter)}")
        loiter = Loiter(convert(loiter["centre_ned_m"], "loiter.centre_ned_m"),
                        float(loiter["radius_m"]), loiter.get("clockwise", True))
    return Mission(waypoints=wps, loiter=loiter, **kw)


# ----------------------------------------------------------------------------- segments
@dataclass(frozen=True, slots=True)
class StraightSegment:
    """Straight leg WP[i] → WP[j] on the plane through both and the earth's centre."""

    kind = "straight"
    from_index: int
    to_index: int
    r1_hat: tuple
    r_n_hat: tuple          # r̂1 × r̂2, normalised: points to the LEFT of the direction of travel
    r1_m: float
    length_m: float         # r12 = ½(|r1| + |r2|) acos(r̂1 · r̂2), section 2.2.5.1
    h1_m: float
    h2_m: float
    gammap_rad: float
    end_along_m: float      # distance covered at which this segment hands over
    end_rule: str           # "switch_distance", "turn_start", "waypoint" or "final"


@dataclass(frozen=True, slots=True)
class ArcSegment:
    """Turn arc at a turning waypoint, or a loiter circle (``kind == "loiter"``).

    Geometry in the ENU tangent frame at ``origin`` (the turning waypoint, or the centre).
    """

    kind: str               # "turn" or "loiter"
    at_index: int           # turning waypoint index (−1 for the loiter)
    origin_ecef: tuple
    basis: tuple            # ENU unit vectors at the origin, in ECEF
    centre_en_m: tuple      # turn centre C in the frame, m (0, 0 for a loiter)
    start_en_m: tuple       # turn start point A relative to C (S_A), m
    radius_m: float
    sigma: float            # +1 clockwise (right-hand), −1 anticlockwise
    turn_angle_rad: float   # heading change π − β (inf for a loiter)
    h_start_m: float
    h_end_m: float


def _surface_ecef(lat_deg, lon_deg):
    return geo.geodetic_to_ecef(lat_deg, lon_deg, 0.0)


def _straight(mission, i, j, end_along_m, end_rule):
    w1, w2 = mission.waypoints[i], mission.waypoints[j]
    r1 = _surface_ecef(w1.lat_deg, w1.lon_deg)
    r2 = _surface_ecef(w2.lat_deg, w2.lon_deg)
    r1h, r2h = geo.unit(r1), geo.unit(r2)
    c = geo.cross(r1h, r2h)
    if geo.norm(c) < 1e-12:
        raise ValueError(f"Mission: waypoints[{i}] and waypoints[{j}] coincide or are antipodal")
    length = 0.5 * (geo.norm(r1) + geo.norm(r2)) * math.atan2(geo.norm(c), geo.dot(r1h, r2h))
    gammap = math.atan2(w2.alt_msl_m - w1.alt_msl_m, length)
    if end_along_m is None:
        end_along_m = length
    return StraightSegment(i, j, r1h, geo.unit(c), geo.norm(r1), length, w1.alt_msl_m,
                           w2.alt_msl_m, gammap, end_along_m, end_rule)


def _surface_basis(r):
    """ENU basis at the surface point under ECEF point ``r`` (r on or within metres of the
    ellipsoid): longitude atan2(y, x) and geodetic latitude atan(z / ((1 − e²) p))."""
    lon = math.degrees(math.atan2(r[1], r[0]))
    lat = math.degrees(math.atan2(r[2], (1.0 - geo.E2) * math.hypot(r[0], r[1])))
    return geo.enu_basis(lat, lon)


def _enu(basis, origin, p):
    d = (p[0] - origin[0], p[1] - origin[1], p[2] - origin[2])
    return geo.dot(d, basis[0]), geo.dot(d, basis[1])


def _turn_geometry(mission, i, j, k, radius):
    """Turn at waypoint j between legs i→j and j→k (section 2.2.5.2), or None if straight."""
    w1, w2, w3 = mission.waypoints[i], mission.waypoints[j], mission.waypoints[k]
    origin = _surface_ecef(w2.lat_deg, w2.lon_deg)
    basis = geo.enu_basis(w2.lat_deg, w2.lon_deg)
    q1 = _enu(basis, origin, _surface_ecef(w1.lat_deg, w1.lon_deg))
    q2 = _enu(basis, origin, _surface_ecef(w3.lat_deg, w3.lon_deg))
    n1, n2 = math.hypot(*q1), math.hypot(*q2)
    q1h = (q1[0] / n1, q1[1] / n1)
    q2h = (q2[0] / n2, q2[1] / n2)
    beta = math.acos(max(-1.0, min(1.0, q1h[0] * q2h[0] + q1h[1] * q2h[1])))  # turn angle β
    turn = math.pi - beta                                                      # heading change
    if turn <= TURN_ANGLE_MIN_RAD:
        return None
    if beta < 1e-6:
        raise ValueError(f"Mission: the path reverses at waypoints[{j}]; no arc can join it")
    tan_half = math.tan(beta / 2.0)
    offset = radius / tan_half                      # |WP2 A| = |WP2 B| = R / tan(β/2)
    if offset >= min(n1, n2):
        raise ValueError(f"Mission: a turn of radius {radius} m at waypoints[{j}] needs "
                         f"{offset:.0f} m of straight leg each side; the legs are "
                         f"{n1:.0f} m and {n2:.0f} m")
    qsum = (q1h[0] + q2h[0], q1h[1] + q2h[1])
    qn = math.hypot(*qsum)
    dc = radius / math.sin(beta / 2.0)              # |WP2 C| = R / sin(β/2)
    centre = (dc * qsum[0] / qn, dc * qsum[1] / qn)
    a = (offset * q1h[0], offset * q1h[1])
    # incoming direction −q̂1, outgoing q̂2; z of their cross product > 0 is a left turn in ENU
    cz = (-q1h[0]) * q2h[1] - (-q1h[1]) * q2h[0]
    sigma = -1.0 if cz > 0.0 else 1.0
    return origin, basis, centre, (a[0] - centre[0], a[1] - centre[1]), sigma, turn, offset


def build_segments(mission: Mission) -> tuple:
    """Segments of a mission in flying order (straight legs, turn arcs, loiter)."""
    wps = mission.waypoints
    n = len(wps)
    arcs = not math.isnan(mission.turn_radius_m)
    legs = [(i, i + 1) for i in range(n - 1)] + ([(n - 1, 0)] if mission.closed else [])
    turns = []
    for li, (i, j) in enumerate(legs):
        nxt = legs[li + 1] if li + 1 < len(legs) else (legs[0] if mission.closed else None)
        turns.append(_turn_geometry(mission, i, j, nxt[1], mission.turn_radius_m)
                     if arcs and nxt is not None else None)
    segs = []
    for li, (i, j) in enumerate(legs):
        last = li == len(legs) - 1 and not mission.closed
        tg = turns[li]
        probe = _straight(mission, i, j, None, "final")
        if last:
            seg = probe
        elif tg is not None:
            seg = _straight(mission, i, j, probe.length_m - tg[6], "turn_start")
        elif arcs:
            seg = _straight(mission, i, j, probe.length_m, "waypoint")
        else:
            seg = _straight(mission, i, j, probe.length_m - mission.switch_distance_m,
                            "switch_distance")
        segs.append(seg)
        if tg is not None:
            origin, basis, centre, s_a, sigma, turn, offset = tg
            nxt_probe = _straight(mission, j, legs[(li + 1) % len(legs)][1], None, "final")
            h_a = seg.h1_m + (seg.h2_m - seg.h1_m) * (seg.length_m - offset) / seg.length_m
            h_b = nxt_probe.h1_m + (nxt_probe.h2_m - nxt_probe.h1_m) * offset / nxt_probe.length_m
            segs.append(ArcSegment("turn", j, origin, basis, centre, s_a, mission.turn_radius_m,
                                   sigma, turn, h_a, h_b))
    if mission.loiter is not None:
        c = mission.loiter.centre
        segs.append(ArcSegment("loiter", -1, _surface_ecef(c.lat_deg, c.lon_deg),
                               geo.enu_basis(c.lat_deg, c.lon_deg), (0.0, 0.0), (0.0, 0.0),
                               mission.loiter.radius_m, 1.0 if mission.loiter.clockwise else -1.0,
                               math.inf, c.alt_msl_m, c.alt_msl_m))
    return tuple(segs)


# ----------------------------------------------------------------------------- manager
#: The motion given to the segment errors where only the position's errors are wanted
#: (:meth:`PathManager.position_errors`): ye and ze do not depend on it.
_STILL = MeasuredMotion(vg_m_s=0.0)


class PathManager:
    """Stateful path manager: only the active segment index and the completion flags.

    Call :meth:`update` at every guidance step with the measured position and motion.
    """

    def __init__(self, mission: Mission):
        if not isinstance(mission, Mission):
            raise ValueError(f"PathManager: expected a Mission, got {type(mission).__name__}")
        self.mission = mission
        self.segments = build_segments(mission)
        self.index = 0
        self.mission_complete = not mission.waypoints  # a loiter-only mission has no waypoint
        self._arc_half_flagged = False
        self._chie_prev_rad = None   # last reported χe (continuous_course_error only)

    # -- errors on one segment -------------------------------------------------------
    def _straight_errors(self, seg: StraightSegment, lat, lon, alt, m: MeasuredMotion,
                         course: bool = True):
        rm = _surface_ecef(lat, lon)
        d_n = geo.dot(rm, seg.r_n_hat)
        ye = -d_n                                           # cross-track = −r_M · r̂_N
        rp = (rm[0] - d_n * seg.r_n_hat[0], rm[1] - d_n * seg.r_n_hat[1], rm[2] - d_n * seg.r_n_hat[2])
        rp_n = geo.norm(rp)
        rph = (rp[0] / rp_n, rp[1] / rp_n, rp[2] / rp_n)
        # signed central angle WP1 → P (negative behind WP1); thesis uses acos(r̂1·r̂P)
        ang = math.atan2(geo.dot(geo.cross(seg.r1_hat, rph), seg.r_n_hat), geo.dot(seg.r1_hat, rph))
        along = 0.5 * (seg.r1_m + rp_n) * ang
        # desired course: direction of the trajectory plane at P, r̂N × r̂P, in the local
        # north/east axes at P (the angle of (2.2) between the trajectory and meridian
        # planes, with its sign); not wanted for a position's errors alone (course=False)
        if course:
            t = geo.cross(seg.r_n_hat, rph)
            east, north, _ = _surface_basis(rph)
            chip = math.atan2(geo.dot(t, east), geo.dot(t, north))
        else:
            chip = NAN
        h_ref = seg.h1_m + (seg.h2_m - seg.h1_m) * along / seg.length_m
        he = alt - h_ref
        return dict(ye_m=ye, chie_rad=geo.wrap_pi(m.chi_rad - chip), chip_rad=chip % (2 * math.pi),
                    chipdot_rad_s=0.0, he_m=he, ze_m=-he * math.cos(seg.gammap_rad),
                    gammae_rad=m.gamma_rad - seg.gammap_rad, gammap_rad=seg.gammap_rad,
                    gammapdot_rad_s=0.0, leg_kind="straight", radius_m=NAN,
                    distance_to_go_m=seg.length_m - along, along_track_m=along)

    def _arc_errors(self, seg: ArcSegment, lat, lon, alt, m: MeasuredMotion,
                    course: bool = True):
        x, y = _enu(seg.basis, seg.origin_ecef, _surface_ecef(lat, lon))
        sx, sy = x - seg.centre_en_m[0], y - seg.centre_en_m[1]      # S_M = M − C
        d = math.hypot(sx, sy)
        r = seg.radius_m
        ye = seg.sigma * (r - d)                                     # R − |S_M|, right positive
        # desired course: the tangent at the nearest point of the circle (Fig. 3.3), taken
        # from the frame at the origin into the north/east axes at that point, so that
        # meridian convergence (large near the poles) does not bias it
        if course:
            ux, uy = (sx / d, sy / d) if d > 0.0 else (1.0, 0.0)
            tx, ty = seg.sigma * uy, -seg.sigma * ux                 # radial turned 90° along the path
            b_e, b_n = seg.basis[0], seg.basis[1]
            cx, cy = seg.centre_en_m[0] + r * ux, seg.centre_en_m[1] + r * uy
            o = seg.origin_ecef
            pc = (o[0] + cx * b_e[0] + cy * b_n[0], o[1] + cx * b_e[1] + cy * b_n[1],
                  o[2] + cx * b_e[2] + cy * b_n[2])
            t = (tx * b_e[0] + ty * b_n[0], tx * b_e[1] + ty * b_n[1],
                 tx * b_e[2] + ty * b_n[2])
            east, north, _ = _surface_basis(pc)
            chip = math.atan2(geo.dot(t, east), geo.dot(t, north))
        else:
            chip = NAN
        chipdot = seg.sigma * m.vg_m_s / r                           # χ̇p = ±Vg / R
        if seg.kind == "loiter":
            theta, dist_to_go, along, gammap, h_ref = NAN, NAN, NAN, 0.0, seg.h_start_m
        else:
            theta = self._arc_angle(seg, sx, sy)
            frac = min(1.0, max(0.0, theta / seg.turn_angle_rad))
            h_ref = seg.h_start_m + (seg.h_end_m - seg.h_start_m) * frac
            gammap = math.atan2(seg.h_end_m - seg.h_start_m, r * seg.turn_angle_rad)
            dist_to_go = r * (seg.turn_angle_rad - theta)
            along = r * theta
        he = alt - h_ref
        return dict(ye_m=ye, chie_rad=geo.wrap_pi(m.chi_rad - chip), chip_rad=chip % (2 * math.pi),
                    chipdot_rad_s=chipdot, he_m=he, ze_m=-he * math.cos(gammap),
                    gammae_rad=m.gamma_rad - gammap, gammap_rad=gammap, gammapdot_rad_s=0.0,
                    leg_kind=seg.kind, radius_m=r, distance_to_go_m=dist_to_go,
                    along_track_m=along), theta

    @staticmethod
    def _arc_angle(seg: ArcSegment, sx, sy):
        """Angular displacement χT from S_A to S_M in the turning direction, rad.

        Wrapped into [−gap/2, turn + gap/2) with gap = 2π − turn, so that the sign changes
        of S_M × S_A (turn start) and S_M × S_B (turn stop) become ``χT ≥ 0`` and
        ``χT ≥ turn``.
        """
        ax, ay = seg.start_en_m
        # math angle from S_A to S_M (anticlockwise positive in east-north axes)
        a = math.atan2(ax * sy - ay * sx, ax * sx + ay * sy)
        theta = -seg.sigma * a
        gap = 2.0 * math.pi - seg.turn_angle_rad
        lo = -gap / 2.0
        return (theta - lo) % (2.0 * math.pi) + lo

    def _errors(self, lat, lon, alt, m):
        seg = self.segments[self.index]
        if seg.kind == "straight":
            return self._straight_errors(seg, lat, lon, alt, m), None
        return self._arc_errors(seg, lat, lon, alt, m)

    def _next_index(self) -> int:
        """The segment after the active one (wrapping for closed patterns); the active one
        itself when it is the last."""
        nxt = self.index + 1
        if nxt >= len(self.segments):
            nxt = 0 if self.mission.closed else self.index
        return nxt

    def _advance(self):
        """Move to the next segment (wrapping for closed patterns)."""
        self.index = self._next_index()
        self._arc_half_flagged = False

    def _previewed_chipdot(self, err: dict, m: MeasuredMotion) -> float:
        """χ̇p with the turn anticipation of ``Mission.turn_lead_s``: the next segment's
        once the along-path distance to the end of the active one is below Vg · lead."""
        seg = self.segments[self.index]
        if seg.kind == "straight":
            to_end = seg.end_along_m - err["along_track_m"]
        else:
            to_end = err["distance_to_go_m"]          # NaN on a loiter circle: no end
        nxt = self._next_index()
        if nxt == self.index or not to_end < m.vg_m_s * self.mission.turn_lead_s:
            return err["chipdot_rad_s"]             # the last segment, or not yet
        after = self.segments[nxt]
        return 0.0 if after.kind == "straight" else after.sigma * m.vg_m_s / after.radius_m

    # -- public ----------------------------------------------------------------------
    def position_errors(self, leg_index: int, lat_deg: float, lon_deg: float,
                        alt_msl_m: float) -> tuple[float, float]:
        """Cross-track and vertical error of a position on segment ``leg_index``, with the
        same geometry as :meth:`update` and without changing any state (no leg switching).

        The harness gives it the true position and the leg guidance was on, so that the
        telemetry holds the aircraft's true errors beside the errors guidance saw.

        Returns
        -------
        (float, float)
            ``ye_m`` (m, positive right of the path) and ``ze_m`` (m, positive below it), as
            the fields of :class:`~guidance.messages.PathErrors`.
        """
        if not 0 <= leg_index < len(self.segments):
            raise ValueError(f"PathManager.position_errors: leg_index must be in "
                             f"[0, {len(self.segments)}), got {leg_index!r}")
        seg = self.segments[leg_index]
        if seg.kind == "straight":
            err = self._straight_errors(seg, lat_deg, lon_deg, alt_msl_m, _STILL, course=False)
        else:
            err = self._arc_errors(seg, lat_deg, lon_deg, alt_msl_m, _STILL, course=False)[0]
        return err["ye_m"], err["ze_m"]

    def update(self, lat_deg: float, lon_deg: float, alt_msl_m: float,
               motion: MeasuredMotion) -> PathErrors:
        """Path errors for the measured position and motion; advances legs when due.

        Parameters
        ----------
        lat_deg, lon_deg : float
            Measured geodetic position, deg (WGS-84).
        alt_msl_m : float
            Measured altitude, m.
        motion : MeasuredMotion
            Measured course χ, flight-path angle γ and ground speed (for χ̇p = ±Vg/R).

        Returns
        -------
        PathErrors
            The errors on the active segment; ``chie_rad`` is wrapped to (−π, π], or
            continuous from the previous update when the mission sets
            ``continuous_course_error``.
        """
        geo.check_lat_lon(lat_deg, lon_deg, "PathManager.update")
        if not math.isfinite(alt_msl_m):
            raise ValueError(f"PathManager.update: alt_msl_m must be finite, got {alt_msl_m!r}")
        switched = False
        achieved = False
        for _ in range(len(self.segments) + 1):   # bounded: each pass advances one segment
            err, theta = self._errors(lat_deg, lon_deg, alt_msl_m, motion)
            seg = self.segments[self.index]
            done = False
            if seg.kind == "straight":
                along = err["along_track_m"]
                if seg.end_rule == "final":
                    if along >= seg.length_m and not self.mission_complete:
                        self.mission_complete = True
                        achieved = True
                        if self.mission.loiter is not None:
                            done = True
                elif seg.end_rule == "switch_distance":
                    done = seg.length_m - along < self.mission.switch_distance_m
                    achieved = achieved or done
                elif seg.end_rule == "waypoint":
                    done = along >= seg.length_m
                    achieved = achieved or done
                else:  # turn start: S_M × S_A changes sign, i.e. the vehicle passes A
                    done = along >= seg.end_along_m
            elif seg.kind == "turn":
                if not self._arc_half_flagged and theta >= seg.turn_angle_rad / 2.0:
                    self._arc_half_flagged = True  # bisector crossed: S_M × C changes sign
                    achieved = True
                done = theta >= seg.turn_angle_rad  # turn stop: S_M × S_B changes sign
            if not done:
                break
            self._advance()
            switched = True
        if self.mission.continuous_course_error:
            chie = err["chie_rad"]
            if self._chie_prev_rad is not None and not switched:
                prev = self._chie_prev_rad          # unwrap from the last value (section 4.2.2)
                chie = prev + math.remainder(chie - prev, 2.0 * math.pi)
            self._chie_prev_rad = err["chie_rad"] = chie
        if self.mission.turn_lead_s > 0.0:
            err["chipdot_rad_s"] = self._previewed_chipdot(err, motion)
        return PathErrors(leg_index=self.index, leg_switched=switched,
                          mission_complete=self.mission_complete, waypoint_achieved=achieved,
                          **err)
