"""Typed messages on the harness's wires (one message type per signal).

Everything here is SI, angles in radians, NED frame unless the name says otherwise.
Only :mod:`harness.jsbsim.adapter` and :mod:`harness.jsbsim.airframe` speak JSBSim units.
"""
from __future__ import annotations

import math
from guidance.message import message

NAN = math.nan


@message
class Truth:
    """True vehicle state read from JSBSim at one base tick (logged beside the navigation)."""

    t_s: float
    lat_deg: float
    lon_deg: float
    alt_msl_m: float
    north_m: float          # relative to the scenario origin, flat-earth tangent plane
    east_m: float
    phi_rad: float
    theta_rad: float
    psi_rad: float
    p_rad_s: float
    q_rad_s: float
    r_rad_s: float
    v_north_m_s: float      # inertial (ground) velocity, NED
    v_east_m_s: float
    v_down_m_s: float
    tas_m_s: float
    alpha_rad: float
    beta_rad: float
    wind_n_m_s: float       # total wind (steady + turbulence + gust), towards north
    wind_e_m_s: float
    wind_d_m_s: float
    vg_m_s: float           # horizontal ground speed
    chi_rad: float          # course over ground, clockwise from north
    gamma_rad: float        # flight-path angle over ground, positive climbing
    climb_rate_m_s: float
    rho_kg_m3: float
    qbar_pa: float
    nz_g: float             # load factor along −z body, g
    #: Body-axis specific force at the CG (what an accelerometer there measures), m/s²,
    #: x forward, y right, z down (level flight: az ≈ −g).
    ax_m_s2: float = NAN
    ay_m_s2: float = NAN
    az_m_s2: float = NAN


@message
class AhrsSample:
    """AHRS packet (Appendix A Table 6): attitude, body rates and NED velocity, 100 Hz."""

    t_s: float
    phi_rad: float
    theta_rad: float
    psi_rad: float
    p_rad_s: float
    q_rad_s: float
    r_rad_s: float
    v_north_m_s: float
    v_east_m_s: float
    v_down_m_s: float
    velocity_valid: bool = True   # False while the GPS that aids the NED velocity is out (NaN)


@message
class AccelSample:
    """IMU accelerometer: body-axis specific force, m/s² (x forward, y right, z down; level
    flight az ≈ −g), 100 Hz. ``valid`` is False (and the values NaN) in an outage."""

    t_s: float
    ax_m_s2: float
    ay_m_s2: float
    az_m_s2: float
    valid: bool = True


@message
class GpsFix:
    """GPS position (Appendix A Table 6: 4 Hz). ``valid`` is False during outages/dropouts."""

    t_s: float
    lat_deg: float
    lon_deg: float
    alt_msl_m: float
    valid: bool = True


@message
class AltimeterSample:
    """Barometric altimeter (RC-ALTPro3, 10 Hz): MSL altitude and rate of climb."""

    t_s: float
    alt_msl_m: float
    climb_rate_m_s: float


@message
class AirspeedSample:
    """Pitot-static true airspeed."""

    t_s: float
    tas_m_s: float


@message
class NavState:
    """Navigation solution that guidance and the inner loops use (measured, not truth)."""

    t_s: float
    lat_deg: float
    lon_deg: float
    alt_msl_m: float
    phi_rad: float
    theta_rad: float
    psi_rad: float
    p_rad_s: float
    q_rad_s: float
    r_rad_s: float
    v_north_m_s: float
    v_east_m_s: float
    v_down_m_s: float
    vg_m_s: float
    chi_rad: float
    gamma_rad: float
    climb_rate_m_s: float
    tas_m_s: float
    gps_valid: bool = True
    #: Body-axis specific force (accelerometer, gravity not included), m/s², x forward,
    #: y right, z down; NaN without an accelerometer sample. In level flight az ≈ −g.
    ax_m_s2: float = NAN
    ay_m_s2: float = NAN
    az_m_s2: float = NAN
    #: Load factor along −z body, g (−az / g0).
    nz_g: float = NAN


@message
class AutopilotReference:
    """References that guidance hands to the inner loops.

    NaN means "not given by guidance": θ_ref then comes from the altitude loop on
    ``alt_ref_m``; the throttle is held at ``throttle_fixed`` unless that is NaN, in which
    case the airspeed loop tracks ``tas_ref_m_s``. ``nz_ref_g`` is the law's required load
    factor along −z body, g (``GuidanceCommand.nz_ref_g``), flown by the load-factor loop
    when ``pitch_mode = "nz"``; NaN: none.
    """

    phi_ref_rad: float = 0.0
    theta_ref_rad: float = NAN
    alt_ref_m: float = NAN
    tas_ref_m_s: float = NAN
    throttle_fixed: float = NAN
    nz_ref_g: float = NAN


@message
class SurfaceCommand:
    """Servo commands, 50 Hz: radians of surface deflection (positive per JSBSim convention),
    and normalised throttle 0..1."""

    aileron_rad: float
    elevator_rad: float
    rudder_rad: float
    throttle_norm: float
