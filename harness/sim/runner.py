"""The stepping loop: one scenario, one ``FGFDMExec``, the mission computer at its rates.

Order of work on a base tick where blocks are due (Appendix A Table 7's calling order):
events (gusts, failures) → sensors sample the truth → navigation → path manager → lateral
guidance (φ_ref) → longitudinal guidance / altitude loop (θ_ref) → inner loops (servo
commands written to JSBSim) → telemetry row and end-of-run checks; then JSBSim steps
``stride`` times in a tight loop to the next tick where anything can be due.

Guidance engages at the first lateral-guidance tick at or after ``sim.guidance_delay_s``
when the navigation solution is complete; until then the autopilot holds the trimmed,
wings-level flight (φ_ref = 0, θ_ref from the altitude loop on the initial altitude).
"""
from __future__ import annotations

import functools
import logging
import math
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from guidance.messages import GuidanceCommand, MeasuredMotion, PathErrors
from guidance.path_manager import PathManager
from harness import stops
from harness.config.scenario import (Scenario, ScenarioError, aircraft_folder, law_params,
                                     theta_ref_limits_rad,
                                     law_spec, to_plain)
from harness.fcc.autopilot import Autopilot
from harness.fcc.navigation import Navigator
from harness.fcc.sensors import SensorSuite
from harness.fcc.sensors.suite import SensorError
from harness.jsbsim.adapter import JSBSimIO
from harness.jsbsim.airframe import (AircraftLoadError, TrimError, airframe_constants, new_fdm,
                                     trim_level)
from harness.messages import AutopilotReference, NavState, SurfaceCommand
from harness.sim import disturbances, logs
from harness.sim.initial import InitialPose, build_mission, initial_pose  # noqa: F401
from harness.sim.scheduler import Scheduler
from harness.sim.telemetry import columns as telemetry_columns
from harness.sim.telemetry import row as telemetry_row

_log = logging.getLogger(__name__)

#: Order in which the seed sequence is split (never reorder: it changes every noise source).
SEED_STREAMS = ("sensors", "jsbsim")

NAN = math.nan


class RunInterrupted(BaseException):
    """Raised inside the loop by SIGTERM or SIGHUP (Ctrl-C raises KeyboardInterrupt).

    A BaseException, as KeyboardInterrupt is: a stop may land anywhere in the loop, inside
    a law, a sensor or a KPI, and no ``except Exception`` there (a plugin's own, or the
    harness's wrapping of a plugin's failure as LawError / SensorError) may take it for the
    plugin's failure: a SIGTERM landing in a sensor's sample was recorded as a sensor error
    and the run as 'error' instead of 'interrupted'."""


class LawError(RuntimeError):
    """The guidance law (or its memory) raised in flight: the message names the law and the
    simulated time; the law's own exception is the cause, with its traceback."""


class LawOutputError(ScenarioError):
    """The guidance law returned what the law contract does not allow (not a
    ``GuidanceCommand``, or a NaN bank reference from a law that commands the lateral
    axis): bad input, named as ``guidance.law`` of the scenario's file."""


#: The reason of a run that Ctrl-C (SIGINT, a notebook's "interrupt the kernel") stopped.
CTRL_C_REASON = "keyboard interrupt (SIGINT)"

#: Signals that stop a run the way Ctrl-C does (files complete, status ``interrupted``):
#: SIGTERM (kill, a scheduler), SIGHUP (the terminal closed, an SSH session dropped).
#: The stop signals the loop turns into :class:`RunInterrupted` (Ctrl-C raises
#: KeyboardInterrupt of itself).
RAISING_SIGNALS = tuple(s for s in stops.STOP_SIGNALS if s != signal.SIGINT)


@dataclass
class RunOutcome:
    """How a run ended and where its files are."""

    out_dir: Path
    status: str                     # completed | terminated | interrupted
    reason: str
    metrics: dict[str, float]
    rows: int
    wall_time_s: float
    sim_time_s: float
    run_info: dict[str, Any] = field(default_factory=dict)


def _stop_inside(exc: BaseException) -> BaseException | None:
    """The stop (KeyboardInterrupt, :class:`RunInterrupted`) a SystemError carries as its
    cause or context: Python raised it inside a callback from C++, which could only return
    'a result with an exception set'. None for any other error."""
    if not isinstance(exc, SystemError):
        return None
    return stops.in_chain(exc, (KeyboardInterrupt, RunInterrupted))


def _finite_number(x: Any) -> bool:
    """A finite real number (a float, an int, a numpy scalar; not a bool, a str, an array)."""
    if type(x) is float:                # the law's usual output: one test
        return x - x == 0.0
    return (isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)
            and math.isfinite(x))


def _number_or_nan(x: Any) -> bool:
    """:func:`_finite_number`, or NaN (a longitudinal field left to the harness's loops)."""
    return _finite_number(x) or (isinstance(x, (float, np.floating)) and x != x)


def _shown(x: Any) -> str:
    """A law's value as an error shows it: the number, or its type and text."""
    if isinstance(x, (float, np.floating)) and not isinstance(x, bool):
        return f"{float(x)!r}"
    return f"{type(x).__name__} {x!r:.40}"


def seeds_for(seed: int) -> dict[str, np.random.SeedSequence]:
    """The scenario seed's child sequences, one per stream of :data:`SEED_STREAMS`."""
    return dict(zip(SEED_STREAMS, np.random.SeedSequence(seed).spawn(len(SEED_STREAMS))))


def jsbsim_seed(seq: np.random.SeedSequence) -> int:
    """A non-negative 31-bit integer for JSBSim's ``simulation/randomseed``."""
    return int(seq.generate_state(1, dtype=np.uint32)[0] & 0x7FFFFFFF)


def _motion(nav: NavState) -> MeasuredMotion:
    """What guidance measures of the motion (navigation solution; no wind estimate)."""
    return MeasuredMotion(vg_m_s=nav.vg_m_s, chi_rad=nav.chi_rad, gamma_rad=nav.gamma_rad,
                          va_m_s=nav.tas_m_s)


def _nav_complete(nav: NavState) -> bool:
    return (math.isfinite(nav.lat_deg) and math.isfinite(nav.lon_deg)
            and math.isfinite(nav.alt_msl_m) and math.isfinite(nav.chi_rad)
            and math.isfinite(nav.phi_rad))


class Runner:
    """One run of one scenario. Build it, then call :meth:`run`.

    Parameters
    ----------
    scenario : Scenario
        Validated scenario (after any overrides).
    out_dir : Path
        Existing, empty directory for the run's files.
    on_progress : callable, optional
        Called as ``on_progress(t_s, duration_s)`` about once per simulated second.
    provenance : mapping, optional
        Recorded in run.json as given: how the run was asked for (``overrides``,
        ``command_line``).
    on_telemetry : callable, optional
        Called as ``on_telemetry(out_dir)`` once ``telemetry.parquet`` is complete, before
        the metrics are computed and run.json is finished (the figures of
        :mod:`harness.figure_process` start from it; they read only the telemetry and the
        run's description, which run.json holds from the start).
    """

    def __init__(self, scenario: Scenario, out_dir: Path,
                 on_progress: Callable[[float, float], None] | None = None,
                 provenance: dict[str, Any] | None = None,
                 on_telemetry: Callable[[Path], None] | None = None):
        self.sc = sc = scenario
        self.on_telemetry = on_telemetry
        self.out_dir = Path(out_dir)
        self.on_progress = on_progress
        self.provenance = dict(provenance or {})
        dt = sc.sim.dt_s
        r = sc.rates
        rates = sc.sensors.rates_hz()        # every sensor of the run, registry order first
        rates.update(lateral=r.lateral_guidance_hz, longitudinal=r.longitudinal_guidance_hz,
                     inner=r.inner_loop_hz, telemetry=r.telemetry_hz)
        self.sched = Scheduler(dt, rates)
        try:
            self.columns = telemetry_columns(sc.sensors.columns())
        except ValueError:
            raise self._column_clash(sc) from None
        self.law = law_spec(sc)
        self.aircraft_dir = aircraft_folder(sc)
        self.law_params = law_params(sc)
        self.lat_law = "lateral" in self.law.axes
        self.lon_law = "longitudinal" in self.law.axes
        self.pose = initial_pose(sc)
        self.mission = build_mission(sc)
        self.seeds = seeds_for(sc.sim.seed)
        self._bank_limited = 0              # the law's bank commands beyond the limit:
        self._bank_largest = 0.0            # how many, and the largest one

    # ------------------------------------------------------------------ set-up
    @staticmethod
    def _column_clash(sc: Scenario) -> ScenarioError:
        """The error for a sensor whose telemetry column has a name already taken (a flight
        column, or another sensor's), naming the sensor(s)."""
        from harness.fcc.sensors.registry import sensor_class
        from harness.sim.telemetry import FLIGHT_COLUMNS
        owner = {c[0]: "a flight column" for c in FLIGHT_COLUMNS}
        said = []
        for n in sc.sensors.names:
            for c, _ in sensor_class(n).columns:
                if c in owner:
                    said.append(f"sensor {n!r} declares {c!r}, already {owner[c]}")
                owner.setdefault(c, f"a column of sensor {n!r}")
        return ScenarioError(f"{sc.source}: field 'sensors.plugins': expected sensors whose "
                             f"telemetry columns have names of their own, got "
                             f"{'; '.join(said) or 'a repeated column'}")

    def _aircraft_error(self, exc: AircraftLoadError) -> ScenarioError:
        return ScenarioError(f"{self.sc.source}: field 'aircraft.path': {exc}")

    def _airframe_constants(self):
        try:
            return airframe_constants(self.aircraft_dir)
        except AircraftLoadError as exc:      # the model file is read here first
            raise self._aircraft_error(exc) from None

    def _setup(self) -> None:
        sc, pose = self.sc, self.pose
        try:
            self.fdm = new_fdm(sc.sim.dt_s, self.aircraft_dir)
        except AircraftLoadError as exc:
            raise self._aircraft_error(exc) from None
        m = sc.mission
        self.io = io = JSBSimIO(self.fdm, m.origin_lat_deg, m.origin_lon_deg, 0.0)
        io.set_random_seed(jsbsim_seed(self.seeds["jsbsim"]))
        io.set_initial_terrain_elevation(m.ground_alt_msl_m)
        disturbances.apply_aircraft_faults(io, sc)
        d = sc.disturbances
        try:
            psi = disturbances.wind_triangle_heading_rad(pose.course_rad, sc.initial.tas_m_s,
                                                         d.wind_n_m_s, d.wind_e_m_s)
        except ValueError as exc:
            raise ScenarioError(
                f"{sc.source}: fields 'disturbances.wind_n_m_s', 'disturbances.wind_e_m_s', "
                f"'initial.tas_m_s': expected a wind whose component across the initial "
                f"course is below the airspeed, got {exc}") from None
        try:   # the vertical wind starts after trim (apply_after_trim)
            self.trim = trim_level(self.fdm, tas_m_s=sc.initial.tas_m_s,
                                   alt_msl_m=pose.alt_msl_m, psi_rad=psi, lat_deg=pose.lat_deg,
                                   lon_deg=pose.lon_deg,
                                   wind_ned_m_s=(d.wind_n_m_s, d.wind_e_m_s, 0.0),
                                   gamma_rad=sc.initial.gamma_rad)
        except AircraftLoadError as exc:         # the model itself, not the flight condition
            raise ScenarioError(f"{sc.source}: field 'aircraft.path': {self.aircraft_dir}: "
                                f"{exc}") from None
        except (TrimError, ValueError) as exc:
            # the airframe faults change what can be trimmed: named when the run has any
            none = type(sc.faults)()
            faults = [f"'faults.{f.name}'" for f in fields(sc.faults)
                      if getattr(sc.faults, f.name) != getattr(none, f.name)]
            # and so does an airframe of the user's own (its mass, its lift, its servos)
            own = ", 'aircraft.path'" if sc.aircraft.path else ""
            craft = (f"the aircraft in {self.aircraft_dir}" if sc.aircraft.path
                     else "the aircraft")
            raise ScenarioError(
                f"{sc.source}: fields 'initial.tas_m_s', 'initial.gamma_deg', 'initial.alt_msl_m',"
                f" 'disturbances.wind_n_m_s', 'disturbances.wind_e_m_s'"
                + "".join(", " + f for f in faults) + own + ": expected a flight "
                f"condition {craft} can be trimmed in, got {exc}") from None
        io.set_terrain_elevation(m.ground_alt_msl_m)
        disturbances.apply_after_trim(io, sc)
        self.events = disturbances.timed_events(io, sc, sc.sim.dt_s, self.sched.stride)
        self.sensors = SensorSuite(sc.sensors, self.seeds["sensors"])
        self.nav = Navigator(sc.navigation, self.sensors)
        self.pm = PathManager(self.mission)
        ap = sc.autopilot
        th_lo, th_hi = theta_ref_limits_rad(sc)      # fixed, or from the envelope
        loops = replace(ap.loops, phi_ref_max_rad=sc.guidance.phi_ref_limit_rad,
                        theta_ref_min_rad=th_lo, theta_ref_max_rad=th_hi)
        self.inner = Autopilot(loops, self.trim, inner_dt_s=1.0 / sc.rates.inner_loop_hz,
                               outer_dt_s=1.0 / sc.rates.longitudinal_guidance_hz)
        self.throttle_fixed = (NAN if ap.throttle_mode == "airspeed" else
                               (ap.throttle_fixed if ap.throttle_fixed is not None
                                else self.trim.throttle_norm))
        self.tas_ref = ap.tas_ref_m_s if ap.tas_ref_m_s is not None else sc.initial.tas_m_s
        # airspeed-reference changes (section 6.4.1.4) as timed events on the same grid
        for i, step in enumerate(ap.tas_schedule):
            def set_tas(v=step.tas_m_s):
                self.tas_ref = v
            k = int(math.ceil(step.start_s / sc.sim.dt_s - 1e-9))
            self.events.append(disturbances.TimedEvent(-(-k // self.sched.stride)
                                                       * self.sched.stride,
                                                       f"tas step {i}", set_tas))
        self.events.sort(key=lambda e: e.tick)

    # ------------------------------------------------------------------ loop
    def run(self) -> RunOutcome:
        """Fly the scenario; always writes telemetry, run.json and metrics.json."""
        sc = self.sc
        wall0 = time.perf_counter()
        started = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        info: dict[str, Any] = {
            "scenario": to_plain(sc), "scenario_name": sc.name, "seed": sc.sim.seed,
            "status": "running", "reason": "", "started_at": started,
            "code_commit": logs.git_commit(), **logs.code_state(), **self.provenance,
            "process": logs.process_info(), "versions": logs.versions(),
            "base_dt_s": sc.sim.dt_s, "block_periods_ticks": dict(self.sched.periods),
            "telemetry_columns": [c[0] for c in self.columns],
            "law_params": to_plain(self.law_params),
            # which law flew: the scenario's name for it, its code, equation and surface
            "law": {"law": sc.guidance.law, **self.law.describe(self.law_params)},
            "aircraft": to_plain(self._airframe_constants()),
            # the user's own code that flew (a law, sensor plug-ins; KPI modules are added
            # when the metrics are computed): file and sha256
            "user_code": logs.user_code(self._user_modules()),
            "warnings": self._warnings(),
        }
        logs.write_json(self.out_dir / logs.RUN_FILE, info)

        beats: list[logs.HeartbeatRecord] = []
        last_beat = [-math.inf]     # wall time of the last heartbeat written

        def heartbeat(rows: int) -> None:
            # a hard kill leaves this: the run was flying, and had got this far. At most one
            # every HEARTBEAT_MIN_INTERVAL_S of wall time (the first batch's always): a run
            # flies a 5 s batch in 25 ms, and rewriting run.json at each was 4 % of its cost
            # for a record nobody reads that often; the journal keeps every batch either way
            now = time.monotonic()
            if now - last_beat[0] < logs.HEARTBEAT_MIN_INTERVAL_S:
                return
            last_beat[0] = now
            info["heartbeat"] = beat = {"sim_time_s": self._t_last, "telemetry_rows": rows,
                                        "at": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
            if not beats:    # info is complete once the loop flies, and fixed until it ends
                beats.append(logs.HeartbeatRecord(self.out_dir / logs.RUN_FILE, info))
            beats[0].write(beat)
        journal_rows = max(1, round(logs.JOURNAL_PERIOD_S * sc.rates.telemetry_hz))
        self._t_last = 0.0
        try:
            writer = logs.TelemetryWriter(self.out_dir / logs.TELEMETRY_FILE, self.columns,
                                          journal_rows=journal_rows, on_flush=heartbeat)
        except OSError as exc:      # not even the journal: say so instead of 'running'
            info.update(status="error", reason=f"OSError: {logs.describe_os_error(exc)}",
                        telemetry_rows=0, finished_at=time.strftime("%Y-%m-%dT%H:%M:%S%z"))
            logs.write_final_json(self.out_dir / logs.RUN_FILE, info)
            raise
        # None until the loop returns or a handler below says why it ended: a stop signal
        # that landed inside one of those handlers (a sweep's SIGTERM just after the
        # terminal's SIGHUP) escaped them, and the files were closed as 'completed' with
        # the telemetry cut where the first signal stopped it
        status, reason, t_end = None, "", 0.0
        old_handlers: dict[int, Any] = {}
        if threading.current_thread() is threading.main_thread():
            def _stop(signum: int) -> BaseException:
                if signum == signal.SIGINT:
                    return KeyboardInterrupt()
                name = signal.Signals(signum).name
                return RunInterrupted(name + (" (hangup: the terminal closed)"
                                              if name == "SIGHUP" else ""))
            # the first stop signal raises; later ones are dropped (the run is already
            # stopping, and a second exception would cut its handling short)
            _on_stop = stops.once(_stop)
            for sig in RAISING_SIGNALS:
                old_handlers[sig] = signal.signal(sig, _on_stop)
            # Python's own Ctrl-C handler too; a command's own (stops.first_stop_raises: the
            # first raises, once) and a sweep worker's SIG_IGN are left as they are
            if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
                old_handlers[signal.SIGINT] = signal.signal(signal.SIGINT, _on_stop)
        write_error: OSError | None = None
        try:
            # JSBSim's set-up calls back into Python with its messages: a stop signal raised
            # in such a callback came out of the C++ call as a SystemError ('returned a
            # result with an exception set') and the run as 'error'; held back for the
            # set-up (a fraction of a second), the stop lands after it: 'interrupted'
            with stops.held():
                self._setup()
            info["trim"] = {f.name: getattr(self.trim, f.name) for f in fields(self.trim)} \
                if hasattr(self.trim, "__dataclass_fields__") else repr(self.trim)
            info["initial_pose"] = to_plain(self.pose)
            status, reason, t_end = self._loop(writer)
        except KeyboardInterrupt:
            status, reason = "interrupted", CTRL_C_REASON
        except RunInterrupted as exc:
            status, reason = "interrupted", str(exc)
        except Exception as exc:   # record the failure in run.json, then re-raise
            stop = _stop_inside(exc)
            if stop is not None:
                # a stop signal raised inside a callback from JSBSim's C++ (its messages)
                # comes out of the call as a SystemError: the run was interrupted, not broken
                status, reason = "interrupted", (
                    CTRL_C_REASON if isinstance(stop, KeyboardInterrupt)
                    else str(stop))
            else:
                status, reason = "error", f"{type(exc).__name__}: {exc}"
                if isinstance(exc, (LawError, SensorError)):
                    exc.out_dir = self.out_dir    # where the files of the run it ended are
                raise
        finally:
            if status is None:       # an exception the handlers above did not see through
                exc = sys.exc_info()[1]
                stop = stops.in_chain(exc, (KeyboardInterrupt, RunInterrupted))
                status, reason = (
                    ("interrupted", CTRL_C_REASON
                     if isinstance(stop, KeyboardInterrupt) else str(stop)) if stop is not None
                    else ("error", f"{type(exc).__name__}: {exc}"))
            # a second stop signal (a second Ctrl-C too) must not cut the files being closed:
            # it left telemetry.parquet.tmp, the journal, and run.json saying 'running'
            try:
                with stops.ignored():
                    status, reason, t_end, wall, metrics, write_error = self._close(
                        writer, info, status, reason, t_end, wall0)
            finally:
                stops.restore(old_handlers)
        if write_error is not None:
            raise write_error
        return RunOutcome(self.out_dir, status, reason, metrics, writer.rows, wall, t_end, info)

    def _close(self, writer: logs.TelemetryWriter, info: dict[str, Any], status: str,
               reason: str, t_end: float, wall0: float):
        """Close the telemetry, compute the metrics and write metrics.json and the final
        run.json: ``(status, reason, t_end, wall_s, metrics, write_error)``; a full disk
        turns the status into ``error`` and is returned, not raised."""
        sc = self.sc
        write_error: OSError | None = None
        metrics_error: Exception | None = None
        try:
            writer.close()
        except OSError as exc:     # a full disk: the journal keeps what was written
            write_error = exc
            if status != "error":
                status, reason = "error", f"OSError: {logs.describe_os_error(exc)}"
        t_end = getattr(self, "_t_last", t_end)
        wall = time.perf_counter() - wall0
        metrics: dict[str, float] = {}
        if writer.complete and writer.rows:
            if self.on_telemetry is not None:
                try:        # a failing listener must not cost the run its metrics
                    self.on_telemetry(self.out_dir)
                except Exception as exc:     # noqa: BLE001 (logged, the run goes on)
                    _log.warning("on_telemetry(%s) failed: %s: %s", self.out_dir,
                                 type(exc).__name__, exc)
            # every registered KPI (harness.kpi), reading only the columns they declare;
            # imported here, with pandas: a process that only flies never needs them. A KPI
            # that fails costs only its own values (compute_metrics); anything else that
            # fails here is recorded and raised once run.json and metrics.json are finished,
            # which used to stay 'running' and unwritten after a flight that had completed
            try:
                from harness.kpi import metrics_of_telemetry_file
                metrics = metrics_of_telemetry_file(
                    self.out_dir / logs.TELEMETRY_FILE,
                    settle_threshold_m=sc.metrics.settle_threshold_m,
                    steady_window_s=sc.metrics.steady_window_s,
                    vertical=self.lon_law or None, meta=info, status=status)
            except Exception as exc:   # noqa: BLE001 - recorded, then raised
                metrics_error = exc
                info["metrics_error"] = f"{type(exc).__name__}: {exc}"
                metrics = {}
        metrics["status"] = status
        try:
            logs.write_json(self.out_dir / logs.METRICS_FILE, metrics)
        except OSError as exc:
            write_error = write_error or exc
            if status != "error":
                status, reason = "error", f"OSError: {logs.describe_os_error(exc)}"
        info.pop("heartbeat", None)
        info["law_output"] = self._law_output_summary()
        kpis = sys.modules.get("harness.kpi.registry")      # loaded by the metrics above
        if kpis is not None:     # the KPI modules beside the law's and sensors' (hashed once)
            info["user_code"] = {**info.get("user_code", {}),
                                 **logs.user_code(k.module for k in kpis.all_kpis())}
        info.update(status=status, reason=reason, wall_time_s=wall, sim_time_s=t_end,
                    telemetry_rows=writer.rows,
                    telemetry_file=(logs.TELEMETRY_FILE if writer.complete
                                    else logs.PARTIAL_TELEMETRY_FILE),
                    telemetry_sha256=writer.sha256,
                    finished_at=time.strftime("%Y-%m-%dT%H:%M:%S%z"))
        logs.write_final_json(self.out_dir / logs.RUN_FILE, info)
        if metrics_error is not None and write_error is None and status != "error":
            raise metrics_error      # (with status 'error' the loop's exception is on its way)
        return status, reason, t_end, wall, metrics, write_error

    @staticmethod
    def _plan(cycle: tuple[tuple[str, ...], ...], sensor_names) -> tuple:
        """What each slot of the scheduler's cycle runs, worked out once (None: nothing).

        A slot is ``(sensors, fast, nav, lateral, longitudinal, inner, telemetry)``; ``fast``
        marks the slots where the AHRS (1), or the AHRS and the IMU accelerometer (2), are the
        only blocks that read the truth, which then read just their properties
        (``ahrs_truth``, ``imu_truth``) instead of a whole :class:`Truth` (0: a whole one).
        """
        plan = []
        for due in cycle:
            if not due:
                plan.append(None)
                continue
            sens = tuple(n for n in due if n in sensor_names)
            tel = "telemetry" in due
            fast = 0 if tel else (1 if sens == ("ahrs",) else
                                  2 if sorted(sens) == ["accel", "ahrs"] else 0)
            plan.append((sens, fast,
                         any(n not in sensor_names and n != "telemetry" for n in due),
                         "lateral" in due, "longitudinal" in due, "inner" in due, tel))
        return tuple(plan)

    def _loop(self, writer: logs.TelemetryWriter) -> tuple[str, str, float]:
        sc, sched, io = self.sc, self.sched, self.io
        fdm_run = self.fdm.run
        # bound methods hoisted out of the loop (it runs at the 100 Hz sensor rate)
        sensors = self.sensors
        sample, sample_ahrs, sample_imu, sensor_telemetry = (
            sensors.sample, sensors.sample_ahrs, sensors.sample_imu, sensors.telemetry)
        nav_update, pm_update = self.nav.update, self.pm.update
        true_errors, true_position = self.pm.position_errors, io.position
        update_outer, update_inner = self.inner.update_outer, self.inner.update_inner
        read_truth, ahrs_truth, imu_truth = io.truth, io.ahrs_truth, io.imu_truth
        state_finite, alt_agl = io.state_finite, io.alt_agl_m
        write_surfaces, append = io.write_surfaces, writer.append
        check_end, truth_finite = self._check_end, self._state_finite
        make_row = functools.partial(telemetry_row, self.io, self.lon_law)
        airspeed_loop = self.throttle_fixed != self.throttle_fixed   # NaN: the throttle loop flies
        isfinite = math.isfinite
        lim = sc.limits
        dt_s = sched.dt_s
        n_ticks = sched.ticks(sc.sim.duration_s)
        stride = sched.stride
        steps = range(stride)
        plan = self._plan(sched.cycle(), set(sensors.rates_hz))
        hyper = sched.hyperperiod
        engage_tick = (sched.ticks(sc.sim.guidance_delay_s) if sc.guidance.enabled
                       else n_ticks + 1)         # never: the trimmed autopilot alone
        phi_limit = sc.guidance.phi_ref_limit_rad
        events = list(self.events)
        law_fn, law_p = self.law.fn, self.law_params
        law_memory, t_law = self.law.memory, NAN    # a law's state in its parameters
        lat_law, lon_law = self.lat_law, self.lon_law
        progress_every = max(1, sched.ticks(1.0) // stride) * stride

        engaged = False
        truth = None
        nav: NavState | None = None
        err: PathErrors | None = None
        cmd_lat = GuidanceCommand()
        cmd_lon = GuidanceCommand()
        phi_ref = 0.0
        alt_ref = self.pose.alt_msl_m
        theta_ref = self.trim.theta_rad
        ref: AutopilotReference | None = None     # inner-loop reference; None: rebuild
        surf = SurfaceCommand(self.trim.aileron_rad, self.trim.elevator_rad,
                              self.trim.rudder_rad, self.trim.throttle_norm)
        t_lat = t_lon = t_inner = NAN
        true_ye = true_ze = NAN        # the true position's errors at the last pm_update
        sensor_values = sensors.telemetry_last()     # each sensor's columns (NaN: no sample)
        tick = 0
        self._t_last = 0.0
        while tick <= n_ticks:
            t = tick * dt_s
            if events and events[0].tick <= tick:
                while events and events[0].tick <= tick:
                    events.pop(0).action()
                ref = None                       # an event may change the airspeed reference
            slot = plan[(tick % hyper) // stride]
            if slot is not None:
                sens, fast, need_nav, lat_due, lon_due, inner_due, tel_due = slot
                truth = None
                if sens:
                    if fast and state_finite():
                        if fast == 2:
                            sample_imu(t, *imu_truth())
                        else:
                            sample_ahrs(t, *ahrs_truth())
                    else:
                        truth = read_truth(t)
                        if not truth_finite(truth):   # before a sensor sees it
                            self._t_last = t
                            append(make_row(truth, nav, err, engaged, cmd_lat, cmd_lon, phi_ref,
                                            theta_ref, alt_ref, surf, t_lat, t_lon, t_inner,
                                            sensor_values, None, true_ye, true_ze,
                                            self.tas_ref if airspeed_loop else NAN))
                            return "terminated", check_end(truth, err, engaged, lim), t
                        for name in sens:
                            sample(name, truth)
                if need_nav:
                    nav = nav_update(t)
                    if (lat_due or lon_due) and _nav_complete(nav):
                        ref = None
                        motion = _motion(nav)
                        err = pm_update(nav.lat_deg, nav.lon_deg, nav.alt_msl_m, motion)
                        # where the aircraft truly is from the same segment, same instant
                        true_ye, true_ze = true_errors(err.leg_index, *true_position())
                        if lat_due and not engaged and tick >= engage_tick:
                            engaged = True
                        if err.he_m == err.he_m:
                            alt_ref = nav.alt_msl_m - err.he_m
                        # one call serves both axes of a MIMO law due at the same tick (7.5)
                        lat_now = engaged and lat_due and lat_law
                        lon_now = engaged and lon_due and lon_law
                        if lat_now or lon_now:
                            if law_memory is not None:       # e.g. ArduPilot's integrator
                                try:
                                    new_p = law_memory(err, motion, law_p,
                                                       t - t_law if t_law == t_law else 0.0)
                                except Exception as exc:
                                    raise LawError(
                                        f"the memory function of the guidance law "
                                        f"{sc.guidance.law!r} raised at t = {t:.2f} s: "
                                        f"{type(exc).__name__}: {exc}") from exc
                                if type(new_p) is not type(law_p):
                                    raise self._law_memory_error(new_p, law_p, t)
                                law_p, t_law = new_p, t
                            try:
                                cmd = law_fn(err, motion, law_p)
                            except Exception as exc:   # (a stop is a BaseException)
                                raise LawError(f"the guidance law {sc.guidance.law!r} raised "
                                               f"at t = {t:.2f} s: {type(exc).__name__}: "
                                               f"{exc}") from exc
                            # the contract: a GuidanceCommand, a finite bank reference from a
                            # lateral law (NaN or inf there became full bank through the
                            # limit), numbers (NaN: the fallback) in a longitudinal law's
                            if not isinstance(cmd, GuidanceCommand) or (
                                    lat_now and not _finite_number(cmd.phi_ref_rad)) or (
                                    lon_now and not (_number_or_nan(cmd.theta_ref_rad)
                                                     and _number_or_nan(cmd.nz_ref_g))):
                                raise self._law_output_error(cmd, t, lat_now, lon_now)
                        if lat_due:
                            t_lat = t
                            if lat_now:
                                cmd_lat = cmd
                                phi_ref = max(-phi_limit, min(phi_limit, cmd_lat.phi_ref_rad))
                                if phi_ref != cmd_lat.phi_ref_rad:     # held to the limit
                                    self._bank_limited += 1
                                    if abs(cmd_lat.phi_ref_rad) > abs(self._bank_largest):
                                        self._bank_largest = cmd_lat.phi_ref_rad
                        if lon_due:
                            t_lon = t
                            th = nz_ref = NAN
                            if lon_now:
                                cmd_lon = cmd
                                th, nz_ref = cmd_lon.theta_ref_rad, cmd_lon.nz_ref_g
                            # θ_ref: the law's (limited) or, if NaN, the altitude loop's;
                            # the law's load factor for pitch_mode = "nz"
                            theta_ref = update_outer(AutopilotReference(
                                phi_ref_rad=phi_ref, theta_ref_rad=th, alt_ref_m=alt_ref,
                                nz_ref_g=nz_ref), nav)
                    if inner_due and isfinite(nav.phi_rad):
                        t_inner = t
                        # the references change only at guidance ticks and events
                        if ref is None or ref.tas_ref_m_s != self.tas_ref:
                            ref = AutopilotReference(phi_ref, theta_ref, alt_ref, self.tas_ref,
                                                     self.throttle_fixed)
                        surf = update_inner(ref, nav)
                        write_surfaces(surf)
                if tel_due:
                    # a truth read for the sensors has been checked finite already (above)
                    finite_known = truth is not None
                    if truth is None:
                        truth = read_truth(t)
                    sensor_values = sensor_telemetry(t)   # GPS: the newest *valid* fix
                    self._t_last = t
                    agl = alt_agl()           # read once: the row logs it, the end check uses it
                    try:
                        append(make_row(truth, nav, err, engaged, cmd_lat, cmd_lon, phi_ref,
                                        theta_ref, alt_ref, surf, t_lat, t_lon, t_inner,
                                        sensor_values, agl, true_ye, true_ze,
                                        self.tas_ref if airspeed_loop else NAN))
                    except logs.TelemetryValueError as exc:     # named: whose value, when
                        raise (sensors.value_error(exc.column, exc.got, t) or exc) from None
                    end = check_end(truth, err, engaged, lim, agl, finite_known)
                    if end is not None:
                        return "terminated", end, t
                    if tick % progress_every == 0 and self.on_progress is not None:
                        self.on_progress(t, sc.sim.duration_s)
            if tick == n_ticks:
                break
            for _ in steps:
                fdm_run()
            tick += stride
        return "completed", "", self._t_last

    def _warnings(self) -> list[str]:
        """What the scenario asks that this run will not do (events after its end), logged
        once and recorded in run.json."""
        from harness.config.scenario import events_after_the_end
        said = events_after_the_end(self.sc)
        for w in said:
            _log.warning("%s: %s", self.sc.source, w)
        return said

    def _user_modules(self) -> list[str]:
        """The modules of the law and the sensors this run flies (a user's among them)."""
        from harness.fcc.sensors.registry import sensor_class
        mods = [getattr(self.law.fn, "__module__", "")]
        mods += [sensor_class(n).__module__ for n in self.sc.sensors.names]
        return mods

    def _law_output_summary(self) -> dict[str, Any]:
        """run.json's record of the law's bank commands that ``guidance.phi_ref_limit`` held
        to the limit (telemetry logs the limited reference only): how many, and the
        largest. One beyond 90 deg is no bank at all (a law in degrees, or a sign of its
        bug): it is said in the log too, once."""
        n = self._bank_limited
        biggest = self._bank_largest if n else None
        if biggest is not None and abs(biggest) > math.pi / 2:
            _log.warning("the guidance law %r commanded a bank of %.4g rad (%.4g deg), held to "
                         "the %.4g deg limit (%d such commands): a law in degrees?",
                         self.sc.guidance.law, biggest, math.degrees(biggest),
                         math.degrees(self.sc.guidance.phi_ref_limit_rad), n)
        return {"phi_ref_limit_rad": self.sc.guidance.phi_ref_limit_rad,
                "bank_commands_limited": n, "largest_bank_command_rad": biggest}

    def _law_output_error(self, cmd: Any, t_s: float, lat_now: bool = True,
                          lon_now: bool = False) -> LawOutputError:
        """The error for a law output the contract does not allow (see :class:`LawOutputError`)."""
        if isinstance(cmd, GuidanceCommand):
            if lat_now and not _finite_number(cmd.phi_ref_rad):
                got, expected = (f"phi_ref_rad = {_shown(cmd.phi_ref_rad)}",
                                 "a GuidanceCommand whose phi_ref_rad is a finite number (the "
                                 "law commands the lateral axis)")
            else:
                bad = next(f for f in ("theta_ref_rad", "nz_ref_g")
                           if not _number_or_nan(getattr(cmd, f)))
                got, expected = (f"{bad} = {_shown(getattr(cmd, bad))}",
                                 f"a GuidanceCommand whose {bad} is a finite number, or NaN for "
                                 "the harness's own loop (the law commands the longitudinal "
                                 "axis)")
        else:
            got, expected = f"{type(cmd).__name__} {cmd!r:.60}", "a GuidanceCommand"
        return self._contract_error(f"a law that returns {expected}", "returning " + got, t_s)

    def _law_memory_error(self, got: Any, params: Any, t_s: float) -> LawOutputError:
        """The error for a law memory function that did not return the law's parameters."""
        return self._contract_error(
            f"a law whose memory function returns its parameters ({type(params).__name__}, "
            "e.g. dataclasses.replace(params, ...))",
            f"'s memory returning {type(got).__name__} {got!r:.60}", t_s)

    def _contract_error(self, expected: str, got: str, t_s: float) -> LawOutputError:
        """``<scenario>: field 'guidance.law': expected <expected>, got '<law>' <got> at t``."""
        sep = "" if got.startswith("'") else " "
        return LawOutputError(
            f"{self.sc.source}: field 'guidance.law': expected {expected}, got "
            f"{self.sc.guidance.law!r}{sep}{got} at t = {t_s:.2f} s (the run stopped there; its "
            f"files are in {self.out_dir})")

    @staticmethod
    def _state_finite(tr) -> bool:
        # a sum is finite only if every term is (NaN and inf propagate); one call, not twelve
        return math.isfinite(tr.lat_deg + tr.lon_deg + tr.alt_msl_m + tr.phi_rad + tr.theta_rad
                             + tr.psi_rad + tr.p_rad_s + tr.q_rad_s + tr.r_rad_s + tr.tas_m_s
                             + tr.alpha_rad + tr.beta_rad)

    def _check_end(self, tr, err, engaged, lim, agl: float | None = None,
                   finite_known: bool = False) -> str | None:
        """Reason to terminate now, or None. ``agl``: the height above terrain if already
        read this tick; ``finite_known``: ``tr`` has been checked finite this tick."""
        if not finite_known and not self._state_finite(tr):
            return f"nan: non-finite aircraft state at t = {tr.t_s:.2f} s"
        if agl is None:
            agl = self.io.alt_agl_m()
        if agl < lim.alt_min_agl_m:
            return (f"ground impact: height {agl:.1f} m above terrain < "
                    f"alt_min_agl_m = {lim.alt_min_agl_m:g} m at t = {tr.t_s:.2f} s")
        if abs(tr.alpha_rad) > lim.alpha_max_rad:
            return (f"stall: |alpha| = {math.degrees(abs(tr.alpha_rad)):.1f} deg > "
                    f"alpha_max = {math.degrees(lim.alpha_max_rad):.1f} deg at t = {tr.t_s:.2f} s")
        if not (lim.nz_min_g <= tr.nz_g <= lim.nz_max_g):
            return (f"load factor: nz = {tr.nz_g:.2f} g outside [{lim.nz_min_g:g}, "
                    f"{lim.nz_max_g:g}] g at t = {tr.t_s:.2f} s")
        if err is not None and engaged and abs(err.ye_m) > lim.ye_max_m:
            return (f"divergence: |ye| = {abs(err.ye_m):.0f} m > ye_max_m = {lim.ye_max_m:g} m "
                    f"at t = {tr.t_s:.2f} s")
        return None
