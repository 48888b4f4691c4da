"""Sensor models: rates, latency, noise, bias, quantisation, outages, dropouts, seeds."""
import math

import numpy as np
import pymap3d
import pytest

from harness.messages import Truth
from harness.fcc.sensors import (AhrsParams, AirspeedParams, AltimeterParams, BiasStep, GpsParams,
                             SensorParams, SensorSuite)

DEG = math.pi / 180.0
#: Samples used for the statistical checks.
N_STAT = 4000
#: A sample standard deviation from N normal draws has relative standard error 1/sqrt(2N);
#: accept 5 of those (a false alarm about once in 10^6 runs, and the seed is fixed anyway).
STD_REL_TOL = 5.0 / math.sqrt(2 * N_STAT)
#: A sample mean has standard error σ/sqrt(N); accept 5 of those.
MEAN_SIGMAS = 5.0 / math.sqrt(N_STAT)
#: Times are built from integer ticks; they agree to rounding only.
TIME_TOL_S = 1e-9


def make_truth(t_s=0.0, **kw):
    base = dict(t_s=t_s, lat_deg=33.6, lon_deg=73.1, alt_msl_m=500.0, north_m=0.0, east_m=0.0,
                phi_rad=0.1, theta_rad=0.05, psi_rad=1.0, p_rad_s=0.01, q_rad_s=-0.02,
                r_rad_s=0.03, v_north_m_s=20.0, v_east_m_s=28.0, v_down_m_s=-1.0, tas_m_s=35.0,
                alpha_rad=0.02, beta_rad=0.0, wind_n_m_s=0.0, wind_e_m_s=0.0, wind_d_m_s=0.0,
                vg_m_s=math.hypot(20.0, 28.0), chi_rad=math.atan2(28.0, 20.0),
                gamma_rad=0.03, climb_rate_m_s=1.0, rho_kg_m3=1.167, qbar_pa=715.0, nz_g=1.0,
                ax_m_s2=0.3, ay_m_s2=-0.2, az_m_s2=-9.8)
    base.update(kw)
    return Truth(**base)


def suite(params=None, seed=1):
    return SensorSuite(params or SensorParams(), np.random.SeedSequence(seed))


def run(s, name, n, truth_fn=make_truth):
    """Sample sensor ``name`` n times at its rate; return the delivered samples."""
    rate = s.rates_hz[name]
    out = []
    for k in range(n):
        t = k / rate
        s.sample(name, truth_fn(t))
        out.append(s.latest(name, t + 10.0))
    return out


def test_rates_default_to_appendix_a():
    # Appendix A Table 6 (AHRS 100 Hz, GPS 4 Hz) and the altimeter's 10 Hz.
    s = suite()
    assert s.rates_hz["ahrs"] == 100.0
    assert s.rates_hz["gps"] == 4.0
    assert s.rates_hz["altimeter"] == 10.0
    assert s.rates_hz["accel"] == 100.0      # the AHRS packet rate (Table 6)
    assert set(s.rates_hz) == {"ahrs", "gps", "altimeter", "airspeed", "accel"}


def test_ideal_sensors_return_truth():
    s = suite(SensorParams.ideal())
    tr = make_truth(0.5)
    for name in s.rates_hz:
        s.sample(name, tr)
    a = s.latest("ahrs", 0.5)
    assert (a.phi_rad, a.theta_rad, a.psi_rad) == (tr.phi_rad, tr.theta_rad, tr.psi_rad)
    assert (a.p_rad_s, a.q_rad_s, a.r_rad_s) == (tr.p_rad_s, tr.q_rad_s, tr.r_rad_s)
    assert (a.v_north_m_s, a.v_east_m_s, a.v_down_m_s) == (20.0, 28.0, -1.0)
    g = s.latest("gps", 0.5)
    assert g.valid and (g.lat_deg, g.lon_deg, g.alt_msl_m) == (33.6, 73.1, 500.0)
    h = s.latest("altimeter", 0.5)
    assert (h.alt_msl_m, h.climb_rate_m_s) == (500.0, 1.0)
    assert s.latest("airspeed", 0.5).tas_m_s == 35.0


def test_latency_delays_delivery():
    p = SensorParams.ideal()
    p = SensorParams(ahrs=AhrsParams(**{**_zero_ahrs(), "latency_s": 0.03}), gps=p.gps,
                     altimeter=p.altimeter, airspeed=p.airspeed)
    s = suite(p)
    assert s.latest("ahrs", 0.0) is None
    s.sample("ahrs", make_truth(0.0, phi_rad=0.2))
    s.sample("ahrs", make_truth(0.01, phi_rad=0.3))
    assert s.latest("ahrs", 0.029) is None
    assert s.latest("ahrs", 0.03).phi_rad == 0.2
    assert s.latest("ahrs", 0.035).phi_rad == 0.2
    assert s.latest("ahrs", 0.04).phi_rad == 0.3
    assert s.latest("ahrs", 0.04).t_s == 0.01   # time of validity, not of delivery


def _zero_ahrs(**kw):
    base = dict(attitude_noise_std_rad=0.0, heading_noise_std_rad=0.0, rate_noise_std_rad_s=0.0,
                velocity_noise_std_m_s=0.0, attitude_quantum_rad=0.0, rate_quantum_rad_s=0.0,
                velocity_quantum_m_s=0.0, latency_s=0.0)
    base.update(kw)
    return base


def test_ahrs_noise_and_bias_statistics():
    att_std, rate_std, vel_std = 0.3 * DEG, 0.2 * DEG, 0.15
    bias = (0.5 * DEG, -0.4 * DEG, 1.0 * DEG)
    p = SensorParams(ahrs=AhrsParams(**_zero_ahrs(attitude_noise_std_rad=att_std,
                                                 heading_noise_std_rad=att_std,
                                                 rate_noise_std_rad_s=rate_std,
                                                 velocity_noise_std_m_s=vel_std),
                                     attitude_bias_rad=bias))
    samples = run(suite(p), "ahrs", N_STAT)
    tr = make_truth()
    err_phi = np.array([a.phi_rad for a in samples]) - tr.phi_rad
    err_q = np.array([a.q_rad_s for a in samples]) - tr.q_rad_s
    err_vn = np.array([a.v_north_m_s for a in samples]) - tr.v_north_m_s
    err_psi = np.array([a.psi_rad for a in samples]) - tr.psi_rad
    for err, std in ((err_phi, att_std), (err_q, rate_std), (err_vn, vel_std)):
        assert abs(err.std() / std - 1.0) < STD_REL_TOL
    assert abs(err_phi.mean() - bias[0]) < MEAN_SIGMAS * att_std
    assert abs(err_psi.mean() - bias[2]) < MEAN_SIGMAS * att_std
    assert abs(err_q.mean()) < MEAN_SIGMAS * rate_std


def test_quantisation_steps():
    # Altimeter: 0.1 m and 0.1 m/s, read off the RC-ALTPro3 sentence of Appendix A.
    s = suite(SensorParams(altimeter=AltimeterParams(noise_std_m=0.0, latency_s=0.0,
                                                     climb_rate_noise_std_m_s=0.0)))
    s.sample("altimeter", make_truth(alt_msl_m=490.7349, climb_rate_m_s=2.2601))
    h = s.latest("altimeter", 0.0)
    assert h.alt_msl_m == pytest.approx(490.7, abs=1e-9)
    assert h.climb_rate_m_s == pytest.approx(2.3, abs=1e-9)
    # AHRS angles: 2-byte field over a full turn (Table 6).
    q = 2 * math.pi / 65536
    s = suite(SensorParams(ahrs=AhrsParams(**_zero_ahrs(attitude_quantum_rad=q))))
    s.sample("ahrs", make_truth(phi_rad=0.123456))
    phi = s.latest("ahrs", 0.0).phi_rad
    assert abs(phi - 0.123456) <= q / 2
    assert phi / q == pytest.approx(round(phi / q), abs=1e-6)


def test_heading_wraps_to_pi():
    s = suite(SensorParams(ahrs=AhrsParams(**_zero_ahrs(), attitude_bias_rad=(0, 0, 0.2))))
    s.sample("ahrs", make_truth(psi_rad=math.pi - 0.1))
    assert s.latest("ahrs", 0.0).psi_rad == pytest.approx(-math.pi + 0.1, abs=1e-12)


def test_gps_error_statistics_in_metres():
    # White GPS error (correlation time 0): its size in metres, measured with pymap3d's
    # independent geodetic->NED conversion, has the configured standard deviation.
    h_std, v_std = 2.0, 4.0
    p = SensorParams(gps=GpsParams(horizontal_noise_std_m=h_std, vertical_noise_std_m=v_std,
                                   correlation_time_s=0.0, latency_s=0.0,
                                   latlon_quantum_deg=0.0, alt_quantum_m=0.0))
    fixes = run(suite(p), "gps", N_STAT)
    tr = make_truth()
    ned = np.array([pymap3d.geodetic2ned(f.lat_deg, f.lon_deg, f.alt_msl_m,
                                         tr.lat_deg, tr.lon_deg, tr.alt_msl_m) for f in fixes])
    assert abs(ned[:, 0].std() / h_std - 1.0) < STD_REL_TOL
    assert abs(ned[:, 1].std() / h_std - 1.0) < STD_REL_TOL
    assert abs(ned[:, 2].std() / v_std - 1.0) < STD_REL_TOL
    # White: neighbouring fixes uncorrelated (|r| < 5/sqrt(N)).
    r = np.corrcoef(ned[:-1, 0], ned[1:, 0])[0, 1]
    assert abs(r) < MEAN_SIGMAS


def test_gps_gauss_markov_correlation():
    # First-order Gauss-Markov: lag-1 autocorrelation exp(-Δt/τ) at Δt = 0.25 s.
    tau = 2.0
    p = SensorParams(gps=GpsParams(horizontal_noise_std_m=1.0, correlation_time_s=tau,
                                   latency_s=0.0, latlon_quantum_deg=0.0, alt_quantum_m=0.0))
    fixes = run(suite(p), "gps", 20000)
    tr = make_truth()
    north = np.array([pymap3d.geodetic2ned(f.lat_deg, f.lon_deg, f.alt_msl_m, tr.lat_deg,
                                           tr.lon_deg, tr.alt_msl_m)[0] for f in fixes])
    r = np.corrcoef(north[:-1], north[1:])[0, 1]
    expected = math.exp(-0.25 / tau)
    # The estimate of r has a standard error of about (1 - r²)/sqrt(N_eff) with
    # N_eff = N (1 - r)/(1 + r); accept 5 of those.
    n_eff = len(north) * (1 - expected) / (1 + expected)
    assert abs(r - expected) < 5 * (1 - expected ** 2) / math.sqrt(n_eff)
    # Stationary spread: the configured 1 m. For an AR(1) sequence with lag-1 correlation a the
    # sample variance has relative standard error sqrt(2 (1 + a²) / (N (1 − a²))), half that
    # for the standard deviation; accept 5 of those (about 7 % here), so that a driving noise
    # of the wrong size (e.g. sqrt(1 − a²) left out: 2.1x) fails, not only a wrong correlation.
    a = expected
    rel_se = 0.5 * math.sqrt(2 * (1 + a * a) / (len(north) * (1 - a * a)))
    assert abs(north.std() / 1.0 - 1.0) < 5 * rel_se


def test_outage_invalidates_gps_and_ahrs_velocity_but_keeps_noise_stream():
    window = (1.0, 2.0)
    base = SensorParams()
    out = SensorParams(gps=GpsParams(outages_s=(window,)))
    s_base, s_out = suite(base, seed=7), suite(out, seed=7)
    for k in range(16):                              # 0 .. 3.75 s at 4 Hz
        t = k * 0.25
        for s in (s_base, s_out):
            s.sample("gps", make_truth(t))
        fb, fo = s_base.latest("gps", t + 1), s_out.latest("gps", t + 1)
        if window[0] <= t < window[1]:
            assert not fo.valid and math.isnan(fo.lat_deg)
        else:
            assert fo.valid and (fo.lat_deg, fo.lon_deg, fo.alt_msl_m) == (
                fb.lat_deg, fb.lon_deg, fb.alt_msl_m)
    for t, valid in ((0.99, True), (1.0, False), (1.99, False), (2.0, True)):
        s_out.sample("ahrs", make_truth(t))
        a = s_out.latest("ahrs", t + 1)
        assert a.velocity_valid is valid
        assert math.isnan(a.v_north_m_s) is (not valid)
        assert math.isfinite(a.phi_rad)              # attitude survives the outage


def test_dropout_fraction():
    prob = 0.3
    fixes = run(suite(SensorParams(gps=GpsParams(dropout_probability=prob))), "gps", N_STAT)
    lost = sum(not f.valid for f in fixes) / len(fixes)
    # Binomial: standard error sqrt(p(1-p)/N); accept 5 of those.
    assert abs(lost - prob) < 5 * math.sqrt(prob * (1 - prob) / N_STAT)


def test_groundspeed_scale_is_the_chapter6_ten_percent():
    # (6.17): V̂g ≈ 1.1 Vg. Horizontal velocity scaled, vertical untouched.
    p = SensorParams.ideal()
    p = SensorParams(ahrs=p.ahrs, gps=p.gps, altimeter=p.altimeter, airspeed=p.airspeed,
                     groundspeed_scale=1.1)
    s = suite(p)
    tr = make_truth()
    s.sample("ahrs", tr)
    a = s.latest("ahrs", 0.0)
    assert math.hypot(a.v_north_m_s, a.v_east_m_s) == pytest.approx(1.1 * tr.vg_m_s, rel=1e-12)
    assert math.atan2(a.v_east_m_s, a.v_north_m_s) == pytest.approx(tr.chi_rad, abs=1e-12)
    assert a.v_down_m_s == tr.v_down_m_s


def test_bias_step():
    ideal = SensorParams.ideal()
    p = SensorParams(ahrs=ideal.ahrs, gps=ideal.gps, altimeter=ideal.altimeter,
                     airspeed=ideal.airspeed,
                     bias_steps=(BiasStep(2.0, "altimeter", "alt_msl_m", 15.0),
                                 BiasStep(1.0, "ahrs", "phi_rad", 0.05)))
    s = suite(p)
    for t, alt_bias, phi_bias in ((1.9, 0.0, 0.05), (2.0, 15.0, 0.05), (0.5, 0.0, 0.0)):
        tr = make_truth(t)
        s.sample("altimeter", tr)
        s.sample("ahrs", tr)
        assert s.latest("altimeter", t).alt_msl_m - tr.alt_msl_m == pytest.approx(alt_bias)
        assert s.latest("ahrs", t).phi_rad - tr.phi_rad == pytest.approx(phi_bias)


def test_same_seed_same_samples_other_seed_differs():
    def draw(seed):
        s = suite(SensorParams(), seed)
        return [(a.phi_rad, a.v_east_m_s) for a in run(s, "ahrs", 50)] + \
               [(f.lat_deg, f.alt_msl_m) for f in run(s, "gps", 10)]
    assert draw(3) == draw(3)
    assert draw(3) != draw(4)


@pytest.mark.parametrize("make, word", [
    (lambda: AhrsParams(rate_hz=0.0), "AhrsParams.rate_hz"),
    (lambda: AhrsParams(attitude_noise_std_rad=-1.0), "AhrsParams.attitude_noise_std_rad"),
    (lambda: AhrsParams(rate_bias_rad_s=(0.0, 0.0)), "AhrsParams.rate_bias_rad_s"),
    (lambda: GpsParams(outages_s=((5.0, 2.0),)), "GpsParams.outages_s"),
    (lambda: GpsParams(dropout_probability=1.5), "GpsParams.dropout_probability"),
    (lambda: AltimeterParams(latency_s=math.nan), "AltimeterParams.latency_s"),
    (lambda: AirspeedParams(noise_std_m_s=-0.1), "AirspeedParams.noise_std_m_s"),
    (lambda: BiasStep(1.0, "gps", "phi_rad", 0.1), "BiasStep.field"),
    (lambda: BiasStep(1.0, "imu", "phi_rad", 0.1), "BiasStep.sensor"),
    (lambda: SensorParams(groundspeed_scale=0.0), "SensorParams.groundspeed_scale"),
])
def test_bad_parameters_raise_value_error_naming_the_field(make, word):
    with pytest.raises(ValueError, match=word.replace(".", r"\.")):
        make()


def test_unknown_sensor_name():
    with pytest.raises(ValueError, match="unknown sensor"):
        suite().sample("lidar", make_truth())


@pytest.mark.parametrize("case", ["default", "nan_rate", "no_attitude_quantum", "outage"])
def test_ahrs_packet_is_truth_plus_error_quantised_field_by_field(case):
    # Independent of the packet code's fast path: each field rebuilt here as
    # quantise(truth + noise, q) with the suite's own noise row, including a non-finite
    # field (quantise leaves it) and a zero quantum (no rounding).
    from harness.fcc.sensors.base import quantise
    from guidance.units import wrap_pi
    kw = {"attitude_quantum_rad": 0.0} if case == "no_attitude_quantum" else {}
    gps = GpsParams(outages_s=((0.0, 1.0),)) if case == "outage" else GpsParams()
    s = suite(SensorParams(ahrs=AhrsParams(latency_s=0.0, **kw), gps=gps), seed=4)
    ahrs = s.sensors["ahrs"]
    p = ahrs.params
    for k in range(200):
        tr = make_truth(k * 0.01, phi_rad=3.1 + 0.001 * k, psi_rad=-3.0 - 0.002 * k,
                        q_rad_s=math.nan if case == "nan_rate" else -0.02)
        ahrs.sample(tr)
        item = ahrs.queue[-1][1]
        n = item[-1]
        got = s.latest("ahrs", tr.t_s)
        want_att = (quantise(wrap_pi(tr.phi_rad + p.attitude_noise_std_rad * n[0]),
                             p.attitude_quantum_rad),
                    quantise(tr.theta_rad + p.attitude_noise_std_rad * n[1],
                             p.attitude_quantum_rad),
                    wrap_pi(quantise(wrap_pi(tr.psi_rad + p.heading_noise_std_rad * n[2]),
                                     p.attitude_quantum_rad)))
        want_rate = tuple(quantise(x + p.rate_noise_std_rad_s * n[3 + i], p.rate_quantum_rad_s)
                          for i, x in enumerate((tr.p_rad_s, tr.q_rad_s, tr.r_rad_s)))
        assert (got.phi_rad, got.theta_rad, got.psi_rad) == want_att
        assert (got.p_rad_s, got.r_rad_s) == (want_rate[0], want_rate[2])
        assert got.q_rad_s == want_rate[1] or (math.isnan(got.q_rad_s)
                                               and math.isnan(want_rate[1]))
        if case == "outage" and tr.t_s < 1.0 - 1e-9:
            assert not got.velocity_valid and math.isnan(got.v_north_m_s)
        else:
            want_v = quantise(tr.v_north_m_s * s.params.groundspeed_scale
                              + p.velocity_noise_std_m_s * n[6], p.velocity_quantum_m_s)
            assert got.velocity_valid and got.v_north_m_s == want_v


def test_a_sensor_field_written_in_degrees_is_refused_with_the_degrees_written():
    # the refusal showed only the radian value the component checks (-0.01745...)
    from harness.config.scenario import ScenarioError, load_scenario
    with pytest.raises(ScenarioError) as info:
        load_scenario("straight_108m", {"sensors.ahrs.attitude_noise_std_deg": -1.0})
    msg = str(info.value)
    assert "field 'sensors.ahrs.attitude_noise_std_deg'" in msg
    assert "(the file's attitude_noise_std_deg = -1.0 deg; the component checks its " \
           "attitude_noise_std_rad in rad)" in msg
    with pytest.raises(ScenarioError) as info:
        load_scenario("straight_108m", {"sensors.ahrs.attitude_bias_deg": [200.0, 0.0, 0.0]})
    assert "attitude_bias_deg = [200.0, 0.0, 0.0] deg" in str(info.value)
