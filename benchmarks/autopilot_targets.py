"""Issue 10's target table, flown: every row on seeds 1-3 with the default sensors, the value
each seed gives, the target and the verdict.

    python benchmarks/autopilot_targets.py [--seeds 1 2 3] [--workers 2]

The rows and bounds are the issue's (the autopilot issue: "Targets (seeds 1-3, default
sensors; a test or CI gate for each)"); the tests that hold each row per seed, as a pass or
pinned at our value, are ``tests/harness/test_lateral_targets.py`` and
``tests/harness/test_table_7_1.py``. Not a test: it prints what the code flies today.
"""
from __future__ import annotations

import argparse
import math
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from harness.thesis import targets as tt
from guidance.design.longitudinal import TABLE_7_1

#: (label, scenarios ("TABLE_7_1": one per row of the table), metric, upper bound)
ROWS = [
    ("circle 800 m (6.35), 5 m/s wind: steady |ye| max", ["circle_800m_6_35"],
     "steady_ye_max_m", 5.0),
    ("circle 800 m: |mean|", ["circle_800m_6_35"], "steady_ye_mean_abs_m", 1.5),
    ("circle 400 m (6.35): steady |ye| max", ["circle_400m_6_35"], "steady_ye_max_m", 7.0),
    ("3d_nominal: steady vertical |ze| max", ["3d_nominal"], "steady_ze_max_m", 2.0),
    ("3d_nominal: lateral after the first leg", ["3d_nominal"], "steady_ye_max_m", 3.0),
    ("3d_disturbance: steady position error", ["3d_disturbance"], "steady_pos_err_m", 5.0),
    ("Table 7.1, every row: flown / designed length", "TABLE_7_1", "design_length_ratio",
     1.15),
    ("Table 7.1, every row: steady |ze| after convergence", "TABLE_7_1",
     "steady_ze_after_reach_max_m", 2.0),
    ("straight_500m settle (18.85 s + 0.5)", ["straight_500m"], "settle_time_10m_s", 19.35),
    ("straight_108m settle (6.51 s + 0.5)", ["straight_108m"], "settle_time_10m_s", 7.01),
]


def _fly(job: tuple[str, int]) -> tuple[str, int, dict]:
    from harness.api import run_scenario
    scenario, seed = job
    with tempfile.TemporaryDirectory() as d:
        res = run_scenario(scenario, out_dir=Path(d) / "run", plots=False, seed=seed)
        return scenario, seed, {k: v for k, v in res.metrics.items()
                                if isinstance(v, (int, float))}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args()
    table_7_1 = [tt.table_7_1_scenario(z0, gp) for z0, gp, *_ in TABLE_7_1]
    rows = [(lbl, table_7_1 if sc == "TABLE_7_1" else sc, m, b) for lbl, sc, m, b in ROWS]
    scenarios = list(dict.fromkeys(s for _, scs, _, _ in rows for s in scs))
    jobs = [(s, seed) for s in scenarios for seed in a.seeds]
    with ProcessPoolExecutor(a.workers) as ex:
        got = {(s, seed): m for s, seed, m in ex.map(_fly, jobs)}
    met_all = True
    for label, scs, metric, bound in rows:
        missed = []
        for s in scs:
            vals = [got[(s, seed)].get(metric, math.nan) for seed in a.seeds]
            bad = [v for v in vals if not v <= bound]
            if bad or len(scs) == 1:
                text = " / ".join(f"{v:.4g}" for v in vals)
                missed.append(f"{s if len(scs) > 1 else ''} {text}".strip()
                              + (" (missed)" if bad else ""))
        ok = not any(m.endswith("(missed)") for m in missed)
        met_all &= ok
        if len(scs) > 1:
            vals = [got[(s, seed)].get(metric, math.nan) for s in scs for seed in a.seeds]
            head = f"{len(scs)} rows, {min(vals):.4g}-{max(vals):.4g}"
            missed = [head] + [m for m in missed if m.endswith("(missed)")]
        print(f"{label}: {'; '.join(missed)}; target <= {bound:g}: "
              f"{'met' if ok else 'NOT MET'}")
    print("every target met" if met_all else "some targets not met (see above)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
