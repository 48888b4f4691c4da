"""Harness cost against raw JSBSim stepping (the floor), same model, dt, simulated time, process.

    python benchmarks/bench_harness.py [--duration 300] [--repeat 3] [--scenario straight_500m]

The floor is ``new_fdm(dt)`` + ``trim_level`` + ``fdm.run()`` for the same number of base
ticks, with the trimmed commands held. The harness figure is a whole ``run-scenario`` of the
same simulated time without plots (set-up, trim, sensors, navigation, guidance, inner loops,
telemetry and metrics). Each is timed ``--repeat`` times; the best is reported, and the ratio
is best harness / best floor. Not a test: timings depend on the machine.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from harness.airframe import new_fdm, trim_level
from harness.api import run_scenario
from harness.scenario import load_scenario
from harness.runner import initial_pose


def floor_s(scenario: str, duration_s: float) -> float:
    """Wall time of raw JSBSim stepping of the same model for ``duration_s``, s."""
    sc = load_scenario(scenario)
    pose = initial_pose(sc)
    t0 = time.perf_counter()
    fdm = new_fdm(sc.sim.dt_s)
    trim_level(fdm, tas_m_s=sc.initial.tas_m_s, alt_msl_m=pose.alt_msl_m,
               psi_rad=pose.course_rad, lat_deg=pose.lat_deg, lon_deg=pose.lon_deg)
    run = fdm.run
    for _ in range(int(round(duration_s / sc.sim.dt_s))):
        run()
    return time.perf_counter() - t0


def harness_s(scenario: str, duration_s: float) -> tuple[float, str]:
    """Wall time of a full run without plots, s, and its status."""
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        res = run_scenario(scenario, out_dir=Path(d) / "run", plots=False,
                           overrides={"sim.duration_s": duration_s})
        return time.perf_counter() - t0, res.status


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="straight_500m")
    ap.add_argument("--duration", type=float, default=300.0)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    floors, runs = [], []
    for _ in range(a.repeat):
        floors.append(floor_s(a.scenario, a.duration))
        t, status = harness_s(a.scenario, a.duration)
        runs.append(t)
    f, h = min(floors), min(runs)
    print(f"scenario {a.scenario}, {a.duration:g} s simulated, best of {a.repeat}")
    print(f"raw JSBSim stepping (floor): {f:.3f} s   ({[round(x, 3) for x in floors]})")
    print(f"harness run-scenario:        {h:.3f} s   ({[round(x, 3) for x in runs]}, "
          f"status {status})")
    print(f"ratio harness / floor:       {h / f:.2f}x")


if __name__ == "__main__":
    main()
