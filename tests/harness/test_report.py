"""thesis-report: the comparison tables, the Markdown/HTML writer, publishing, the CLI.

The writer is tested on hand-made run records (no flying); one short real run checks the
whole path from the command line to report.md/report.html with its figures.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from harness.thesis import report as rp
from harness.thesis import targets as tt


def _record(label, scenario=None, status="completed", metrics=None, out_dir="/nonexistent",
            figures=()):
    return {"label": label, "scenario": scenario or label, "overrides": {}, "note": "",
            "out_dir": out_dir, "status": status, "reason": "" if status == "completed"
            else "divergence", "description": f"{label} description", "thesis_section": "x",
            "metrics": metrics or {}, "figures": list(figures), "wall_time_s": 1.0}


def test_compare_puts_every_target_beside_ours_with_its_verdict():
    t108 = {t.metric: t.thesis_value for t in tt.targets_for("straight_108m")}
    recs = [_record("straight_108m", metrics={"settle_time_10m_s": t108["settle_time_10m_s"],
                                              "max_abs_phi_ref_deg": 40.0}),
            _record("loiter_pattern", status="terminated")]
    rows = rp.compare(recs)
    by = {r.quantity.split(" ")[0]: r for r in rows["straight_108m"]}
    assert by["run"].verdict == "pass"
    assert by["settle_time_10m_s"].verdict == "pass"
    assert by["max_abs_phi_ref_deg"].verdict == "FAIL"            # 40 deg is out
    assert by["ye_at_max_phi_ref_m"].ours == "n/a" and by["ye_at_max_phi_ref_m"].verdict == "FAIL"
    assert rows["loiter_pattern"][0].verdict == "FAIL"            # the run did not complete
    # one row per target plus the status row
    assert len(rows["straight_108m"]) == len(tt.targets_for("straight_108m")) + 1


def test_variants_are_not_compared_with_their_scenarios_targets():
    rec = _record("sim_vs_flight_straight_cy0_0", scenario="sim_vs_flight_straight")
    assert [r.quantity for r in rp.compare([rec])[rec["label"]]] == ["run status"]


def test_ordering_rows_follow_the_claims():
    m = lambda v: {"steady_ye_max_m": v}
    recs = [_record("circle_800m_6_34", metrics=m(200.0)), _record("circle_800m_park",
            metrics=m(2.0)), _record("circle_800m_6_35", metrics=m(15.0))]
    rows = {r.quantity: r.verdict for r in rp.compare_orderings(recs)}
    assert rows["800 m: (6.35) < (6.34)"] == "pass"
    assert rows["800 m: Park < (6.34)"] == "pass"
    assert rows["800 m: (6.35) < Park"].startswith("differs")
    recs[2]["metrics"] = m(1.0)          # if (6.35) beat Park, the listed difference is stale
    rows = {r.quantity: r.verdict for r in rp.compare_orderings(recs)}
    assert rows["800 m: (6.35) < Park"].startswith("FAIL")


def test_write_report_md_html_and_figure_links(tmp_path):
    run_dir = tmp_path / "runs" / "straight_500m"
    run_dir.mkdir(parents=True)
    (run_dir / "errors.png").write_bytes(b"\x89PNG fake")
    recs = [_record("straight_500m", metrics={"settle_time_10m_s": 19.2}, out_dir=str(run_dir),
                    figures=["errors.png"])]
    md, html = rp.write_report(recs, tmp_path / "rep", wall_time_s=12.0)
    text = md.read_text()
    assert "## Summary" in text and "## straight_500m (section x)" in text
    assert "settle_time_10m_s" in text and "19.2 s" in text and "19.0 s" in text
    assert "(figures/straight_500m__errors.png)" in text
    assert (tmp_path / "rep" / "figures" / "straight_500m__errors.png").is_file()
    h = html.read_text()
    assert h.startswith("<!DOCTYPE html>") and "<table>" in h and 'class="pass"' in h
    assert 'src="figures/straight_500m__errors.png"' in h
    summary = json.loads((tmp_path / "rep" / "summary.json").read_text())
    assert summary["runs"][0]["label"] == "straight_500m"
    # the run is outside the report's folder: no path of this machine's recorded for it
    # (the published report listed /tmp/tr/runs/... for every run)
    assert summary["runs"][0]["out_dir"] is None
    inside = tmp_path / "rep2" / "runs" / "straight_500m"
    inside.mkdir(parents=True)
    (inside / "errors.png").write_bytes(b"\x89PNG fake")
    rp.write_report([dict(recs[0], out_dir=str(inside))], tmp_path / "rep2")
    rec = json.loads((tmp_path / "rep2" / "summary.json").read_text())["runs"][0]
    assert rec["out_dir"] == "runs/straight_500m"             # relative to the report
    assert rp.publish(tmp_path / "rep2", tmp_path / "pub") == 0
    assert (tmp_path / "pub" / "figures" / "straight_500m__errors.png").is_file()
    assert json.loads((tmp_path / "pub" / "summary.json").read_text())["runs"][0][
        "out_dir"] is None


def test_programme_only_rejects_unknown_names():
    with pytest.raises(ValueError, match="no run named"):
        rp.programme(["no_such_run"])
    assert [r.label for r in rp.programme(["straight_108m"])] == ["straight_108m"]


def test_cli_flies_and_writes_the_report(tmp_path, capsys):
    """One real, short run end to end: CLI -> worker process -> run dir -> report + figures,
    then --publish copies the report and the small figure set without the telemetry."""
    out, pub = tmp_path / "out", tmp_path / "pub"
    code = rp.main(["--out", str(out), "--workers", "1", "--only", "straight_108m",
                    "--publish", str(pub)])
    assert code == 0, capsys.readouterr().out
    assert (out / "runs" / "straight_108m" / "telemetry.parquet").is_file()
    text = (out / "report.md").read_text()
    assert "straight_108m" in text and "| run status | completed | completed |" in text
    assert json.loads((out / "summary.json").read_text())["totals"]["FAIL"] == 0
    assert (out / "figures" / "straight_108m__roll.png").is_file()
    assert (pub / "report.md").is_file() and (pub / "report.html").is_file()
    pub_figs = {p.name for p in (pub / "figures").iterdir()}
    assert pub_figs == {f"straight_108m__{f}" for f in ("ground_track.png", "errors.png")}
    assert not list(pub.rglob("*.parquet"))


def test_cli_bad_input_is_exit_2(capsys):
    assert rp.main(["--workers", "0"]) == 2
    assert rp.main(["--only", "nope"]) == 2
    assert "no run named" in capsys.readouterr().err


def test_ctrl_c_stops_the_report_in_one_line_and_its_folder_stays_reusable(tmp_path):
    """Ctrl-C while the programme flies (pressed twice): exit 130, one line naming what was
    flown, no traceback (it used to end in one, exit 1), and a manifest listing the run
    folders written, so that the next thesis-report into the folder replaces them instead
    of refusing a folder it cannot tell from someone else's."""
    import signal
    import subprocess
    import sys
    import time
    out = tmp_path / "tr"
    p = subprocess.Popen([sys.executable, "-m", "harness.thesis.report", "--out", str(out),
                          "--workers", "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 120:           # once two runs have their folders
        if (out / "runs").is_dir() and len(list((out / "runs").iterdir())) >= 2:
            break
        time.sleep(0.1)
    p.send_signal(signal.SIGINT)
    time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    stdout, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "stopped by SIGINT: " in err and "no report written" in err
    listed = json.loads((out / rp.MANIFEST).read_text())["files"]      # file -> sha256
    written = sorted(f"runs/{d.name}" for d in (out / "runs").iterdir())
    assert all(e.startswith("runs/") for e in listed)
    assert sorted({"/".join(e.split("/")[:2]) for e in listed}) == written
    again = subprocess.run([sys.executable, "-m", "harness.thesis.report", "--out", str(out),
                            "--only", "straight_108m"], capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert sorted(d.name for d in (out / "runs").iterdir()) == ["straight_108m"]


def test_no_target_text_keeps_an_unformatted_placeholder():
    """Every text of every target (source, reason, difference) is finished prose: a
    '{name}' or '{name:.1f}' left in one is an f-string prefix forgotten on one of its lines
    (the ze_recovery_s reason printed '{_T_SURF_80:.1f}' into the published report)."""
    import dataclasses
    import re
    placeholder = re.compile(r"\{[A-Za-z_][A-Za-z0-9_.]*(![rsa])?(:[^{}]*)?\}")
    found = []
    for t in tt.ALL_TARGETS:
        for f in dataclasses.fields(t):
            v = getattr(t, f.name)
            if isinstance(v, str) and placeholder.search(v):
                found.append((t.scenario, t.metric, f.name, placeholder.search(v).group()))
    assert not found, found


def test_the_publish_folder_check_leaves_nothing_it_made(tmp_path):
    from harness.thesis.report import ReportFolderError, _check_can_make
    _check_can_make(tmp_path / "a" / "b" / "c", "--publish")
    assert list(tmp_path.iterdir()) == []             # made to check, and removed again
    (tmp_path / "kept").mkdir()
    _check_can_make(tmp_path / "kept" / "new", "--publish")
    assert [p.name for p in tmp_path.iterdir()] == ["kept"]
    assert list((tmp_path / "kept").iterdir()) == []
    (tmp_path / "f").write_text("x")
    with pytest.raises(ReportFolderError, match="expected a folder that can be created"):
        _check_can_make(tmp_path / "f" / "sub", "--publish")
