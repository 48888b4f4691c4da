"""What a sweep costs before its first flight: expanding its runs and loading every run's
scenario with its overrides (the check that fails a bad sweep before anything flies).

    python benchmarks/bench_sweep_check.py [--sweep mc_lateral] [--repeat 3]

Prints the expansion's time (the first includes importing ``scipy.stats`` for the samplers)
and the check's time per run, best of ``--repeat``, and what that makes for the largest sweep
the schema accepts (``samples = 1000000``). Not a test: timings depend on the machine.
"""
from __future__ import annotations

import argparse
import time

from harness.batch.schema import _check_runs, load_sweep


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sweep", default="mc_lateral")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    t0 = time.perf_counter()
    sw = load_sweep(a.sweep, check_runs=False)
    runs = sw.runs()
    expand_s = time.perf_counter() - t0
    best = float("inf")
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        _check_runs(sw, runs)
        best = min(best, time.perf_counter() - t0)
    per = best / len(runs)
    print(f"sweep {a.sweep}: {len(runs)} runs, expanded in {expand_s:.3f} s")
    print(f"check of every run's scenario: {best:.3f} s, {per * 1e3:.3f} ms per run "
          f"(best of {a.repeat}); 1 000 000 runs: {per * 1e6 / 60:.1f} min")


if __name__ == "__main__":
    main()
