"""An error names the scenario file and its field; when the value came from ``--set`` or a
sweep's override, the message says so. Before, it named only the file (for a shipped
scenario, the installed copy), where the value the user typed is not."""
from __future__ import annotations

import os
import subprocess
import sys

from harness.batch.executor import error_record
from harness.config.engine import overridden_fields, overridden_note


def test_the_fields_an_error_names_are_matched_to_the_override_keys():
    msg = "f.toml: field 'guidance.params': expected …"
    assert overridden_fields(msg, {"guidance.params.k": 1}) == ["guidance.params.k"]  # inside
    assert overridden_fields(msg, {"guidance": {}}) == ["guidance"]                     # above
    assert overridden_fields(msg, {"guidance.params": {}}) == ["guidance.params"]      # equal
    assert overridden_fields(msg, {"guidance.paramsX": 1, "sim.seed": 2}) == []         # others
    two = "f.toml: fields 'initial.tas_m_s', 'initial.gamma_deg': cannot be trimmed"
    assert overridden_fields(two, {"initial.gamma_deg": 3, "sim.seed": 1}) == ["initial.gamma_deg"]
    assert overridden_fields("no field named here", {"sim.seed": 1}) == []
    assert overridden_note(msg, None, "--set") == ""
    assert overridden_note(two, {"initial.tas_m_s": 1, "initial.gamma_deg": 3}, "the sweep") == (
        " (initial.tas_m_s, initial.gamma_deg were given by the sweep, not by the scenario file)")


def test_run_scenario_says_a_bad_value_was_given_by_set(tmp_path):
    r = subprocess.run([sys.executable, "-c", "from harness.commands import run_scenario; "
                        "run_scenario()", "straight_108m", "--set", "sim.duration_s=-1",
                        "--no-plots"], capture_output=True, text=True, cwd=tmp_path,
                       timeout=60, env=os.environ)
    assert r.returncode == 2
    (line,) = r.stderr.strip().splitlines()
    assert line.endswith("straight_108m.toml: field 'sim.duration_s': expected a duration in "
                         "(0, 1e+06] s, got -1.0 (sim.duration_s was given by --set, not by "
                         "the scenario file)")


def test_a_sweep_runs_error_record_says_the_sweep_set_the_field():
    exc = ValueError("/x/straight_108m.toml: field 'guidance.law': expected a law that …")
    rec = error_record(exc, 0.0, {"guidance.law": "m:f", "sim.duration_s": 3.0})
    assert rec["reason"].endswith("(guidance.law was given by the sweep, not by the scenario "
                                  "file)")
    assert "given by" not in error_record(exc, 0.0, {"sim.duration_s": 3.0})["reason"]
