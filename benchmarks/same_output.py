"""Check that a refactor or speed-up changed no number: fly the same cases with an earlier
commit's code and with the working tree's, and compare telemetry and metrics.

    python benchmarks/same_output.py [--against d1070bb] [--cases straight,dist3d,...]

The earlier commit's ``harness/``, ``guidance/``, ``aircraft/`` and ``scenarios/`` are taken
with ``git archive`` into a temporary folder (the parts a commit does not have, e.g. a folder
added later, are linked from this checkout), so that the two sides are the two commits. Each side runs in its own process. Telemetry must be equal
column by column (same columns, dtypes and values; NaN where the other has NaN) and
``metrics.json`` equal key by key; ``--added-columns`` / ``--added-metrics`` name what a stated
change adds, which must be in the working tree's output only (an added metric's reason in
``metrics_notes`` is part of it). File bytes are reported too, but Parquet settings may
change bytes without changing a value. Exit status 1 if any case differs.

The cases cover every sensor and navigation path: noise on and off, GPS outage and dropouts,
bias steps on every sensor, GPS altitude source, turbulence, latency, ground-speed scale and
an airspeed schedule.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
#: What a side consists of: the packages and the data files they read.
TREE_PARTS = ("harness", "guidance", "aircraft", "scenarios")

_ZERO_NOISE = {f"sensors.{k}": 0.0 for k in (
    "ahrs.attitude_noise_std_deg", "ahrs.heading_noise_std_deg", "ahrs.rate_noise_std_deg_s",
    "ahrs.velocity_noise_std_m_s", "gps.horizontal_noise_std_m", "gps.vertical_noise_std_m",
    "altimeter.noise_std_m", "altimeter.climb_rate_noise_std_m_s", "airspeed.noise_std_m_s")}

#: name -> (scenario, overrides)
CASES: dict[str, tuple[str, dict]] = {
    "straight": ("straight_500m", {}),
    "dist3d": ("3d_disturbance", {"sim.duration_s": 215.0}),   # outage 195-200 s, GPS alt
    "circle_mix": ("circle_400m_6_35", {
        "sim.duration_s": 60.0, "sim.seed": 7,
        "disturbances.turbulence.model": "milspec", "disturbances.turbulence.severity": 3,
        "disturbances.turbulence.wind_at_20ft_m_s": 8.0,
        "sensors.gps.dropout_probability": 0.2,
        "sensors.gps.outages_s": [[20.0, 26.0]],
        "sensors.groundspeed_scale": 1.1,
        "sensors.ahrs.latency_s": 0.03,
        "sensors.bias_steps": [
            {"t_s": 10.0, "sensor": "ahrs", "field": "phi_rad", "value": 0.02},
            {"t_s": 15.0, "sensor": "ahrs", "field": "q_rad_s", "value": 0.01},
            {"t_s": 12.0, "sensor": "ahrs", "field": "v_east_m_s", "value": 0.5},
            {"t_s": 18.0, "sensor": "altimeter", "field": "alt_msl_m", "value": 3.0},
            {"t_s": 19.0, "sensor": "airspeed", "field": "tas_m_s", "value": -1.0},
            {"t_s": 30.0, "sensor": "gps", "field": "north_m", "value": 5.0}]}),
    "ideal": ("straight_108m", {"sim.duration_s": 40.0, **_ZERO_NOISE}),
    "sharp": ("sharp_turn_135", {"sim.duration_s": 80.0}),
    # the one shipped law with a memory (its cross-track integrator), on a circle
    "l1_memory": ("circle_400m_park", {"sim.duration_s": 90.0, "guidance.law": "ardupilot_l1",
                                       "guidance.params": {}}),
}

_RUNNER = """
import json, sys
from pathlib import Path
from harness.api import run_scenario
cases = json.loads(sys.argv[1])
for name, (scenario, overrides) in cases.items():
    r = run_scenario(scenario, out_dir=Path(sys.argv[2]) / name, plots=False,
                     overrides=overrides)
    print(name, r.status, f"{r.wall_time_s:.2f} s", flush=True)
"""


def _baseline_tree(commit: str, dest: Path) -> Path:
    """The code parts of ``commit`` under ``dest`` (see the module docstring)."""
    archive = dest / "tree.tar"
    parts = [p for p in TREE_PARTS if subprocess.run(
        ["git", "cat-file", "-e", f"{commit}:{p}"], cwd=ROOT).returncode == 0]
    with open(archive, "wb") as fh:
        subprocess.run(["git", "archive", "--format=tar", commit, *parts], cwd=ROOT,
                       stdout=fh, check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(dest, filter="data")
    archive.unlink()
    for part in TREE_PARTS:
        if part not in parts:
            os.symlink(ROOT / part, dest / part)
    return dest


def _fly(tree: Path, cases: dict, out: Path) -> None:
    env = dict(os.environ, PYTHONPATH=str(tree))
    subprocess.run([sys.executable, "-c", _RUNNER, json.dumps(cases), str(out)], cwd=tree,
                   env=env, check=True)


def _without_metrics(metrics: dict, names) -> dict:
    """``metrics`` without the keys ``names``, and without their reasons in the notes
    (:data:`harness.kpi.NOTES_KEY`), which a stated change adds with them; the notes
    compared as name -> reason."""
    from harness.kpi.registry import NOTES_KEY, split_notes
    out = {k: v for k, v in metrics.items() if k not in names}
    notes = {k: v for k, v in split_notes(out.pop(NOTES_KEY, None)).items() if k not in names}
    if notes:
        out[NOTES_KEY] = notes
    return out


def _compare(a: Path, b: Path, added_columns=(), added_metrics=()) -> tuple[bool, str]:
    ta = pd.read_parquet(a / "telemetry.parquet")
    tb = pd.read_parquet(b / "telemetry.parquet")
    ma = json.loads((a / "metrics.json").read_text())
    mb = json.loads((b / "metrics.json").read_text())
    same_bytes = (a / "telemetry.parquet").read_bytes() == (b / "telemetry.parquet").read_bytes()
    notes = []
    # what a stated change adds: never in the reference's files; a column in every new
    # telemetry, a metric where it applies (a vertical-only KPI is absent from lateral runs)
    for c in added_columns:
        if c in ta.columns or c not in tb.columns:
            notes.append(f"added column {c!r}: expected in the working tree's telemetry only")
    for c in added_metrics:
        if c in ma:
            notes.append(f"added metric {c!r}: expected in the working tree's metrics only")
    ta = ta.drop(columns=[c for c in added_columns if c in ta.columns])
    tb = tb.drop(columns=[c for c in added_columns if c in tb.columns])
    ma = _without_metrics(ma, added_metrics)
    mb = _without_metrics(mb, added_metrics)
    if list(ta.columns) != list(tb.columns) or len(ta) != len(tb):
        notes.append(f"shape/columns differ: {ta.shape} vs {tb.shape}")
    else:
        for c in ta.columns:
            if not ta[c].equals(tb[c]):
                x, y = ta[c].to_numpy(float), tb[c].to_numpy(float)
                bad = np.flatnonzero(~((x == y) | (np.isnan(x) & np.isnan(y))))
                notes.append(f"{c}: {len(bad)} rows differ from row {bad[:1].tolist()}")
    if ma != mb:
        notes.append("metrics differ: " + ", ".join(
            k for k in sorted(set(ma) | set(mb)) if ma.get(k) != mb.get(k)))
    ok = not notes
    head = (f"rows {len(ta):6d}  values {'equal' if ok else 'DIFFER'}  "
            f"bytes {'equal' if same_bytes else 'differ'}")
    return ok, "; ".join([head] + notes)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", default="d1070bb",
                    help="commit whose harness/ is the reference (default: before the "
                         "speed-up of issue 4)")
    ap.add_argument("--cases", default=",".join(CASES), help="comma-separated case names")
    ap.add_argument("--added-columns", default="",
                    help="comma-separated telemetry columns a stated change adds: they must be "
                         "in the working tree's telemetry only; every other column must match")
    ap.add_argument("--added-metrics", default="",
                    help="comma-separated metrics.json keys a stated change adds (likewise)")
    a = ap.parse_args()
    added_columns = tuple(c for c in a.added_columns.split(",") if c)
    added_metrics = tuple(c for c in a.added_metrics.split(",") if c)
    names = [c for c in a.cases.split(",") if c]
    unknown = [c for c in names if c not in CASES]
    if unknown:
        raise ValueError(f"--cases: unknown case(s) {unknown}; expected some of {list(CASES)}")
    cases = {n: CASES[n] for n in names}
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        (d / "base").mkdir()
        base = _baseline_tree(a.against, d / "base")
        print(f"reference: {', '.join(TREE_PARTS)} of {a.against}")
        _fly(base, cases, d / "ref")
        print("working tree:")
        _fly(ROOT, cases, d / "new")
        all_ok = True
        for n in names:
            ok, text = _compare(d / "ref" / n, d / "new" / n, added_columns, added_metrics)
            all_ok &= ok
            print(f"  {n:11s} {text}")
    added = ", ".join(added_columns + added_metrics)
    print(("SAME VALUES" if all_ok else "DIFFERENT VALUES")
          + (f" (but for the added {added})" if added else ""))
    sys.exit(0 if all_ok else 1)


if __name__ == "__main__":
    main()
