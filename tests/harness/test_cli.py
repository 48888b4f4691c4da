"""run-scenario: summary, files, plots, --list, exit codes; the notebook API."""
import json

from harness.api import load_run
from harness.cli import run_scenario_main


def test_run_writes_files_plots_and_summary(tmp_path, capsys):
    out = tmp_path / "run"
    rc = run_scenario_main(["straight_108m", "--out", str(out), "--seed", "4",
                            "--set", "sim.duration_s=12"])
    text = capsys.readouterr().out
    assert rc == 0
    assert "status    completed" in text and "settle to 10 m" in text and str(out) in text
    for f in ("telemetry.parquet", "run.json", "metrics.json", "ground_track.png",
              "errors.png", "phase_portrait.png", "roll.png"):
        assert (out / f).is_file() and (out / f).stat().st_size > 0, f
    meta = json.loads((out / "run.json").read_text())
    assert meta["seed"] == 4 and meta["scenario"]["sim"]["seed"] == 4
    run = load_run(out)
    assert run.metrics["status"] == "completed" and len(run.telemetry) == 12 * 50 + 1


def test_default_run_dirs_do_not_overwrite(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    for _ in range(2):
        assert run_scenario_main(["straight_108m", "--no-plots", "--set",
                                  "sim.duration_s=0.5"]) == 0
    dirs = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert len(dirs) == 2 and all(d.startswith("straight_108m-") for d in dirs)


def test_list_and_bad_input(capsys):
    assert run_scenario_main(["--list"]) == 0
    listed = capsys.readouterr().out
    assert "straight_500m" in listed and "6.4.1.2" in listed
    assert run_scenario_main(["straight_108m", "--set", "sim.nope=1"]) == 2
    assert "'sim.nope'" in capsys.readouterr().err
    assert run_scenario_main(["no_such_scenario"]) == 2


def test_terminated_exit_code(tmp_path, capsys):
    rc = run_scenario_main(["straight_108m", "--out", str(tmp_path / "r"), "--no-plots",
                            "--set", "limits.ye_max_m=50"])
    assert rc == 1 and "terminated: divergence" in capsys.readouterr().out


def test_terminal_progress_shows_time_rate_and_end_after_a_few_seconds():
    import io

    from harness.cli import TerminalProgress
    now = [0.0]
    out = io.StringIO()
    prog = TerminalProgress(stream=out, after_s=2.0, clock=lambda: now[0])
    now[0] = 1.0
    prog(20.0, 300.0)                 # a run that ends within 2 s shows nothing
    assert out.getvalue() == ""
    now[0] = 4.0
    prog(60.0, 300.0)                 # 60 s flown in 4 s: x15, 240 s left -> 16 s
    line = out.getvalue()
    assert line.startswith("\r") and "60.0 / 300 s" in line and "x 15.0" in line
    assert "ends in ~  16 s" in line
    prog.close()
    assert out.getvalue().endswith("\n")
    prog.close()                      # closing twice writes one newline
    assert out.getvalue().count("\n") == 1


def test_the_command_leaves_at_once_with_its_code_and_complete_files(tmp_path):
    """``run-scenario`` (harness.cli:main) leaves through os._exit after the run: its exit
    code, its printed summary and every file the run writes are there; bad input still
    exits 2 with one line."""
    import subprocess
    import sys

    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "harness.cli", "straight_108m", "--out", str(out),
           "--set", "sim.duration_s=4"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "status    completed" in done.stdout and done.stdout.rstrip().endswith(")")
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "completed" and meta["telemetry_sha256"]
    assert json.loads((out / "metrics.json").read_text())["status"] == "completed"
    assert {"ground_track.png", "errors.png", "roll.png"} <= {p.name for p in out.iterdir()}
    assert load_run(out).telemetry["t_s"].iloc[-1] == 4.0
    bad = subprocess.run([sys.executable, "-m", "harness.cli", "straight_108m", "--set",
                          "sim.nope=1"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert "Traceback" not in bad.stderr


def test_where_prints_the_shipped_folders_a_pip_install_copies_from():
    # docs/extending.md's worked examples copy the shipped aircraft and law from these (with a
    # pip install they are inside site-packages, which the docs could not name)
    import subprocess
    import sys
    from pathlib import Path

    def where(*a):
        r = subprocess.run([sys.executable, "-m", "harness.cli", "--where", *a],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stderr
        return r.stdout
    assert (Path(where("aircraft").strip()) / "yak54" / "yak54.xml").is_file()
    assert (Path(where("scenarios").strip()) / "straight_500m.toml").is_file()
    assert (Path(where("sweeps").strip()) / "ci.toml").is_file()
    assert (Path(where("examples").strip()) / "mylaw.py").is_file()
    listed = dict(line.split(None, 1) for line in where().splitlines())
    assert sorted(listed) == ["aircraft", "examples", "scenarios", "sweeps"]
    assert listed["examples"].strip() == where("examples").strip()
