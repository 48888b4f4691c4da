"""notebooks/analysis.ipynb executes headless (nbclient, a real ipykernel) against runs made here.

The committed notebook must have its outputs cleared, so a stale figure cannot pass for a
fresh one.
"""
from __future__ import annotations

import math
import os
import time
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from harness.api import run_scenario
from harness.batch import run_sweep, sweep_from_dict

NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "analysis.ipynb"
#: Per-cell limit, s: the notebook only loads and plots here (runs are made by the test).
CELL_TIMEOUT_S = 120
#: Short runs: enough simulated time for the 108 m case to reach and hold the 10 m band.
DURATION_S = 15.0


def _execute(tmp_path, monkeypatch, env: dict) -> tuple[str, str]:
    """Execute the notebook with ``env`` (None: unset) and no error in any cell; returns
    the text of its streams and the HTML of its results."""
    for k, v in env.items():
        if v is None:
            monkeypatch.delenv(k, raising=False)
        else:
            monkeypatch.setenv(k, v)
    monkeypatch.delenv("MPLBACKEND", raising=False)
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(nb, timeout=CELL_TIMEOUT_S, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    outs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    errors = [o for o in outs if o.output_type == "error"]
    assert not errors, errors[0].get("evalue")
    text = "".join(o.get("text", "") for o in outs if o.output_type == "stream")
    html = "".join(o.data.get("text/html", "") for o in outs
                   if o.output_type == "execute_result")
    return text, html


def test_committed_notebook_has_no_outputs():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    for i, c in enumerate(nb.cells):
        if c.cell_type == "code":
            assert not c.get("outputs") and c.get("execution_count") is None, f"cell {i}"


def test_notebook_executes_against_runs_made_here(tmp_path, monkeypatch):
    t0 = time.perf_counter()
    ov = {"sim.duration_s": DURATION_S}
    smc = run_scenario("straight_108m", out_dir=tmp_path / "smc", plots=False, overrides=ov)
    park = run_scenario("straight_108m", out_dir=tmp_path / "park", plots=False, overrides={
        **ov, "guidance.law": "park_l1", "guidance.params": {},
        "initial.chie_on_sliding_surface": False,
        "initial.chie_deg": -math.degrees(0.9 * math.atan(0.012 * 108.0))})
    assert smc.status == park.status == "completed"
    small = sweep_from_dict({
        "name": "nbtest", "defaults": {"sim.duration_s": DURATION_S},
        "grids": [{"name": "ye", "scenarios": ["straight_108m"],
                   "params": {"initial.ye_m": [108.0, -108.0]}}],
        "gates": [{"name": "band", "metric": "steady_ye_max_m", "max": 10.0,
                   "reason": "thesis 10 m band"},
                  # cannot pass: 98 m to close at ~35 m/s takes 2.8 s (the notebook said
                  # "0 gate failure(s)" for a sweep whose probabilistic gates all failed)
                  {"name": "p_fast", "metric": "settle_time_10m_s", "max": 1.0,
                   "probability": 0.5, "confidence": 0.9, "reason": "cannot pass"}]},
        file="nbtest")
    sw = run_sweep(small, out_dir=tmp_path / "sweep", workers=1, progress=False)
    assert not sw.passed
    monkeypatch.setenv("NB_RUN_DIR", str(smc.out_dir))
    monkeypatch.setenv("NB_SWEEP_DIR", str(sw.out_dir))
    monkeypatch.setenv("NB_COMPARE_DIRS", os.pathsep.join([str(smc.out_dir),
                                                           str(park.out_dir)]))
    monkeypatch.setenv("NB_WORK_DIR", str(tmp_path / "nb"))
    monkeypatch.delenv("MPLBACKEND", raising=False)   # the kernel's inline backend shows figures
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(nb, timeout=CELL_TIMEOUT_S, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    outs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outs if o.output_type == "error"]
    text = "".join(o.get("text", "") for o in outs if o.output_type == "stream")
    assert f"run: {smc.out_dir}" in text                    # it used our runs, made none
    assert not (tmp_path / "nb").exists()
    assert "2 runs;" in text
    assert "sweep FAILED" in text and "FAIL p_fast: P(settle_time_10m_s <= 1" in text
    assert "2 of 2 runs completed; the boxes are of those" in text
    images = [o for o in outs if o.output_type == "display_data" and "image/png" in o.data]
    assert len(images) >= 6                                  # errors, phase, roll, KPIs, scatter, compare
    html = "".join(o.data.get("text/html", "") for o in outs
                   if o.output_type == "execute_result")
    assert "park_l1" in html and "smc_lateral" in html      # the two laws side by side
    print(f"notebook test: {time.perf_counter() - t0:.1f} s")


def test_notebook_on_a_run_that_never_engaged_leaves_no_temp_folder(tmp_path, monkeypatch):
    # a run with guidance off has no engaged row (the phase-portrait cell raised IndexError);
    # the comparison is left unset, so the notebook flies it into its own temporary folder,
    # which must be gone once the kernel has stopped (analysis-nb-* folders were left behind)
    ne = run_scenario("straight_108m", out_dir=tmp_path / "ne", plots=False,
                      overrides={"sim.duration_s": 4.0, "guidance.enabled": False})
    assert ne.status == "completed" and not ne.load().telemetry["guidance_engaged"].any()
    small = sweep_from_dict({
        "name": "nbtest", "defaults": {"sim.duration_s": 4.0},
        "grids": [{"name": "ye", "scenarios": ["straight_108m"],
                   "params": {"initial.ye_m": [108.0]}}]}, file="nbtest")
    sw = run_sweep(small, out_dir=tmp_path / "sweep", workers=1, progress=False)
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    text, _ = _execute(tmp_path, monkeypatch, {
        "TMPDIR": str(tmp),                               # the kernel's tempfile.gettempdir()
        "NB_RUN_DIR": str(ne.out_dir), "NB_SWEEP_DIR": str(sw.out_dir),
        "NB_COMPARE_DIRS": None, "NB_WORK_DIR": None})
    assert "guidance never engaged" in text
    assert str(tmp / "analysis-nb-") in text                # the comparison was flown there
    assert not list(tmp.glob("analysis-nb-*"))              # and removed with the kernel


def test_notebook_on_a_killed_run_and_two_runs_of_one_law(tmp_path, monkeypatch):
    # a run killed mid-flight (journal only, run.json 'running' for a gone process, no
    # metrics.json): the run cells raised KeyError 'settle_threshold_m'; and two seeds of one
    # law compared: the table keyed by law kept one column for both
    import json
    import signal
    import subprocess
    import sys
    killed = tmp_path / "killed"
    p = subprocess.Popen([sys.executable, "-m", "harness.cli", "straight_108m", "--no-plots",
                          "--out", str(killed), "--set", "sim.duration_s=3000"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 60:        # two journal batches: 10 s of flight
        try:
            beat = json.loads((killed / "run.json").read_text()).get("heartbeat") or {}
        except (OSError, ValueError):
            beat = {}
        if beat.get("sim_time_s", 0.0) >= 10.0:
            break
        time.sleep(0.05)
    p.send_signal(signal.SIGKILL)
    p.wait(timeout=60)
    seeds = [run_scenario("straight_108m", out_dir=tmp_path / f"seed{s}", plots=False, seed=s,
                          overrides={"sim.duration_s": 4.0}) for s in (1, 2)]
    small = sweep_from_dict({
        "name": "nbtest", "defaults": {"sim.duration_s": 4.0},
        "grids": [{"name": "ye", "scenarios": ["straight_108m"],
                   "params": {"initial.ye_m": [108.0]}}]}, file="nbtest")
    sw = run_sweep(small, out_dir=tmp_path / "sweep", workers=1, progress=False)
    text, html = _execute(tmp_path, monkeypatch, {
        "NB_RUN_DIR": str(killed), "NB_SWEEP_DIR": str(sw.out_dir),
        "NB_COMPARE_DIRS": os.pathsep.join(str(r.out_dir) for r in seeds),
        "NB_WORK_DIR": str(tmp_path / "nb")})
    assert "status cut - cut at t = " in text
    assert "sweep PASSED" in text                           # a sweep without gates
    assert "smc_lateral (seed1)" in html and "smc_lateral (seed2)" in html
    assert not (tmp_path / "nb").exists()                   # it flew nothing of its own
