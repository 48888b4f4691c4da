"""Navigation solution for guidance and the inner loops, built from the sensor samples.

The flights used the AHRS/GPS output directly (section 6.4): attitude, rates and the
GPS-aided NED velocity at 100 Hz, position at 4 Hz. This module does the same, plus the two
things a flight computer must do between and without fixes.

Model
-----
* **Attitude and rates** are the latest AHRS sample, unchanged.
* **Velocity** is the AHRS NED velocity while it is valid. During a GPS outage the AHRS loses
  its GPS aiding and flags its velocity invalid; the navigator then uses the air-relative
  velocity from the airspeed and attitude, assuming the airspeed lies along the body x axis
  (α = β = 0, no angle-of-attack or sideslip sensor on board) and **no wind** (the flight
  computer has no wind estimate):
  ``v_N = V cos θ cos ψ, v_E = V cos θ sin ψ, v_D = −V sin θ``.
  The position it integrates therefore drifts with the wind (about ``wind × outage``) and,
  vertically, with ``V sin α``.
* **Position** (latitude, longitude) is the latest valid GPS fix carried forward to the
  current time by integrating the velocity from the fix's time of validity (so the fix's
  latency is compensated). When a fix arrives after an outage the position snaps to it
  (a reset filter, the behaviour described in section 2.2.1 and seen in Fig. 7.13).
* **Altitude** comes from ``NavParams.altitude_source``:

  - ``"altimeter"`` (default): the barometric altimeter's MSL altitude and climb rate, as the
    flights' altitude controller used (section 6.4, Appendix C). A GPS outage does not
    touch it.
  - ``"gps"``: the AHRS/GPS packet altitude (Table 6), carried and dead-reckoned like the
    horizontal position, with climb rate −v_D. Section 7.5.3 reports an ≈80 m vertical error
    when the GPS returns, which only a GPS-derived altitude can have; this is that reading.

Ground speed, course and flight-path angle are computed from the velocity in use.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from harness.messages import NavState
from guidance.units import DEG2RAD, G0_M_S2
from harness.fcc.sensors import TIME_EPS_S, SensorSuite, latlon_scale_m

ALTITUDE_SOURCES = ("altimeter", "gps")


@dataclass(frozen=True, slots=True)
class NavParams:
    """Navigation parameters.

    Attributes
    ----------
    altitude_source : str
        ``"altimeter"`` or ``"gps"``; see the module docstring.
    gps_timeout_s : float
        ``NavState.gps_valid`` is False once the newest valid fix is older than this, s.
        Default 1.0 s (four missed fixes at 4 Hz).
    history_s : float
        How far back the navigator keeps its integrated displacement, s, to bring a late fix
        forward to the present; must exceed the GPS latency. Default 2.0 s.
    """

    altitude_source: str = "altimeter"
    gps_timeout_s: float = 1.0
    history_s: float = 2.0

    def __post_init__(self) -> None:
        if self.altitude_source not in ALTITUDE_SOURCES:
            raise ValueError(f"NavParams.altitude_source must be one of {list(ALTITUDE_SOURCES)}, "
                             f"got {self.altitude_source!r}")
        for name in ("gps_timeout_s", "history_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ValueError(f"NavParams.{name} must be a finite number > 0 s, got {v!r}")


def air_relative_velocity_ned(tas_m_s: float, theta_rad: float,
                              psi_rad: float) -> tuple[float, float, float]:
    """Air-relative NED velocity, m/s, from airspeed along body x (α = β = 0) and attitude."""
    c = tas_m_s * math.cos(theta_rad)
    return c * math.cos(psi_rad), c * math.sin(psi_rad), -tas_m_s * math.sin(theta_rad)


class Navigator:
    """Turns the latest sensor samples into a :class:`~harness.messages.NavState`.

    Parameters
    ----------
    params : NavParams
        Navigation parameters.
    sensors : SensorSuite
        Where the samples come from (read with :meth:`SensorSuite.latest`).

    Notes
    -----
    Call :meth:`update` at the rate that guidance or the inner loops need; the dead-reckoned
    position is integrated between calls with the velocity of the current call. Until the
    first AHRS sample and GPS fix have arrived the returned state holds NaN where it has no
    data; :meth:`ready` says when it is complete.
    """

    def __init__(self, params: NavParams, sensors: SensorSuite) -> None:
        if not isinstance(params, NavParams):
            raise ValueError(f"Navigator needs NavParams, got {type(params).__name__}")
        self.params = params
        self.sensors = sensors
        self._t_prev: float | None = None
        self._disp = [0.0, 0.0, 0.0]                   # integrated NED displacement, m
        self._history: deque = deque()                  # (t_s, n, e, d) after each update
        self._anchor = None                             # (lat, lon, alt, n, e, d) at the fix
        self._anchor_scale = (math.nan, math.nan)       # latlon_scale_m at the anchor, m/rad
        self._gps_alt = params.altitude_source == "gps"
        self._fix_t: float | None = None                # t_s of the fix in the anchor
        self._last_valid_fix_t = -math.inf
        self._has_accel = "accel" in sensors.sensors   # the IMU accelerometer, if in the run
        # the sensors read at every update, looked up once (not by name at each update)
        def sensor(name):
            try:
                return sensors.sensors[name]
            except KeyError:
                raise ValueError(f"Navigator needs the sensor {name!r}; the run has "
                                 f"{list(sensors.sensors)}") from None
        self._ahrs = sensor("ahrs")
        self._air = sensor("airspeed")
        self._gps = sensor("gps")
        self._alti = None if self._gps_alt else sensor("altimeter")
        self._accel = sensor("accel") if self._has_accel else None

    def ready(self, t_s: float) -> bool:
        """True once attitude, a position fix and (per altitude source) altitude exist."""
        have_alt = (self._anchor is not None if self.params.altitude_source == "gps"
                    else self.sensors.latest("altimeter", t_s) is not None)
        return (self.sensors.latest("ahrs", t_s) is not None and self._anchor is not None
                and have_alt)

    def _displacement_at(self, t_s: float) -> tuple[float, float, float]:
        """Integrated displacement at ``t_s``, linearly interpolated in the history."""
        hist = self._history
        if not hist or t_s >= hist[-1][0]:
            return tuple(self._disp)
        if t_s <= hist[0][0]:
            return hist[0][1:]
        lo, hi = 0, len(hist) - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if hist[mid][0] <= t_s:
                lo = mid
            else:
                hi = mid
        t0, *d0 = hist[lo]
        t1, *d1 = hist[hi]
        w = (t_s - t0) / (t1 - t0) if t1 > t0 else 1.0
        return tuple(a + w * (b - a) for a, b in zip(d0, d1))

    def update(self, t_s: float) -> NavState:
        """Navigation state at ``t_s`` from the samples delivered by then.

        Returns
        -------
        NavState
            Latitude/longitude in deg, altitude MSL in m, attitude in rad, NED velocity in
            m/s, ground speed, course (clockwise from north) and flight-path angle (positive
            climbing); ``gps_valid`` False once the newest valid fix is older than
            ``params.gps_timeout_s``.
        """
        nan = math.nan
        isfinite = math.isfinite
        # each sensor read through the reference taken at construction (Sensor.latest)
        ahrs = self._ahrs.latest(t_s)
        air = self._air.latest(t_s)
        tas = air.tas_m_s if air is not None else nan

        if ahrs is not None and ahrs.velocity_valid:
            vn, ve, vd = ahrs.v_north_m_s, ahrs.v_east_m_s, ahrs.v_down_m_s
        elif ahrs is not None and air is not None:
            vn, ve, vd = air_relative_velocity_ned(tas, ahrs.theta_rad, ahrs.psi_rad)
        else:
            vn = ve = vd = nan

        t_prev = self._t_prev
        disp = self._disp
        if t_prev is not None:
            if t_s < t_prev - TIME_EPS_S:
                raise ValueError(f"Navigator.update: time went backwards ({t_s} s after "
                                 f"{t_prev} s)")
            if isfinite(vn) and isfinite(ve) and isfinite(vd):
                dt = t_s - t_prev
                disp[0] += vn * dt
                disp[1] += ve * dt
                disp[2] += vd * dt
        self._t_prev = t_s
        hist = self._history
        hist.append((t_s, disp[0], disp[1], disp[2]))
        t_old = t_s - self.params.history_s
        while hist and hist[0][0] < t_old:
            hist.popleft()

        fix = self._gps.latest(t_s)
        if fix is not None and fix.valid and fix.t_s != self._fix_t:
            self._fix_t = fix.t_s
            self._last_valid_fix_t = fix.t_s
            self._anchor = (fix.lat_deg, fix.lon_deg, fix.alt_msl_m,
                            *self._displacement_at(fix.t_s))
            # the tangent-plane scale of ned_offset_to_latlon, once per fix
            self._anchor_scale = latlon_scale_m(fix.lat_deg, fix.alt_msl_m)

        if self._anchor is not None:
            lat0, lon0, alt0, n0, e0, d0 = self._anchor
            r_lat, r_lon = self._anchor_scale
            lat = lat0 + (disp[0] - n0) / r_lat / DEG2RAD
            lon = lon0 + (disp[1] - e0) / r_lon / DEG2RAD
            gps_alt = alt0 - (disp[2] - d0)
        else:
            lat = lon = gps_alt = nan

        if self._gps_alt:
            alt, climb = gps_alt, -vd
        else:
            alti = self._alti.latest(t_s)
            if alti is not None:
                alt, climb = alti.alt_msl_m, alti.climb_rate_m_s
            else:
                alt = climb = nan

        vg = math.hypot(vn, ve)
        if ahrs is not None:
            phi, theta, psi = ahrs.phi_rad, ahrs.theta_rad, ahrs.psi_rad
            p, q, r = ahrs.p_rad_s, ahrs.q_rad_s, ahrs.r_rad_s
        else:
            phi = theta = psi = p = q = r = nan
        # positional, in NavState's field order (cheaper than keywords at 50 Hz)
        # body specific force from the IMU accelerometer (NaN without one, or in an outage)
        acc = self._accel.latest(t_s) if self._accel is not None else None
        if acc is not None:
            ax, ay, az = acc.ax_m_s2, acc.ay_m_s2, acc.az_m_s2
        else:
            ax = ay = az = nan
        return NavState(
            t_s, lat, lon, alt, phi, theta, psi, p, q, r, vn, ve, vd,
            vg, math.atan2(ve, vn), math.atan2(-vd, vg), climb, tas,
            (t_s - self._last_valid_fix_t) <= self.params.gps_timeout_s + TIME_EPS_S,
            ax, ay, az, -az / G0_M_S2)
