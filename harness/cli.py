"""``run-scenario``: fly one scenario and write its run directory.

    run-scenario NAME_OR_PATH [--out DIR] [--seed N] [--set key=value ...] [--no-plots]
                 [--kpi-module MOD ...]
    run-scenario --list
"""
from __future__ import annotations

import argparse
import logging
import math
import os
import sys

from harness import log, resources, stops

#: Exit code of a run stopped by a guidance law or sensor that raised (LawError,
#: SensorError): neither a flight's end (1) nor bad input (2).
EXIT_BLOCK_ERROR = 3
#: Metrics shown in the one-screen summary, with their display format.
SUMMARY_METRICS = (
    ("settle_time_10m_s", "settle to 10 m", "{:.2f} s"),
    ("max_abs_phi_ref_deg", "peak |phi_ref|", "{:.1f} deg"),
    ("ye_at_max_phi_ref_m", "ye at peak phi_ref", "{:.1f} m"),
    ("overshoot_m", "overshoot", "{:.2f} m"),
    ("steady_ye_rms_m", "steady ye rms", "{:.2f} m"),
    ("steady_ye_max_m", "steady |ye| max", "{:.2f} m"),
    ("max_abs_s1", "max |s1|", "{:.3f}"),
    ("settle_time_ze_s", "ze settle", "{:.2f} s"),
    ("max_abs_ze_m", "max |ze|", "{:.1f} m"),
    ("steady_ze_rms_m", "steady ze rms", "{:.2f} m"),
    ("max_abs_s2", "max |s2|", "{:.3f}"),
)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="run-scenario", description=(
        "Fly a scenario on the JSBSim YAK-54 and write telemetry.parquet, run.json, "
        "metrics.json and plots."))
    p.add_argument("scenario", nargs="?", help="scenario name in scenarios/ or a TOML path")
    p.add_argument("--out", metavar="DIR", type=log.folder_option, help="run directory (default: a new "
                   "runs/<scenario>-<law>-<YYYYmmdd-HHMMSS>[-N])")
    p.add_argument("--seed", type=int, help="replace sim.seed")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE", help="override a scenario field by dotted path, "
                   "value in TOML syntax (repeatable), e.g. --set guidance.params.k=0.3")
    p.add_argument("--no-plots", action="store_true", help="do not write the figures")
    p.add_argument("--kpi-module", nargs="+", default=[], metavar="MOD",
                   help="modules of your own KPIs (harness.kpi.kpi; on PYTHONPATH), imported "
                   "before the flight: their values are in metrics.json")
    p.add_argument("--list", action="store_true", help="list the scenarios and exit")
    p.add_argument("--where", nargs="?", const="all", choices=sorted(WHERE) + ["all"],
                   help="print the folder of the shipped aircraft, scenarios, sweeps or "
                   "docs examples (all: each with its name) and exit; e.g. cp -r "
                   "\"$(run-scenario --where aircraft)/yak54\" mine/")
    log.add_log_level_option(p)
    return p


#: ``--where NAME``: the :mod:`harness.resources` function that gives the shipped folder (the
#: checkout's own folders in an editable install, the package's copies in a wheel).
WHERE = {"aircraft": "aircraft_root", "scenarios": "scenario_dir", "sweeps": "sweep_dir",
         "examples": "examples_dir"}


def _fmt(v, fmt: str) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    return fmt.format(v)


class TerminalProgress(log.ProgressLine):
    """``on_progress`` for a terminal: after ``after_s`` of wall time, one line rewritten in
    place with the simulated time, the rate against real time and the expected end.

    Nothing is shown for a run that ends sooner, or when ``stream`` is not a terminal (the
    caller gives it only for one)."""

    def __init__(self, stream=None, after_s: float = 2.0, clock=None):
        super().__init__(stream, after_s, clock, tty=True)

    def __call__(self, t_s: float, duration_s: float) -> None:
        wall = self.clock() - self.t0
        if wall < self.after_s or t_s <= 0.0:
            return
        rate = t_s / wall
        left = max(duration_s - t_s, 0.0) / rate
        self.draw(f"  t = {t_s:7.1f} / {duration_s:g} s   x{rate:5.1f} real time   "
                  f"ends in ~{left:4.0f} s ")


def run_scenario_main(argv: list[str] | None = None) -> int:
    """Entry point of ``run-scenario``; returns the process exit code.

    0: completed; 1: terminated (the reason is printed); 2: bad input; 3: a block of the
    user's (a guidance law, a sensor) raised in flight (its traceback, then one line; the
    run's files say ``error``); 130: interrupted.
    """
    args = _parser().parse_args(argv)
    log.configure(args.log_level)
    drawer = None
    if not args.list and args.scenario and not args.no_plots:
        # first of all, so that the child's imports (matplotlib) overlap ours and the flight
        from harness import figure_process
        drawer = figure_process.start()
    from harness.config.scenario import ScenarioError, list_scenarios, parse_override
    if args.where:
        for name, fn in WHERE.items():
            if args.where in (name, "all"):
                folder = getattr(resources, fn)()
                print(folder if args.where == name else f"{name:<10} {folder}")
        return 0
    if args.list:
        rows = list_scenarios()
        width = max((len(n) for n, _ in rows), default=0)
        for name, desc in rows:
            print(f"{name:<{width}}  {desc}")
        return 0
    if not args.scenario:
        _parser().print_usage(sys.stderr)
        print("run-scenario: error: give a scenario name or path (or --list)", file=sys.stderr)
        return 2
    from harness.api import run_scenario
    from harness.fcc.sensors.suite import SensorError
    from harness.sim.logs import describe_os_error
    from harness.sim.runner import LawError
    progress = TerminalProgress() if sys.stderr.isatty() else None
    try:
        if args.kpi_module:
            from harness.kpi import load_kpi_modules
            try:
                load_kpi_modules(args.kpi_module)
            except ValueError as exc:
                raise ValueError(f"--kpi-module: {exc}") from None
        overrides = dict(parse_override(s) for s in args.overrides)
        if args.seed is not None and "sim.seed" in overrides:
            raise ValueError(f"--seed {args.seed} and --set sim.seed={overrides['sim.seed']!r} "
                             "both give the seed; give one")
        res = run_scenario(args.scenario, out_dir=args.out, seed=args.seed,
                           overrides=overrides, plots=not args.no_plots,
                           command_line=["run-scenario", *(sys.argv[1:] if argv is None
                                                           else argv)],
                           on_progress=progress, figure_process=drawer or False,
                           on_ctrl_c="return")
    except (ScenarioError, ValueError) as exc:
        if progress is not None:
            progress.close()
        print(f"run-scenario: error: {exc}{_set_by(exc, args.overrides)}", file=sys.stderr)
        return 2
    except (LawError, SensorError) as exc:
        # the bug is in the user's block: its own traceback (not the harness's frames around
        # it), then one line saying which block, when, and where the run's files are
        if progress is not None:
            progress.close()
        import traceback
        cause = exc.__cause__
        if cause is not None:
            traceback.print_exception(type(cause), cause, cause.__traceback__, file=sys.stderr)
        where = getattr(exc, "out_dir", None)
        print(f"run-scenario: error: {exc}" + (f" (its traceback above; the run's files, "
                                               f"status error, are in {where})" if where
                                               else "") + _set_by(exc, args.overrides),
              file=sys.stderr)
        return EXIT_BLOCK_ERROR
    except OSError as exc:      # a path that cannot be written, a full disk: not a flight's end
        if progress is not None:
            progress.close()
        print(f"run-scenario: error: {describe_os_error(exc)}", file=sys.stderr)
        return 2
    finally:
        if progress is not None:
            progress.close()
        if drawer is not None:
            drawer.cancel()
    if argv is None:
        stops.ignore_from_now()     # every file is written: a stop would only cut the summary
    sc = res.scenario
    print(f"scenario  {sc.name}  ({sc.description})")
    print(f"law       {sc.guidance.law}  seed {sc.sim.seed}  duration {sc.sim.duration_s:g} s"
          f"  wall {res.wall_time_s:.2f} s")
    line = f"status    {res.status}"
    if res.reason:
        line += f": {res.reason}"
    print(line)
    for key, label, fmt in SUMMARY_METRICS:
        if key in res.metrics:
            print(f"  {label:<20} {_fmt(res.metrics[key], fmt)}")
    print(f"files     {res.out_dir}/  (telemetry.parquet, run.json, metrics.json"
          + (", " + ", ".join(p.name for p in res.plots) if res.plots else "") + ")")
    if res.status == "interrupted":     # as run-sweep and thesis-report say a stop: one line
        print(f"run-scenario: stopped ({res.reason}); the run's files, status interrupted, "
              f"are in {res.out_dir}", file=sys.stderr)
    return {"completed": 0, "terminated": 1, "interrupted": 130}.get(res.status, 1)


def _set_by(exc: BaseException, settings: list[str]) -> str:
    """Says so when the fields the error names came from ``--set``: the message names the
    scenario file (for a shipped one, its installed copy), where that value is not."""
    from harness.config.engine import overridden_note
    return overridden_note(str(exc), {s.partition("=")[0].strip(): None for s in settings},
                           "--set")


def main(argv: list[str] | None = None) -> int:
    """The ``run-scenario`` command: :func:`run_scenario_main`, then, when it is the command
    itself (``argv`` None), out of the process at once. Everything the run writes is closed
    by then (telemetry, run.json, metrics.json, the figures the child drew); what is skipped
    is the interpreter's tear-down of the flight's modules and objects, 0.2 s of the
    command's wall time. A run that raises leaves the usual way, with its traceback; given
    ``argv`` (a caller in Python), it returns the exit code."""
    code = run_scenario_main(argv)
    if argv is not None:
        return code
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (BrokenPipeError, ValueError):   # `run-scenario … | head`: the reader left
            pass
    logging.shutdown()
    os._exit(code)


if __name__ == "__main__":   # python -m harness.cli: the command itself (this module's main:
    from harness.commands import _run    # importing it again as harness.cli, a stop there
    sys.exit(_run("run-scenario", main, None))   # left the process killed by SIGINT)
