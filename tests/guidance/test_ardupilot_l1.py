"""ArduPilot's L1 controller (guidance.laws.ardupilot) against its published algorithm: the L1
distance and gain from NAVL1_PERIOD / NAVL1_DAMPING, the linearised track response, the
cross-track integrator's rules and the loiter's capture / circle switch-over."""
import dataclasses
import math

import pytest

from guidance.laws import LAWS, make_params
from guidance.laws import ardupilot as ap
from guidance.messages import MeasuredMotion, PathErrors

G = 9.80665
DEG = math.pi / 180
V = 35.0
#: Finite-difference step of the linearisation, m and rad, and its tolerance (relative).
H = 1e-4
LIN_REL = 1e-3
EXACT = 1e-12

MOTION = MeasuredMotion(vg_m_s=V, va_m_s=V)


def _straight(ye=0.0, chie=0.0, along=math.nan):
    return PathErrors(ye_m=ye, chie_rad=chie, chip_rad=0.0, along_track_m=along)


def _circle(ye=0.0, chie=0.0, r=400.0, clockwise=True):
    s = 1.0 if clockwise else -1.0
    return PathErrors(ye_m=ye, chie_rad=chie, chip_rad=0.0, chipdot_rad_s=s * V / r,
                      leg_kind="loiter", radius_m=r)


def _accel(e, p=None, m=MOTION):
    return G * math.tan(ap.ardupilot_l1(e, m, p or ap.ArduPilotL1Params()).phi_ref_rad)


def test_registered_with_ardupilot_defaults_and_its_memory():
    spec = LAWS["ardupilot_l1"]
    p = make_params("ardupilot_l1", {})
    assert (p.period_s, p.damping, p.xtrack_i_gain, p.xtrack_i_rad) == (17.0, 0.75, 0.02, 0.0)
    assert spec.memory is ap.xtrack_memory and spec.surface is None
    with pytest.raises(ValueError, match="xtrack_i_gain"):
        make_params("ardupilot_l1", {"xtrack_i_gain": 0.5})


def test_l1_distance_is_period_damping_groundspeed_over_pi():
    p = ap.ArduPilotL1Params()
    assert ap.l1_distance_m(p, V) == pytest.approx(0.75 * 17.0 * V / math.pi, rel=EXACT)
    assert ap.l1_distance_m(p, V) == pytest.approx(142.04, abs=0.01)


@pytest.mark.parametrize("period,zeta", [(17.0, 0.75), (20.0, 0.75), (12.0, 0.9)])
def test_linearised_straight_track_has_the_period_and_damping(period, zeta):
    """Small errors: ÿe = a = −ω² ye − 2ζω ẏe with ω = 2π/T and ẏe = V χe."""
    p = ap.ArduPilotL1Params(period_s=period, damping=zeta, xtrack_i_gain=0.0)
    w = 2.0 * math.pi / period
    da_dy = (_accel(_straight(ye=H), p) - _accel(_straight(ye=-H), p)) / (2 * H)
    da_dchi = (_accel(_straight(chie=H), p) - _accel(_straight(chie=-H), p)) / (2 * H)
    assert da_dy == pytest.approx(-w * w, rel=LIN_REL)
    assert da_dchi / V == pytest.approx(-2.0 * zeta * w, rel=LIN_REL)


def test_l1_point_angle_limited_to_45_deg_and_behind_the_leg_points_at_its_start():
    p = ap.ArduPilotL1Params(xtrack_i_gain=0.0, phi_max_rad=80 * DEG)   # no roll limit here
    l1 = ap.l1_distance_m(p, V)
    k = 4 * 0.75 ** 2 * V * V / l1
    far = _accel(_straight(ye=5 * l1), p)            # η = −45°: a = −K sin 45°, not −K
    assert far == pytest.approx(-k * math.sqrt(0.5), rel=1e-9)
    # 3 L1 behind the first waypoint (outside the ±135° arc about it), 10 m right: the law
    # points at the waypoint, η = atan2(−10, 3 L1) − χe, not at the L1 point on the track
    e = _straight(ye=10.0, along=-3 * l1)
    assert _accel(e, p) == pytest.approx(k * math.sin(math.atan2(-10.0, 3 * l1)), rel=1e-9)
    # ... and flying away from it (χe = 170°), η = −171° is limited to −π/2: the full turn
    # back, to the left (the shorter way round)
    away = _straight(ye=10.0, chie=170 * DEG, along=-3 * l1)
    assert _accel(away, p) == pytest.approx(-k, rel=1e-9)


def test_cross_track_integrator_rules():
    p = ap.ArduPilotL1Params()
    l1 = ap.l1_distance_m(p, V)
    e = _straight(ye=5.0)                            # η1 = asin(−5/142) ≈ −2°: inside 5°
    q = ap.xtrack_memory(e, MOTION, p, 0.1)
    assert q.xtrack_i_rad == pytest.approx(math.asin(-5.0 / l1) * 0.02 * 0.1, rel=EXACT)
    for _ in range(100000):
        q = ap.xtrack_memory(e, MOTION, q, 0.1)
    assert q.xtrack_i_rad == pytest.approx(-ap.XTRACK_I_LIMIT_RAD)          # clamped
    outside = _straight(ye=math.sin(6 * DEG) * l1)                            # |η1| = 6°
    assert ap.xtrack_memory(outside, MOTION, p, 0.1) is p
    assert ap.xtrack_memory(_circle(ye=5.0), MOTION, p, 0.1) is p             # loiter: unused
    off = dataclasses.replace(q, xtrack_i_gain=0.0)
    assert ap.xtrack_memory(e, MOTION, off, 0.1).xtrack_i_rad == 0.0          # gain 0: reset
    # the integrator pushes η1: the same error with i = −0.1 rad asks for more left turn
    assert _accel(e, q) < _accel(e, dataclasses.replace(q, xtrack_i_rad=0.0)) < 0.0


@pytest.mark.parametrize("r", [400.0, 800.0])
@pytest.mark.parametrize("clockwise", [True, False])
def test_loiter_on_the_circle_flies_the_centripetal_acceleration(r, clockwise):
    a = _accel(_circle(r=r, clockwise=clockwise))
    assert a == pytest.approx((1 if clockwise else -1) * V * V / r, rel=1e-9)


def test_loiter_radial_pd_gains():
    p = ap.ArduPilotL1Params()
    w = 2 * math.pi / p.period_s
    a0 = _accel(_circle(), p)
    # 1 m outside a clockwise circle (ye = −1): Kx ω² more right turn, plus the centripetal
    # term's change V²/(R+1) − V²/R
    a1 = _accel(_circle(ye=-1.0), p)
    assert a1 - a0 == pytest.approx(w * w + V * V / 401.0 - V * V / 400.0, rel=1e-6)


def test_loiter_capture_from_outside_aims_at_the_centre_then_switches_to_the_circle():
    # 2 km outside a clockwise 400 m circle, flying at the centre (χe = +90°): η_c = 0
    assert _accel(_circle(ye=-2000.0, chie=90 * DEG)) == pytest.approx(0.0, abs=1e-9)
    # inside the circle the capture law is never flown
    inside = _accel(_circle(ye=50.0, chie=90 * DEG))
    p = ap.ArduPilotL1Params()
    w = 2 * math.pi / p.period_s
    dr, v_in = -50.0, V
    a_circ = dr * w * w - v_in * 2 * p.damping * w + 0.0   # tangential speed 0
    assert inside == pytest.approx(G * math.tan(max(-p.phi_max_rad, math.atan(a_circ / G))))
