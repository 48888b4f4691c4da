"""Load-factor tracking (``pitch_mode = "nz"``, issue 10): the law's message, the loop's
parameters, its margins on the linear model, its step on JSBSim and the 3-D flights."""
from __future__ import annotations

import math

import numpy as np
import pytest

from guidance.laws.lateral import SmcLateralParams, smc_lateral
from guidance.laws.vertical import Smc3dParams, SmcLongitudinalParams, smc_3d, smc_longitudinal
from guidance.messages import MeasuredMotion, PathErrors
from harness.fcc import loop_analysis as la
from harness.fcc import loop_flights as lf
from harness.fcc.autopilot import (Autopilot, InnerLoopParams, NzLoopParams,
                                   NZ_SCHEDULE_TAS_M_S)
from harness.jsbsim.linear_model import linearise
from harness.messages import AutopilotReference, NavState

#: MIL-F-9490D margins the loops are held to.
GM_MIN_DB, PM_MIN_DEG = 6.0, 45.0
INNER_DT_S, OUTER_DT_S = 0.02, 0.1
AIRFRAME = dict(mass_kg=11.0, s_ref_m2=1.0126, cl_alpha_per_rad=4.5465, cl0=0.147)
#: The thesis's vertical gains (section 7.5.1).
THESIS_VERTICAL = dict(c3=0.17, c4=0.69, k_delta=1.2, k_prop=0.5, eps=0.4)
#: Command gain the 3-D scenarios fly (scenarios/3d_*.toml).
SCENARIO_COMMAND_GAIN = 0.25


@pytest.fixture(scope="module")
def models():
    return {v: linearise(v) for v in NZ_SCHEDULE_TAS_M_S}


def _nz_params(**kw) -> InnerLoopParams:
    return InnerLoopParams(pitch_mode="nz", nz=NzLoopParams(**kw))


# ---------------------------------------------------------------------------- the message
def test_vertical_laws_give_their_load_factor_as_nz_ref_and_lateral_laws_nan():
    e = PathErrors(ye_m=20.0, chie_rad=-0.1, chip_rad=0.0, ze_m=8.0, gammae_rad=0.02)
    m = MeasuredMotion(vg_m_s=35.0, va_m_s=35.0)
    c3 = smc_3d(e, m, Smc3dParams(**AIRFRAME))
    cl = smc_longitudinal(e, m, SmcLongitudinalParams(**AIRFRAME))
    for c in (c3, cl):
        assert math.isfinite(c.nz_ref_g)
        assert c.nz_ref_g == c.load_factor_req
        assert c.nz_ref_g == pytest.approx(c.lift_req_n / (AIRFRAME["mass_kg"] * 9.80665))
    assert math.isnan(smc_lateral(e, m, SmcLateralParams()).nz_ref_g)


# ---------------------------------------------------------------------------- parameters
@pytest.mark.parametrize("kw, field", [
    (dict(command_gain=0.0), "command_gain"), (dict(command_gain=1.5), "command_gain"),
    (dict(nz_kp_rad_s_per_g=-0.1), "nz_kp_rad_s_per_g"),
    (dict(elevator_per_g_rad=(-0.05, -0.04)), "elevator_per_g_rad"),
    (dict(nz_min_g=1.2), "nz_min_g"),
])
def test_bad_nz_parameters_are_refused_with_the_field_named(kw, field):
    with pytest.raises(ValueError, match=field):
        NzLoopParams(**kw)


def test_bad_pitch_mode_is_refused():
    with pytest.raises(ValueError, match="pitch_mode"):
        InnerLoopParams(pitch_mode="alpha")


class _Trim:
    aileron_rad, elevator_rad, rudder_rad, throttle_norm = 0.0, 0.003, 0.0, 0.4
    theta_rad, alt_msl_m = 0.0, 500.0


def _nav(nz_g=1.0, q=0.0, theta=0.0, tas=35.0):
    return NavState(t_s=0.0, lat_deg=33.0, lon_deg=73.0, alt_msl_m=500.0, phi_rad=0.0,
                    theta_rad=theta, psi_rad=0.0, p_rad_s=0.0, q_rad_s=q, r_rad_s=0.0,
                    v_north_m_s=tas, v_east_m_s=0.0, v_down_m_s=0.0, vg_m_s=tas, chi_rad=0.0,
                    gamma_rad=0.0, climb_rate_m_s=0.0, tas_m_s=tas, nz_g=nz_g, az_m_s2=-9.80665 * nz_g)


def test_nz_mode_without_a_load_factor_flies_the_pitch_attitude_loop_exactly():
    a = Autopilot(InnerLoopParams(), _Trim())
    b = Autopilot(InnerLoopParams(pitch_mode="nz"), _Trim())
    ref = AutopilotReference(theta_ref_rad=0.05, throttle_fixed=0.4)
    for k in range(20):
        nav = _nav(theta=0.002 * k)
        if k % 5 == 0:
            assert a.update_outer(ref, nav) == b.update_outer(ref, nav)
        assert a.update_inner(ref, nav) == b.update_inner(ref, nav)


def test_nz_loop_at_one_g_in_level_flight_holds_trim_elevator_and_pulls_for_more():
    ap = Autopilot(_nz_params(), _Trim())
    ref = AutopilotReference(nz_ref_g=1.0, throttle_fixed=0.4)
    ap.update_outer(ref, _nav())
    assert ap.nz_cmd_g == 1.0
    assert ap.update_inner(ref, _nav()).elevator_rad == pytest.approx(_Trim.elevator_rad)
    ap.update_outer(AutopilotReference(nz_ref_g=1.5, throttle_fixed=0.4), _nav())
    # more load factor: trailing edge up (negative elevator on this model)
    assert ap.update_inner(ref, _nav()).elevator_rad < _Trim.elevator_rad - 0.02


def test_command_gain_scales_the_demand_about_the_weight_balancing_load_factor():
    ap = Autopilot(_nz_params(command_gain=0.25), _Trim())
    phi = math.radians(30.0)
    ap.update_outer(AutopilotReference(phi_ref_rad=phi, nz_ref_g=1.8, throttle_fixed=0.4),
                    _nav())
    n0 = 1.0 / math.cos(phi)
    assert ap.nz_cmd_g == pytest.approx(n0 + 0.25 * (1.8 - n0))


# ---------------------------------------------------------------------------- linear model
def test_elevator_feedforward_table_is_the_linear_models_pull_up_balance(models):
    table = NzLoopParams().elevator_per_g_rad
    for v, k in zip(NZ_SCHEDULE_TAS_M_S, table):
        assert la.elevator_per_g(models[v]) == pytest.approx(k, rel=0.01)


def test_nz_loop_margins_at_30_35_40_m_s(models):
    """Broken at the elevator command: the pitch-rate damper alone and the whole loop."""
    nyq = 0.999 * math.pi / INNER_DT_S
    p = _nz_params()
    for v in NZ_SCHEDULE_TAS_M_S:
        l_q, l_all, t = la.nz_loop(models[v], p, INNER_DT_S)
        for loop in (l_q, l_all):
            m = la.loop_margins(loop, omega_max=nyq)
            assert m.gain_margin_db >= GM_MIN_DB and m.phase_margin_deg >= PM_MIN_DEG, (v, m)
        # n_cmd -> n_z near unity at a fraction of a rad/s (phugoid well below)
        assert abs(t(np.array([0.3]))[0]) == pytest.approx(1.0, abs=0.1)


def test_thesis_vertical_gains_cannot_be_flown_through_the_nz_loop_and_the_command_gain_margins(
        models):
    """Outer loop of (5.5)/(7.5) near the path around the n_z loop, broken at h: at the
    thesis's gains it is unstable (negative phase margin); at the scenarios' command gain it
    is stable but below 6 dB / 45 deg. Our values pinned (docs/inner_loops.md)."""
    nyq = 0.999 * math.pi / OUTER_DT_S
    p = _nz_params()
    pinned = {30.0: (3.0, 15.4), 35.0: (3.2, 19.9), 40.0: (3.4, 24.5)}
    for v in NZ_SCHEDULE_TAS_M_S:
        thesis = la.loop_margins(la.vertical_guidance_loop(models[v], p, **THESIS_VERTICAL),
                                 omega_max=nyq)
        assert thesis.phase_margin_deg < 0.0, (v, thesis)
        ours = la.loop_margins(la.vertical_guidance_loop(
            models[v], p, **THESIS_VERTICAL, command_gain=SCENARIO_COMMAND_GAIN), omega_max=nyq)
        gm, pm = pinned[v]
        assert ours.gain_margin_db == pytest.approx(gm, abs=0.3), (v, ours)
        assert ours.phase_margin_deg == pytest.approx(pm, abs=2.0), (v, ours)


def test_vertical_guidance_loop_old_call_gives_the_single_delay_loops_margins(models):
    """Without the path arguments both h and ḣ take ``nav_delay_s``: the margins of the
    single-delay loop computed before the paths were split (to 0.01 dB / 0.01 deg), and
    moving that delay into the path arguments changes nothing."""
    nyq = 0.999 * math.pi / OUTER_DT_S
    p = _nz_params()
    old = {30.0: (2.9583, 15.4396), 35.0: (3.2043, 19.9040), 40.0: (3.3868, 24.4806)}
    for v in NZ_SCHEDULE_TAS_M_S:
        for kw in ({}, dict(nav_delay_s=0.0, h_delay_s=la.AHRS_LATENCY_S,
                            hdot_delay_s=la.AHRS_LATENCY_S)):
            m = la.loop_margins(la.vertical_guidance_loop(
                models[v], p, **THESIS_VERTICAL, command_gain=SCENARIO_COMMAND_GAIN, **kw),
                omega_max=nyq)
            assert m.gain_margin_db == pytest.approx(old[v][0], abs=0.01), (v, kw, m)
            assert m.phase_margin_deg == pytest.approx(old[v][1], abs=0.01), (v, kw, m)


def test_vertical_feedback_paths_are_the_navigations():
    """ḣ (the law's γ) from the AHRS velocity whatever the altitude source; h from the
    altimeter (its latency and 10 Hz hold) or, with the GPS altitude, the AHRS-integrated
    position (the AHRS latency)."""
    assert la.vertical_feedback_paths("altimeter") == dict(
        h_delay_s=0.05, h_hold_dt_s=0.1, hdot_delay_s=0.01, hdot_hold_dt_s=0.0)
    assert la.vertical_feedback_paths("gps") == dict(
        h_delay_s=0.01, h_hold_dt_s=0.0, hdot_delay_s=0.01, hdot_hold_dt_s=0.0)
    with pytest.raises(ValueError, match="altitude_source"):
        la.vertical_feedback_paths("baro")


#: The retune of the vertical boundary layer that meets 6 dB / 45 deg with the scenarios'
#: command gain: eps2 2.0 (K = kΔ2/eps2 + k2 = 1.1 /s against 3.5 /s), k_c 0.25.
RETUNED_VERTICAL = dict(THESIS_VERTICAL, eps=2.0)


def test_retuned_vertical_boundary_layer_meets_the_margins_on_the_flights_feedback_paths(
        models):
    """Outer loop with the h and ḣ paths the 3-D flights have (3d_nominal: altimeter h,
    3d_disturbance: GPS altitude; ḣ from the AHRS in both): eps2 2.0 at k_c 0.25 meets
    6 dB / 45 deg at 30/35/40 m/s; the thesis's eps2 0.4 at k_c 0.25 does not, nor k_c 1.
    Our analysis values pinned (0.05 dB / 0.1 deg). An exact multi-rate sampled-data model of
    the same loop (5 ms grid, blocks in phase, stability of the 0.1 s monodromy matrix) gives
    altimeter GM 9.79 / 9.32 / 8.87 dB and delay margins 540-545 / 525-530 / 510-515 ms
    (about 47 / 50 / 53 deg at these crossovers): the frequency model is on the safe side by
    0.3-0.4 dB and about 1 deg."""
    nyq = 0.999 * math.pi / OUTER_DT_S
    p = _nz_params()
    pinned = {  # source: {v: (GM dB, PM deg, crossover rad/s)}
        "altimeter": {30.0: (9.449, 46.349, 1.522), 35.0: (8.998, 49.231, 1.661),
                      40.0: (8.572, 51.528, 1.792)},
        "gps": {30.0: (8.764, 47.678, 1.624), 35.0: (8.267, 50.761, 1.784),
                40.0: (7.815, 53.216, 1.933)},
    }
    thesis_eps = {30.0: (3.840, 15.864), 35.0: (4.385, 20.561), 40.0: (4.822, 24.809)}
    for source, table in pinned.items():
        paths = la.vertical_feedback_paths(source)
        for v in NZ_SCHEDULE_TAS_M_S:
            m = la.loop_margins(la.vertical_guidance_loop(
                models[v], p, **RETUNED_VERTICAL, command_gain=SCENARIO_COMMAND_GAIN,
                **paths), omega_max=nyq)
            assert m.gain_margin_db >= GM_MIN_DB and m.phase_margin_deg >= PM_MIN_DEG, (
                source, v, m)
            gm, pm, wc = table[v]
            assert m.gain_margin_db == pytest.approx(gm, abs=0.05), (source, v, m)
            assert m.phase_margin_deg == pytest.approx(pm, abs=0.1), (source, v, m)
            assert m.gain_crossover_rad_s == pytest.approx(wc, abs=0.01), (source, v, m)
    paths = la.vertical_feedback_paths("altimeter")
    for v in NZ_SCHEDULE_TAS_M_S:
        today = la.loop_margins(la.vertical_guidance_loop(
            models[v], p, **THESIS_VERTICAL, command_gain=SCENARIO_COMMAND_GAIN, **paths),
            omega_max=nyq)
        assert today.gain_margin_db == pytest.approx(thesis_eps[v][0], abs=0.05), (v, today)
        assert today.phase_margin_deg == pytest.approx(thesis_eps[v][1], abs=0.1), (v, today)
        thesis = la.loop_margins(la.vertical_guidance_loop(
            models[v], p, **THESIS_VERTICAL, **paths), omega_max=nyq)
        assert thesis.phase_margin_deg < 0.0, (v, thesis)


# ---------------------------------------------------------------------------- JSBSim
#: Overshoot of the 0.3 g step at 35 m/s, %, as flown (loop_flights.nonlinear_step).
NZ_STEP_OVERSHOOT_PCT = 37.39


def test_nz_step_on_jsbsim_rises_within_a_fifth_of_a_second():
    """0.3 g step at 35 m/s, truth with the AHRS delay: 10-90 % rise and the tracked value."""
    run = lf.nonlinear_step(_nz_params(), "nz", 0.3, duration_s=2.0, tas_m_s=35.0)
    sm = la.step_metrics(run.t_s, run.y, run.y0)
    assert sm.rise_time_s < 0.2
    assert (sm.final_value - 1.0) / 0.3 == pytest.approx(1.0, abs=0.06)
    # no physics bounds the overshoot (it is the feed-forward's, docs/inner_loops.md): our
    # own value of this deterministic, noise-free flight is pinned, so a change either way
    # fails; the band is a 1 % point allowance for floating-point differences between builds
    assert sm.overshoot_pct == pytest.approx(NZ_STEP_OVERSHOOT_PCT, abs=1.0)


#: Issue 10's target for the 3-D vertical error, m (3d_nominal flies the default sensors:
#: altitude from the barometric altimeter).
ZE_TARGET_M = 2.0


@pytest.mark.sweep
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_3d_nominal_steady_vertical_error_within_2_m(tmp_path, seed):
    from harness.api import run_scenario
    res = run_scenario("3d_nominal", out_dir=tmp_path, plots=False,
                       overrides={"sim.seed": seed})
    assert res.status == "completed"
    assert res.metrics["steady_ze_max_m"] <= ZE_TARGET_M, res.metrics["steady_ze_max_m"]
