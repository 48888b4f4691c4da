"""Sweep throughput: runs per minute for 1 and 2 local workers and a 2-worker local Dask cluster.

    python benchmarks/bench_sweeps.py [--runs 16] [--duration 120] [--scenario straight_108m]
                                      [--repeat 3]

Each engine flies the same sweep (``--runs`` runs of ``--scenario``, ``--duration`` simulated
seconds each, initial cross-track errors spread so no two runs are alike) through
:func:`harness.batch.run_sweep`; the figure is the sweep's wall time, starting the workers
(and, for Dask, the ``LocalCluster``) included, as a user sees it, the best of ``--repeat``
passes that alternate between the engines (no sampler thread runs in them). The speed-ups are
against one local worker. CPU and RSS come from one more pass per engine with the sampler. CPU s/run is the CPU time of this process and all its descendants (workers,
run processes; sampled, so a process's last 0.2 s may be missed) per run: unlike wall time, it
does not grow when other processes share the cores. Peak RSS is sampled every 0.2 s over this process's descendants: the local
executor's workers, the Dask workers and their run processes (a Dask worker slot costs both).
The metrics tables of the three engines are compared (all columns but wall time).

Not a test: timings depend on the machine, and the load average printed beside them says how
busy it was (the issue's 2 local workers >= 1.8 x one worker is for an idle machine).
"""
from __future__ import annotations

import argparse
import os
import tempfile
import threading
import time
from pathlib import Path

import psutil

from harness.batch import run_sweep, sweep_from_dict

MB = 1024.0 * 1024.0


class RssSampler:
    """Peak RSS of each descendant process of this one, by kind, sampled in a thread."""

    def __init__(self, period_s: float = 0.2) -> None:
        self.period_s = period_s
        self.peak: dict[int, tuple[str, float]] = {}
        self.cpu_s: dict[int, float] = {}      # last seen CPU time of every descendant, s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)

    @staticmethod
    def _kind(p: psutil.Process) -> str | None:
        cmd = " ".join(p.cmdline())
        if "resource_tracker" in cmd:
            return None
        if "_child_main" in cmd:
            return "dask run process"
        if "spawn_main" in cmd or "forkserver" in cmd:
            return "worker"
        return None

    def _loop(self) -> None:
        me = psutil.Process()
        while not self._stop.is_set():
            try:
                procs = me.children(recursive=True)
            except psutil.Error:
                procs = []
            for p in procs:
                try:
                    t = p.cpu_times()
                    self.cpu_s[p.pid] = t.user + t.system
                    kind = self._kind(p)
                    if kind is None:
                        continue
                    rss = p.memory_info().rss / MB
                except psutil.Error:
                    continue
                old = self.peak.get(p.pid, (kind, 0.0))[1]
                self.peak[p.pid] = (kind, max(old, rss))
            self._stop.wait(self.period_s)

    def __enter__(self) -> RssSampler:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()

    def by_kind(self) -> dict[str, list[float]]:
        out: dict[str, list[float]] = {}
        for kind, rss in self.peak.values():
            out.setdefault(kind, []).append(rss)
        return out


def bench_sweep(n_runs: int, scenario: str, duration_s: float):
    ye = [100.0 + 400.0 * k / max(1, n_runs - 1) for k in range(n_runs)]
    return sweep_from_dict({"name": "bench", "grids": [{
        "name": "g", "scenarios": [scenario], "set": {"sim.duration_s": duration_s},
        "params": {"initial.ye_m": [y if k % 2 == 0 else -y for k, y in enumerate(ye)]}}]},
        file="bench_sweeps.py")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--duration", type=float, default=120.0, help="simulated s per run")
    ap.add_argument("--scenario", default="straight_108m")
    ap.add_argument("--repeat", type=int, default=3,
                    help="timed passes per engine, alternating (the best is reported)")
    args = ap.parse_args()
    sw = bench_sweep(args.runs, args.scenario, args.duration)
    engines = [("local, 1 worker", {"workers": 1}),
               ("local, 2 workers", {"workers": 2}),
               ("Dask LocalCluster, 2 workers", {"workers": 2, "cluster": "local"})]
    print(f"{args.runs} runs of {args.scenario}, {args.duration:g} s simulated each; "
          f"{os.cpu_count()} CPUs; wall: best of {args.repeat} alternating passes without the "
          "RSS sampler; CPU and RSS: one more pass with it")
    rows, tables = [], []
    walls: dict[str, list[float]] = {name: [] for name, _ in engines}
    loads: dict[str, list[float]] = {name: [] for name, _ in engines}
    with tempfile.TemporaryDirectory() as d:
        for r in range(args.repeat):      # alternately, so a busy spell hits every engine
            for k, (name, kw) in enumerate(engines):
                loads[name].append(os.getloadavg()[0])
                t0 = time.perf_counter()
                res = run_sweep(sw, out_dir=Path(d) / f"t{r}-{k}", progress=False, **kw)
                walls[name].append(time.perf_counter() - t0)
                loads[name].append(os.getloadavg()[0])
                if r == 0:
                    tables.append(res.table)
        for k, (name, kw) in enumerate(engines):
            with RssSampler() as rss:
                c0 = time.process_time()
                res = run_sweep(sw, out_dir=Path(d) / f"e{k}", progress=False, **kw)
                cpu = time.process_time() - c0    # this process: client (and LocalCluster)
            cpu += sum(rss.cpu_s.values())
            n_ok = int((res.table["status"] == "completed").sum())
            wall = min(walls[name])
            rows.append((name, wall, 60.0 * args.runs / wall, rss.by_kind(), min(loads[name]),
                         max(loads[name]), n_ok, cpu / args.runs))
            tables.append(res.table)
    base = rows[0][2]
    print(f"{'engine':30s} {'wall s':>7s} {'runs/min':>9s} {'speed-up':>9s} {'CPU s/run':>9s}  "
          f"peak RSS per process, MB            load avg (1 min) min/max")
    for name, wall, rpm, kinds, l0, l1, n_ok, cpu_run in rows:
        mem = "; ".join(f"{kind} {', '.join(f'{v:.0f}' for v in sorted(vals))}"
                        for kind, vals in sorted(kinds.items()))
        print(f"{name:30s} {wall:7.1f} {rpm:9.1f} {rpm / base:8.2f}x {cpu_run:9.2f}  {mem:36s} "
              f"{l0:.1f}/{l1:.1f}" + ("" if n_ok == args.runs else f"  ({n_ok} completed)"))
    print(f"speed-ups: 2 local / 1 local = {rows[1][2] / base:.2f}x; "
          f"2-worker Dask / 1 local = {rows[2][2] / base:.2f}x; "
          f"2-worker Dask / 2 local = {rows[2][2] / rows[1][2]:.2f}x")
    same = [c for c in tables[0].columns if "wall" not in c]
    ident = all(t.columns.tolist() == tables[0].columns.tolist()
                and t[same].equals(tables[0][same]) for t in tables[1:])
    print(f"metrics tables of the three engines (and of every pass) identical but for wall "
          f"time: {ident}")
    print("(the machine's load average is printed beside each figure: on a shared machine "
          "other processes take cores from the workers, so speed-ups are lower than idle)")


if __name__ == "__main__":
    main()
