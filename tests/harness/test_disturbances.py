"""Each disturbance and fault of the scenario file has its physical effect on the run.

Runs are a few seconds long with perfect sensors, guidance held off (``guidance.enabled = false``)
where the aircraft should fly trimmed and straight, so each effect stands alone.
"""
import math

import numpy as np
import pytest

from guidance.geodesy import wrap_pi
from harness.jsbsim.airframe import FT_M
from tests.harness.run_helpers import fly

DEG = math.pi / 180.0
#: Table 6.1: take-off mass 11 kg.
MASS_KG = 11.0
#: Appendix A reference area, the one the coefficients (and the model XML) are referred to;
#: Table 6.1's 0.943869 m² wing area is not the reference area of the derivatives.
S_REF_M2 = 1.0126
G = 9.80665
#: WGS-84 Earth rotation rate, rad/s.
OMEGA_EARTH_RAD_S = 7.292115e-5
HOLD = {"guidance__enabled": False}   # trimmed straight flight, no guidance
#: Bank angle FGTrim may leave unbalanced: its |vdot| tolerance (1e-3 ft/s²) over g.
TRIM_BANK_RESIDUAL_RAD = 1e-3 * FT_M / G
#: JSBSim's gravity at 33.6° N, 500 m (WGS-84 normal gravity, ≈ 9.795 m/s²) is 0.12 % below
#: the standard 9.80665 used here: a bank computed with G is that much too small.
LOCAL_G_REL = 0.0012
#: The ground/air velocity identities below hold to rounding; the only approximation is the
#: ground flight-path angle used for the air one, second order in |γ| < 1e-4 rad (V γ² ~ 1e-7).
WIND_TRIANGLE_TOL_M_S = 1e-6
#: Heading is the air-velocity direction up to the sideslip, which the trim leaves < 1e-7 rad.
CRAB_TOL_RAD = 1e-6


def _trim(run):
    return run.meta["trim"]


def test_steady_wind_is_the_wind_triangle(tmp_path):
    # a meteorological east wind of 4 m/s (section 7.5.3) blows towards the west
    run, _ = fly(tmp_path, duration_s=3.0, ideal=True, disturbances__wind_e_m_s=-4.0, **HOLD)
    df = run.telemetry
    assert np.allclose(df["wind_e_m_s"], -4.0, atol=1e-9) and np.allclose(df["wind_n_m_s"], 0.0)
    # ground velocity − wind = air velocity, whose magnitude is the airspeed
    vn = df["vg_m_s"] * np.cos(df["chi_rad"]) - df["wind_n_m_s"]
    ve = df["vg_m_s"] * np.sin(df["chi_rad"]) - df["wind_e_m_s"]
    assert np.allclose(np.hypot(vn, ve), df["tas_m_s"] * np.cos(df["gamma_rad"]),
                       rtol=0.0, atol=WIND_TRIANGLE_TOL_M_S)
    # the trim crabs so that the initial course is the commanded one (χp + χe(0))
    r = df.iloc[0]
    assert r.chi_rad == pytest.approx(run.meta["initial_pose"]["course_rad"], abs=CRAB_TOL_RAD)
    # ... with the nose along the air velocity (ground velocity − wind), wrapped: ψ is logged
    # in [0, 2π) and χ in (−π, π], so an unwrapped difference is ~2π with or without a crab
    air_dir = math.atan2(ve.iloc[0], vn.iloc[0])
    assert wrap_pi(r.psi_rad - air_dir) == pytest.approx(0.0, abs=CRAB_TOL_RAD)
    # and that crab is the wind triangle's: the air velocity's component across the course
    # cancels the wind's, Va sin(ψ − χ) = −(wind across the course, right positive)
    wind_right = -r.wind_n_m_s * math.sin(r.chi_rad) + r.wind_e_m_s * math.cos(r.chi_rad)
    crab = math.asin(-wind_right / (r.tas_m_s * math.cos(r.gamma_rad)))
    assert abs(crab) > 3.0 * DEG                       # 4 m/s across 35 m/s: a real crab
    assert wrap_pi(r.psi_rad - r.chi_rad) == pytest.approx(crab, abs=CRAB_TOL_RAD)


@pytest.mark.parametrize("model", ["milspec", "tustin"])
def test_turbulence_makes_the_air_move(tmp_path, model):
    run, _ = fly(tmp_path / model, duration_s=6.0, ideal=True, **HOLD,
                 disturbances__turbulence__model=model,
                 disturbances__turbulence__severity=4,
                 disturbances__turbulence__wind_at_20ft_m_s=10.0)
    calm, _ = fly(tmp_path / "calm", duration_s=6.0, ideal=True, **HOLD)
    std = run.telemetry[["wind_n_m_s", "wind_e_m_s", "wind_d_m_s"]].std()
    assert (std > 0.2).all(), std                      # a moderate-turbulence level
    assert calm.telemetry[["wind_n_m_s", "wind_e_m_s", "wind_d_m_s"]].abs().max().max() < 1e-9
    assert run.telemetry["phi_rad"].abs().max() > calm.telemetry["phi_rad"].abs().max()


def test_cosine_gust_ramps_holds_and_dies(tmp_path):
    gust = {"start_s": 1.0, "rise_s": 0.5, "steady_s": 2.0, "fall_s": 0.5,
            "magnitude_m_s": 5.0, "east": 1.0}
    run, _ = fly(tmp_path, duration_s=5.0, ideal=True, **HOLD, disturbances__gusts=[gust])
    df = run.telemetry.set_index("t_s")
    w = df["wind_e_m_s"]
    assert abs(w.loc[:0.98]).max() < 1e-9                         # before the gust
    assert np.allclose(w.loc[1.6:3.4], 5.0, atol=0.05)            # steady part
    assert abs(w.loc[4.1:]).max() < 1e-6                          # after it
    # on the ramp: 5 (1 − cos(π τ / rise)) / 2, with τ counted from the gust start; the logged
    # wind is that of JSBSim's previous frame, so it lies between τ − dt and τ
    dt_s = 0.005
    ramp = lambda tau: 5.0 * (1.0 - math.cos(math.pi * tau / 0.5)) / 2.0
    assert ramp(0.24 - dt_s) - 1e-9 <= w.loc[1.24] <= ramp(0.24) + 1e-9


def test_cy0_side_force_is_trimmed_with_bank(tmp_path):
    run, _ = fly(tmp_path, duration_s=1.0, ideal=True, faults__cy0=-0.013, **HOLD)
    tel = run.telemetry.iloc[0]
    # Straight flight over the rotating Earth: the Coriolis acceleration 2 Ω V sin(lat) to the
    # right (northern hemisphere) is held by a small left bank, in every trim.
    coriolis_bank = -2.0 * OMEGA_EARTH_RAD_S * _trim(run)["tas_m_s"] * math.sin(
        math.radians(tel.lat_deg)) / G
    # sideslip-free balance: m g sin φ = −q̄ S Cy0 (side force from section 6.5), plus that bank
    phi_cy0 = math.asin(-tel.qbar_pa * S_REF_M2 * -0.013 / (MASS_KG * G))
    tol = LOCAL_G_REL * phi_cy0 + TRIM_BANK_RESIDUAL_RAD
    assert _trim(run)["phi_rad"] == pytest.approx(phi_cy0 + coriolis_bank, abs=tol)
    nominal, _ = fly(tmp_path / "nom", duration_s=1.0, ideal=True, **HOLD)
    assert _trim(nominal)["phi_rad"] == pytest.approx(coriolis_bank, abs=TRIM_BANK_RESIDUAL_RAD)


def test_aero_factors_change_the_trim(tmp_path):
    nom, _ = fly(tmp_path / "nom", duration_s=0.5, ideal=True, **HOLD)
    cd, _ = fly(tmp_path / "cd", duration_s=0.5, ideal=True, faults__aero_factors__CD=1.5, **HOLD)
    cl, _ = fly(tmp_path / "cl", duration_s=0.5, ideal=True, faults__aero_factors__CL=0.8, **HOLD)
    # 50 % more drag needs 50 % more thrust; the model's thrust is linear in throttle at a
    # fixed airspeed (1 % allows the small change in the trim's alpha)
    assert _trim(cd)["throttle_norm"] / _trim(nom)["throttle_norm"] == pytest.approx(1.5, rel=0.01)
    # less lift per alpha: the same lift needs more alpha
    assert _trim(cl)["alpha_rad"] > _trim(nom)["alpha_rad"] + 0.003
    # (Cm, Cl, Cn are zero in a trim, so their factors show in the dynamics: see below)


# CY is not here: halving it changes the turn's sideslip by under 2 % on this airframe
# (side force is small beside bank), so no log column shows it above noise; see the report.
@pytest.mark.parametrize("factor", ["Cl", "Cn", "Cm"])
def test_lateral_aero_factors_change_the_turn(tmp_path, factor):
    # the 108 m start turns hard at once: roll rate and sideslip respond to Cl, Cn, CY
    nom, _ = fly(tmp_path / "nom", duration_s=3.0, ideal=True)
    run, _ = fly(tmp_path / factor, duration_s=3.0, ideal=True,
                 **{f"faults__aero_factors__{factor}": 0.5})
    col = {"Cl": "p_rad_s", "Cn": "beta_rad", "Cm": "alpha_rad"}[factor]
    a = run.telemetry[col].abs().max()
    b = nom.telemetry[col].abs().max()
    # 5 %: well above run-to-run noise (ideal sensors: none) and far below a halved derivative
    assert abs(a - b) > 0.05 * b, (a, b)


# Appendix A Table 1 derivatives (per rad) and geometry, for the trim balance below.
CL_ALPHA, CL_DE = 4.5465, 0.3792
CM_ALPHA, CM_T_ALPHA, CM_DE = -0.3937, 0.0275, -0.8778
CL0 = 0.1470
CBAR_M = 0.4408


def _trim_cl(trim):
    # CL in steady level trim: q = α̇ = 0, so CL = CL0 + CLα α + CLδe δe (+ CLu u/V, 0.0017)
    return CL0 + CL_ALPHA * trim["alpha_rad"] + CL_DE * trim["elevator_pos_rad"] + 0.0017


def test_payload_mass_raises_the_trim_lift_in_proportion(tmp_path):
    # Level trim at the same airspeed and air density: CL q S = m g, so CL scales with mass.
    nom, _ = fly(tmp_path / "nom", duration_s=0.2, ideal=True, **HOLD)
    heavy, _ = fly(tmp_path / "heavy", duration_s=0.2, ideal=True,
                   faults__mass_delta_kg=2.0, **HOLD)
    ratio = _trim_cl(_trim(heavy)) / _trim_cl(_trim(nom))
    # 0.5 %: thrust's share of lift (T sin α, under 0.2 % of weight at |α| < 0.5°) and the
    # 4.8e-6 m/s² trim residuals are far below it; a wrong mass would be off by ~18 %.
    assert ratio == pytest.approx((MASS_KG + 2.0) / MASS_KG, rel=5e-3)


def test_aft_cg_shift_moves_the_trim_elevator_as_the_moment_balance_says(tmp_path):
    # 2 kg at the CG vs the same 2 kg 0.1 m aft: the CG moves d = 2 * 0.1 / 13 m aft and the
    # lift, acting at the aerodynamic reference point, adds CL d / cbar nose-up about the CG.
    # Same CL (same weight): CLα Δα + CLδe Δδe = 0 and (Cmα + CmTα) Δα + Cmδe Δδe = −CL d / cbar.
    at_cg, _ = fly(tmp_path / "cg", duration_s=0.2, ideal=True,
                   faults__mass_delta_kg=2.0, **HOLD)
    aft, _ = fly(tmp_path / "aft", duration_s=0.2, ideal=True,
                 faults__mass_delta_kg=2.0, faults__cg_shift_x_m=0.1, **HOLD)
    d_m = 2.0 * 0.1 / (MASS_KG + 2.0)
    cl = _trim_cl(_trim(at_cg))
    a = np.array([[CL_ALPHA, CL_DE], [CM_ALPHA + CM_T_ALPHA, CM_DE]])
    d_alpha, d_de = np.linalg.solve(a, [0.0, -cl * d_m / CBAR_M])
    got = _trim(aft)["elevator_pos_rad"] - _trim(at_cg)["elevator_pos_rad"]
    # 3 %: the balance is linear in α and δe while JSBSim trims the full nonlinear model
    # (induced drag, thrust line); the shift itself is ~0.007 rad (0.4°), so a sign or lever-arm
    # error would miss by 100 %.
    assert got == pytest.approx(d_de, rel=0.03), (got, d_de, d_alpha)


def test_stuck_aileron_holds_its_position(tmp_path):
    run, res = fly(tmp_path, duration_s=4.0, ideal=True,
                   faults__actuators=[{"surface": "aileron", "mode": "stuck", "start_s": 1.0}])
    df = run.telemetry.set_index("t_s")
    after = df.loc[1.1:]
    assert after["aileron_rad"].nunique() == 1                  # frozen
    assert after["aileron_cmd_rad"].nunique() > 10              # while the autopilot commands
    nom, _ = fly(tmp_path / "nom", duration_s=4.0, ideal=True)
    assert nom.telemetry.set_index("t_s").loc[1.1:, "aileron_rad"].nunique() > 10


def test_rudder_hardover_goes_to_the_stop_and_yaws(tmp_path):
    run, _ = fly(tmp_path, duration_s=3.0, ideal=True, **HOLD,
                 faults__actuators=[{"surface": "rudder", "mode": "hardover", "start_s": 1.0}])
    df = run.telemetry.set_index("t_s")
    assert abs(df.loc[:0.98, "rudder_rad"]).max() < 1e-6
    # servo to its ±50° limit, surface stop at ±25° (aircraft/yak54 servo chain)
    assert np.allclose(abs(df.loc[1.5:, "rudder_rad"]), 25.0 * DEG, atol=1e-6)
    assert abs(df.loc[1.5:, "r_rad_s"]).max() > 0.05


def test_aileron_hardover_stays_on_the_side_it_failed_to(tmp_path):
    # straight_108m with guidance flying: the autopilot's aileron command changes sign many
    # times after the failure; JSBSim's fail_hardover alone follows that sign from stop to
    # stop (122 sign changes in 35 s were seen), a real hard-over stays on its side
    # the aircraft then rolls hard: the envelope limits are opened (the widest the schema
    # allows) so that the run goes on long enough for the command to change sign
    run, _ = fly(tmp_path, duration_s=20.0, limits__nz_max_g=20.0,
                 limits__nz_min_g=-10.0, limits__alpha_max_deg=57.0,
                 faults__actuators=[{"surface": "aileron", "mode": "hardover", "start_s": 5.0}])
    df = run.telemetry.set_index("t_s")
    side = np.sign(df.loc[:5.0, "aileron_rad"].iloc[-1]) or 1.0
    after = df.loc[5.3:, "aileron_rad"]          # the servo reaches the stop within 0.3 s
    assert run.meta["status"] == "completed" and len(after) > 100
    assert np.allclose(after, side * 25.0 * DEG, atol=1e-6)           # at the stop, all along
    cmd = np.sign(df.loc[5.3:, "aileron_cmd_rad"].to_numpy())
    assert (np.diff(cmd) != 0).any()      # while the autopilot's command did change sign


#: Dead reckoning assumes α = β = 0: the trimmed |β| < 1e-7 rad and |α| ≈ 2e-4 rad over the
#: 140 m flown in 4 s move the position by under 1 cm.
DEAD_RECKONING_TOL_M = 0.01


def test_gps_outage_dead_reckons_drifts_and_snaps_back(tmp_path):
    run, _ = fly(tmp_path, duration_s=10.0, ideal=True, **HOLD,
                 disturbances__wind_e_m_s=5.0, sensors__gps__outages_s=[[2.0, 6.0]])
    df = run.telemetry.set_index("t_s")
    from guidance.geodesy import geodetic_to_enu
    err = []
    for t, r in df.iterrows():
        e, n, _ = geodetic_to_enu(r.nav_lat_deg, r.nav_lon_deg, 0.0, r.lat_deg, r.lon_deg, 0.0)
        err.append(math.hypot(e, n))
    err = np.array(err)
    t = df.index.to_numpy()
    assert err[(t > 0.5) & (t < 2.0)].max() < 0.5               # GPS in use
    assert not df.loc[3.2:5.9, "nav_gps_valid"].any()           # outage seen after 1 s timeout
    # windless dead reckoning drifts by wind × time (navigation docstring): the navigator
    # (50 Hz) integrates each step with the velocity at its end, so the first outage sample
    # (2.0 s) already covers 1.98 .. 2.0 s: 5 m/s × (5.98 − 2.0 + 0.02) s = 20 m
    assert err[np.argmin(abs(t - 5.98))] == pytest.approx(5.0 * (5.98 - 2.0 + 0.02),
                                                          abs=DEAD_RECKONING_TOL_M)
    assert err[t > 6.5].max() < 0.5                              # snapped back to the fix
    assert df.loc[6.5:, "nav_gps_valid"].all()


def test_ground_speed_error_scales_measured_speed(tmp_path):
    run, _ = fly(tmp_path, duration_s=2.0, ideal=True, **HOLD, sensors__groundspeed_scale=1.1)
    df = run.telemetry.iloc[10:]
    assert np.allclose(df["nav_vg_m_s"] / df["vg_m_s"], 1.1, rtol=2e-3)


#: The roll loop's lag 0.5(s+1)/(s+0.1) acts with a 10 s time constant, so 4-6 s after the
#: step the measured φ still carries a loop error of about 5 % of it (the closed-loop step
#: requirement of test_inner_loops_jsbsim, FINAL_TOL); a tenth of the 3° bias allows that,
#: while a loop ignoring the bias (0°) or doubling it (−6°) misses by 3°.
ROLL_HOLD_TOL_RAD = 0.3 * DEG


def test_roll_bias_step_tilts_the_aircraft(tmp_path):
    step = {"t_s": 2.0, "sensor": "ahrs", "field": "phi_rad", "value": 3.0 * DEG}
    run, _ = fly(tmp_path, duration_s=8.0, ideal=True, **HOLD, sensors__bias_steps=[step])
    df = run.telemetry.set_index("t_s")
    assert np.allclose(df.loc[:1.98, "nav_phi_rad"] - df.loc[:1.98, "phi_rad"], 0.0, atol=1e-3)
    assert np.allclose(df.loc[2.02:, "nav_phi_rad"] - df.loc[2.02:, "phi_rad"], 3.0 * DEG,
                       atol=1e-3)
    # the roll loop holds the *measured* φ at 0, so the true bank settles near −3°
    assert df.loc[6.0:, "phi_rad"].mean() == pytest.approx(-3.0 * DEG, abs=ROLL_HOLD_TOL_RAD)


def test_gps_dropouts_lose_fixes(tmp_path):
    run, _ = fly(tmp_path, duration_s=10.0, ideal=True, **HOLD,
                 sensors__gps__dropout_probability=0.5)
    fixes = run.telemetry["gps_fix_t_s"].dropna().unique()
    # 4 Hz for 10 s gives 41 fix times; about half survive (binomial, 41 draws: 5 sigma ≈ 16)
    assert 4 < len(fixes) < 37
    iv = np.diff(fixes)
    assert iv.max() >= 0.5 - 1e-9                                  # gaps of missed fixes
