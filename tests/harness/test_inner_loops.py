"""Inner loops without JSBSim: discretisation, bumpless start, signs, limits, modes."""
import dataclasses
import math
import subprocess
import sys
from dataclasses import dataclass, replace

import numpy as np
import pytest
from scipy import signal

from harness.fcc.autopilot import (AirspeedLoopParams, Autopilot, ContinuousTF, DiscreteFilter,
                                 InnerLoopParams, YawLoopParams, thesis_pitch_loop,
                                 thesis_roll_loop)
from harness.fcc.filters import _tustin
from harness.messages import AutopilotReference, NavState

DEG = math.pi / 180.0
#: Rounding of the printed continuous K1 coefficients (153.5, 1.402e4, 3.354e5) moves the
#: discrete coefficients by up to about 1e-4 (checked by discretising the printed K1).
K1_ROUNDING_TOL = 1e-4


def printed_tol(values):
    """Half a unit in the 4th significant digit of each printed value (Appendix B prints 4)."""
    return np.array([0.5 * 10.0 ** (math.floor(math.log10(abs(v))) - 3) for v in values])

# Appendix B, pitch loop: K1_z = Klead_θ × Filter_θ discretised, and Klag_z.
THESIS_K1Z_NUM = (0.2675, 0.2848, -0.2327, -0.2501)
THESIS_K1Z_DEN = (1.0, -1.524, 0.9293, -0.2504)
THESIS_KLAGZ_NUM = (1.507, -1.492)
THESIS_KLAGZ_DEN = (1.0, -0.9995)


def k1_continuous():
    p = thesis_pitch_loop()
    return ContinuousTF(tuple(np.polymul(p.lead.num, p.filter.num)),
                        tuple(np.polymul(p.lead.den, p.filter.den)))


def test_tustin_reproduces_the_thesis_discrete_pitch_compensators_at_100_hz():
    # The printed K1_z and Klag_z are the Tustin transforms at T = 0.01 s (100 Hz, the AHRS
    # rate), not at the 20 ms of CONTROL() in Table 7.
    k1 = DiscreteFilter.from_continuous(k1_continuous(), 0.01)
    lag = DiscreteFilter.from_continuous(thesis_pitch_loop().lag, 0.01)
    for ours, printed in ((k1.b, THESIS_K1Z_NUM), (k1.a, THESIS_K1Z_DEN)):
        assert np.all(np.abs(np.subtract(ours, printed)) <= printed_tol(printed) + K1_ROUNDING_TOL)
    for ours, printed in ((lag.b, THESIS_KLAGZ_NUM), (lag.a, THESIS_KLAGZ_DEN)):
        assert np.all(np.abs(np.subtract(ours, printed)) <= printed_tol(printed))


def test_at_50_hz_the_coefficients_differ_from_the_printed_ones():
    # The same transfer functions at the 50 Hz loop rate: Klag_z pole exp-like at 0.9990,
    # not 0.9995, and K1_z is a different filter. Our loops use the loop rate.
    k1 = DiscreteFilter.from_continuous(k1_continuous(), 0.02)
    lag = DiscreteFilter.from_continuous(thesis_pitch_loop().lag, 0.02)
    # Tustin pole of (s + 0.05) at T: (1 − 0.05 T/2)/(1 + 0.05 T/2).
    assert lag.a[1] == pytest.approx(-(1 - 0.0005) / (1 + 0.0005), abs=1e-12)
    assert abs(lag.a[1] - THESIS_KLAGZ_DEN[1]) > 5 * printed_tol(THESIS_KLAGZ_DEN)[1]
    assert max(abs(np.subtract(k1.a, THESIS_K1Z_DEN))) > 0.5


@pytest.mark.parametrize("tf", [thesis_roll_loop().filter, thesis_roll_loop().lead,
                                thesis_roll_loop().lag, thesis_pitch_loop().lag, k1_continuous()])
def test_discrete_filter_matches_scipy_dlsim_and_keeps_dc_gain(tf):
    dt = 0.02
    f = DiscreteFilter.from_continuous(tf, dt)
    assert f.dc_gain == pytest.approx(tf.dc_gain, rel=1e-9)   # Tustin maps s = 0 to z = 1
    u = np.sin(np.arange(200) * 0.37) + (np.arange(200) > 50)
    y = np.array([f.step(x) for x in u])
    num, den, _ = signal.cont2discrete((tf.num, tf.den), dt, method="bilinear")
    _, y_ref = signal.dlsim((np.ravel(num), den, dt), u)
    np.testing.assert_allclose(y, np.ravel(y_ref), rtol=1e-9, atol=1e-12)


def _compensators_of_the_harness():
    """Every continuous compensator the default and thesis inner loops discretise."""
    from harness.fcc.autopilot import InnerLoopParams
    tfs = {}

    def walk(obj, name):
        if isinstance(obj, ContinuousTF):
            tfs[name] = obj
        elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
            for f in dataclasses.fields(obj):
                walk(getattr(obj, f.name), f"{name}.{f.name}")

    for label, params in (("default", InnerLoopParams()), ("thesis_roll", thesis_roll_loop()),
                          ("thesis_pitch", thesis_pitch_loop())):
        walk(params, label)
    tfs["k1"] = k1_continuous()
    return tfs


def test_tustin_is_scipy_cont2discrete_to_the_last_bit():
    # Independent computation: scipy.signal.cont2discrete(method="bilinear"), which the
    # harness no longer imports at run time. Bit-for-bit, so that telemetry does not move.
    rng = np.random.default_rng(7)
    cases = [(tf.num, tf.den) for tf in _compensators_of_the_harness().values()]
    assert len(cases) >= 8                     # the roll, pitch, yaw and n_z compensators
    for _ in range(400):
        k = int(rng.integers(1, 4))
        m = int(rng.integers(1, k + 1))
        cases.append((tuple(rng.normal(size=m) * 10 ** rng.uniform(-2, 2)),
                      tuple(np.r_[rng.uniform(0.1, 3.0), rng.normal(size=k - 1)
                                  * 10 ** rng.uniform(-2, 2)])))
    for num, den in cases:
        for dt in (0.005, 0.01, 0.02, 0.1):
            b, a, _ = signal.cont2discrete((num, den), dt, method="bilinear")
            ours = _tustin.__wrapped__(tuple(map(float, num)), tuple(map(float, den)), dt)
            assert ours == (tuple(np.ravel(b).tolist()), tuple(np.ravel(a).tolist())), (num, den)


def test_a_run_does_not_import_scipy():
    # scipy.signal alone is 0.8 s of CPU at start-up; the flight path needs none of scipy
    code = ("import sys, harness.sim.runner, harness.api, harness.cli; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'scipy'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"


def test_reset_gives_steady_state():
    f = DiscreteFilter.from_continuous(k1_continuous(), 0.02)
    y0 = f.reset(0.3)
    for _ in range(10):
        assert f.step(0.3) == pytest.approx(y0, rel=1e-12)
    assert y0 == pytest.approx(0.3 * k1_continuous().dc_gain, rel=1e-12)


@dataclass(frozen=True)
class FakeTrim:
    aileron_rad: float = 0.001
    elevator_rad: float = -0.02
    rudder_rad: float = 0.003
    throttle_norm: float = 0.43
    theta_rad: float = 0.01
    alt_msl_m: float = 500.0


def nav(**kw):
    base = dict(t_s=0.0, lat_deg=33.6, lon_deg=73.1, alt_msl_m=500.0, phi_rad=0.0,
                theta_rad=0.01, psi_rad=0.0, p_rad_s=0.0, q_rad_s=0.0, r_rad_s=0.0,
                v_north_m_s=35.0, v_east_m_s=0.0, v_down_m_s=0.0, vg_m_s=35.0, chi_rad=0.0,
                gamma_rad=0.0, climb_rate_m_s=0.0, tas_m_s=35.0)
    base.update(kw)
    return NavState(**base)


def test_bumpless_start_outputs_equal_trim():
    trim = FakeTrim()
    ap = Autopilot(InnerLoopParams(yaw=YawLoopParams(mode="damper", yaw_damper_gain_rad_per_rad_s=0.2,
                                                     aileron_to_rudder=0.1)), trim)
    ref = AutopilotReference(phi_ref_rad=0.0, tas_ref_m_s=35.0)
    for k in range(100):
        if k % 5 == 0:
            assert ap.update_outer(ref, nav()) == pytest.approx(trim.theta_rad, abs=1e-15)
        cmd = ap.update_inner(ref, nav())
        assert cmd.aileron_rad == pytest.approx(trim.aileron_rad, abs=1e-15)
        assert cmd.elevator_rad == pytest.approx(trim.elevator_rad, abs=1e-15)
        assert cmd.rudder_rad == pytest.approx(trim.rudder_rad, abs=1e-15)
        assert cmd.throttle_norm == pytest.approx(trim.throttle_norm, abs=1e-15)


def test_signs_roll_right_and_nose_up():
    # JSBSim convention on the YAK-54 model: +aileron rolls right, +elevator pitches down.
    ap = Autopilot(InnerLoopParams(), FakeTrim())
    ap.update_outer(AutopilotReference(theta_ref_rad=0.1), nav())
    cmd = ap.update_inner(AutopilotReference(phi_ref_rad=0.2, theta_ref_rad=0.1), nav())
    assert cmd.aileron_rad > FakeTrim.aileron_rad
    assert cmd.elevator_rad < FakeTrim.elevator_rad


def test_reference_and_surface_limits():
    p = InnerLoopParams()
    ap = Autopilot(p, FakeTrim())
    ap2 = Autopilot(p, FakeTrim())
    # φ_ref beyond 35° is treated as 35°.
    c1 = ap.update_inner(AutopilotReference(phi_ref_rad=80 * DEG), nav())
    c2 = ap2.update_inner(AutopilotReference(phi_ref_rad=35 * DEG), nav())
    assert c1 == c2
    # A huge attitude error saturates the surfaces at their limits.
    for _ in range(50):
        c = ap.update_inner(AutopilotReference(phi_ref_rad=35 * DEG), nav(phi_rad=-1.0,
                                                                           theta_rad=1.0))
    assert c.aileron_rad == p.aileron_limit_rad
    assert ap.update_outer(AutopilotReference(theta_ref_rad=1.0), nav()) == p.theta_ref_max_rad
    assert ap.update_outer(AutopilotReference(theta_ref_rad=-1.0), nav()) == p.theta_ref_min_rad


def test_altitude_loop_climbs_when_low_and_enters_bumplessly():
    trim = FakeTrim()
    ap = Autopilot(InnerLoopParams(), trim)
    th = ap.update_outer(AutopilotReference(theta_ref_rad=0.05), nav())
    # Switch to altitude mode at zero altitude error: θ_ref stays where it was.
    assert ap.update_outer(AutopilotReference(alt_ref_m=500.0), nav()) == pytest.approx(th)
    # 20 m low: θ_ref rises (Klag_alt > 0) and keeps rising (lag ≈ integral action).
    ups = [ap.update_outer(AutopilotReference(alt_ref_m=520.0), nav()) for _ in range(20)]
    assert all(b > a for a, b in zip(ups, ups[1:])) and ups[0] > th


def test_altitude_hold_defaults_to_trim_altitude():
    ap = Autopilot(InnerLoopParams(), FakeTrim())
    th = [ap.update_outer(AutopilotReference(), nav(alt_msl_m=490.0)) for _ in range(5)]
    assert th[-1] > FakeTrim.theta_rad


def test_throttle_fixed_and_airspeed_loop():
    trim = FakeTrim()
    ap = Autopilot(InnerLoopParams(), trim)
    assert ap.update_inner(AutopilotReference(throttle_fixed=0.6), nav()).throttle_norm == 0.6
    ap = Autopilot(InnerLoopParams(), trim)
    t = [ap.update_inner(AutopilotReference(tas_ref_m_s=37.0), nav(tas_m_s=35.0)).throttle_norm
         for _ in range(10)]
    a = AirspeedLoopParams()
    # PI: first step kp·e + ki·e·dt above trim, then growing by ki·e·dt per step.
    assert t[0] == pytest.approx(trim.throttle_norm + a.kp_per_m_s * 2 + a.ki_per_m * 2 * 0.02)
    assert t[-1] - t[-2] == pytest.approx(a.ki_per_m * 2 * 0.02)


def test_airspeed_integrator_does_not_wind_up_at_full_throttle():
    ap = Autopilot(InnerLoopParams(), FakeTrim())
    for _ in range(5000):
        c = ap.update_inner(AutopilotReference(tas_ref_m_s=60.0), nav(tas_m_s=35.0))
    assert c.throttle_norm == 1.0
    # Once the error reverses the throttle leaves the limit at once.
    c = ap.update_inner(AutopilotReference(tas_ref_m_s=30.0), nav(tas_m_s=35.0))
    assert c.throttle_norm < 1.0


def test_yaw_damper_opposes_yaw_rate_and_washes_out():
    # Positive rudder yaws nose left on this model (Cnδr < 0): a positive r gets +δr.
    trim = FakeTrim()
    for mode in ("damper", "coordinated"):
        ap = Autopilot(InnerLoopParams(yaw=YawLoopParams(mode=mode,
                                                         yaw_damper_gain_rad_per_rad_s=0.3)), trim)
        rud = [ap.update_inner(AutopilotReference(), nav(r_rad_s=0.1, ay_m_s2=0.0)).rudder_rad
               - trim.rudder_rad for _ in range(500)]
        assert rud[0] > 0.0
        assert abs(rud[-1]) < 1e-3 * rud[0]        # a steady turn rate passes after 10 τ


def test_yaw_off_holds_trim_rudder():
    trim = FakeTrim()
    ap = Autopilot(InnerLoopParams(yaw=YawLoopParams(mode="off")), trim)
    for _ in range(50):
        c = ap.update_inner(AutopilotReference(phi_ref_rad=0.5), nav(r_rad_s=0.2, ay_m_s2=1.0))
        assert c.rudder_rad == trim.rudder_rad


def test_coordinated_rudder_feedforward_and_ay_integrator():
    # A commanded right turn (r > 0) needs negative rudder (nose right: K_ff < 0); a positive
    # lateral specific force winds the integrator towards positive rudder (through β, the
    # steady effect of +δr on a_y is negative), clamped at its limit.
    trim = FakeTrim()
    yaw = YawLoopParams(yaw_damper_gain_rad_per_rad_s=0.0)
    phi_ref = 30.0 * DEG
    ap = Autopilot(InnerLoopParams(yaw=yaw), trim)
    c = ap.update_inner(AutopilotReference(phi_ref_rad=phi_ref), nav(tas_m_s=35.0, ay_m_s2=0.0))
    k_ff = yaw.gains(35.0)[1]
    assert c.rudder_rad - trim.rudder_rad == pytest.approx(k_ff * 9.80665 * math.sin(phi_ref) / 35.0)
    assert yaw.gains(32.5)[1] == pytest.approx(0.5 * (yaw.turn_feedforward_rad_per_rad_s[0]
                                                      + yaw.turn_feedforward_rad_per_rad_s[1]))
    ap = Autopilot(InnerLoopParams(yaw=yaw), trim)
    out = [ap.update_inner(AutopilotReference(), nav(tas_m_s=35.0, ay_m_s2=0.5)).rudder_rad
           - trim.rudder_rad for _ in range(2000)]
    assert out[1] > out[0] > 0.0
    assert out[1] - out[0] == pytest.approx(yaw.gains(35.0)[2] * 0.5 * 0.02)
    assert out[-1] == pytest.approx(yaw.ay_integral_limit_rad)


def test_yaw_schedule_validated():
    with pytest.raises(ValueError, match="turn_feedforward_rad_per_rad_s"):
        YawLoopParams(turn_feedforward_rad_per_rad_s=(0.1, 0.2))
    with pytest.raises(ValueError, match="mode"):
        YawLoopParams(mode="on")


def test_nan_navigation_holds_last_command():
    ap = Autopilot(InnerLoopParams(), FakeTrim())
    c0 = ap.update_inner(AutopilotReference(phi_ref_rad=0.1), nav())
    c1 = ap.update_inner(AutopilotReference(phi_ref_rad=0.3), nav(phi_rad=math.nan))
    assert c1 == c0


def test_bad_params_raise():
    with pytest.raises(ValueError, match="InnerLoopParams.phi_ref_max_rad"):
        InnerLoopParams(phi_ref_max_rad=-1.0)
    with pytest.raises(ValueError, match="surface_sign"):
        replace(thesis_roll_loop(), surface_sign=2.0)
    with pytest.raises(ValueError, match="proper"):
        ContinuousTF((1.0, 2.0, 3.0), (1.0, 1.0))
    with pytest.raises(ValueError, match="inner_dt_s"):
        Autopilot(InnerLoopParams(), FakeTrim(), inner_dt_s=0.0)


def test_yaw_gain_schedule_is_the_piecewise_linear_table_of_each_gain():
    # independent computation: numpy's interp (held at the ends), and the one-table look-up
    from harness.fcc.autopilot import _interp
    p = YawLoopParams()
    v = p.schedule_tas_m_s
    tables = (p.yaw_damper_gain_rad_per_rad_s, p.turn_feedforward_rad_per_rad_s,
              p.ay_integral_gain_rad_per_m_s)
    for x in list(np.linspace(v[0] - 5.0, v[-1] + 5.0, 2001)) + list(v):
        got = p.gains(x)
        assert got == tuple(_interp(x, v, g) for g in tables)        # one table at a time
        assert got == pytest.approx(tuple(np.interp(x, v, g) for g in tables), abs=1e-12)
    mid = v[len(v) // 2]
    assert p.gains(math.nan) == p.gains(mid) == p.gains(math.inf)   # no airspeed: the middle


@pytest.mark.parametrize("table, den", [
    ("roll.lag", [1.0, 0.0]),          # an integrator: "DiscreteFilter.reset: no finite
    ("pitch.filter", [1.0, -100.0]),   # steady state" / "Singular matrix", naming no field
    ("altitude.lag", [1.0, 0.0]),
])
def test_a_compensator_without_a_steady_state_is_refused_naming_its_table(table, den):
    from harness.config.scenario import ScenarioError, load_scenario
    with pytest.raises(ScenarioError) as info:
        load_scenario("straight_108m", {f"autopilot.loops.{table}.num": [1.0],
                                        f"autopilot.loops.{table}.den": den})
    msg = str(info.value)
    assert f"field 'autopilot.loops.{table}'" in msg
    assert "must be stable with a finite DC gain" in msg
