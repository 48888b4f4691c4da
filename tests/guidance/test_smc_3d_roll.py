"""How the 3-D law (7.5) turns its two forces into φ_req: the printed force direction
atan2(F_lat, F_vert), or, with ``roll_on_weight``, atan(F_lat / (m g cos γ)), the
non-accelerating longitudinal assumption L cos φ = m g cos γ of (7.19).

The expected values are (7.5) written out again here, independently of the law's code."""
import math

import pytest

from guidance.design.tables import YAK54_AIRFRAME
from guidance.laws import LAWS, PRESETS, make_params
from guidance.messages import MeasuredMotion, PathErrors

G = 9.80665
#: Two evaluations of the same closed form in floating point.
EXACT = 1e-12
#: 1 degree, rad: a roll-reference swing larger than this is one the roll loop flies.
DEG = math.pi / 180


def _forces(v, gam, ye, chie, chipdot, ze, ge):
    """F_lat/m and F_vert/m of (7.5) with the section 7.5.1 gains, m/s²."""
    s1 = chie + 0.7 * math.atan(0.002 * ye)
    s2 = ge - 0.17 * math.atan(0.69 * ze)
    a_lat = v * math.cos(gam) * (-0.0014 / (1 + (0.002 * ye) ** 2) * v * math.cos(gam)
                                 * math.sin(chie) + chipdot - 0.05 * s1 / (abs(s1) + 0.7)
                                 - 0.02 * s1)
    a_ver = v * (G * math.cos(gam) / v - 0.1173 / (1 + (0.69 * ze) ** 2) * v * math.sin(ge)
                 - 1.2 * s2 / (abs(s2) + 0.4) - 0.5 * s2)
    return a_lat, a_ver


def _run(roll_on_weight, ze, ge, ye=-20.0, chie=-0.05, v=34.0, gam=0.05, chipdot=34.0 / 400):
    name, values = PRESETS["mimo_7_5"]
    p = make_params(name, {**values, "roll_on_weight": roll_on_weight})
    m = MeasuredMotion(vg_m_s=v, gamma_rad=gam, va_m_s=v, g_m_s2=G)
    e = PathErrors(ye_m=ye, chie_rad=chie, chip_rad=0.0, chipdot_rad_s=chipdot, ze_m=ze,
                   gammae_rad=ge, leg_kind="turn", radius_m=400.0)
    return LAWS["smc_3d"].fn(e, m, p), _forces(v, gam, ye, chie, chipdot, ze, ge)


def test_default_is_the_force_direction_of_7_5():
    c, (a_lat, a_ver) = _run(False, ze=0.3, ge=0.03)
    assert c.phi_ref_rad == pytest.approx(math.atan2(a_lat, a_ver), abs=EXACT)


def test_roll_on_weight_is_7_19_and_keeps_the_vertical_force():
    gam = 0.05
    c, (a_lat, a_ver) = _run(True, ze=0.3, ge=0.03, gam=gam)
    phi = math.atan(a_lat / (G * math.cos(gam)))
    assert c.phi_ref_rad == pytest.approx(phi, abs=EXACT)
    # L_req cos φ_req = F_vert of (7.5): the vertical demand is the same
    assert c.lift_req_n * math.cos(c.phi_ref_rad) == pytest.approx(11.0 * a_ver, rel=EXACT)


def test_the_two_agree_on_the_vertical_surface():
    """On s2 = 0 with γe = 0 (so ze = 0), F_vert = m g cos γ exactly, and both give φ."""
    a, _ = _run(False, ze=0.0, ge=0.0)
    b, _ = _run(True, ze=0.0, ge=0.0)
    assert a.s2 == 0.0
    assert a.phi_ref_rad == pytest.approx(b.phi_ref_rad, abs=EXACT)


def test_a_vertical_transient_moves_only_the_force_direction_roll():
    """A vertical swing of s2 = ±0.2 (what the JSBSim pitch loop's limit cycle gives in
    3d_nominal) on a 400 m arc: the force direction moves φ_req by many degrees, the
    weight-referenced one does not move at all (it does not depend on ze, γe)."""
    lo_a, _ = _run(False, ze=4.0, ge=0.0)      # below the path: climb, F_vert large
    hi_a, _ = _run(False, ze=-4.0, ge=0.0)     # above: F_vert small
    lo_b, _ = _run(True, ze=4.0, ge=0.0)
    hi_b, _ = _run(True, ze=-4.0, ge=0.0)
    assert abs(lo_a.s2) > 0.2 and abs(hi_a.s2) > 0.2
    assert abs(hi_a.phi_ref_rad - lo_a.phi_ref_rad) > 10 * DEG
    assert hi_b.phi_ref_rad == lo_b.phi_ref_rad
    # and the vertical demand still differs as (7.5) asks
    assert lo_b.load_factor_req > hi_b.load_factor_req


def test_roll_on_weight_must_be_a_bool():
    with pytest.raises(ValueError, match="roll_on_weight"):
        make_params("smc_3d", {**YAK54_AIRFRAME, "roll_on_weight": 1.0})


def test_theta_ref_uses_the_air_relative_flight_path_angle():
    """θ_ref = α_req + γa (section 7.5) with sin γa = ḣ / Va. A 4 m/s head wind on a 20°
    air-path climb at 35 m/s (the 3d_disturbance wind on its eastbound climb) makes the ground
    angle 22.5°; θ_ref built on it would leave the aircraft 2.5° more α than the law asks,
    more than the whole α range from n = 1 down to n = 0 (1.9°), so a law asking for n = 0
    still climbed, and 3d_disturbance climbed 600 m above its path. Geometry by hand here."""
    va, gam_air, wind = 35.0, 20 * DEG, 4.0
    climb = va * math.sin(gam_air)
    vg = va * math.cos(gam_air) - wind                   # horizontal ground speed, head wind
    gam_ground = math.atan2(climb, vg)
    assert math.degrees(gam_ground - gam_air) > 2.0      # the bias is real
    m = MeasuredMotion(vg_m_s=vg, gamma_rad=gam_ground, va_m_s=va, g_m_s2=G)
    for law in ("smc_3d", "smc_longitudinal"):
        p = make_params(law, YAK54_AIRFRAME)
        c = LAWS[law].fn(PathErrors(ye_m=0.0, chie_rad=0.0, chip_rad=0.0, ze_m=-50.0, gammae_rad=0.2,
                                    gammap_rad=0.0), m, p)
        qbar = 0.5 * m.rho_kg_m3 * va ** 2
        alpha = (c.lift_req_n / (qbar * p.s_ref_m2) - p.cl0) / p.cl_alpha_per_rad
        assert c.theta_ref_rad == pytest.approx(alpha + gam_air, abs=EXACT)
    # still air: γa = γ
    still = MeasuredMotion(vg_m_s=va * math.cos(gam_air), gamma_rad=gam_air, va_m_s=va, g_m_s2=G)
    from guidance.laws.vertical import air_path_angle_rad
    assert air_path_angle_rad(still) == pytest.approx(gam_air, abs=EXACT)
