"""The telemetry row: its columns (name, Arrow kind; SI with the unit in every name) and how
one row is assembled from the blocks' latest outputs at a telemetry tick (Table 7's TELMS()).

The row is a flat list in :func:`columns` order, written by
:class:`harness.sim.logs.TelemetryWriter`. Truth comes first, then the errors as guidance saw
them, the references, the surface commands and positions, the navigation solution, the
times at which each block last ran (:data:`FLIGHT_COLUMNS`), and last the columns each sensor
of the run declares (``Sensor.columns``, in the run's sensor order: ``ahrs_sample_t_s``,
``gps_fix_t_s``, ``altimeter_sample_t_s``, ``airspeed_sample_t_s``, then any user sensor's).

Headings and courses (``psi_rad``, ``chi_rad``, ``chip_rad``, ``nav_psi_rad``,
``nav_chi_rad``) are all in (−π, π], clockwise from north, as :func:`guidance.units.wrap_pi`
gives. JSBSim's ψ and the path manager's χp are in [0, 2π); they are wrapped here, in the row
only, so that the loop still computes with the same numbers. ``chie_rad`` is the course error
as guidance saw it: in (−π, π] too, except with ``[mission] continuous_course_error``, where
it is carried continuously (a full loop reads 2π).
"""
from __future__ import annotations

import math

from guidance.units import wrap_pi

NAN = math.nan

#: Telemetry columns before the sensors': (name, kind). The issue's list first, then extras;
#: units in every name.
FLIGHT_COLUMNS: tuple[tuple[str, str], ...] = (
    ("t_s", "f8"),
    ("north_m", "f8"), ("east_m", "f8"), ("alt_m", "f8"), ("lat_deg", "f8"), ("lon_deg", "f8"),
    ("phi_rad", "f8"), ("theta_rad", "f8"), ("psi_rad", "f8"),
    ("p_rad_s", "f8"), ("q_rad_s", "f8"), ("r_rad_s", "f8"),
    ("tas_m_s", "f8"), ("vg_m_s", "f8"), ("chi_rad", "f8"), ("gamma_rad", "f8"),
    ("alpha_rad", "f8"), ("beta_rad", "f8"),
    ("wind_n_m_s", "f8"), ("wind_e_m_s", "f8"), ("wind_d_m_s", "f8"),
    ("ye_m", "f8"), ("chie_rad", "f8"), ("ze_m", "f8"), ("gammae_rad", "f8"),
    ("s1", "f8"), ("s2", "f8"), ("leg", "i8"),
    ("phi_ref_rad", "f8"), ("theta_ref_rad", "f8"),
    ("aileron_cmd_rad", "f8"), ("elevator_cmd_rad", "f8"), ("rudder_cmd_rad", "f8"),
    ("throttle_cmd", "f8"),
    ("aileron_rad", "f8"), ("elevator_rad", "f8"), ("rudder_rad", "f8"),
    # extras
    ("guidance_engaged", "b1"), ("chip_rad", "f8"), ("he_m", "f8"), ("alt_ref_m", "f8"),
    ("alt_agl_m", "f8"), ("nz_g", "f8"), ("qbar_pa", "f8"),
    ("nav_lat_deg", "f8"), ("nav_lon_deg", "f8"), ("nav_alt_m", "f8"),
    ("nav_phi_rad", "f8"), ("nav_theta_rad", "f8"), ("nav_psi_rad", "f8"),
    ("nav_vg_m_s", "f8"), ("nav_chi_rad", "f8"), ("nav_gamma_rad", "f8"),
    ("nav_tas_m_s", "f8"), ("nav_gps_valid", "b1"),
    # true body lateral specific force, and the navigation's load factor (IMU accelerometer)
    ("ay_m_s2", "f8"), ("nav_nz_g", "f8"),
    # the law's required load factor (GuidanceCommand.nz_ref_g; NaN for laws without one)
    ("nz_ref_g", "f8"),
    # the throttle loop's true-airspeed reference as flown (autopilot.tas_ref_m_s or the
    # initial airspeed, then autopilot.tas_schedule's steps; NaN with a fixed throttle)
    ("tas_ref_m_s", "f8"),
    # the aircraft's true errors on the segment guidance was on, at the same guidance ticks
    # as ye_m / ze_m (which are the navigation solution's): true − guidance's = what the
    # navigation error put between them (PathManager.position_errors)
    ("true_ye_m", "f8"), ("true_ze_m", "f8"),
    # when each block last ran (for measuring rates from the log)
    ("lat_guidance_t_s", "f8"), ("lon_guidance_t_s", "f8"), ("inner_loop_t_s", "f8"),
)


def columns(sensor_columns) -> tuple[tuple[str, str], ...]:
    """The run's telemetry columns: :data:`FLIGHT_COLUMNS`, then the sensors' columns
    (``SensorSuite.columns``: which sample each sensor last delivered; ``gps_fix_t_s`` is the
    newest *valid* fix). ValueError if a sensor column repeats a name."""
    out = FLIGHT_COLUMNS + tuple(sensor_columns)
    names = [c[0] for c in out]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ValueError(f"telemetry: sensor column(s) {dup} repeat a column name")
    return out


def row(io, lon_law, tr, nav, err, engaged, cmd_lat, cmd_lon, phi_ref, theta_ref, alt_ref,
    surf, t_lat, t_lon, t_inner, sensor_values, alt_agl_m=None, true_ye_m=NAN,
    true_ze_m=NAN, tas_ref_m_s=NAN) -> list[float]:
    """One telemetry row, in :func:`columns` order.

    ``io`` is the run's JSBSim adapter (surface positions, height above terrain), ``lon_law``
    whether the law commands the longitudinal axis (then ``s2`` is its own, else the lateral
    command's), ``tr`` the truth now; the rest are the blocks' latest outputs, and
    ``alt_agl_m`` the height above terrain now if the caller has read it (else read here);
    ``true_ye_m``, ``true_ze_m`` the true position's errors at the last path-manager update
    (NaN before the first); ``tas_ref_m_s`` the throttle loop's airspeed reference now (NaN
    with a fixed throttle).
    """
    a, e, r = io.surfaces()
    if err is None:
        ye = chie = ze = gammae = chip = he = NAN
        leg = -1
    else:
        ye, chie, ze, gammae = err.ye_m, err.chie_rad, err.ze_m, err.gammae_rad
        chip, he, leg = wrap_pi(err.chip_rad), err.he_m, err.leg_index
    s1 = cmd_lat.s1 if engaged else NAN
    s2 = cmd_lon.s2 if engaged and lon_law else (cmd_lat.s2 if engaged else NAN)
    if nav is None:
        nv = (NAN,) * 10 + (0.0,)
    else:
        nv = (nav.lat_deg, nav.lon_deg, nav.alt_msl_m, nav.phi_rad, nav.theta_rad,
              nav.psi_rad, nav.vg_m_s, nav.chi_rad, nav.gamma_rad, nav.tas_m_s,
              1.0 if nav.gps_valid else 0.0)
    return [
        tr.t_s, tr.north_m, tr.east_m, tr.alt_msl_m, tr.lat_deg, tr.lon_deg,
        tr.phi_rad, tr.theta_rad, wrap_pi(tr.psi_rad), tr.p_rad_s, tr.q_rad_s, tr.r_rad_s,
        tr.tas_m_s, tr.vg_m_s, tr.chi_rad, tr.gamma_rad, tr.alpha_rad, tr.beta_rad,
        tr.wind_n_m_s, tr.wind_e_m_s, tr.wind_d_m_s,
        ye, chie, ze, gammae, s1, s2, leg,
        phi_ref, theta_ref,
        surf.aileron_rad, surf.elevator_rad, surf.rudder_rad, surf.throttle_norm,
        a, e, r,
        1.0 if engaged else 0.0, chip, he, alt_ref,
        io.alt_agl_m() if alt_agl_m is None else alt_agl_m, tr.nz_g, tr.qbar_pa,
        *nv,
        tr.ay_m_s2, NAN if nav is None else nav.nz_g,
        cmd_lon.nz_ref_g if engaged and lon_law else NAN,
        tas_ref_m_s,
        true_ye_m, true_ze_m,
        t_lat, t_lon, t_inner,
        *sensor_values,
    ]
