"""trim_level: JSBSim full trim, then hand-over to the *-cmd-rad properties with no jump.

Tolerances come from what JSBSim's trim accepts and from the geometry of a round Earth:
FGTrim stops when |udot|, |vdot|, |wdot| <= 1e-3 ft/s^2 and |pdot|, |qdot|, |rdot| <=
1e-4 rad/s^2 (its default tolerances), and a trimmed aircraft flies a straight line in
inertial space, so over a time t its altitude grows by (V t)^2 / (2 R) and its pitch attitude
relative to the local horizontal changes by V t / R.
"""
import math

import jsbsim
import pytest

from harness.jsbsim.airframe import (FT_M, JSBSIM_ROOT, NORM_CHANNELS, SURFACES, TrimError,
                              TrimResult, new_fdm, trim_level)

R_EARTH_M = 6.371e6
TRIM_ACCEL_M_S2 = 1e-3 * FT_M          # FGTrim's udot/vdot/wdot tolerance
TRIM_ANG_ACCEL_RAD_S2 = 1e-4           # FGTrim's pdot/qdot/rdot tolerance
HOLD_S = 2.0
#: A servo chain at rest with a constant input reproduces it to rounding error.
SURFACE_STILL_RAD = 1e-12
#: theta - alpha - gamma_air in a wings-level trim: second order in phi, beta (< 3e-4 rad).
WINGS_LEVEL_KINEMATICS_RAD = 1e-6


def test_plain_jsbsim_loads_the_model():
    """The issue's load recipe, with no project code."""
    fdm = jsbsim.FGFDMExec(str(JSBSIM_ROOT / "aircraft"))
    fdm.set_debug_level(0)
    fdm.set_aircraft_path(".")
    assert fdm.load_model("yak54")
    assert fdm["inertia/mass-slugs"] * 14.59390294 == pytest.approx(11.0, rel=1e-6)  # Table 6.1


def test_plain_do_simple_trim_works_at_small_dt():
    """JSBSim's own trim channels reach the surfaces: do_simple_trim succeeds at 400 Hz with
    no project code (the servo filter is skipped while the integration is suspended)."""
    fdm = jsbsim.FGFDMExec(str(JSBSIM_ROOT / "aircraft"))
    fdm.set_debug_level(0)
    fdm.set_aircraft_path(".")
    fdm.set_dt(0.0025)
    assert fdm.load_model("yak54")
    fdm["ic/h-sl-ft"] = 500.0 / FT_M
    fdm["ic/vt-fps"] = 30.0 / FT_M
    fdm.run_ic()
    fdm["simulation/do_simple_trim"] = 1        # raises jsbsim.TrimFailureError on failure
    assert abs(fdm["accelerations/qdot-rad_sec2"]) <= TRIM_ANG_ACCEL_RAD_S2
    assert fdm["fcs/pitch-trim-cmd-norm"] != 0.0   # trim moved the elevator through its channel


@pytest.mark.parametrize("dt_s", [0.0025, 0.005, 0.01])
@pytest.mark.parametrize("tas_m_s,wind", [(25.0, (0.0, 0.0, 0.0)), (40.0, (5.0, -3.0, 0.0))])
def test_handover_holds_trim_for_two_seconds(dt_s, tas_m_s, wind):
    fdm = new_fdm(dt_s)
    tr = trim_level(fdm, tas_m_s, 500.0, psi_rad=0.3, wind_ned_m_s=wind)
    assert isinstance(tr, TrimResult)
    # hand-over: the normalised channels are zero and the commands hold the trim
    for name in NORM_CHANNELS:
        assert fdm[name] == 0.0
    for s in SURFACES:
        assert fdm[f"fcs/{s}-cmd-rad"] == getattr(tr, f"{s}_rad")
        assert fdm[f"fcs/{s}-pos-rad"] == pytest.approx(getattr(tr, f"{s}_pos_rad"), abs=1e-15)
    assert fdm["fcs/throttle-cmd-norm"] == tr.throttle_norm
    assert tr.tas_m_s == pytest.approx(tas_m_s, abs=1e-6)
    assert tr.alt_msl_m == pytest.approx(500.0, abs=1e-6)

    start = {k: fdm[k] for k in ("attitude/theta-rad", "attitude/phi-rad", "velocities/vt-fps",
                                 "position/h-sl-ft", "fcs/elevator-pos-rad",
                                 "fcs/aileron-pos-rad", "fcs/rudder-pos-rad")}
    n = round(HOLD_S / dt_s)
    surface_moved = 0.0
    for _ in range(n):
        fdm.run()
        for s in SURFACES:
            surface_moved = max(surface_moved,
                                abs(fdm[f"fcs/{s}-pos-rad"] - start[f"fcs/{s}-pos-rad"]))
    t = n * dt_s
    assert surface_moved <= SURFACE_STILL_RAD
    # speed: the accepted udot residual, integrated (factor 2 for the slow phugoid coupling)
    dv = abs(fdm["velocities/vt-fps"] - start["velocities/vt-fps"]) * FT_M
    assert dv <= 2 * TRIM_ACCEL_M_S2 * t
    # altitude: Earth curvature plus the accepted wdot residual, integrated twice
    dh = abs(fdm["position/h-sl-ft"] - start["position/h-sl-ft"]) * FT_M
    assert dh <= (tas_m_s * t) ** 2 / (2 * R_EARTH_M) + 0.5 * TRIM_ACCEL_M_S2 * t ** 2
    # attitude: local horizontal turning at V/R plus the accepted angular residuals
    dtheta = abs(fdm["attitude/theta-rad"] - start["attitude/theta-rad"])
    assert dtheta <= 2 * tas_m_s * t / R_EARTH_M + 0.5 * TRIM_ANG_ACCEL_RAD_S2 * t ** 2
    dphi = abs(fdm["attitude/phi-rad"] - start["attitude/phi-rad"])
    assert dphi <= 0.5 * TRIM_ANG_ACCEL_RAD_S2 * t ** 2
    # the wind stays after trim (trim resets it to the IC wind; trim_level sets it so)
    assert fdm["atmosphere/wind-north-fps"] * FT_M == pytest.approx(wind[0], abs=1e-9)
    assert fdm["atmosphere/wind-east-fps"] * FT_M == pytest.approx(wind[1], abs=1e-9)


def test_climbing_trim_has_the_asked_climb_rate():
    fdm = new_fdm(0.005)
    tr = trim_level(fdm, 30.0, 500.0, gamma_rad=0.05, wind_ned_m_s=(3.0, 4.0, 0.0))
    climb_m_s = fdm["velocities/h-dot-fps"] * FT_M
    assert climb_m_s == pytest.approx(30.0 * math.sin(0.05), abs=1e-6)
    # theta = alpha + gamma_air when wings level with no sideslip; the trim leaves |phi| and
    # |beta| below 3e-4 rad, and the relation's error is second order in them (< 1e-7 rad)
    assert tr.theta_rad == pytest.approx(tr.alpha_rad + 0.05, abs=WINGS_LEVEL_KINEMATICS_RAD)


@pytest.mark.parametrize("kwargs,field", [
    (dict(tas_m_s=float("nan")), "tas_m_s"),
    (dict(tas_m_s=5.0), "tas_m_s"),
    (dict(tas_m_s=30.0, alt_msl_m="high"), "alt_msl_m"),
    (dict(tas_m_s=30.0, lat_deg=95.0), "lat_deg"),
    (dict(tas_m_s=30.0, wind_ned_m_s=(1.0, 2.0)), "wind_ned_m_s"),
    (dict(tas_m_s=30.0, wind_ned_m_s=(0.0, 0.0, 1.0)), "wind_ned_m_s[2]"),
    (dict(tas_m_s=30.0, gamma_rad=0.5), "gamma_rad"),
])
def test_bad_input_is_a_clear_value_error(kwargs, field):
    fdm = new_fdm(0.005)
    with pytest.raises(ValueError, match=field.replace("[", r"\[").replace("]", r"\]")):
        trim_level(fdm, **kwargs)


def test_new_fdm_rejects_bad_dt():
    with pytest.raises(ValueError, match="dt_s"):
        new_fdm(0.0)


def test_untrimmable_condition_raises_trim_error():
    """Elevator actuator failed to zero: at 25 m/s the pitching moment needs about -0.7 deg of
    elevator (Cm0 + Cm_alpha alpha < 0, Table 1), so the full trim cannot converge and must
    fail loudly."""
    fdm = new_fdm(0.005)
    fdm["fcs/elevator-actuator/malfunction/fail_zero"] = 1
    with pytest.raises(TrimError, match="25.0 m/s"):
        trim_level(fdm, 25.0, 500.0)
