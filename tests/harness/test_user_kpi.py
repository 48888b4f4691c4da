"""The worked example of docs/extending.md, "Your own KPI": a KPI in a module outside the
package, gated in a real 2-worker sweep, and the KPI contract on it."""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pytest

from harness import batch, kpi
from harness.config.engine import ConfigError

DOC = Path(__file__).resolve().parents[2] / "docs" / "extending.md"
#: straight_108m starts 108 m off the path and settles into the 10 m band; the thesis's
#: flight took 6.5 s (Fig. 6.13, section 6.4.1.1) and its target allows 1 s of reading.
START_YE_M, BAND_M, THESIS_SETTLE_S, READ_S = 108.0, 10.0, 6.5, 1.0
#: Closing the band at the ground speed (35 m/s, never more than ~36 m/s in still air) takes
#: at least (108 - 10) / 35 = 2.8 s: a gate below that cannot pass.
VG_M_S = 35.0
FASTEST_S = (START_YE_M - BAND_M) / VG_M_S


def _doc_module() -> str:
    """The Python block of the doc's KPI section (what a user copies)."""
    text = DOC.read_text()
    section = text.split("## Your own KPI", 1)[1].split("\n## ", 1)[0]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


@pytest.fixture
def user_kpi_module(tmp_path, monkeypatch):
    """The doc's module written outside the package and put on sys.path (spawn workers
    inherit the parent's sys.path); unregistered afterwards."""
    mod = "mykpis_docexample"
    (tmp_path / f"{mod}.py").write_text(_doc_module())
    monkeypatch.syspath_prepend(str(tmp_path))
    yield mod
    if "time_outside_band_s" in kpi.names():
        kpi.unregister_kpi("time_outside_band_s")
    sys.modules.pop(mod, None)


def test_user_kpi_gated_in_a_two_worker_sweep(user_kpi_module, tmp_path):
    assert "time_outside_band_s" not in kpi.names()      # not built in
    raw = {"name": "band", "kpi_modules": [user_kpi_module], "scenarios": ["straight_108m"],
           # a 14 s run: settled at ~7 s, then inside the band for >= 5 s
           "defaults": {"sim.duration_s": 14.0, "metrics.settle_min_s": 5.0},
           "grids": [{"name": "seed", "scenarios": ["straight_108m"],
                      "params": {"sim.seed": [2]}}],
           "gates": [
               {"name": "band_like_the_thesis", "metric": "time_outside_band_s",
                "max": THESIS_SETTLE_S + READ_S, "reason": "thesis 6.5 s + 1 s"},
               {"name": "faster_than_flight", "metric": "time_outside_band_s",
                "max": FASTEST_S, "reason": "(108 - 10) m at 35 m/s: cannot pass"}]}
    sweep = batch.sweep_from_dict(raw, file="band.toml")
    assert "time_outside_band_s" in batch.known_metrics()
    res = batch.run_sweep(sweep, out_dir=tmp_path / "out", workers=2, progress=False)
    t = res.table
    assert t["status"].tolist() == ["completed", "completed"]
    failed = sorted({(f.gate, f.run_id) for f in res.failures})
    assert failed == [("faster_than_flight", "0000-scenarios-straight_108m"),
                      ("faster_than_flight", "0001-seed-straight_108m")]
    for _, row in t.iterrows():
        v = row["time_outside_band_s"]
        # physics: at least the flight time across the band gap, at most the settle time
        # (after it |ye| stays inside) plus one 0.1 s telemetry sample
        assert FASTEST_S * 0.95 <= v <= row["settle_time_10m_s"] + 0.1
        assert v <= THESIS_SETTLE_S + READ_S
        m = json.loads((res.out_dir / row["run_dir"] / "metrics.json").read_text())
        assert m["time_outside_band_s"] == v            # metrics.json of the worker's run
    kpi.check_kpi(next(s for s in kpi.all_kpis() if "time_outside_band_s" in s.names))


def test_run_scenario_flies_a_kpi_module_given_on_its_command_line(user_kpi_module, tmp_path):
    # run-scenario had no way to a user KPI but an installed package: the value was missing
    # from metrics.json without a word
    import os
    import subprocess
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [sys.path[0]] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "harness.cli", "straight_108m", "--no-plots",
                        "--out", str(out), "--set", "sim.duration_s=14.0",
                        "--set", "metrics.settle_min_s=5.0",
                        "--kpi-module", user_kpi_module], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    m = json.loads((out / "metrics.json").read_text())
    # physics, as in the sweep above: at least the flight time across the band gap
    assert FASTEST_S * 0.95 <= m["time_outside_band_s"] <= m["settle_time_10m_s"] + 0.1
    r = subprocess.run([sys.executable, "-m", "harness.cli", "straight_108m", "--no-plots",
                        "--out", str(tmp_path / "bad"), "--kpi-module", "no_such_kpi_module"],
                       cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "--kpi-module: KPI module 'no_such_kpi_module': cannot import it" in r.stderr
    assert not (tmp_path / "bad").exists()


def test_a_kpi_module_that_does_not_import_names_the_field():
    with pytest.raises(ConfigError, match=r"band\.toml: field 'kpi_modules': expected "
                       r"importable modules .*'no_such_kpi_module'"):
        batch.sweep_from_dict({"name": "b", "kpi_modules": ["no_such_kpi_module"],
                               "scenarios": ["straight_108m"]}, file="band.toml")


def test_entry_point_group_loads_an_installed_kpi_module(user_kpi_module, tmp_path):
    # an installed distribution (a .dist-info on sys.path) declaring the entry point
    dist = tmp_path / "mykpis_docexample-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: mykpis-docexample\n"
                                   "Version: 1.0\n")
    (dist / "entry_points.txt").write_text(f"[{kpi.ENTRY_POINT_GROUP}]\n"
                                           f"band = {user_kpi_module}\n")
    import harness.kpi.registry as reg
    old = reg._ENTRY_POINTS_LOADED
    reg._ENTRY_POINTS_LOADED = False
    try:
        assert "time_outside_band_s" in kpi.names()
    finally:
        reg._ENTRY_POINTS_LOADED = old
