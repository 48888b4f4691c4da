"""Harness cost against raw JSBSim stepping (the floor), same model, dt, simulated time, process.

    python benchmarks/bench_harness.py [--duration 300] [--repeat 3] [--scenario straight_500m]
                                       [--no-breakdown]

The floor is ``new_fdm(dt)`` + ``trim_level`` + ``fdm.run()`` for the same number of base
ticks, with the trimmed commands held. The harness figure is a whole ``run-scenario`` of the
same simulated time without plots (set-up, trim, sensors, navigation, guidance, inner loops,
telemetry and metrics). Each is timed ``--repeat`` times, alternately; the best is reported,
and the ratio is best harness / best floor, in wall time and in this process's CPU time
(``time.process_time``: on a shared machine other processes stretch the wall time but not the
CPU time). Not a test: timings depend on the machine.

The per-block breakdown comes from one more run in which each block's entry point is wrapped
in a timer (sensors per sensor, truth read, navigation, path manager, law, inner loops,
surface writes, telemetry rows and writes, end checks, JSBSim ``run()``). The wrapper's own
cost per call is measured on a no-op and subtracted; what is left of the loop is the loop's
own bookkeeping (scheduler look-up, events, branches). The instrumented run is slower than the
plain one, so the breakdown's total is not the timed figure above.
"""
from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
import types
from collections import defaultdict
from pathlib import Path

from harness.jsbsim.airframe import new_fdm, trim_level
from harness.api import run_scenario
from harness.config.scenario import load_scenario
from harness.sim.initial import initial_pose
from harness.sim.runner import Runner


def floor_s(scenario: str, duration_s: float) -> tuple[float, float]:
    """Wall and CPU time of raw JSBSim stepping of the same model for ``duration_s``, s."""
    sc = load_scenario(scenario)
    pose = initial_pose(sc)
    t0, c0 = time.perf_counter(), time.process_time()
    fdm = new_fdm(sc.sim.dt_s)
    trim_level(fdm, tas_m_s=sc.initial.tas_m_s, alt_msl_m=pose.alt_msl_m,
               psi_rad=pose.course_rad, lat_deg=pose.lat_deg, lon_deg=pose.lon_deg)
    run = fdm.run
    for _ in range(int(round(duration_s / sc.sim.dt_s))):
        run()
    return time.perf_counter() - t0, time.process_time() - c0


def harness_s(scenario: str, duration_s: float) -> tuple[float, float, str]:
    """Wall and CPU time of a full run without plots, s, and its status."""
    with tempfile.TemporaryDirectory() as d:
        t0, c0 = time.perf_counter(), time.process_time()
        res = run_scenario(scenario, out_dir=Path(d) / "run", plots=False,
                           overrides={"sim.duration_s": duration_s})
        return time.perf_counter() - t0, time.process_time() - c0, res.status


class _Acc:
    """Wall time (s) and number of calls of one block."""

    __slots__ = ("s", "n")

    def __init__(self) -> None:
        self.s = 0.0
        self.n = 0


def _timed(fn, acc: _Acc):
    """``fn`` wrapped so that every call adds its wall time to ``acc``."""
    pc = time.perf_counter

    def wrapped(*args, **kw):
        t0 = pc()
        out = fn(*args, **kw)
        acc.s += pc() - t0
        acc.n += 1
        return out
    return wrapped


def _wrapper_cost_s(n: int = 200_000) -> float:
    """Cost of one :func:`_timed` call around a no-op, s (subtracted from each block)."""
    def noop(*args):
        return None
    acc = _Acc()
    f = _timed(noop, acc)
    t0 = time.perf_counter()
    for _ in range(n):
        f(1)
    wrapped = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(n):
        noop(1)
    bare = time.perf_counter() - t0
    return max(0.0, (wrapped - bare) / n)


class _TimedRunner(Runner):
    """A Runner whose blocks are wrapped in timers (benchmark only; relies on its internals)."""

    def __init__(self, *args, **kw) -> None:
        super().__init__(*args, **kw)
        self.acc: dict[str, _Acc] = defaultdict(_Acc)
        law = self.law
        self.law = dataclasses.replace(law, fn=_timed(law.fn, self.acc["guidance law"]))

    def _setup(self) -> None:
        t0 = time.perf_counter()
        super()._setup()
        self.acc["set-up (load, trim, blocks)"].s += time.perf_counter() - t0
        a = self.acc
        sample = self.sensors.sample
        # the AHRS is timed at sample_ahrs, which sample("ahrs", truth) calls
        per = {n: (_timed(lambda tr, n=n: sample(n, tr), a[f"sensor {n}"]) if n != "ahrs"
                   else lambda tr: sample("ahrs", tr)) for n in self.sensors.rates_hz}
        self.sensors.sample = lambda name, truth: per[name](truth)
        self.sensors.sample_ahrs = _timed(self.sensors.sample_ahrs, a["sensor ahrs"])
        self.io.truth = _timed(self.io.truth, a["truth read (Truth)"])
        self.io.ahrs_truth = _timed(self.io.ahrs_truth, a["truth read (AHRS only)"])
        self.sensors.sample_imu = _timed(self.sensors.sample_imu, a["sensors ahrs + accel (IMU)"])
        self.io.imu_truth = _timed(self.io.imu_truth, a["truth read (IMU only)"])
        self.io.state_finite = _timed(self.io.state_finite, a["state finite check"])
        self.io.write_surfaces = _timed(self.io.write_surfaces, a["surface write"])
        self.nav.update = _timed(self.nav.update, a["navigation"])
        self.pm.update = _timed(self.pm.update, a["path manager"])
        self.inner.update_outer = _timed(self.inner.update_outer, a["altitude loop (outer)"])
        self.inner.update_inner = _timed(self.inner.update_inner, a["inner loops"])
        # the row is built by harness.sim.telemetry.row, bound in _loop from the runner's module
        import harness.sim.runner as runner_mod
        if not hasattr(runner_mod, "_untimed_row"):
            runner_mod._untimed_row = runner_mod.telemetry_row
        runner_mod.telemetry_row = _timed(runner_mod._untimed_row, a["telemetry row"])
        self._check_end = _timed(self._check_end, a["end checks"])
        self.fdm = types.SimpleNamespace(run=_timed(self.fdm.run, a["JSBSim run()"]))

    def _loop(self, writer):
        writer.append = _timed(writer.append, self.acc["telemetry write"])
        t0 = time.perf_counter()
        try:
            return super()._loop(writer)
        finally:
            self.acc["loop"].s += time.perf_counter() - t0


def _message_cost(acc: dict[str, _Acc], duration_s: float) -> None:
    """Print what building the typed messages alone costs per simulated second.

    Each message type is timed on its own (positional construction, as the loop does) and
    multiplied by how often the instrumented run built it: one ``Truth`` per full truth read,
    one ``NavState`` and at most one ``AhrsSample`` per navigation update, one
    ``SurfaceCommand`` per inner-loop step, one ``AirspeedSample`` per airspeed sample.
    """
    import timeit

    from harness.messages import AhrsSample, AirspeedSample, NavState, SurfaceCommand, Truth
    f = 1.0
    cases = (("Truth", lambda: Truth(*(f,) * 28), "truth read (Truth)"),
             ("NavState", lambda: NavState(*(f,) * 18, True), "navigation"),
             ("AhrsSample", lambda: AhrsSample(*(f,) * 10, True), "navigation"),
             ("SurfaceCommand", lambda: SurfaceCommand(f, f, f, f), "inner loops"),
             ("AirspeedSample", lambda: AirspeedSample(f, f), "sensor airspeed"))
    total = 0.0
    parts = []
    for name, make, block in cases:
        n = 20000
        per = min(timeit.repeat(make, number=n, repeat=3)) / n
        s = per * acc[block].n if block in acc else 0.0
        total += s
        parts.append(f"{name} {per * 1e6:.1f} us x {acc[block].n}")
    print(f"  building the typed messages alone: {total:.3f} s, {total / duration_s * 1e3:.3f} "
          f"ms/s ({'; '.join(parts)})")


def breakdown(scenario: str, duration_s: float, plain_s: float | None = None) -> None:
    """Print the per-block wall time of one instrumented run (``plain_s``: the plain run's)."""
    from harness.api import prepare_scenario
    sc = prepare_scenario(scenario, overrides={"sim.duration_s": duration_s})
    w = _wrapper_cost_s()
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "run"
        out.mkdir()
        t0 = time.perf_counter()
        r = _TimedRunner(sc, out)
        r.run()
        total = time.perf_counter() - t0
    acc = dict(r.acc)
    loop = acc.pop("loop").s
    setup = acc.pop("set-up (load, trim, blocks)").s
    net = {k: max(0.0, v.s - v.n * w) for k, v in acc.items()}
    # telemetry rows and end checks are called inside the loop, the rest too
    in_loop = sum(net.values())
    wrappers = sum(v.n for v in acc.values()) * w
    print(f"per-block breakdown (one instrumented run; wrapper cost {w * 1e6:.2f} us/call "
          f"subtracted), per simulated second and per call:")
    rows = sorted(net.items(), key=lambda kv: -kv[1])
    rows.append(("loop bookkeeping (rest of the loop)", max(0.0, loop - in_loop - wrappers)))
    rows.append(("set-up (load, trim, blocks)", setup))
    rows.append(("before/after the loop (files, metrics)", max(0.0, total - loop - setup)))
    for name, s in rows:
        n = acc[name].n if name in acc else 0
        per_call = f"{s / n * 1e6:8.2f} us x {n:6d}" if n else " " * 19
        print(f"  {name:40s} {s:7.3f} s  {s / duration_s * 1e3:7.3f} ms/s  {per_call}")
    print(f"  {'total (instrumented)':40s} {total:7.3f} s")
    _message_cost(acc, duration_s)
    if plain_s is not None:
        # the no-op calibration is only an estimate of the timers' cost inside the loop; what
        # it misses (or over-counts) ends up in the bookkeeping row
        print(f"  instrumented - plain run = {total - plain_s:.3f} s; timer cost subtracted "
              f"{wrappers:.3f} s (calibrated on a no-op): the bookkeeping row carries the "
              f"difference between the two")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="straight_500m")
    ap.add_argument("--duration", type=float, default=300.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-breakdown", action="store_true", help="skip the per-block breakdown")
    a = ap.parse_args()
    floors, runs, floors_cpu, runs_cpu = [], [], [], []
    for _ in range(a.repeat):
        fw, fc = floor_s(a.scenario, a.duration)
        hw, hc, status = harness_s(a.scenario, a.duration)
        floors.append(fw)
        floors_cpu.append(fc)
        runs.append(hw)
        runs_cpu.append(hc)
    f, h = min(floors), min(runs)
    print(f"scenario {a.scenario}, {a.duration:g} s simulated, best of {a.repeat}")
    print(f"raw JSBSim stepping (floor): {f:.3f} s   ({[round(x, 3) for x in floors]})")
    print(f"harness run-scenario:        {h:.3f} s   ({[round(x, 3) for x in runs]}, "
          f"status {status})")
    print(f"ratio harness / floor:       {h / f:.2f}x wall, "
          f"{min(runs_cpu) / min(floors_cpu):.2f}x CPU "
          f"({min(runs_cpu):.3f} s / {min(floors_cpu):.3f} s)")
    if not a.no_breakdown:
        breakdown(a.scenario, a.duration, h)


if __name__ == "__main__":
    main()
