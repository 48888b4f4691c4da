"""Where the aircraft lives, how a fresh JSBSim instance of it is made, and how it is trimmed.

This is part of the one place that speaks JSBSim (with :mod:`harness.jsbsim.adapter`): nothing
past it uses feet, slugs or property strings.

The YAK-54 model (``aircraft/yak54``) is documented in ``aircraft/yak54/README.md``.
After :func:`trim_level` returns, the aircraft is driven only by

* ``fcs/aileron-cmd-rad``, ``fcs/elevator-cmd-rad``, ``fcs/rudder-cmd-rad`` (servo commands,
  rad of surface deflection, JSBSim signs: elevator trailing edge down, rudder trailing edge
  left, aileron right-wing-down rolling moment positive), and
* ``fcs/throttle-cmd-norm`` (0..1),

and the surfaces read back on ``fcs/aileron-pos-rad``, ``fcs/elevator-pos-rad``,
``fcs/rudder-pos-rad``.
"""
from __future__ import annotations

import contextlib
import logging
import math
import threading
from dataclasses import dataclass
from pathlib import Path

import jsbsim

from guidance.units import FT_M, LB_KG
from harness import resources
from harness.jsbsim.adapter import FCS_KINDS, SURFACES, THROTTLE_CMD, fcs_property
from harness.jsbsim.envelope import ALT_RANGE_M, GAMMA_TRIM_MAX_RAD, TAS_RANGE_M_S
from harness.log import JSBSIM_LOGGER

#: Folder that holds ``aircraft/yak54/yak54.xml`` (the checkout, or the installed package's
#: data folder: :func:`harness.resources.aircraft_root` is its ``aircraft``).
JSBSIM_ROOT = resources.aircraft_root().parent
#: Repository root when run from a checkout, else the installed data folder.
ROOT = resources.source_checkout() or JSBSIM_ROOT
AIRCRAFT_NAME = "yak54"
#: Properties through which a model declares the linear lift curve CL = CL0 + CLα α that the
#: vertical guidance laws design with (``aircraft/yak54/yak54.xml`` declares and uses them).
LIFT_MODEL_CL0 = "aero/lift-model/CL0"
LIFT_MODEL_CL_ALPHA = "aero/lift-model/CLalpha-per-rad"
#: Significant digits kept of the mass and area JSBSim derives from the XML: it converts SI
#: inputs with factors carried to 8-9 digits (M2 -> FT2 is 10.7639104), so 1.0126 m^2 comes
#: back as 1.0126000031 m^2 and 11 kg as 10.999999999999998 kg; 8 digits give back the typed
#: value of any input typed with 8 digits or fewer.
MODEL_SIGNIFICANT_DIGITS = 8


def default_aircraft_dir() -> Path:
    """The shipped YAK-54 folder (``<aircraft root>/yak54``, holding ``yak54.xml``)."""
    return resources.aircraft_root() / AIRCRAFT_NAME


def aircraft_model_file(aircraft_dir: Path | str | None = None) -> Path:
    """``<folder>/<folder name>.xml`` of an aircraft folder; ValueError if it is not there."""
    folder = Path(aircraft_dir) if aircraft_dir is not None else default_aircraft_dir()
    xml = folder / f"{folder.name}.xml"
    if not xml.is_file():
        raise ValueError(f"aircraft folder {folder}: no {folder.name}.xml in it (an aircraft "
                         f"folder holds <name>.xml, named as the folder, with Engines/ and "
                         f"Systems/)")
    return xml


@dataclass(frozen=True, slots=True)
class AirframeConstants:
    """What the guidance laws need of an airframe, read from its loaded JSBSim model.

    Attributes
    ----------
    aircraft_dir : str
        The aircraft folder.
    mass_kg : float
        Mass with the model's point masses as loaded (``inertia/weight-lbs``), kg.
    s_ref_m2 : float
        Wing reference area (``metrics/Sw-sqft``), m^2.
    cl_alpha_per_rad, cl0 : float
        The declared linear lift curve (:data:`LIFT_MODEL_CL_ALPHA`, :data:`LIFT_MODEL_CL0`);
        NaN when the model does not declare it.
    """

    aircraft_dir: str
    mass_kg: float
    s_ref_m2: float
    cl_alpha_per_rad: float
    cl0: float


def _typed(value: float) -> float:
    return float(f"{value:.{MODEL_SIGNIFICANT_DIGITS}g}")


_CONSTANTS: dict[tuple[str, float], AirframeConstants] = {}


def airframe_constants(aircraft_dir: Path | str | None = None) -> AirframeConstants:
    """Mass, wing area and declared lift curve of an aircraft folder's model (cached per file).

    The mass and area are what JSBSim loaded, to :data:`MODEL_SIGNIFICANT_DIGITS` digits.
    """
    xml = aircraft_model_file(aircraft_dir).resolve()
    key = (str(xml), xml.stat().st_mtime)
    if key not in _CONSTANTS:
        fdm = new_fdm(0.005, xml.parent)
        pm = fdm.get_property_manager()
        nan = math.nan
        _CONSTANTS[key] = AirframeConstants(
            aircraft_dir=str(xml.parent),
            mass_kg=_typed(fdm["inertia/weight-lbs"] * LB_KG),
            s_ref_m2=_typed(fdm["metrics/Sw-sqft"] * FT_M * FT_M),
            cl_alpha_per_rad=fdm[LIFT_MODEL_CL_ALPHA] if pm.hasNode(LIFT_MODEL_CL_ALPHA) else nan,
            cl0=fdm[LIFT_MODEL_CL0] if pm.hasNode(LIFT_MODEL_CL0) else nan)
    return _CONSTANTS[key]


#: Default trim location. The thesis does not say where it flew; 33.6 N, 73.0 E
#: (Islamabad/Rawalpindi area) is the project's default, at the thesis's 500 m MSL.
DEFAULT_LAT_DEG = 33.6
DEFAULT_LON_DEG = 73.0
DEFAULT_ALT_MSL_M = 500.0

#: JSBSim's normalised channels that the servo inputs add (25 deg per unit; FGTrim drives
#: aileron-cmd-norm, pitch-trim-cmd-norm, rudder-cmd-norm). Zeroed at hand-over.
NORM_CHANNELS = ("fcs/aileron-cmd-norm", "fcs/elevator-cmd-norm", "fcs/pitch-trim-cmd-norm",
                 "fcs/rudder-cmd-norm", "fcs/roll-trim-cmd-norm", "fcs/yaw-trim-cmd-norm")
TRIM_BYPASS_PROPERTY = "fcs/servo-trim-bypass"

#: Hand-over check: after re-initialising from the trimmed state, the translational and
#: rotational accelerations must stay within what FGTrim itself accepts (its default
#: tolerances are 1e-3 ft/s^2 on udot/vdot/wdot and 1e-4 rad/s^2 on pdot/qdot/rdot) with a
#: factor 10 margin, else the hand-over has changed the state and we say so.
HANDOVER_ACCEL_TOL_M_S2 = 10 * 1e-3 * FT_M
HANDOVER_ANG_ACCEL_TOL_RAD_S2 = 10 * 1e-4

#: Servo filter settling at hand-over: 729/(s^2+48s+729) decays as exp(-24 t) (zeta*omega_n
#: = 24 /s), so 1.5 s of frozen-state FCS frames brings a 1 rad offset below 1e-15 rad;
#: the check allows 1e-9 rad (2e-8 deg), far below the 0.1 deg dead zone.
SERVO_SETTLE_S = 1.5
SERVO_SETTLE_TOL_RAD = 1e-9

#: The trimmed condition must be the one asked for: airspeed, wind, heading and climb rate
#: through the air within 1e-6 (m/s, rad), far below what any test or sensor resolves;
#: JSBSim's trim moves alpha, theta, phi and the controls only.
TRIM_CONDITION_TOL = 1e-6


class TrimError(RuntimeError):
    """JSBSim's full trim did not converge, or the hand-over left the aircraft untrimmed."""


@dataclass(frozen=True, slots=True)
class TrimResult:
    """A trimmed flight condition, after hand-over to the ``*-cmd-rad`` properties.

    Attributes
    ----------
    tas_m_s : float
        True airspeed, m/s.
    alt_msl_m : float
        Altitude above mean sea level, m.
    alpha_rad, theta_rad : float
        Angle of attack and pitch attitude, rad, positive nose up.
    elevator_rad, aileron_rad, rudder_rad : float
        Servo commands that hold the trim, rad of surface deflection, JSBSim signs (elevator
        trailing edge down positive, rudder trailing edge left positive, aileron positive for
        a right-wing-down rolling moment). These are the values that ``fcs/*-cmd-rad`` hold
        after hand-over; because of the servo's ±0.1° dead zone they differ from the
        surface positions (``*_pos_rad``) by 0.1° in the direction of the deflection, or lie
        inside ±0.1° when the surface rests at 0.
    throttle_norm : float
        Throttle command 0..1 that holds the trim.
    udot_m_s2, vdot_m_s2, wdot_m_s2 : float
        Body-axis translational accelerations after hand-over (trim residuals), m/s^2.
    pdot_rad_s2, qdot_rad_s2, rdot_rad_s2 : float
        Body-axis angular accelerations after hand-over (trim residuals), rad/s^2.
    beta_rad, phi_rad, psi_rad, gamma_rad : float
        Sideslip, bank, heading (true, clockwise from north, wrapped to (-pi, pi]) and
        flight-path angle over ground (positive climbing), rad.
    elevator_pos_rad, aileron_pos_rad, rudder_pos_rad : float
        Trimmed surface positions, rad, same signs as the commands.
    """

    tas_m_s: float
    alt_msl_m: float
    alpha_rad: float
    theta_rad: float
    elevator_rad: float
    aileron_rad: float
    rudder_rad: float
    throttle_norm: float
    udot_m_s2: float
    vdot_m_s2: float
    wdot_m_s2: float
    pdot_rad_s2: float
    qdot_rad_s2: float
    rdot_rad_s2: float
    beta_rad: float = 0.0
    phi_rad: float = 0.0
    psi_rad: float = 0.0
    gamma_rad: float = 0.0
    elevator_pos_rad: float = 0.0
    aileron_pos_rad: float = 0.0
    rudder_pos_rad: float = 0.0


def quiet_jsbsim() -> None:
    """Send JSBSim's console output (banner included) to the logger ``harness.jsbsim``, quiet
    below ERROR unless configured (:mod:`harness.log`, :mod:`harness.jsbsim.console`), in
    this thread (JSBSim's logger is per thread)."""
    from harness.jsbsim.console import forward_jsbsim_messages
    forward_jsbsim_messages()


def new_fdm(dt_s: float, aircraft_dir: Path | str | None = None) -> jsbsim.FGFDMExec:
    """Return a fresh ``FGFDMExec`` with an aircraft loaded at time step ``dt_s``.

    ``aircraft_dir`` is an aircraft folder holding ``<folder name>.xml`` with its ``Engines/``
    and ``Systems/``; None is the shipped YAK-54 (:func:`default_aircraft_dir`). The time step
    is set before the model loads, because JSBSim discretises its filters (Tustin) and sizes
    the servo delay buffers once at load time.
    """
    if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0.0):
        raise ValueError(f"dt_s must be a finite time step > 0 s, got {dt_s!r}")
    xml = aircraft_model_file(aircraft_dir)
    # one model loads at a time in this process: the load holds JSBSim's messages by
    # toggling the one logger harness.jsbsim (a handler added, propagation off; see
    # _held_jsbsim_messages), and two loads at once in two threads (a notebook's thread
    # pool) would take each other's records and restore each other's state
    with _LOAD_LOCK:
        return _new_fdm(dt_s, xml)


#: Serialises :func:`new_fdm` across threads (see there).
_LOAD_LOCK = threading.Lock()


def _new_fdm(dt_s: float, xml: Path) -> jsbsim.FGFDMExec:
    quiet_jsbsim()
    fdm = jsbsim.FGFDMExec(str(xml.parent.parent))
    fdm.set_debug_level(0)          # no per-component load messages on stdout
    fdm.set_aircraft_path(".")
    fdm.set_dt(dt_s)
    # JSBSim logs why a model does not load, then raises or returns False: the messages go
    # into the one error raised here (they are logged as usual when the model loads)
    with _held_jsbsim_messages() as held:
        try:
            loaded = fdm.load_model(xml.parent.name)
        except RuntimeError as exc:       # JSBSim's BaseError (an XML parse error, ...)
            loaded, why = False, " ".join(str(exc).split())
        else:
            why = ""
        if not loaded:
            raise AircraftLoadError(f"{xml}: expected a JSBSim aircraft model, but JSBSim "
                                    f"could not load it ({why or held.errors() or 'no reason given'})")
    _check_fcs_properties(fdm, xml)
    return fdm


def fcs_properties() -> tuple[str, ...]:
    """The flight-control properties the harness writes and reads on every airframe: per
    surface (:data:`SURFACES`) the servo command it writes (``fcs/<s>-cmd-rad``), the servo
    chain's input and filter stage the trim hand-over reads (``fcs/<s>-servo-cmd-rad``,
    ``fcs/<s>-servo-filter-rad``) and the surface position it reads (``fcs/<s>-pos-rad``),
    and the throttle command (``fcs/throttle-cmd-norm``): the layout of
    ``aircraft/yak54/Systems/hs5645mg-servos.xml``."""
    return tuple(fcs_property(s, k) for s in SURFACES for k in FCS_KINDS) + (THROTTLE_CMD,)


def _check_fcs_properties(fdm, xml: Path) -> None:
    """AircraftLoadError naming what is missing if the model lacks a property of
    :func:`fcs_properties`. The missing ones are then created, empty: JSBSim aborts the whole
    process (SIGABRT, no file finished) when an FDM whose functions read a property nobody
    defines is destroyed, so the error must leave none undefined."""
    pm = fdm.get_property_manager()
    missing = [name for name in fcs_properties() if not pm.hasNode(name)]
    if missing:
        for name in missing:
            pm.get_node(name, True)
        raise AircraftLoadError(
            f"{xml}: expected a flight-control system that defines the properties the "
            f"harness writes and reads (fcs/<surface>-cmd-rad, -servo-cmd-rad, "
            f"-servo-filter-rad and -pos-rad for {', '.join(SURFACES)}, and "
            f"fcs/throttle-cmd-norm: harness.jsbsim.airframe.fcs_properties), but the model "
            f"lacks {', '.join(missing)}")


class AircraftLoadError(ValueError):
    """An aircraft folder's model file that JSBSim cannot load; the message names the file."""


#: Most characters of JSBSim's own messages an error quotes.
HELD_MESSAGES_MAX_CHARS = 400


class _HeldRecords(logging.Handler):
    """Keeps the log records it is given (JSBSim's messages while a model loads or trims)."""

    def __init__(self) -> None:
        super().__init__()
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)

    def errors(self, limit: int = HELD_MESSAGES_MAX_CHARS) -> str:
        """The error messages held, once each, in one line of at most about ``limit``
        characters (a zero mass made 11 kB of JSBSim's divide-by-zero messages)."""
        text = "; ".join(dict.fromkeys(" ".join(r.getMessage().split()) for r in self.records
                                       if r.levelno >= logging.ERROR))
        if len(text) > limit:
            text = f"{text[:limit]} ... ({len(text) - limit} more characters of JSBSim's messages)"
        return text


@contextlib.contextmanager
def _held_jsbsim_messages():
    """JSBSim's log messages are held while the block runs: an error the block raises says
    them (one line for a user, not a log line and then the error); otherwise they are
    logged as usual when it ends."""
    held = _HeldRecords()
    logger = logging.getLogger(JSBSIM_LOGGER)
    logger.addHandler(held)
    propagate, logger.propagate = logger.propagate, False
    failed = False
    try:
        yield held
    except BaseException:
        failed = True
        raise
    finally:
        logger.removeHandler(held)
        logger.propagate = propagate
        if not failed:
            for record in held.records:
                logger.handle(record)


def _check_finite(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"trim_level: {name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"trim_level: {name} must be finite, got {value!r}")
    return v


def trim_level(fdm: jsbsim.FGFDMExec, tas_m_s: float, alt_msl_m: float = DEFAULT_ALT_MSL_M,
               psi_rad: float = 0.0, lat_deg: float = DEFAULT_LAT_DEG,
               lon_deg: float = DEFAULT_LON_DEG,
               wind_ned_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0),
               gamma_rad: float = 0.0) -> TrimResult:
    """Trim the aircraft (JSBSim FULL trim) and hand over to the servo command properties.

    Parameters
    ----------
    fdm : jsbsim.FGFDMExec
        Instance from :func:`new_fdm` (any time step).
    tas_m_s : float
        True airspeed, m/s, within :data:`TAS_RANGE_M_S`.
    alt_msl_m : float
        Altitude above mean sea level, m (default 500 m, the thesis's trim altitude).
    psi_rad : float
        True heading, rad, clockwise from north.
    lat_deg, lon_deg : float
        Geodetic latitude and longitude, deg (default 33.6 N, 73.0 E).
    wind_ned_m_s : tuple of 3 float
        Steady wind, m/s, NED, the velocity *towards* which the air moves. The down component
        must be 0: JSBSim's initial conditions carry horizontal wind only and trim resets the
        wind to them.
    gamma_rad : float
        Flight-path angle through the air mass, rad, positive climbing (0: level). With a
        horizontal wind the climb rate is the same over ground, the angle over ground is not.

    Returns
    -------
    TrimResult
        The trimmed condition. Afterwards ``fcs/*-cmd-rad`` and ``fcs/throttle-cmd-norm``
        hold the trimmed commands, every JSBSim normalised channel is 0, the servo filters
        and delay lines are at rest at the trimmed deflections, and the wind is set in
        ``atmosphere/wind-*-fps``. Stepping
        ``fdm.run()`` with fixed commands continues the trimmed flight with no jump.

    Raises
    ------
    ValueError
        For a non-finite or out-of-range argument.
    TrimError
        When JSBSim's trim fails, or the hand-over does not preserve the trim.
    """
    tas = _check_finite("tas_m_s", tas_m_s)
    alt = _check_finite("alt_msl_m", alt_msl_m)
    psi = _check_finite("psi_rad", psi_rad)
    lat = _check_finite("lat_deg", lat_deg)
    lon = _check_finite("lon_deg", lon_deg)
    gamma = _check_finite("gamma_rad", gamma_rad)
    if not TAS_RANGE_M_S[0] <= tas <= TAS_RANGE_M_S[1]:
        raise ValueError(f"trim_level: tas_m_s must be within {TAS_RANGE_M_S} m/s "
                         f"(the model's validated range), got {tas}")
    if not ALT_RANGE_M[0] <= alt <= ALT_RANGE_M[1]:
        raise ValueError(f"trim_level: alt_msl_m must be within [{ALT_RANGE_M[0]:g}, "
                         f"{ALT_RANGE_M[1]:g}] m, got {alt}")
    if not -90.0 <= lat <= 90.0:
        raise ValueError(f"trim_level: lat_deg must be within [-90, 90] deg, got {lat}")
    if not -180.0 <= lon <= 360.0:
        raise ValueError(f"trim_level: lon_deg must be within [-180, 360] deg, got {lon}")
    if abs(gamma) > GAMMA_TRIM_MAX_RAD:
        raise ValueError(f"trim_level: |gamma_rad| must be <= {GAMMA_TRIM_MAX_RAD:.4f} rad "
                         f"(15 deg), got {gamma}")
    try:
        wn, we, wd = (_check_finite(f"wind_ned_m_s[{i}]", w) for i, w in
                      enumerate(wind_ned_m_s))
    except TypeError:
        raise ValueError(f"trim_level: wind_ned_m_s must be 3 numbers (north, east, down) m/s, "
                         f"got {wind_ned_m_s!r}") from None
    except ValueError as err:
        if "must be" in str(err):
            raise
        raise ValueError(f"trim_level: wind_ned_m_s must be 3 numbers (north, east, down) m/s, "
                         f"got {wind_ned_m_s!r}") from None
    if wd != 0.0:
        raise ValueError("trim_level: wind_ned_m_s[2] (down) must be 0: JSBSim's initial "
                         "conditions hold horizontal wind only and trim resets the wind to "
                         f"them; set a vertical wind after trimming. Got {wd} m/s")
    if math.hypot(wn, we) >= 0.8 * tas:
        raise ValueError(f"trim_level: horizontal wind {math.hypot(wn, we):.1f} m/s must be "
                         f"below 0.8 x tas_m_s = {0.8 * tas:.1f} m/s")

    # --- initial conditions (JSBSim units) -------------------------------------------------
    for s in SURFACES:
        fdm[fcs_property(s, "cmd-rad")] = 0.0
    for name in NORM_CHANNELS:
        fdm[name] = 0.0
    fdm[THROTTLE_CMD] = 0.5
    fdm["ic/lat-geod-deg"] = lat
    fdm["ic/long-gc-deg"] = lon
    fdm["ic/h-sl-ft"] = alt / FT_M
    fdm["ic/psi-true-rad"] = psi
    fdm["ic/phi-rad"] = 0.0
    fdm["ic/p-rad_sec"] = fdm["ic/q-rad_sec"] = fdm["ic/r-rad_sec"] = 0.0
    # Air-relative velocity first (no wind: ground = air), then the wind, then the ground
    # velocity = air + wind. JSBSim's IC keeps the ground velocity when the wind is set and
    # keeps the wind when the ground velocity is set, so this order leaves both as asked
    # (ic/vw-dir-deg is the direction the air moves towards: north 0, east 90).
    fdm["ic/vt-fps"] = tas / FT_M
    fdm["ic/gamma-rad"] = gamma
    fdm["ic/vw-mag-fps"] = math.hypot(wn, we) / FT_M
    fdm["ic/vw-dir-deg"] = math.degrees(math.atan2(we, wn))
    air_h = tas * math.cos(gamma)
    fdm["ic/vn-fps"] = (air_h * math.cos(psi) + wn) / FT_M
    fdm["ic/ve-fps"] = (air_h * math.sin(psi) + we) / FT_M
    fdm["ic/vd-fps"] = -tas * math.sin(gamma) / FT_M
    fdm[TRIM_BYPASS_PROPERTY] = 1.0
    try:
        fdm.run_ic()
    except jsbsim.BaseError as exc:    # a model JSBSim loaded but cannot start (no aero)
        raise AircraftLoadError(f"expected a model JSBSim can initialise, but its run_ic "
                                f"failed: {' '.join(str(exc).split())}") from None

    # --- JSBSim full trim --------------------------------------------------------------------
    where = (f"tas {tas} m/s, alt {alt} m MSL, psi {psi} rad, gamma {gamma} rad, "
             f"wind NED ({wn}, {we}, {wd}) m/s")
    with _held_jsbsim_messages() as held:        # a failed trim's reasons go in its error
        try:
            converged = jsbsim.FGTrim(fdm, jsbsim.TrimMode.FULL).do_trim()
        except jsbsim.TrimFailureError as err:
            fdm[TRIM_BYPASS_PROPERTY] = 0.0
            said = held.errors()
            raise TrimError(f"JSBSim full trim failed at {where}: {err}"
                            + (f" (JSBSim: {said})" if said else "")) from err
        if converged is False:
            fdm[TRIM_BYPASS_PROPERTY] = 0.0
            said = held.errors()
            raise TrimError(f"JSBSim full trim did not converge at {where}"
                            + (f" (JSBSim: {said})" if said else ""))
    got = {"tas_m_s": (fdm["velocities/vt-fps"] * FT_M, tas),
           "wind north m/s": (fdm["atmosphere/wind-north-fps"] * FT_M, wn),
           "wind east m/s": (fdm["atmosphere/wind-east-fps"] * FT_M, we),
           "heading error rad": (math.remainder(fdm["attitude/psi-rad"] - psi, math.tau), 0.0),
           "climb rate through the air m/s": (
               -(fdm["velocities/v-down-fps"] - fdm["atmosphere/wind-down-fps"]) * FT_M,
               tas * math.sin(gamma))}
    for what, (value, wanted) in got.items():
        if abs(value - wanted) > TRIM_CONDITION_TOL:
            fdm[TRIM_BYPASS_PROPERTY] = 0.0
            raise TrimError(f"trim at {where} ended with {what} = {value:.9g}, "
                            f"asked for {wanted:.9g}")

    # --- hand-over ---------------------------------------------------------------------------
    # The servo inputs the trim found move into the *-cmd-rad properties and the normalised
    # channels go to zero, so the servo sees the same input. The servo filters ran with dt = 0
    # during trim (state not at rest); they are settled by stepping the FCS with the
    # integration suspended (aircraft state frozen) until their state has converged onto the
    # constant input. Trim status stays on meanwhile, so that the actuators skip their rate
    # limit and fill their delay lines with the trimmed servo position.
    cmd = {s: fdm[fcs_property(s, "servo-cmd-rad")] for s in SURFACES}
    throttle = fdm[THROTTLE_CMD]
    _set_commands(fdm, cmd, throttle)
    fdm[TRIM_BYPASS_PROPERTY] = 0.0
    n_settle = math.ceil(SERVO_SETTLE_S / fdm.get_delta_t())
    fdm.set_trim_status(True)
    fdm.suspend_integration()
    try:
        for _ in range(n_settle):
            fdm.run()
    finally:
        fdm.resume_integration()
        fdm.set_trim_status(False)
    unsettled = max(abs(fdm[fcs_property(s, "servo-filter-rad")] - cmd[s]) for s in SURFACES)
    if unsettled > SERVO_SETTLE_TOL_RAD:
        raise TrimError(f"servo filters did not settle on the trimmed commands after "
                        f"{n_settle} frames: {unsettled:.2e} rad off (is each "
                        f"fcs/<surface>-cmd-rad wired into its servo chain?)")
    fdm["atmosphere/wind-north-fps"] = wn / FT_M
    fdm["atmosphere/wind-east-fps"] = we / FT_M
    fdm["atmosphere/wind-down-fps"] = 0.0

    result = TrimResult(
        tas_m_s=fdm["velocities/vt-fps"] * FT_M,
        alt_msl_m=fdm["position/h-sl-ft"] * FT_M,
        alpha_rad=fdm["aero/alpha-rad"],
        theta_rad=fdm["attitude/theta-rad"],
        elevator_rad=cmd["elevator"],
        aileron_rad=cmd["aileron"],
        rudder_rad=cmd["rudder"],
        throttle_norm=throttle,
        udot_m_s2=fdm["accelerations/udot-ft_sec2"] * FT_M,
        vdot_m_s2=fdm["accelerations/vdot-ft_sec2"] * FT_M,
        wdot_m_s2=fdm["accelerations/wdot-ft_sec2"] * FT_M,
        pdot_rad_s2=fdm["accelerations/pdot-rad_sec2"],
        qdot_rad_s2=fdm["accelerations/qdot-rad_sec2"],
        rdot_rad_s2=fdm["accelerations/rdot-rad_sec2"],
        beta_rad=fdm["aero/beta-rad"],
        phi_rad=fdm["attitude/phi-rad"],
        psi_rad=math.remainder(fdm["attitude/psi-rad"], math.tau),
        gamma_rad=fdm["flight-path/gamma-rad"],
        elevator_pos_rad=fdm["fcs/elevator-pos-rad"],
        aileron_pos_rad=fdm["fcs/aileron-pos-rad"],
        rudder_pos_rad=fdm["fcs/rudder-pos-rad"],
    )
    worst_lin = max(abs(result.udot_m_s2), abs(result.vdot_m_s2), abs(result.wdot_m_s2))
    worst_ang = max(abs(result.pdot_rad_s2), abs(result.qdot_rad_s2), abs(result.rdot_rad_s2))
    if worst_lin > HANDOVER_ACCEL_TOL_M_S2 or worst_ang > HANDOVER_ANG_ACCEL_TOL_RAD_S2:
        raise TrimError(f"hand-over after trim at {tas} m/s left residual accelerations "
                        f"{worst_lin:.2e} m/s^2 / {worst_ang:.2e} rad/s^2 (limits "
                        f"{HANDOVER_ACCEL_TOL_M_S2:.1e} / {HANDOVER_ANG_ACCEL_TOL_RAD_S2:.1e})")
    return result


def _set_commands(fdm: jsbsim.FGFDMExec, cmd: dict[str, float], throttle: float) -> None:
    for s in SURFACES:
        fdm[fcs_property(s, "cmd-rad")] = cmd[s]
    for name in NORM_CHANNELS:
        fdm[name] = 0.0
    fdm[THROTTLE_CMD] = throttle
