"""Path manager: flat-earth cases done by hand, and WGS-84 cases against GeographicLib."""
import math

import pytest
from geographiclib.geodesic import Geodesic

from guidance import geodesy as geo
from guidance.messages import MeasuredMotion
from guidance.path_manager import Loiter, Mission, PathManager, Waypoint, mission_from_local

G = Geodesic.WGS84
O = (45.0, 7.0, 500.0)           # local origin for the hand-computed cases
#: Hand cases are flat-earth; over a few km the tangent plane differs from the ellipsoid by
#: d²/(2R) vertically and ~d³/R² horizontally: sub-millimetre horizontally at 2 km, but the
#: surface-projected leg length is shorter than the tangent-plane one by h/R (8e-5 at 500 m).
FLAT_TOL_M = 0.2
#: Course in the hand cases: the local north at the vehicle turns from the origin's north by
#: the meridian convergence d sin(az) tan φ / R, ≤ 5e-4 rad for d ≤ 3 km at 45°.
ANG_TOL_RAD = 6e-4
#: Against GeographicLib: the thesis's legs are plane sections through the earth's centre,
#: not geodesics; over 10-20 km legs they separate by centimetres (measured ≤ 6 cm).
GEO_TOL_M = 0.1
GEO_ANG_TOL_RAD = math.radians(0.01)


def at_local(n, e, alt=500.0):
    lat, lon, _ = geo.enu_to_geodetic(e, n, 0.0, *O)
    return lat, lon, alt


def motion(chi=0.0, gamma=0.0, vg=35.0):
    return MeasuredMotion(vg_m_s=vg, chi_rad=chi, gamma_rad=gamma)


# ----------------------------------------------------------------------------- flat-earth
def test_straight_leg_by_hand():
    # north-bound leg climbing 100 m over 2000 m: γp = atan(100/2000)
    pm = PathManager(mission_from_local(*O, [(0, 0, 500), (2000, 0, 600), (2000, 3000, 600)]))
    e = pm.update(*at_local(500.0, 30.0, 560.0), motion(chi=0.1, gamma=0.02))
    assert e.leg_kind == "straight" and e.leg_index == 0
    assert e.ye_m == pytest.approx(30.0, abs=FLAT_TOL_M)            # right of a north leg
    assert e.along_track_m == pytest.approx(500.0, abs=FLAT_TOL_M)
    assert e.distance_to_go_m == pytest.approx(1500.0, abs=FLAT_TOL_M)
    assert geo.wrap_pi(e.chip_rad) == pytest.approx(0.0, abs=ANG_TOL_RAD)
    assert e.chie_rad == pytest.approx(0.1, abs=ANG_TOL_RAD)
    gp = math.atan2(100.0, 2000.0)
    assert e.gammap_rad == pytest.approx(gp, abs=ANG_TOL_RAD)
    assert e.he_m == pytest.approx(560.0 - 525.0, abs=FLAT_TOL_M)     # above the path: h_e > 0
    assert e.ze_m == pytest.approx(-35.0 * math.cos(gp), abs=FLAT_TOL_M)  # and z_e < 0 (Fig. 3.7)
    assert e.gammae_rad == pytest.approx(0.02 - gp, abs=ANG_TOL_RAD)
    left = pm.update(*at_local(500.0, -30.0, 500.0), motion())
    assert left.ye_m == pytest.approx(-30.0, abs=FLAT_TOL_M)
    # an east-bound leg: χp = 90°, and south of it is right of the path
    pm2 = PathManager(mission_from_local(*O, [(0, 0, 500), (0, 3000, 500)]))
    e2 = pm2.update(*at_local(-40.0, 1000.0), motion(chi=math.pi / 2))
    assert e2.chip_rad == pytest.approx(math.pi / 2, abs=ANG_TOL_RAD)
    assert e2.ye_m == pytest.approx(40.0, abs=FLAT_TOL_M)
    assert e2.chie_rad == pytest.approx(0.0, abs=ANG_TOL_RAD)


def test_leg_switch_by_distance_to_go_and_closed_pattern():
    # section 6.4.1.3: the leg shifts when the distance to go drops below 300 m
    pts = [(0, 0, 500), (2000, 0, 500), (2000, 2000, 500), (0, 2000, 500)]
    pm = PathManager(mission_from_local(*O, pts, closed=True))
    assert pm.update(*at_local(1650.0, 0.0), motion()).leg_index == 0   # 350 m to go
    e = pm.update(*at_local(1710.0, 0.0), motion())                     # 290 m to go
    assert e.leg_switched and e.leg_index == 1 and e.waypoint_achieved
    assert e.ye_m == pytest.approx(290.0, abs=FLAT_TOL_M)   # south of an east-bound leg = right
    assert e.chip_rad == pytest.approx(math.pi / 2, abs=ANG_TOL_RAD)
    pm.update(*at_local(2000.0, 1750.0), motion())
    pm.update(*at_local(250.0, 2000.0), motion())
    e = pm.update(*at_local(0.0, 250.0), motion())
    assert e.leg_index == 0 and e.leg_switched and not e.mission_complete  # closed: back to leg 0


def test_open_mission_completes_and_goes_to_loiter():
    loiter = {"centre_ned_m": (3000.0, 0.0, 550.0), "radius_m": 400.0, "clockwise": False}
    pm = PathManager(mission_from_local(*O, [(0, 0, 500), (2000, 0, 500)], loiter=loiter))
    assert not pm.update(*at_local(1990.0, 0.0), motion()).mission_complete
    e = pm.update(*at_local(2001.0, 0.0), motion())
    assert e.mission_complete and e.waypoint_achieved and e.leg_kind == "loiter"
    # 1000 m south of the centre of an anticlockwise circle: outside = right of the path
    assert e.ye_m == pytest.approx(1000.0 - 1.0 - 400.0, abs=FLAT_TOL_M)
    assert e.chipdot_rad_s == pytest.approx(-35.0 / 400.0)
    assert e.he_m == pytest.approx(-50.0, abs=FLAT_TOL_M)


@pytest.mark.parametrize("clockwise", [True, False])
def test_loiter_signs(clockwise):
    R = 800.0
    pm = PathManager(Mission(loiter=Loiter(Waypoint(*at_local(0.0, 0.0)), R, clockwise)))
    sigma = 1.0 if clockwise else -1.0
    # vehicle 50 m inside the circle, due east of the centre
    e = pm.update(*at_local(0.0, R - 50.0), motion(chi=math.pi))
    assert e.leg_kind == "loiter" and math.isnan(e.distance_to_go_m)
    # inside is right of the path on a clockwise circle, left on an anticlockwise one
    assert e.ye_m == pytest.approx(sigma * 50.0, abs=FLAT_TOL_M)
    assert e.chipdot_rad_s == pytest.approx(sigma * 35.0 / R)
    # tangent due east of the centre: south (π) clockwise, north (0) anticlockwise
    assert geo.wrap_pi(e.chip_rad - (math.pi if clockwise else 0.0)) == pytest.approx(0, abs=ANG_TOL_RAD)
    # ẏe = Vg sin χe (3.15): heading inward (west) from the tangent must move ye towards
    # "inside", i.e. sin χe has the sign of σ
    chi_t = math.pi if clockwise else 0.0
    inward = pm.update(*at_local(0.0, R - 50.0), motion(chi=chi_t + sigma * 0.2))
    assert inward.chie_rad == pytest.approx(sigma * 0.2, abs=ANG_TOL_RAD)


def test_turn_arc_by_hand():
    # 90° right turn at WP2 = (2000, 0) with R = 200: A = (1800, 0), B = (2000, 200),
    # centre C = (1800, 200) (section 2.2.5.2: |WP2 A| = R/tan(β/2), |WP2 C| = R/sin(β/2))
    pm = PathManager(mission_from_local(*O, [(0, 0, 500), (2000, 0, 500), (2000, 2000, 500)],
                                        turn_radius_m=200.0))
    kinds = [s.kind for s in pm.segments]
    assert kinds == ["straight", "turn", "straight"]
    assert pm.update(*at_local(1790.0, 0.0), motion()).leg_kind == "straight"
    e = pm.update(*at_local(1805.0, 10.0), motion())            # past A: turn started
    assert e.leg_switched and e.leg_kind == "turn" and e.radius_m == 200.0
    d = math.hypot(1805.0 - 1800.0, 10.0 - 200.0)
    assert e.ye_m == pytest.approx(200.0 - d, abs=FLAT_TOL_M)    # R − |S_M|, inside = right
    assert e.chipdot_rad_s == pytest.approx(35.0 / 200.0)
    # 45° round the arc: on the bisector, course 45°
    p45 = (1800.0 + 200 * math.sin(math.pi / 4), 200.0 - 200 * math.cos(math.pi / 4))
    e = pm.update(*at_local(*p45), motion(chi=math.pi / 4))
    assert e.ye_m == pytest.approx(0.0, abs=FLAT_TOL_M)
    assert e.chie_rad == pytest.approx(0.0, abs=1e-3)
    assert e.waypoint_achieved                                     # bisector crossed
    assert e.distance_to_go_m == pytest.approx(200 * math.pi / 4, abs=1.0)
    e = pm.update(*at_local(1999.0, 205.0), motion(chi=math.pi / 2))  # past B: turn stop
    assert e.leg_switched and e.leg_kind == "straight" and e.leg_index == 2
    assert e.ye_m == pytest.approx(1.0, abs=FLAT_TOL_M)          # south of an east leg = right


def test_turn_lead_previews_the_next_segments_course_rate():
    """Mission.turn_lead_s: χ̇p is the next segment's from Vg·lead before the arc starts
    (A at north 1800 m, hand geometry of test_turn_arc_by_hand) and before it ends; every
    other field stays the active segment's, and lead 0 is the thesis's path manager."""
    wps = [(0, 0, 500), (2000, 0, 500), (2000, 2000, 500)]
    lead = 0.5                                          # Vg·lead = 17.5 m at 35 m/s
    pm = PathManager(mission_from_local(*O, wps, turn_radius_m=200.0, turn_lead_s=lead))
    plain = PathManager(mission_from_local(*O, wps, turn_radius_m=200.0))
    before = pm.update(*at_local(1800.0 - 20.0, 0.0), motion())      # 20 m before A
    assert before.leg_kind == "straight" and before.chipdot_rad_s == 0.0
    near = pm.update(*at_local(1800.0 - 15.0, 0.0), motion())        # 15 m before A
    ref = plain.update(*at_local(1800.0 - 15.0, 0.0), motion())
    assert near.leg_kind == "straight" and near.chipdot_rad_s == pytest.approx(35.0 / 200.0)
    assert ref.chipdot_rad_s == 0.0
    assert (near.ye_m, near.chie_rad, near.chip_rad, near.leg_index) == \
        (ref.ye_m, ref.chie_rad, ref.chip_rad, ref.leg_index)
    # on the arc, 15 m (of 314 m) before B = (2000, 200): the next straight's 0 already
    ang = math.pi / 2 - 15.0 / 200.0
    p_end = (1800.0 + 200 * math.sin(ang), 200.0 - 200 * math.cos(ang))
    mid = pm.update(*at_local(1800.0 + 200 * math.sin(0.5), 200.0 - 200 * math.cos(0.5)),
                    motion(chi=0.5))
    assert mid.leg_kind == "turn" and mid.chipdot_rad_s == pytest.approx(35.0 / 200.0)
    end = pm.update(*at_local(*p_end), motion(chi=ang))
    assert end.leg_kind == "turn" and end.chipdot_rad_s == 0.0
    # the last segment has nothing to preview
    last = pm.update(*at_local(2010.0, 1990.0), motion(chi=math.pi / 2))
    assert last.leg_kind == "straight" and last.chipdot_rad_s == 0.0


@pytest.mark.parametrize("lead", [-0.1, 5.1, math.nan, True, "0.3"])
def test_turn_lead_out_of_range_is_refused(lead):
    with pytest.raises(ValueError, match="turn_lead_s"):
        mission_from_local(*O, [(0, 0, 500), (2000, 0, 500)], turn_lead_s=lead)


def test_anticlockwise_turn_sign():
    pm = PathManager(mission_from_local(*O, [(0, 0, 500), (2000, 0, 500), (2000, -2000, 500)],
                                        turn_radius_m=200.0))
    e = pm.update(*at_local(1850.0, -20.0), motion())
    assert e.leg_kind == "turn" and e.chipdot_rad_s < 0
    d = math.hypot(1850.0 - 1800.0, -20.0 + 200.0)
    assert e.ye_m == pytest.approx(d - 200.0, abs=FLAT_TOL_M)    # inside = left = negative


def test_small_turn_angle_is_a_straight_waypoint():
    # 3° heading change (< 5°, section 2.2.5): no arc is inserted
    e3 = 2000.0 * math.tan(math.radians(3.0))
    pm = PathManager(mission_from_local(*O, [(0, 0, 500), (2000, 0, 500), (4000, e3, 500)],
                                        turn_radius_m=200.0))
    assert [s.kind for s in pm.segments] == ["straight", "straight"]


# ----------------------------------------------------------------------------- WGS-84
CASES = [  # (lat1, lon1, azimuth deg, leg m) incl. near a pole and across the antimeridian
    (45.0, 7.0, 30.0, 20000.0),
    (-33.0, 151.0, 250.0, 15000.0),
    (89.7, 10.0, 100.0, 12000.0),
    (-89.6, -120.0, 10.0, 10000.0),
    (10.0, 179.95, 80.0, 20000.0),
    (0.0, -179.99, 270.0, 8000.0),
]


@pytest.mark.parametrize("lat1,lon1,az,leg", CASES)
@pytest.mark.parametrize("s_frac,d", [(0.3, 1500.0), (0.7, -800.0), (0.05, 20.0)])
def test_straight_leg_against_geographiclib(lat1, lon1, az, leg, s_frac, d):
    """Vehicle placed by GeographicLib a distance s along the leg's geodesic and then d at
    right angles (right positive): the exact answers are ye = d, along = s, χp = the
    geodesic azimuth at the foot point."""
    w2 = G.Direct(lat1, lon1, az, leg)
    pm = PathManager(Mission((Waypoint(lat1, lon1, 500.0), Waypoint(w2["lat2"], w2["lon2"], 500.0))))
    assert pm.segments[0].length_m == pytest.approx(leg, abs=GEO_TOL_M)
    foot = G.Direct(lat1, lon1, az, s_frac * leg)
    veh = G.Direct(foot["lat2"], foot["lon2"], foot["azi2"] + 90.0, d)
    chi = math.radians(foot["azi2"]) + 0.05
    e = pm.update(veh["lat2"], veh["lon2"], 500.0, motion(chi=chi))
    assert e.ye_m == pytest.approx(d, abs=GEO_TOL_M)
    assert e.along_track_m == pytest.approx(s_frac * leg, abs=GEO_TOL_M + abs(d) * 1e-4)
    assert geo.wrap_pi(e.chip_rad - math.radians(foot["azi2"])) == pytest.approx(0.0, abs=GEO_ANG_TOL_RAD)
    assert e.chie_rad == pytest.approx(0.05, abs=GEO_ANG_TOL_RAD)


@pytest.mark.parametrize("lat,lon", [(45.0, 7.0), (89.8, 40.0), (-20.0, 179.99)])
def test_loiter_against_geographiclib(lat, lon):
    """Points placed by GeographicLib at a geodesic distance r from the centre."""
    R = 400.0
    pm = PathManager(Mission(loiter=Loiter(Waypoint(lat, lon, 500.0), R, True)))
    for az in (0.0, 73.0, 200.0):
        for r in (100.0, 380.0, 1500.0):
            p = G.Direct(lat, lon, az, r)
            e = pm.update(p["lat2"], p["lon2"], 520.0, motion())
            assert e.ye_m == pytest.approx(R - r, abs=GEO_TOL_M)
            # clockwise tangent at the nearest point C of the circle (Fig. 3.3): the
            # radial geodesic's azimuth there + 90°
            c = G.Direct(lat, lon, az, R)
            assert geo.wrap_pi(e.chip_rad - math.radians(c["azi2"] + 90.0)) == pytest.approx(0.0, abs=GEO_ANG_TOL_RAD)
            assert e.he_m == pytest.approx(20.0)


def test_bad_input_is_rejected():
    with pytest.raises(ValueError, match="at least two waypoints"):
        Mission((Waypoint(0, 0, 0),))
    with pytest.raises(ValueError, match="lat_deg"):
        Waypoint(95.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="radius_m"):
        Loiter(Waypoint(0, 0, 0), -5.0)
    with pytest.raises(ValueError, match="needs"):
        PathManager(mission_from_local(*O, [(0, 0, 500), (300, 0, 500), (300, 300, 500)],
                                       turn_radius_m=400.0))
    pm = PathManager(mission_from_local(*O, [(0, 0, 500), (2000, 0, 500)]))
    with pytest.raises(ValueError, match="alt_msl_m"):
        pm.update(45.0, 7.0, math.nan, motion())
    with pytest.raises(ValueError, match="points_ned_m\\[1\\]"):
        mission_from_local(*O, [(0, 0, 500), (1, 2)])


def test_update_is_cheap():
    import time
    pm = PathManager(mission_from_local(*O, [(0, 0, 500), (2000, 0, 500), (2000, 2000, 500)],
                                        turn_radius_m=200.0))
    p = at_local(1000.0, 20.0)
    m = motion()
    t = time.perf_counter()
    for _ in range(2000):
        pm.update(*p, m)
    per_call = (time.perf_counter() - t) / 2000
    assert per_call < 1e-3   # 10 Hz for 500 s is 5000 calls: must cost well under a second


def test_position_errors_of_a_given_segment_by_hand_and_without_state():
    """PathManager.position_errors: the ye / ze of a position on the segment asked for (the
    hand geometry of test_turn_arc_by_hand), whatever the active segment, changing nothing."""
    pm = PathManager(mission_from_local(*O, [(0, 0, 500), (2000, 0, 600), (2000, 2000, 600)],
                                        turn_radius_m=200.0))
    before = (pm.index, pm.mission_complete, pm._arc_half_flagged)
    # leg 0 climbs 100 m over the 1800 m to A (ends at the turn start): 30 m east, 10 m low
    gp = math.atan2(100.0, 2000.0)
    ye, ze = pm.position_errors(0, *at_local(900.0, 30.0, 500.0 + 900.0 * 100 / 2000 - 10.0))
    assert ye == pytest.approx(30.0, abs=FLAT_TOL_M)
    assert ze == pytest.approx(10.0 * math.cos(gp), abs=FLAT_TOL_M)   # below: z_e > 0
    # the arc (segment 1), centre (1800, 200), R = 200: 20 m outside the circle due west of
    # the centre is left of a right-hand turn
    ye, _ = pm.position_errors(1, *at_local(1800.0, 200.0 - 220.0, 600.0))
    assert ye == pytest.approx(-20.0, abs=FLAT_TOL_M)
    # a position past the turn's end is still measured on the segment asked for
    ye, _ = pm.position_errors(0, *at_local(1999.0, 205.0, 600.0))
    assert ye == pytest.approx(205.0, abs=FLAT_TOL_M)
    assert (pm.index, pm.mission_complete, pm._arc_half_flagged) == before
    # and it is update()'s own geometry: the same numbers at the same position
    e = pm.update(*at_local(500.0, -12.0, 530.0), motion())
    assert pm.position_errors(e.leg_index, *at_local(500.0, -12.0, 530.0)) == (e.ye_m, e.ze_m)
    with pytest.raises(ValueError, match="leg_index"):
        pm.position_errors(len(pm.segments), *at_local(0.0, 0.0))
