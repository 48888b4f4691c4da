"""Mission.continuous_course_error: χe carried continuously, as section 4.2.2's simulation did.

The expected course errors are written out by hand: on a north-bound leg χp = 0, so the
continuous χe of an aircraft flying a full circle is minus (left) or plus (right) the angle
turned, and the wrapped one is that angle reduced to (−π, π].
"""
import math

import pytest

from guidance import geodesy as geo
from guidance.messages import MeasuredMotion
from guidance.path_manager import Mission, PathManager, mission_from_local

O = (45.0, 7.0, 500.0)
#: The local north at the vehicle turns from the leg's by the meridian convergence,
#: d sin(az) tan φ / R ≤ 2e-4 rad within 1 km of the origin at 45° (test_path_manager.py).
ANG_TOL_RAD = 3e-4
#: Turn per update: a 35° bank at 35 m/s turns g tan 35° / 35 = 0.196 rad/s, i.e. 0.05 rad at
#: the 4 Hz lateral guidance rate (Appendix A Table 7).
STEP_RAD = 0.05
R_M = 200.0          # loop radius, m
CENTRE_EAST_M = -700.0


def _loop(sigma, continuous, turn_rad=2.0 * math.pi + 1.0):
    """Fly a circle from (0, −500 m) heading north; sigma +1 right (clockwise), −1 left.

    Returns the list of (angle turned, rad, reported χe, rad).
    """
    pm = PathManager(mission_from_local(*O, [(-1000.0, 0.0, 500.0), (9000.0, 0.0, 500.0)],
                                        continuous_course_error=continuous))
    centre_e = -500.0 + sigma * R_M     # right loop: centre east of the start; left: west
    out = []
    n_steps = int(round(turn_rad / STEP_RAD))
    for k in range(n_steps + 1):
        a = k * STEP_RAD
        # position on the circle: radial from the centre turned by a from the start radial
        north = R_M * math.sin(a)
        east = centre_e - sigma * R_M * math.cos(a)
        lat, lon, _ = geo.enu_to_geodetic(east, north, 0.0, *O)
        chi = geo.wrap_pi(sigma * a)       # the measured course is an angle, (−π, π]
        e = pm.update(lat, lon, 500.0, MeasuredMotion(vg_m_s=35.0, chi_rad=chi))
        out.append((a, e.chie_rad))
    return out


def test_left_loop_goes_past_minus_180_continuously():
    # a full anticlockwise loop: χe = −(angle turned), down to −(2π + 1) rad
    for a, chie in _loop(-1.0, continuous=True):
        assert chie == pytest.approx(-a, abs=ANG_TOL_RAD)
    steps = [b - a for (_, a), (_, b) in zip(_loop(-1.0, True), _loop(-1.0, True)[1:])]
    assert max(abs(s) for s in steps) < STEP_RAD + ANG_TOL_RAD     # no 2π jump anywhere


def test_right_loop_goes_past_plus_180():
    res = _loop(+1.0, continuous=True)
    for a, chie in res:
        assert chie == pytest.approx(a, abs=ANG_TOL_RAD)
    assert res[-1][1] > 2.0 * math.pi      # past 360°: the 209° of Fig. 4.8 and beyond


def test_default_stays_wrapped():
    assert Mission.__dataclass_fields__["continuous_course_error"].default is False
    for a, chie in _loop(-1.0, continuous=False):
        assert -math.pi <= chie <= math.pi
        assert math.remainder(chie + a, 2.0 * math.pi) == pytest.approx(0.0, abs=ANG_TOL_RAD)


def test_first_update_and_leg_switch_start_from_the_wrapped_value():
    # first update: nothing to unwrap from, so the wrapped value (170° stays 170°)
    pm = PathManager(mission_from_local(*O, [(0.0, 0.0, 500.0), (3000.0, 0.0, 500.0),
                                             (3000.0, 3000.0, 500.0)],
                                        continuous_course_error=True))
    lat, lon, _ = geo.enu_to_geodetic(-20.0, 1000.0, 0.0, *O)
    e = pm.update(lat, lon, 500.0, MeasuredMotion(vg_m_s=35.0, chi_rad=math.radians(170.0)))
    assert e.chie_rad == pytest.approx(math.radians(170.0), abs=ANG_TOL_RAD)
    # 20° further right: unwrapped to 190°, not −170°
    e = pm.update(lat, lon, 500.0, MeasuredMotion(vg_m_s=35.0, chi_rad=math.radians(-170.0)))
    assert e.chie_rad == pytest.approx(math.radians(190.0), abs=ANG_TOL_RAD)
    # the leg shifts 300 m before WP[1] (section 6.4.1.3); the east leg's χe starts afresh:
    # course 350° against χp = 90° is −100°, not the 260° an unwrap from 190° would give
    lat, lon, _ = geo.enu_to_geodetic(0.0, 2800.0, 0.0, *O)
    e = pm.update(lat, lon, 500.0, MeasuredMotion(vg_m_s=35.0, chi_rad=math.radians(-10.0)))
    assert e.leg_switched and e.leg_index == 1
    assert e.chie_rad == pytest.approx(math.radians(-100.0), abs=ANG_TOL_RAD)


def test_bad_flag_is_rejected():
    with pytest.raises(ValueError, match="continuous_course_error"):
        mission_from_local(*O, [(0.0, 0.0, 500.0), (1000.0, 0.0, 500.0)],
                           continuous_course_error=1)
