"""Scenario files: the TOML schema as frozen dataclasses, and a loader that validates them.

A scenario is one human-readable TOML file in ``scenarios/`` (documented field by field in
``docs/scenario-schema.md``). :func:`load_scenario` reads it with :mod:`tomllib`, applies any
``--set key=value`` overrides to the raw table, and builds a :class:`Scenario`, checking every
field's type and range and rejecting unknown keys. Every error is a :class:`ScenarioError` (a
``ValueError``) whose message names the file, the dotted field and what was expected.

Angles in the file carry their unit in the key (``_deg`` or ``_rad``); inside the dataclasses
everything is SI with radians where the field name says ``_rad``.
"""
from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any, Literal

from harness.config.engine import (ConfigError, Ctx, apply_overrides, build, check, ffinite,
                                   finite, fnonneg, fpos, frange, read_toml,
                                   to_plain)
from harness import resources
from harness.config import engine
from harness.jsbsim.envelope import ALT_RANGE_M, GAMMA_TRIM_MAX_RAD, TAS_RANGE_M_S
from harness.fcc.autopilot import InnerLoopParams
from harness.fcc.navigation import NavParams
from harness.fcc.sensors import SensorParams
from harness.config.kpi_defaults import SETTLE_MIN_S
from guidance.path_manager import MAX_TURN_LEAD_S
from harness.sim.scheduler import MAX_CYCLE_STRIDES, cycle_strides

#: Folder that holds the scenario files shipped with the project (see harness.resources).
SCENARIO_DIR = resources.scenario_dir()


class ScenarioError(ConfigError):
    """A scenario file or override is invalid; the message names file, field and expectation."""


# --------------------------------------------------------------------------------------------
# Schema
# --------------------------------------------------------------------------------------------

#: Largest distance of a waypoint, a loiter centre or the start from the mission's origin
#: and along or across a leg, m (1000 km: the path manager's great circles hold far beyond,
#: a small UAV's flight does not).
MAX_DISTANCE_M = 1.0e6
#: Radii of turn arcs and loiter circles, m: from 1 m (far below what the aircraft can fly,
#: which the harness lets a user try) to 100 km.
MIN_RADIUS_M, MAX_RADIUS_M = 1.0, 1.0e5
#: Largest steady wind component, m/s (beyond the model's fastest airspeed, 45 m/s, and the
#: trim's limit of 0.8 x the airspeed).
MAX_WIND_M_S = 50.0
#: Largest gust, m/s: a gust may be meant to end the flight (a load-factor or stall test,
#: tests/harness/test_crashed_runs.py flies 80 m/s); 1e300 is not a gust.
MAX_GUST_M_S = 200.0
#: Longest run, s simulated (11.6 days; a run's telemetry grows by ~3 MB per simulated hour).
MAX_DURATION_S = 1.0e6


@dataclass(frozen=True, kw_only=True)
class SimConfig:
    """Time base and run length.

    Attributes
    ----------
    dt_s : float
        JSBSim base time step, s (set before the model loads). Every block rate must divide
        ``1 / dt_s`` exactly.
    duration_s : float
        Simulated time after trim, s.
    seed : int
        Root of the one :class:`numpy.random.SeedSequence` that seeds every noise source and
        JSBSim's random seeds.
    guidance_delay_s : float
        Time after trim before guidance engages, s; until then the autopilot holds wings level
        on the trimmed course.
    """

    dt_s: float = field(default=0.005, metadata=check(lambda v: 1e-4 <= v <= 0.05,
                                                         "a time step in [0.0001, 0.05] s"))
    duration_s: float = field(default=60.0, metadata=check(
        lambda v: 0.0 < v <= MAX_DURATION_S, f"a duration in (0, {MAX_DURATION_S:g}] s"))
    seed: int = field(default=0, metadata=check(lambda v: 0 <= v < 2**63,
                                                  "an integer in [0, 2**63)"))
    guidance_delay_s: float = fnonneg(0.0)


@dataclass(frozen=True, kw_only=True)
class RatesConfig:
    """Mission-computer block rates, Hz. Defaults are Appendix A Table 7's.

    Sensor update rates are ``sensors.<name>.rate_hz`` (:mod:`harness.fcc.sensors`, Table 6).

    Attributes
    ----------
    lateral_guidance_hz : float
        LATCONT(), φ_ref every 0.25 s (Table 7: 4 Hz).
    longitudinal_guidance_hz : float
        LONGCONT(), θ_ref every 0.1 s (Table 7: 10 Hz); also the altitude loop's rate.
    inner_loop_hz : float
        CONTROL(), δa δe δr every 20 ms (Table 7: 50 Hz).
    telemetry_hz : float
        TELMS() data-logger rate (Table 7: 50 Hz): one telemetry row per tick at this rate.
    """

    lateral_guidance_hz: float = fpos(4.0)
    longitudinal_guidance_hz: float = fpos(10.0)
    inner_loop_hz: float = fpos(50.0)
    telemetry_hz: float = fpos(50.0)


@dataclass(frozen=True, kw_only=True)
class WaypointSpec:
    """A waypoint in the mission's local frame: metres north/east of the origin, MSL altitude."""

    north_m: float = frange(-MAX_DISTANCE_M, MAX_DISTANCE_M)
    east_m: float = frange(-MAX_DISTANCE_M, MAX_DISTANCE_M)
    alt_msl_m: float = ffinite()


@dataclass(frozen=True, kw_only=True)
class LoiterSpec:
    """A loiter circle flown after the last waypoint (or alone when there are no waypoints)."""

    center_north_m: float = frange(-MAX_DISTANCE_M, MAX_DISTANCE_M)
    center_east_m: float = frange(-MAX_DISTANCE_M, MAX_DISTANCE_M)
    radius_m: float = frange(MIN_RADIUS_M, MAX_RADIUS_M)
    alt_msl_m: float = ffinite()
    clockwise: bool = True


@dataclass(frozen=True, kw_only=True)
class MissionConfig:
    """The mission: an origin on the earth, waypoints relative to it, optional loiter.

    Attributes
    ----------
    origin_lat_deg, origin_lon_deg : float
        Geodetic origin of the local north/east frame, deg.
    ground_alt_msl_m : float
        Terrain elevation, m MSL (JSBSim terrain; the ground-impact check uses it).
    waypoints : tuple of WaypointSpec
        At least two, unless a loiter is given.
    loiter : LoiterSpec or None
    leg_switch_distance_m : float or None
        Distance to the next waypoint at which the next leg is taken (section 6.4.1.3 uses
        300 m); None keeps the path manager's default.
    turn_radius_m : float or None
        Radius of the arcs the path manager inserts at turning waypoints, m (section
        2.2.5.2); None flies straight legs with the leg shift (no arcs).
    closed : bool
        Closed pattern: after the last waypoint the first leg is flown again, for ever.
    continuous_course_error : bool
        The path manager reports χe continuous (unwrapped step to step) instead of wrapped
        to (−180°, 180°] (``guidance.path_manager.Mission.continuous_course_error``): the
        thesis's chapter-4 simulation carried χe so (section 4.2.2, χe ≈ 209°).
    turn_lead_s : float
        Turn anticipation of the law's course-rate feed-forward, s
        (``guidance.path_manager.Mission.turn_lead_s``): χ̇p of the next segment from
        Vg · ``turn_lead_s`` before an arc starts or ends. 0 (default) is the thesis's.
    """

    origin_lat_deg: float = frange(-89.0, 89.0)
    origin_lon_deg: float = frange(-180.0, 180.0)
    ground_alt_msl_m: float = field(default=0.0, metadata=check(
        lambda v: -500.0 <= v <= 9000.0, "a terrain elevation in [-500, 9000] m"))
    waypoints: tuple[WaypointSpec, ...] = ()
    loiter: LoiterSpec | None = None
    leg_switch_distance_m: float | None = field(default=None, metadata=check(
        lambda v: 0.0 <= v <= MAX_DISTANCE_M, f"a distance in [0, {MAX_DISTANCE_M:g}] m"))
    turn_radius_m: float | None = field(default=None, metadata=check(
        lambda v: MIN_RADIUS_M <= v <= MAX_RADIUS_M,
        f"a turn radius in [{MIN_RADIUS_M:g}, {MAX_RADIUS_M:g}] m"))
    closed: bool = False
    continuous_course_error: bool = False
    turn_lead_s: float = frange(0.0, MAX_TURN_LEAD_S, 0.0)

    def _validate(self, err) -> None:
        if self.closed and (len(self.waypoints) < 3 or self.loiter is not None):
            err("closed", "at least three waypoints and no loiter for a closed pattern",
                f"{len(self.waypoints)} waypoint(s)"
                + (" and a loiter" if self.loiter is not None else ""))
        if len(self.waypoints) < 2 and self.loiter is None:
            err("waypoints", "at least two waypoints, or a [mission.loiter] table",
                f"{len(self.waypoints)} waypoint(s) and no loiter")
        for i, (a, b) in enumerate(zip(self.waypoints, self.waypoints[1:])):
            if math.hypot(b.north_m - a.north_m, b.east_m - a.east_m) < 1.0:
                err(f"waypoints.{i + 1}", "a waypoint at least 1 m (horizontally) from the "
                    "previous one", "a repeated waypoint")


@dataclass(frozen=True, kw_only=True)
class InitialConfig:
    """Initial condition, relative to the first leg of the mission, trimmed by JSBSim.

    Attributes
    ----------
    along_track_m : float
        Distance along the first leg from its first waypoint, m.
    ye_m : float
        Cross-track offset, m, positive to the right of the path (thesis Fig. 3.2).
    chie_rad : float or None
        Course error χe = χ − χp, rad (or give ``chie_deg`` in the file).
    chie_on_sliding_surface : bool
        If true, χe(0) = −c1·atan(c2·ye(0)) from the guidance law's c1, c2: the start on the
        sliding surface s1 = 0 of (5.1) that the thesis's straight-path flights had
        (see ``docs/scenario-schema.md``). Exactly one of ``chie_*`` must be given.
    tas_m_s : float
        True airspeed to trim at, m/s.
    alt_msl_m : float or None
        Altitude, m MSL; None puts the aircraft on the leg's altitude (ze = 0).
    gamma_rad : float
        Flight-path angle to trim at, rad (file: ``gamma_deg`` or ``gamma_rad``).
    """

    along_track_m: float = frange(-MAX_DISTANCE_M, MAX_DISTANCE_M, 0.0)
    ye_m: float = frange(-MAX_DISTANCE_M, MAX_DISTANCE_M, 0.0)
    chie_rad: float | None = field(default=None, metadata=check(
        lambda v: -math.pi <= v <= math.pi, "a course error in [-pi, pi] rad ([-180, 180] deg)"))
    chie_on_sliding_surface: bool = False
    tas_m_s: float = frange(*TAS_RANGE_M_S, 35.0)
    alt_msl_m: float | None = field(default=None, metadata=check(finite, "a finite altitude"))
    gamma_rad: float = frange(-GAMMA_TRIM_MAX_RAD, GAMMA_TRIM_MAX_RAD, 0.0)

    def _validate(self, err) -> None:
        if (self.chie_rad is None) == (not self.chie_on_sliding_surface):
            # either spelling may have been given (the file's, or an override's)
            err("chie_deg' / 'initial.chie_rad' / 'initial.chie_on_sliding_surface",
                "exactly one of chie_deg / chie_rad / chie_on_sliding_surface = true",
                "none" if self.chie_rad is None else
                "both a course error and chie_on_sliding_surface = true")


@dataclass(frozen=True, kw_only=True)
class GuidanceConfig:
    """Guidance law and its parameters.

    Attributes
    ----------
    law : str
        A name in :data:`guidance.laws.LAWS` (e.g. ``smc_lateral``), a name published in the
        entry-point group ``yak54_harness.laws``, or the import path ``"module:function"`` of
        a user law (:func:`guidance.laws.resolve_law`; ``docs/extending.md``).
    enabled : bool
        False flies the whole run on the trimmed autopilot alone (wings level, altitude
        hold), guidance never engaging: the way to see a disturbance or fault on its own.
    params : dict
        Keyword arguments of :func:`guidance.laws.make_params` for that law (numbers or
        booleans; angles with their unit in the key, as the law defines them).
    phi_ref_limit_rad : float
        Roll-reference limit the harness applies to every law's output, rad (file:
        ``phi_ref_limit_deg``; the thesis flew ±35°, section 6.3.2).
    """

    law: str = field(default=MISSING, metadata=check(lambda v: len(v) > 0, "a law name"))
    enabled: bool = True
    params: Mapping[str, Any] = field(default_factory=dict)
    phi_ref_limit_rad: float = field(default=math.radians(35.0), metadata=check(
        lambda v: 0 < v <= math.radians(60.0), "a limit in (0, 60] deg"))


@dataclass(frozen=True, kw_only=True)
class AircraftConfig:
    """The airframe flown.

    Attributes
    ----------
    path : str
        An aircraft folder holding ``<folder name>.xml`` with its ``Engines/`` and ``Systems/``
        (plain JSBSim layout); a relative path is taken from the scenario file's folder. Empty:
        the shipped YAK-54. The airframe constants a law needs (mass, S, CLα, CL0) are read
        from this model unless ``guidance.params`` sets them.
    """

    path: str = ""


@dataclass(frozen=True, kw_only=True)
class TasStep:
    """A change of the throttle loop's airspeed reference at ``start_s`` (s after trim)."""

    start_s: float = fnonneg()
    tas_m_s: float = frange(*TAS_RANGE_M_S)


@dataclass(frozen=True, kw_only=True)
class AutopilotConfig:
    """Inner-loop settings (Appendix B loops of :mod:`harness.fcc.autopilot`).

    Attributes
    ----------
    throttle_mode : {"fixed", "airspeed"}
        ``fixed`` holds the throttle (the circle flights did), ``airspeed`` runs the throttle loop.
    throttle_fixed : float or None
        Fixed throttle 0..1; None keeps the trim throttle.
    tas_ref_m_s : float or None
        Airspeed reference of the throttle loop; None keeps the initial airspeed.
    tas_schedule : tuple of TasStep
        Airspeed-reference changes during the run (``[[autopilot.tas_schedule]]``; the
        speed changes of section 6.4.1.4); used with ``throttle_mode = "airspeed"``.
    loops : InnerLoopParams
        Gains, compensators and limits; a table in the file changes only the keys it gives
        (e.g. ``[autopilot.loops.yaw]`` ``yaw_damper_gain_rad_per_rad_s = 0.1``). Its roll
        limit ``phi_ref_max_rad`` is replaced by ``guidance.phi_ref_limit_deg``, the one roll
        limit of a scenario.
    """

    throttle_mode: Literal["fixed", "airspeed"] = "fixed"
    throttle_fixed: float | None = field(default=None, metadata=check(
        lambda v: 0.0 <= v <= 1.0, "a throttle in [0, 1]"))
    tas_ref_m_s: float | None = frange(*TAS_RANGE_M_S, None)
    loops: InnerLoopParams = field(default_factory=InnerLoopParams)
    tas_schedule: tuple[TasStep, ...] = ()

    def _validate(self, err) -> None:
        if self.tas_schedule and self.throttle_mode != "airspeed":
            err("tas_schedule", 'throttle_mode = "airspeed" (a fixed throttle has no airspeed '
                "reference to change)", f"throttle_mode = {self.throttle_mode!r}")
        default = InnerLoopParams().phi_ref_max_rad
        if self.loops.phi_ref_max_rad != default:    # given, and the run would ignore it
            err("loops.phi_ref_max_rad' / 'autopilot.loops.phi_ref_max_deg",
                "no roll limit here: a scenario's one roll limit is "
                "guidance.phi_ref_limit_deg, which the autopilot takes",
                f"{math.degrees(self.loops.phi_ref_max_rad):g} deg")


@dataclass(frozen=True, kw_only=True)
class TurbulenceSpec:
    """JSBSim turbulence (``atmosphere/turb-type``): MIL-F-8785C Dryden or Tustin forms.

    Attributes
    ----------
    model : {"none", "milspec", "tustin"}
    severity : int
        MIL-spec probability-of-exceedance index 0..7 (3 ≈ light, 4 ≈ moderate, 6 ≈ severe).
    wind_at_20ft_m_s : float
        Wind speed at 6.1 m AGL that sets the low-altitude intensity, m/s.
    """

    model: Literal["none", "milspec", "tustin"] = "none"
    severity: int = field(default=3, metadata=check(lambda v: 0 <= v <= 7,
                                                      "an integer severity in 0..7"))
    wind_at_20ft_m_s: float = fnonneg(0.0)


@dataclass(frozen=True, kw_only=True)
class GustSpec:
    """One-minus-cosine gust (JSBSim ``atmosphere/cosine-gust``) in the NED frame.

    Attributes
    ----------
    start_s : float
        When the gust starts, s after trim.
    rise_s, steady_s, fall_s : float
        Ramp-up, hold and ramp-down durations, s.
    magnitude_m_s : float
        Peak gust speed, m/s.
    north, east, down : float
        Direction (normalised by JSBSim), NED.
    """

    start_s: float = fnonneg()
    rise_s: float = fnonneg(1.0)
    steady_s: float = fnonneg(1.0)
    fall_s: float = fnonneg(1.0)
    magnitude_m_s: float = frange(0.0, MAX_GUST_M_S)
    north: float = ffinite(0.0)
    east: float = ffinite(0.0)
    down: float = ffinite(0.0)

    def _validate(self, err) -> None:
        if self.north == self.east == self.down == 0.0:
            err("north", "a non-zero direction (north, east, down)", "all zero")


@dataclass(frozen=True, kw_only=True)
class DisturbancesConfig:
    """Wind, turbulence and gusts.

    Attributes
    ----------
    wind_n_m_s, wind_e_m_s, wind_d_m_s : float
        Steady wind, m/s, the velocity of the air (towards north/east/down). A meteorological
        "east wind" of 4 m/s blows from the east: ``wind_e_m_s = -4``. The aircraft is
        trimmed in the horizontal wind; the down component (an updraft is negative) starts
        after trim, at t = 0, a disturbance the autopilot meets (JSBSim's initial conditions
        and trim carry a horizontal wind only).
    turbulence : TurbulenceSpec
    gusts : tuple of GustSpec
    """

    wind_n_m_s: float = frange(-MAX_WIND_M_S, MAX_WIND_M_S, 0.0)
    wind_e_m_s: float = frange(-MAX_WIND_M_S, MAX_WIND_M_S, 0.0)
    wind_d_m_s: float = frange(-MAX_WIND_M_S, MAX_WIND_M_S, 0.0)
    turbulence: TurbulenceSpec = TurbulenceSpec()
    gusts: tuple[GustSpec, ...] = ()


@dataclass(frozen=True, kw_only=True)
class AeroFactorsSpec:
    """Multiplicative uncertainty on each aerodynamic coefficient (1 = nominal)."""

    CL: float = frange(0.0, 3.0, 1.0)
    CD: float = frange(0.0, 3.0, 1.0)
    CY: float = frange(0.0, 3.0, 1.0)
    Cl: float = frange(0.0, 3.0, 1.0)
    Cm: float = frange(0.0, 3.0, 1.0)
    Cn: float = frange(0.0, 3.0, 1.0)


@dataclass(frozen=True, kw_only=True)
class ActuatorFaultSpec:
    """An actuator failure from ``start_s`` on (JSBSim actuator malfunction properties).

    Attributes
    ----------
    surface : {"aileron", "elevator", "rudder"}
    mode : {"stuck", "hardover", "zero"}
        ``stuck`` freezes the servo where it is; ``hardover`` drives it to its ±50° stop on
        the side it is deflected to at the failure instant (JSBSim's ``fail_hardover``), which
        the ±25° surface stop then limits; ``zero`` centres it.
    start_s : float
        Failure time, s after trim.
    """

    surface: Literal["aileron", "elevator", "rudder"] = "aileron"
    mode: Literal["stuck", "hardover", "zero"] = "stuck"
    start_s: float = fnonneg()


@dataclass(frozen=True, kw_only=True)
class FaultsConfig:
    """Aircraft faults and model errors.

    Attributes
    ----------
    cy0 : float
        Side-force coefficient at zero sideslip (section 6.5 used −0.013).
    mass_delta_kg : float
        Extra mass (payload point mass), kg.
    cg_shift_x_m : float
        Payload point-mass position, m aft (+) of the reference CG, carried with ``mass_delta_kg``.
    aero_factors : AeroFactorsSpec
    actuators : tuple of ActuatorFaultSpec
    """

    cy0: float = frange(-0.2, 0.2, 0.0)
    mass_delta_kg: float = frange(-5.0, 10.0, 0.0)
    cg_shift_x_m: float = frange(-0.5, 0.5, 0.0)
    aero_factors: AeroFactorsSpec = AeroFactorsSpec()
    actuators: tuple[ActuatorFaultSpec, ...] = ()


@dataclass(frozen=True, kw_only=True)
class LimitsConfig:
    """Conditions that end a run as ``terminated``.

    Attributes
    ----------
    ye_max_m : float
        Divergence: |ye| above this, m.
    alpha_max_rad : float
        Stall: |α| above this, rad (file: ``alpha_max_deg``).
    nz_max_g, nz_min_g : float
        Load-factor envelope, g.
    alt_min_agl_m : float
        Ground impact: height above the terrain below this, m.
    """

    ye_max_m: float = fpos(5000.0)
    alpha_max_rad: float = frange(0.05, 1.0, math.radians(20.0))
    nz_max_g: float = frange(1.0, 20.0, 4.0)
    nz_min_g: float = frange(-10.0, 1.0, -2.0)
    alt_min_agl_m: float = frange(0.0, 1000.0, 0.0)


@dataclass(frozen=True, kw_only=True)
class MetricsConfig:
    """Metric windows.

    Attributes
    ----------
    settle_threshold_m : float
        The |ye| band of ``settle_time_10m_s`` (10 m in the thesis's flights).
    steady_window_s : tuple of two floats or None
        [start, end] of the steady-state window, s of run time; None is the last third.
    settle_min_s : float
        A settle time needs the run inside its band for at least this long before its end,
        s; a run that enters the band later is not settled (NaN, with the reason in
        ``metrics_notes``). Default :data:`harness.config.kpi_defaults.SETTLE_MIN_S` (20 s: longer
        than half the period of the phugoid and of the 3-D runs' vertical limit cycle).
    """

    settle_threshold_m: float = fpos(10.0)
    steady_window_s: tuple[float, float] | None = None
    settle_min_s: float = fnonneg(SETTLE_MIN_S)

    def _validate(self, err) -> None:
        w = self.steady_window_s
        if w is not None and not (len(w) == 2 and 0 <= w[0] < w[1]):
            err("steady_window_s", "[start_s, end_s] with 0 <= start_s < end_s", repr(w))


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """One scenario file, validated. ``source`` is the file it came from (not a TOML key)."""

    name: str = field(default=MISSING, metadata=check(
        lambda v: v.replace("_", "").replace("-", "").isalnum(),
        "a name of letters, digits, '_' and '-'"))
    description: str = ""
    thesis_section: str = ""
    sim: SimConfig = SimConfig()
    rates: RatesConfig = RatesConfig()
    mission: MissionConfig = field(default=MISSING)
    initial: InitialConfig = field(default=MISSING)
    guidance: GuidanceConfig = field(default=MISSING)
    aircraft: AircraftConfig = AircraftConfig()
    autopilot: AutopilotConfig = AutopilotConfig()
    sensors: SensorParams = field(default_factory=SensorParams)
    navigation: NavParams = field(default_factory=NavParams)
    disturbances: DisturbancesConfig = DisturbancesConfig()
    faults: FaultsConfig = FaultsConfig()
    limits: LimitsConfig = LimitsConfig()
    metrics: MetricsConfig = MetricsConfig()
    source: str = field(default="", metadata={"internal": True})

    def _validate(self, err) -> None:
        base_hz = 1.0 / self.sim.dt_s
        rates = [(f"rates.{f.name}", getattr(self.rates, f.name)) for f in fields(RatesConfig)]
        rates += [(f"sensors.{n}.rate_hz", rate) for n, rate in self.sensors.rates_hz().items()]
        periods = []
        for where, rate in rates:
            ratio = base_hz / rate
            if rate > base_hz * (1 + 1e-9) or abs(ratio - round(ratio)) > 1e-6:
                err(where, f"a rate that divides the base rate 1/dt_s = {base_hz:g} Hz",
                    f"{rate:g} Hz")
            periods.append((round(ratio), where, rate))
        if cycle_strides([n for n, _, _ in periods]) > MAX_CYCLE_STRIDES:
            _, where, rate = max(periods)           # the slowest block makes the cycle long
            err(where, f"a rate whose period, with the other blocks' rates, repeats within "
                f"{MAX_CYCLE_STRIDES} of their common steps (e.g. >= 0.001 Hz at dt_s = "
                f"0.005 s)", f"{rate:g} Hz")
        _validate_aircraft(self, err)
        _validate_law(self, err)
        _validate_run(self, err)


def _start_alt_msl_m(sc: Scenario) -> float:
    """Altitude the run starts at, m MSL (as :func:`harness.sim.initial.initial_pose` puts it)."""
    m, ic = sc.mission, sc.initial
    if ic.alt_msl_m is not None:
        return ic.alt_msl_m
    if len(m.waypoints) >= 2:
        a, b = m.waypoints[0], m.waypoints[1]
        length = math.hypot(b.north_m - a.north_m, b.east_m - a.east_m)
        frac = min(max(ic.along_track_m / length, 0.0), 1.0)
        return a.alt_msl_m + (b.alt_msl_m - a.alt_msl_m) * frac
    return m.loiter.alt_msl_m


def _validate_run(sc: Scenario, err) -> None:
    """Checks across tables: guidance engages within the run; the start and the path are
    above the terrain (a start below it would end the run at t = 0 as a ground impact)."""
    if sc.guidance.enabled and sc.sim.guidance_delay_s >= sc.sim.duration_s:
        err("sim.guidance_delay_s", f"a delay shorter than sim.duration_s = "
            f"{sc.sim.duration_s:g} s (guidance would never engage; to fly the trimmed "
            f"autopilot alone, set guidance.enabled = false)",
            f"{sc.sim.guidance_delay_s:g} s")
    floor = sc.mission.ground_alt_msl_m + sc.limits.alt_min_agl_m
    ceiling = ALT_RANGE_M[1]
    alt0 = _start_alt_msl_m(sc)
    # the start is the first leg's altitude there unless initial.alt_msl_m gives it
    start_field = ("initial.alt_msl_m" if sc.initial.alt_msl_m is not None or
                   len(sc.mission.waypoints) < 2 else
                   "mission.waypoints.0.alt_msl_m' / 'mission.waypoints.1.alt_msl_m")
    for i, w in enumerate(sc.mission.waypoints):
        if not floor < w.alt_msl_m <= ceiling:
            err(f"mission.waypoints.{i}.alt_msl_m", f"a waypoint above the terrain + "
                f"limits.alt_min_agl_m = {floor:g} m MSL and at most {ceiling:g} m MSL",
                f"{w.alt_msl_m:g} m MSL")
    lo = sc.mission.loiter
    if lo is not None and not floor < lo.alt_msl_m <= ceiling:
        err("mission.loiter.alt_msl_m", f"a loiter above the terrain + limits.alt_min_agl_m "
            f"= {floor:g} m MSL and at most {ceiling:g} m MSL", f"{lo.alt_msl_m:g} m MSL")
    # after the waypoints: a start between two good ones is good too
    if not alt0 > floor:
        err(start_field, f"a start above the terrain + limits.alt_min_agl_m = "
            f"{floor:g} m MSL (mission.ground_alt_msl_m {sc.mission.ground_alt_msl_m:g} m)",
            f"{alt0:g} m MSL")
    elif not alt0 <= ceiling:
        err(start_field, f"a start at most {ceiling:g} m MSL (the altitudes the model is "
            f"trimmed at)", f"{alt0:g} m MSL")


def aircraft_folder(sc: Scenario) -> Path:
    """The aircraft folder flown: ``aircraft.path`` (relative to the scenario file's folder),
    or the shipped YAK-54."""
    from harness.jsbsim.airframe import default_aircraft_dir
    if not sc.aircraft.path:
        return default_aircraft_dir()
    p = Path(sc.aircraft.path).expanduser()
    if not p.is_absolute() and sc.source and Path(sc.source).is_file():
        p = Path(sc.source).resolve().parent / p
    return p.resolve()


def _validate_aircraft(sc: Scenario, err) -> None:
    if not sc.aircraft.path:
        return
    folder = aircraft_folder(sc)
    if not (folder / f"{folder.name}.xml").is_file():
        err("aircraft.path", "an aircraft folder holding <folder name>.xml (relative paths from "
            "the scenario file's folder; from the current folder in --set)", f"{sc.aircraft.path!r} ({folder / (folder.name + '.xml')}"
            " does not exist)")


def _validate_law(sc: Scenario, err) -> None:
    """The law must exist and accept the parameters (checked by the guidance library)."""
    from guidance.laws import resolve_law
    try:       # its message names the source given, says what was expected and what came
        resolve_law(sc.guidance.law, source=f"{sc.source or 'scenario'}: field 'guidance.law'")
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None
    try:
        law_params(sc)
    except ValueError as exc:   # make_params names the file and the field itself
        raise ScenarioError(str(exc)) from None
    if sc.initial.chie_on_sliding_surface and law_surface(sc) is None:
        err("initial.chie_on_sliding_surface", "a law that declares a sliding surface "
            "(LawSpec.surface)", f"law {sc.guidance.law!r}, which declares none (start it on "
            "a course of its own instead: initial.chie_on_sliding_surface = false with "
            "initial.chie_deg = ..., e.g. --set initial.chie_on_sliding_surface=false --set "
            "initial.chie_deg=0)")


def events_after_the_end(sc: Scenario) -> list[str]:
    """The scenario's timed events that start at or after the end of the run (they never
    happen): gusts, actuator faults, airspeed steps, sensor bias steps and outages, and a
    steady window. Not an error (a run shortened with ``--set sim.duration_s`` to try
    something keeps its file's events), but said: in run.json's ``warnings`` and the log."""
    end = sc.sim.duration_s
    out = []

    def late(what: str, t_s: float) -> None:
        if t_s >= end:
            out.append(f"{what} at t = {t_s:g} s is at or after the run's end "
                       f"(sim.duration_s = {end:g} s): it never happens")
    for i, g in enumerate(sc.disturbances.gusts):
        late(f"disturbances.gusts.{i}", g.start_s)
    for i, a in enumerate(sc.faults.actuators):
        late(f"faults.actuators.{i}", a.start_s)
    for i, step in enumerate(sc.autopilot.tas_schedule):
        late(f"autopilot.tas_schedule.{i}", step.start_s)
    for i, b in enumerate(sc.sensors.bias_steps):
        late(f"sensors.bias_steps.{i}", b.t_s)
    for name in sc.sensors.names:
        for i, (t0, _t1) in enumerate(getattr(getattr(sc.sensors, name), "outages_s", ())):
            late(f"sensors.{name}.outages_s.{i}", t0)
    w = sc.metrics.steady_window_s
    if w is not None:
        late("metrics.steady_window_s", w[0])
    return out


def law_spec(sc: Scenario):
    """The :class:`guidance.laws.LawSpec` that ``guidance.law`` names."""
    from guidance.laws import resolve_law
    return resolve_law(sc.guidance.law, source=f"{sc.source or 'scenario'}: guidance.law")


def law_params(sc: Scenario):
    """The law's parameter dataclass, built by :func:`guidance.laws.make_params`.

    What the file does not set is filled by the harness: a ``phi_max_rad`` parameter gets the
    scenario's ``guidance.phi_ref_limit_rad``, so that the law and the harness limit agree;
    the airframe constants the law declares (:func:`guidance.laws.params.airframe_param`:
    mass, S, CLα, CL0) come from the aircraft model flown (:func:`aircraft_folder`,
    :func:`harness.jsbsim.airframe.airframe_constants`).
    """
    from dataclasses import fields as dc_fields

    from guidance.laws import airframe_fields, make_params
    spec = law_spec(sc)
    src = f"{sc.source or 'scenario'}: guidance.params"
    values = dict(sc.guidance.params)
    names = {f.name for f in dc_fields(spec.params_type)}
    if "phi_max_rad" in names and "phi_max_rad" not in values:
        values["phi_max_rad"] = sc.guidance.phi_ref_limit_rad
    if sc.autopilot.loops.theta_ref_limits == "envelope":
        # the law's θ_ref limits are the harness's (autopilot.loops.theta_ref_limits)
        lo, hi = theta_ref_limits_rad(sc)
        for f, v in (("theta_min_rad", lo), ("theta_max_rad", hi)):
            if f in names and f not in values:
                values[f] = v
    need = {f: key for f, key in airframe_fields(spec.params_type).items() if f not in values}
    if need:
        from harness.jsbsim.airframe import airframe_constants
        consts = airframe_constants(aircraft_folder(sc))
        for f, key in need.items():
            v = getattr(consts, key)
            if not math.isfinite(v):
                raise ScenarioError(f"{src}: law {sc.guidance.law!r} needs {f} and the aircraft "
                                    f"model {consts.aircraft_dir} does not declare it (see "
                                    "docs/extending.md, 'Your own airframe'); set "
                                    f"guidance.params.{f}")
            values[f] = v
    return make_params(spec, values, source=sc.source or "scenario", table="guidance.params")


def theta_ref_limits_rad(sc: Scenario) -> tuple[float, float]:
    """(θ_ref min, max), rad, that the autopilot and the vertical law fly.

    ``autopilot.loops.theta_ref_limits = "fixed"``: the file's ``theta_ref_min/max``.
    ``"envelope"``: :func:`guidance.design.longitudinal.theta_ref_limits`, i.e.
    γmin + α(n_min) and γmax + α(n_max) with γ within [−20°, 30°] (section 7.3.1), the load
    factor within the law's ``[n_min, n_max]`` (the n_z loop's ``[nz_min_g, nz_max_g]`` for a
    law without them), α from the airframe model's lift curve (mass, S, CLα, CL0) at the
    scenario's initial airspeed (the speed the throttle loop holds; Table 7.1 is designed at
    35 m/s) and the ISA density at its start altitude, within ``limits.alpha_max``.
    """
    loops = sc.autopilot.loops
    if loops.theta_ref_limits == "fixed":
        return loops.theta_ref_min_rad, loops.theta_ref_max_rad
    from dataclasses import fields as dc_fields

    from guidance.design.longitudinal import theta_ref_limits
    from harness.jsbsim.airframe import airframe_constants
    from harness.jsbsim.validation.trim import isa_density_kg_m3
    spec = law_spec(sc)
    defaults = {f.name: f.default for f in dc_fields(spec.params_type)}
    given = dict(sc.guidance.params)
    n_lo = given.get("n_min", defaults.get("n_min", loops.nz.nz_min_g))
    n_hi = given.get("n_max", defaults.get("n_max", loops.nz.nz_max_g))
    c = airframe_constants(aircraft_folder(sc))
    air = {k: given.get(k, getattr(c, k)) for k in ("mass_kg", "s_ref_m2", "cl_alpha_per_rad",
                                                    "cl0")}
    qbar = 0.5 * isa_density_kg_m3(_start_alt_msl_m(sc)) * sc.initial.tas_m_s ** 2
    try:
        lim = theta_ref_limits(**air, qbar_pa=qbar, n_min=float(n_lo), n_max=float(n_hi),
                               alpha_max_rad=sc.limits.alpha_max_rad)
    except ValueError as exc:
        raise ScenarioError(f"{sc.source or 'scenario'}: field 'autopilot.loops."
                            f"theta_ref_limits': expected an envelope the airframe's lift curve "
                            f"gives limits for, got 'envelope' ({exc})") from None
    return lim.theta_min_rad, lim.theta_max_rad


def law_surface(sc: Scenario):
    """The lateral sliding surface the law declares for these parameters, or None."""
    return law_spec(sc).sliding_surface(law_params(sc))


def run_label(sc: Scenario) -> str:
    """``<scenario>-<law>`` for run directory names: the law with ':' and other characters a
    folder name should not hold turned into '.' (``mylaw:my_law`` -> ``mylaw.my_law``)."""
    import re
    return f"{sc.name}-{re.sub(r'[^A-Za-z0-9_.-]+', '.', sc.guidance.law)}"


def initial_course_error_rad(sc: Scenario) -> float:
    """χe(0), rad: given, or on the law's declared sliding surface s1 = 0 (e.g. χe =
    −c1·atan(c2·ye(0)) of (5.1)/(6.1))."""
    if not sc.initial.chie_on_sliding_surface:
        return sc.initial.chie_rad
    return law_surface(sc).chie_rad(sc.initial.ye_m)


# --------------------------------------------------------------------------------------------
# Loader
# --------------------------------------------------------------------------------------------

def parse_override(item: str) -> tuple[str, Any]:
    """``key=value`` of ``--set`` (value in TOML syntax); a ScenarioError if malformed."""
    return engine.parse_override(item, ScenarioError)


def resolve_scenario_path(name_or_path: str | Path) -> Path:
    """A path to an existing file, or the name of a file in ``scenarios/`` (``.toml`` optional).

    A path with a folder in it (``my/straight_108m.toml``) is that file or an error: it used
    to fall back to the shipped scenario of the same file name when it did not exist (from
    another working directory), and the shipped one flew in its place without a word.
    """
    p = engine.path_argument("scenario", name_or_path,
                             what=f"a name in {SCENARIO_DIR} or a path to a .toml file")
    if p.suffix == ".toml" and p.is_file():
        return p
    shipped = SCENARIO_DIR / (p.name if p.suffix == ".toml" else f"{p.name}.toml")
    if len(p.parts) > 1 or not shipped.is_file():     # (a bare name is the shipped one's)
        if p.is_dir():
            raise ScenarioError(f"{name_or_path}: a folder, not a scenario file (expected a "
                                f"TOML file, or a name in {SCENARIO_DIR}; see run-scenario "
                                "--list)")
        if p.is_file() and p.suffix != ".toml":
            raise ScenarioError(f"{name_or_path}: not a scenario file (expected a .toml "
                                f"file, got a {p.suffix or 'suffix-less'} file)")
    if len(p.parts) > 1:
        raise ScenarioError(f"{name_or_path}: no such scenario file (a path is taken as "
                            f"given, relative to the working directory {Path.cwd()}; a bare "
                            f"name is looked up in {SCENARIO_DIR})")
    if shipped.is_file():
        return shipped
    raise ScenarioError(f"{name_or_path}: no such scenario file (looked for {p} and {shipped}; "
                        f"see run-scenario --list)")


def scenario_from_dict(raw: Mapping[str, Any], *, file: str = "<dict>",
                       overrides: Mapping[str, Any] | None = None,
                       default_name: str | None = None) -> Scenario:
    """Validate a raw table (as parsed from TOML) into a :class:`Scenario`."""
    raw = apply_overrides(dict(raw), overrides, file, ScenarioError)
    if "name" not in raw and default_name is not None:
        raw["name"] = default_name
    ctx = Ctx(file, ScenarioError)
    if "source" in raw:
        ctx.fail("source", "no 'source' key (it is set to the file's path by the loader)",
                 repr(raw["source"]))
    raw["source"] = file
    return build(Scenario, raw, "", ctx)


def load_scenario(name_or_path: str | Path, overrides: Mapping[str, Any] | None = None
                  ) -> Scenario:
    """Load and validate a scenario file.

    Parameters
    ----------
    name_or_path : str or Path
        A scenario name in ``scenarios/`` (e.g. ``"straight_500m"``) or a path to a TOML file.
    overrides : mapping, optional
        Dotted key -> value, applied to the file's table before validation (``--set``).

    Raises
    ------
    ScenarioError
        (a ``ValueError``) naming the file, the field and what was expected.
    """
    path = resolve_scenario_path(name_or_path)
    raw = read_toml(path, ScenarioError)
    return scenario_from_dict(raw, file=str(path), overrides=_paths_from_cwd(overrides),
                              default_name=path.stem)


def _paths_from_cwd(overrides: Mapping[str, Any] | None) -> Mapping[str, Any] | None:
    """The overrides with a relative ``aircraft.path`` made absolute from the current folder.

    A path in the scenario file is taken from the file's folder; one given by ``--set`` (or
    an API or sweep override) is the caller's, typed where the command runs. It used to be
    taken from the scenario's folder too: for a shipped scenario, the installed package's."""
    if not overrides:
        return overrides
    def here(v: str) -> str:
        return v if not v or Path(v).expanduser().is_absolute() else str(Path.cwd() / v)
    out = dict(overrides)
    for key, val in overrides.items():
        if key == "aircraft.path" and isinstance(val, str):
            out[key] = here(val)
        elif key == "aircraft" and isinstance(val, Mapping) and isinstance(val.get("path"), str):
            out[key] = {**val, "path": here(val["path"])}
    return out


def list_scenarios(folder: Path = SCENARIO_DIR) -> list[tuple[str, str]]:
    """(name, description) of every ``*.toml`` in the folder; unreadable files say why."""
    out = []
    for p in sorted(folder.glob("*.toml")):
        try:
            with open(p, "rb") as fh:
                desc = tomllib.load(fh).get("description", "")
        except (OSError, tomllib.TOMLDecodeError) as exc:
            desc = f"(unreadable: {exc})"
        out.append((p.stem, str(desc).strip().splitlines()[0] if desc else ""))
    return out
