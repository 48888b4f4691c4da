"""Wall time of the commands a user waits for: ``run-scenario --help`` and the README's main
command ``run-scenario straight_500m`` (a 60 s run with its figures), each in a fresh process.

    python benchmarks/bench_startup.py [--repeat 7]

The main command is also timed with its figures drawn in its own process
(``run_scenario(..., figure_process=False)``, what the Python API does) beside the default
(a child process started before the flight draws them, :mod:`harness.figure_process`), so the
gain of the child is measured, not assumed. Prints the best and the median of ``--repeat``
runs of each, and the machine's load average. Not a test: timings depend on the machine.
"""
from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

IN_PROCESS = ("import sys; from harness.api import run_scenario; "
              "run_scenario('straight_500m', out_dir=sys.argv[1], figure_process=False)")


def _wall(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    exe = shutil.which("run-scenario") or sys.exit("run-scenario is not on PATH (pip install .)")
    cases = {"run-scenario --help": lambda d: [exe, "--help"],
             "run-scenario straight_500m (figures: child process)":
                 lambda d: [exe, "straight_500m", "--out", str(d)],
             "same run, figures drawn in the process":
                 lambda d: [sys.executable, "-c", IN_PROCESS, str(d)]}
    times: dict[str, list[float]] = {k: [] for k in cases}
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):                 # alternately, so drifts hit all alike
            for name, cmd in cases.items():
                out = Path(tmp) / f"{len(times[name])}-{abs(hash(name))}"
                times[name].append(_wall(cmd(out)))
                shutil.rmtree(out, ignore_errors=True)
    print(f"wall time, s, best and median of {args.repeat} (load average {load0:.2f} before, "
          f"{os.getloadavg()[0]:.2f} after, {os.cpu_count()} CPUs):")
    for name, ts in times.items():
        print(f"  {name:<52} best {min(ts):.2f}  median {statistics.median(ts):.2f}")


if __name__ == "__main__":
    main()
