"""Closed-loop flights of the flight control computer's loops on the nonlinear JSBSim model:
a reference step (:func:`nonlinear_step`) and a lateral manoeuvre with a rudder doublet or a
steady bank (:func:`fly_lateral`), each through the harness's own
:class:`~harness.fcc.autopilot.Autopilot` and the adapter's SI truth."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from guidance.units import G0_M_S2
from harness.fcc.loop_analysis import AHRS_LATENCY_S
from harness.jsbsim import airframe


def _nav_from_truth(t_s: float, tr, **imu):
    """A perfect navigation solution from the (delayed) truth ``tr``; ``imu`` adds the
    specific-force fields a flight's loops read (the n_z loop, the a_y integrator)."""
    from harness.messages import NavState
    return NavState(t_s=t_s, lat_deg=tr.lat_deg, lon_deg=tr.lon_deg, alt_msl_m=tr.alt_msl_m,
                    phi_rad=tr.phi_rad, theta_rad=tr.theta_rad, psi_rad=tr.psi_rad,
                    p_rad_s=tr.p_rad_s, q_rad_s=tr.q_rad_s, r_rad_s=tr.r_rad_s,
                    v_north_m_s=tr.v_north_m_s, v_east_m_s=tr.v_east_m_s,
                    v_down_m_s=tr.v_down_m_s, vg_m_s=tr.vg_m_s, chi_rad=tr.chi_rad,
                    gamma_rad=tr.gamma_rad, climb_rate_m_s=tr.climb_rate_m_s,
                    tas_m_s=tr.tas_m_s, **imu)


@dataclass(frozen=True)
class StepRun:
    """Time history of one closed-loop step on JSBSim (SI; angles rad)."""

    t_s: np.ndarray
    y: np.ndarray
    command: np.ndarray
    y0: float
    step: float


def without_servo_dead_zone(dest_dir: Path, aircraft_dir: Path | None = None) -> Path:
    """A copy of an aircraft folder (default: the shipped YAK-54) in ``dest_dir`` whose servo
    actuators have no dead zone (every ``<deadband_width>`` set to 0), everything else as it
    was: the airframe that separates the HS-5645MG's ±0.1° dead zone from the rest of a flown
    response (``docs/inner_loops.md``, "Flown against linearised doublet"). Returns the
    copy's folder."""
    import shutil
    import xml.etree.ElementTree as ET
    src = Path(aircraft_dir) if aircraft_dir is not None else airframe.default_aircraft_dir()
    out = Path(dest_dir) / src.name
    shutil.copytree(src, out)
    changed = 0
    for xml in sorted(out.rglob("*.xml")):
        tree = ET.parse(xml)
        hits = tree.getroot().findall(".//actuator/deadband_width")
        for el in hits:
            el.text = " 0.0 "
        if hits:
            tree.write(xml, encoding="utf-8", xml_declaration=True)
            changed += len(hits)
    if not changed:
        raise ValueError(f"without_servo_dead_zone: no actuator <deadband_width> in {src}")
    return out


def _rig(params, tas_m_s: float, alt_msl_m: float, base_dt_s: float, inner_dt_s: float,
         outer_dt_s: float, aircraft_dir: Path | None = None):
    """The YAK-54 (or the aircraft in ``aircraft_dir``) trimmed level at ``tas_m_s`` and an
    autopilot handed over to at trim:
    ``(fdm, trim, io, autopilot, base ticks per inner step, base ticks per outer step)``."""
    from harness.fcc.autopilot import Autopilot
    from harness.jsbsim.adapter import JSBSimIO
    fdm = airframe.new_fdm(base_dt_s, aircraft_dir)
    trim = airframe.trim_level(fdm, tas_m_s, alt_msl_m)
    io = JSBSimIO(fdm, airframe.DEFAULT_LAT_DEG, airframe.DEFAULT_LON_DEG, alt_msl_m)
    ap = Autopilot(params, trim, inner_dt_s=inner_dt_s, outer_dt_s=outer_dt_s)
    return fdm, trim, io, ap, round(inner_dt_s / base_dt_s), round(outer_dt_s / base_dt_s)


def _flown(fdm, io, duration_s: float, base_dt_s: float, sensor_delay_s: float):
    """Step JSBSim for ``duration_s``; at each base tick ``k`` yield ``(k, t, delayed, now)``:
    the truth ``sensor_delay_s`` ago (what the autopilot reads) and the truth now. The caller
    acts on the tick before the model advances to the next."""
    n_steps = round(duration_s / base_dt_s)
    history = [io.truth(0.0)] * (round(sensor_delay_s / base_dt_s) + 1)
    for k in range(n_steps + 1):
        t = k * base_dt_s
        history.append(io.truth(t))
        history.pop(0)
        yield k, t, history[0], history[-1]
        if k < n_steps:
            fdm.run()


def nonlinear_step(params, channel: str, step: float, duration_s: float = 8.0,
                   tas_m_s: float = 35.0, alt_msl_m: float = airframe.DEFAULT_ALT_MSL_M,
                   base_dt_s: float = 0.005, inner_dt_s: float = 0.02,
                   outer_dt_s: float = 0.1, sensor_delay_s: float = AHRS_LATENCY_S) -> StepRun:
    """Trim the YAK-54, hand over to the :class:`~harness.fcc.autopilot.Autopilot`, step one
    reference at t = 0 and fly ``duration_s`` on the nonlinear JSBSim model.

    The autopilot reads the truth delayed by ``sensor_delay_s`` (the AHRS latency; no noise),
    so the run shows the loops, the servo chain and the airframe. ``channel`` is ``"roll"`` (φ_ref step, rad), ``"pitch"`` (θ_ref step, rad),
    ``"altitude"`` (altitude reference step, m), ``"airspeed"`` (airspeed reference step,
    m/s) or ``"nz"`` (load-factor step, g, above 1 g, flown by the load-factor loop:
    ``params.pitch_mode`` is set to ``"nz"``; the output is the body load factor −a_z/g).
    Throttle is held at trim except in the airspeed step; the altitude loop holds the
    trim altitude except in the pitch and n_z steps.
    """
    from harness.messages import AutopilotReference

    if channel not in ("roll", "pitch", "altitude", "airspeed", "nz"):
        raise ValueError(f"nonlinear_step: channel must be roll, pitch, altitude, airspeed or "
                         f"nz, got {channel!r}")
    if channel == "nz" and params.pitch_mode != "nz":
        from dataclasses import replace
        params = replace(params, pitch_mode="nz")
    fdm, trim, io, ap, n_in, n_out = _rig(params, tas_m_s, alt_msl_m, base_dt_s, inner_dt_s,
                                          outer_dt_s)
    ref = AutopilotReference(
        phi_ref_rad=step if channel == "roll" else 0.0,
        theta_ref_rad=trim.theta_rad + step if channel == "pitch" else math.nan,
        alt_ref_m=trim.alt_msl_m + step if channel == "altitude" else math.nan,
        tas_ref_m_s=trim.tas_m_s + step if channel == "airspeed" else math.nan,
        throttle_fixed=math.nan if channel == "airspeed" else trim.throttle_norm,
        nz_ref_g=1.0 + step if channel == "nz" else math.nan)
    pick = {"roll": lambda tr: tr.phi_rad, "pitch": lambda tr: tr.theta_rad,
            "altitude": lambda tr: tr.alt_msl_m, "airspeed": lambda tr: tr.tas_m_s,
            "nz": lambda tr: -tr.az_m_s2 / G0_M_S2}[channel]
    cmd_pick = {"roll": "aileron_rad", "pitch": "elevator_rad", "altitude": "elevator_rad",
                "airspeed": "throttle_norm", "nz": "elevator_rad"}[channel]
    ts, ys, us = [], [], []
    y0 = 1.0 if channel == "nz" else pick(io.truth(0.0))   # n_z from 1 g (trim)
    for k, t, tr, now in _flown(fdm, io, duration_s, base_dt_s, sensor_delay_s):
        if k % n_in == 0:
            nav = _nav_from_truth(t, tr, az_m_s2=tr.az_m_s2, nz_g=-tr.az_m_s2 / G0_M_S2) \
                if channel == "nz" else _nav_from_truth(t, tr)
            if k % n_out == 0:
                ap.update_outer(ref, nav)
            cmd = ap.update_inner(ref, nav)
            io.write_surfaces(cmd)
            ts.append(t)
            ys.append(pick(now))
            us.append(getattr(cmd, cmd_pick))
    return StepRun(t_s=np.array(ts), y=np.array(ys), command=np.array(us), y0=y0, step=step)


@dataclass(frozen=True)
class LateralRun:
    """Time history of a lateral flight on JSBSim at the inner-loop rate (SI; angles rad).

    ``ay_m_s2`` is the true body lateral specific force, ``chi_rad`` the course over ground
    (unwrapped), ``vg_m_s`` the ground speed.
    """

    t_s: np.ndarray
    phi_rad: np.ndarray
    beta_rad: np.ndarray
    r_rad_s: np.ndarray
    ay_m_s2: np.ndarray
    chi_rad: np.ndarray
    vg_m_s: np.ndarray
    tas_m_s: np.ndarray
    rudder_rad: np.ndarray


def fly_lateral(params, duration_s: float, phi_ref_rad: float = 0.0,
                doublet: tuple[float, float, float] | None = None, tas_m_s: float = 35.0,
                alt_msl_m: float = airframe.DEFAULT_ALT_MSL_M, base_dt_s: float = 0.005,
                inner_dt_s: float = 0.02, outer_dt_s: float = 0.1,
                sensor_delay_s: float = AHRS_LATENCY_S,
                aircraft_dir: Path | None = None) -> LateralRun:
    """Fly the :class:`~harness.fcc.autopilot.Autopilot` on JSBSim with a constant roll
    reference (altitude and airspeed held by their loops) and, optionally, a rudder doublet
    ``(start_s, half_width_s, amplitude_rad)`` added to the rudder command; ``aircraft_dir``
    is the aircraft folder (default: the shipped YAK-54; e.g. :func:`without_servo_dead_zone`).

    The autopilot reads the truth (attitude, rates, airspeed and the body specific force)
    delayed by ``sensor_delay_s``, no noise: the run shows the loops, the servos and the
    airframe.
    """
    from harness.messages import AutopilotReference, SurfaceCommand

    fdm, trim, io, ap, n_in, n_out = _rig(params, tas_m_s, alt_msl_m, base_dt_s, inner_dt_s,
                                          outer_dt_s, aircraft_dir)
    ref = AutopilotReference(phi_ref_rad=phi_ref_rad, alt_ref_m=trim.alt_msl_m,
                             tas_ref_m_s=trim.tas_m_s)
    rows = []
    for k, t, tr, now in _flown(fdm, io, duration_s, base_dt_s, sensor_delay_s):
        if k % n_in == 0:
            nav = _nav_from_truth(t, tr, ax_m_s2=tr.ax_m_s2, ay_m_s2=tr.ay_m_s2,
                                  az_m_s2=tr.az_m_s2, nz_g=-tr.az_m_s2 / G0_M_S2)
            if k % n_out == 0:
                ap.update_outer(ref, nav)
            cmd = ap.update_inner(ref, nav)
            if doublet is not None:
                t0, half, amp = doublet
                extra = amp if t0 <= t < t0 + half else -amp if t0 + half <= t < t0 + 2 * half else 0.0
                cmd = SurfaceCommand(cmd.aileron_rad, cmd.elevator_rad, cmd.rudder_rad + extra,
                                     cmd.throttle_norm)
            io.write_surfaces(cmd)
            rows.append((t, now.phi_rad, now.beta_rad, now.r_rad_s, now.ay_m_s2, now.chi_rad,
                         now.vg_m_s, now.tas_m_s, cmd.rudder_rad))
    a = np.array(rows)
    return LateralRun(t_s=a[:, 0], phi_rad=a[:, 1], beta_rad=a[:, 2], r_rad_s=a[:, 3],
                      ay_m_s2=a[:, 4], chi_rad=np.unwrap(a[:, 5]), vg_m_s=a[:, 6],
                      tas_m_s=a[:, 7], rudder_rad=a[:, 8])
