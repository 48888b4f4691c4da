"""Navigator: carrying fixes forward, dead reckoning through a GPS outage, snapping back."""
import math

import numpy as np
import pymap3d
import pytest

from harness.messages import Truth
from harness.fcc.navigation import Navigator, NavParams
from harness.fcc.sensors import GpsParams, SensorParams, SensorSuite

LAT0, LON0, ALT0 = 33.6, 73.1, 500.0
BASE_DT_S = 0.01                      # 100 Hz base tick: every sensor rate divides it
NAV_EVERY = 2                         # navigator at 50 Hz, like the inner loops
#: Dead reckoning with a constant velocity is exact up to the flat-earth increments between
#: fixes (< 10 m, so curvature terms ~ (10 m)² / R ≈ 1e-5 m) and float rounding.
EXACT_TOL_M = 1e-3
#: Over a 2 km dead-reckoned leg the navigator's single tangent-plane conversion differs
#: from pymap3d's exact geodesy by (scale change of cos(lat) over the leg) × offset:
#: tan(33.6°) × 1750 m / 6.37e6 m × 200 m ≈ 0.04 m.
FLAT_EARTH_TOL_M = 0.05


def truth_at(t_s, tas_m_s=35.0, psi_rad=0.0, wind_n_m_s=0.0, wind_e_m_s=0.0,
             theta_rad=0.0, alpha_rad=0.0):
    """Straight, steady flight from the origin: air velocity along ψ, flight path θ − α."""
    gamma = theta_rad - alpha_rad
    va_h = tas_m_s * math.cos(gamma)
    vn = va_h * math.cos(psi_rad) + wind_n_m_s
    ve = va_h * math.sin(psi_rad) + wind_e_m_s
    vd = -tas_m_s * math.sin(gamma)
    n, e, alt = vn * t_s, ve * t_s, ALT0 - vd * t_s
    # Geodetic altitude is set directly: a point of the tangent plane rises above the
    # ellipsoid by d²/2R, which would make "level" flight climb.
    lat, lon, _ = pymap3d.ned2geodetic(n, e, 0.0, LAT0, LON0, ALT0)
    h = alt
    vg = math.hypot(vn, ve)
    return Truth(t_s=t_s, lat_deg=lat, lon_deg=lon, alt_msl_m=h, north_m=n, east_m=e,
                 phi_rad=0.0, theta_rad=theta_rad, psi_rad=psi_rad, p_rad_s=0.0, q_rad_s=0.0,
                 r_rad_s=0.0, v_north_m_s=vn, v_east_m_s=ve, v_down_m_s=vd, tas_m_s=tas_m_s,
                 alpha_rad=alpha_rad, beta_rad=0.0, wind_n_m_s=wind_n_m_s,
                 wind_e_m_s=wind_e_m_s, wind_d_m_s=0.0, vg_m_s=vg,
                 chi_rad=math.atan2(ve, vn), gamma_rad=math.atan2(-vd, vg),
                 climb_rate_m_s=-vd, rho_kg_m3=1.167, qbar_pa=715.0, nz_g=1.0)


def fly(sensor_params, nav_params, duration_s, **flight):
    """Step sensors at their rates and the navigator at 50 Hz; return (truth, nav) pairs."""
    suite = SensorSuite(sensor_params, np.random.SeedSequence(0))
    nav = Navigator(nav_params, suite)
    every = {name: round(1.0 / (rate * BASE_DT_S)) for name, rate in suite.rates_hz.items()}
    out = []
    for k in range(round(duration_s / BASE_DT_S) + 1):
        t = k * BASE_DT_S
        tr = truth_at(t, **flight)
        for name, n in every.items():
            if k % n == 0:
                suite.sample(name, tr)
        if k % NAV_EVERY == 0:
            out.append((tr, nav.update(t)))
    return out


def horizontal_error_m(tr, ns):
    n, e, _ = pymap3d.geodetic2ned(ns.lat_deg, ns.lon_deg, tr.alt_msl_m,
                                   tr.lat_deg, tr.lon_deg, tr.alt_msl_m)
    return n, e


def ideal_with(**gps):
    p = SensorParams.ideal()
    return SensorParams(ahrs=p.ahrs, gps=GpsParams(**{**{f: 0.0 for f in (
        "horizontal_noise_std_m", "vertical_noise_std_m", "correlation_time_s", "latency_s",
        "latlon_quantum_deg", "alt_quantum_m")}, **gps}), altimeter=p.altimeter,
        airspeed=p.airspeed)


def test_between_fixes_dead_reckoning_is_exact_for_steady_flight():
    run = fly(SensorParams.ideal(), NavParams(), 5.0, psi_rad=0.7, wind_e_m_s=3.0)
    for tr, ns in run:
        n, e = horizontal_error_m(tr, ns)
        assert math.hypot(n, e) < EXACT_TOL_M
        assert ns.vg_m_s == pytest.approx(tr.vg_m_s, rel=1e-12)
        assert ns.chi_rad == pytest.approx(tr.chi_rad, abs=1e-12)
        assert ns.alt_msl_m == pytest.approx(tr.alt_msl_m, abs=1e-9)
        assert ns.gps_valid


def test_gps_latency_is_compensated_by_carrying_the_fix_forward():
    # A fix 0.1 s old describes a point 3.5 m behind; the navigator adds the displacement
    # flown since its time of validity.
    run = fly(ideal_with(latency_s=0.1), NavParams(), 5.0, psi_rad=-1.2)
    errors = [math.hypot(*horizontal_error_m(tr, ns)) for tr, ns in run if tr.t_s >= 0.1]
    assert max(errors) < EXACT_TOL_M


def test_outage_in_east_wind_drifts_by_wind_times_outage_and_snaps_back():
    # North-bound, 4 m/s east wind (the section 7.5.3 disturbance), GPS lost 10 s .. 60 s.
    # Without GPS the navigator knows neither its velocity over ground nor the wind, so its
    # position drifts west of the truth by wind × outage = 4 m/s × 50 s = 200 m.
    wind, start, end = 4.0, 10.0, 60.0
    run = fly(ideal_with(outages_s=((start, end),)), NavParams(), 62.0, wind_e_m_s=wind)
    at = {round(tr.t_s, 2): (tr, ns) for tr, ns in run}
    n, e = horizontal_error_m(*at[59.98])
    # The navigator integrates each interval with the velocity of the sample at its end, so
    # the windless air velocity of the first outage sample (10.0 s) already covers the
    # interval 9.98 .. 10.0 s: drift = wind × (t − start + one navigator step).
    expected_e = -wind * (59.98 - start + NAV_EVERY * BASE_DT_S)
    assert e == pytest.approx(expected_e, abs=FLAT_EARTH_TOL_M)
    assert abs(n) < FLAT_EARTH_TOL_M
    assert not at[59.98][1].gps_valid and at[10.5][1].gps_valid
    assert at[11.02][1].gps_valid is False             # > gps_timeout_s after 9.75 s
    # GPS back at 60 s: snap back to the fix.
    n, e = horizontal_error_m(*at[60.0])
    assert math.hypot(n, e) < EXACT_TOL_M
    assert at[60.0][1].gps_valid
    # During the outage the measured course is the heading (no wind known): 0 rad.
    assert at[30.0][1].chi_rad == pytest.approx(0.0, abs=1e-12)
    assert at[30.0][1].vg_m_s == pytest.approx(35.0, abs=1e-12)


def test_gps_altitude_dead_reckons_with_the_unknown_angle_of_attack():
    # Level flight with θ = α = 2°: the air-relative climb rate from attitude alone is
    # V sin θ, so a GPS-derived altitude climbs away from the truth at V sin α.
    alpha = 2.0 * math.pi / 180.0
    tas, start, end = 35.0, 5.0, 45.0
    run = fly(ideal_with(outages_s=((start, end),)), NavParams(altitude_source="gps"), 46.0,
              tas_m_s=tas, theta_rad=alpha, alpha_rad=alpha)
    at = {round(tr.t_s, 2): (tr, ns) for tr, ns in run}
    tr, ns = at[44.98]
    expected = tas * math.sin(alpha) * (44.98 - start + NAV_EVERY * BASE_DT_S)
    assert ns.alt_msl_m - tr.alt_msl_m == pytest.approx(expected, abs=1e-6)
    tr, ns = at[45.0]
    assert ns.alt_msl_m == pytest.approx(tr.alt_msl_m, abs=1e-6)


def test_altimeter_altitude_survives_outage():
    run = fly(ideal_with(outages_s=((1.0, 20.0),)), NavParams(), 20.0,
              theta_rad=0.05, alpha_rad=0.02)
    # The 10 Hz altimeter value is held for up to 0.1 s while the truth climbs at
    # V sin(θ − α) = 35 × sin(0.03) ≈ 1.05 m/s: at most 0.105 m behind.
    hold_tol_m = 0.1 * 35.0 * math.sin(0.03) + 1e-9
    for tr, ns in run[1:]:
        assert 0.0 <= tr.alt_msl_m - ns.alt_msl_m <= hold_tol_m


def test_nan_until_first_samples_then_ready():
    suite = SensorSuite(SensorParams(), np.random.SeedSequence(0))
    nav = Navigator(NavParams(), suite)
    ns = nav.update(0.0)
    assert math.isnan(ns.phi_rad) and math.isnan(ns.lat_deg) and not nav.ready(0.0)
    for name in suite.rates_hz:
        suite.sample(name, truth_at(0.0))
    ns = nav.update(0.2)
    assert nav.ready(0.2) and math.isfinite(ns.lat_deg) and math.isfinite(ns.phi_rad)


def test_bad_params():
    with pytest.raises(ValueError, match=r"NavParams\.altitude_source"):
        NavParams(altitude_source="radar")
    with pytest.raises(ValueError, match=r"NavParams\.gps_timeout_s"):
        NavParams(gps_timeout_s=0.0)
