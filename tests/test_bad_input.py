"""Bad input and faults, as a user meets them on the command line.

Each case runs a real command in a subprocess and checks what a user sees: the exit code
(0 completed, 1 terminated flight, 2 bad input, 130 interrupted), one line of error on stderr
that names the file, the field or the path, no Python traceback, and that a run written
earlier in the same folder is still there, byte for byte, and readable.
"""
from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

#: A short flight: long enough to write every file, short enough for a test.
SHORT = ["--set", "sim.duration_s=2", "--no-plots"]


def _cli(*args: str, cwd: Path, timeout: float = 120.0) -> subprocess.CompletedProcess:
    """Run ``python -m <module> args`` as a user would run the console script."""
    return subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})


def _digest(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def earlier(tmp_path_factory) -> tuple[Path, dict[str, str]]:
    """A completed run in the working folder, written before any bad command."""
    work = tmp_path_factory.mktemp("work")
    r = _cli("-m", "harness.cli", "straight_108m", "--out", "runs/earlier", *SHORT, cwd=work)
    assert r.returncode == 0, r.stderr
    return work, _digest(work / "runs" / "earlier")


def _bad_utf8(work: Path) -> list[str]:
    p = work / "garbage.toml"
    p.write_bytes(b"\xff\xfe\x00 not a scenario")
    return [str(p)]


def _bad_aircraft(work: Path) -> Path:
    """An aircraft folder whose model file is not XML."""
    d = work / "bad54"
    (d / "Engines").mkdir(parents=True, exist_ok=True)
    (d / "Systems").mkdir(exist_ok=True)
    (d / "bad54.xml").write_text("garbage <<\n")
    return d


def _plain(work: Path, name: str, text: str) -> Path:
    p = work / name
    p.write_text(text)
    return p


def _setting(case_id: str, *settings: str, needles: list[str]):
    """A case of straight_108m with ``--set`` for each setting, exit 2."""
    argv = ["straight_108m"] + [x for kv in settings for x in ("--set", kv)]
    return case_id, lambda w: argv, 2, needles


#: (id, argv builder, exit code, strings the one-line message must contain)
CASES = [
    ("unknown key", lambda w: ["straight_108m", "--set", "sim.sede=3"], 2, ["sim.sede"]),
    ("override not TOML", lambda w: ["straight_108m", "--set", "k=[1,"], 2, ["k=[1,"]),
    ("law parameter out of range", lambda w: ["straight_108m", "--set", "guidance.params.c1=1.5"],
     2, ["straight_108m.toml", "field 'guidance.params.c1'", "got 1.5"]),
    ("unknown law parameter", lambda w: ["straight_108m", "--set", "guidance.params.c9=1"], 2,
     ["field 'guidance.params.c9'", "known parameter"]),
    ("non-UTF-8 file", _bad_utf8, 2, ["garbage.toml", "UTF-8"]),
    ("missing file", lambda w: [str(w / "nope.toml")], 2, ["nope.toml"]),
    ("deg value echoed in deg", lambda w: ["straight_108m", "--set", "mission.origin_lat_deg=91"],
     2, ["mission.origin_lat_deg", "91"]),
    ("deg range shown in deg", lambda w: ["straight_108m", "--set", "initial.gamma_deg=60"], 2,
     ["initial.gamma_deg", "[-15, 15] deg", "60 deg"]),
    ("airspeed outside the trim range", lambda w: ["straight_108m", "--set",
                                                  "initial.tas_m_s=60"], 2,
     ["initial.tas_m_s", "[20.0, 45.0]"]),
    ("guidance delay past the end", lambda w: ["straight_108m", "--set",
                                              "sim.guidance_delay_s=100", "--set",
                                              "sim.duration_s=10"], 2,
     ["sim.guidance_delay_s", "guidance.enabled"]),
    ("theta_ref limit out of range", lambda w: ["straight_108m", "--set",
                                               "autopilot.loops.theta_ref_min_deg=-100"], 2,
     ["autopilot.loops.theta_ref_min_deg", "-100 deg"]),
    ("start below the ground", lambda w: ["straight_108m", "--set", "initial.alt_msl_m=300"], 2,
     ["initial.alt_msl_m", "terrain"]),
    ("waypoint below the ground", lambda w: ["straight_108m", "--set",
                                            "mission.waypoints.1.alt_msl_m=10"], 2,
     ["mission.waypoints.1.alt_msl_m"]),
    ("trim infeasible names the fields", lambda w: ["straight_108m", "--set",
                                                   "disturbances.wind_e_m_s=30", "--set",
                                                   "disturbances.wind_n_m_s=0"], 2,
     ["disturbances.wind_e_m_s"]),
    # an overflowing duration was a traceback (OverflowError), 1e17 s a run without end
    _setting("duration beyond the limit", "sim.duration_s=1e308",
             needles=["sim.duration_s", "(0, 1e+06] s", "1e+308"]),
    # a 1e-9 Hz sensor made the scheduler list a 2e11-tick cycle: the command never returned
    _setting("rate too slow to schedule", "sensors.gps.rate_hz=1e-9",
             needles=["sensors.gps.rate_hz", "1e-09 Hz"]),
    # a waypoint above the trimmed altitudes was blamed on initial.* (the trim failed)
    _setting("waypoint above the ceiling", "mission.waypoints.1.alt_msl_m=1e6",
             needles=["mission.waypoints.1.alt_msl_m", "at most 10000 m MSL", "1e+06"]),
    # a cross-wind faster than the airspeed named no file or field (straight_108m starts on
    # its sliding surface, course -47 deg: this 49 m/s wind is all across it; the trim's own
    # limit, 0.8 x airspeed, is never reached)
    _setting("cross-wind faster than the airspeed", "disturbances.wind_n_m_s=35.9",
             "disturbances.wind_e_m_s=33.5",
             needles=["straight_108m.toml", "disturbances.wind_n_m_s", "initial.tas_m_s",
                      "cross-wind"]),
    _setting("wind beyond the range", "disturbances.wind_e_m_s=1e300",
             needles=["disturbances.wind_e_m_s", "[-50.0, 50.0]"]),
    # a lift factor that makes trim impossible was blamed on initial.* and the wind only
    _setting("untrimmable airframe fault", "faults.aero_factors.CL=0",
             needles=["'faults.aero_factors'", "trimmed"]),
    # accepted, and silently replaced by guidance.phi_ref_limit_deg
    _setting("autopilot roll limit", "autopilot.loops.phi_ref_max_deg=30",
             needles=["autopilot.loops.phi_ref_max_deg", "guidance.phi_ref_limit_deg"]),
    # the law error said the file, the field and the list of laws twice over
    _setting("unknown law", "guidance.law=nonexistent",
             needles=["straight_108m.toml: field 'guidance.law': unknown guidance law "
                      "'nonexistent'"]),
    # an override's chie_rad beside the file's chie_on_sliding_surface named only chie_deg
    _setting("course error given twice", "initial.chie_rad=0.1",
             needles=["'initial.chie_rad'", "chie_on_sliding_surface = true"]),
    # these reached the path manager as a latitude of 1e294 deg, named as such
    _setting("ground-speed scale beyond the range", "sensors.groundspeed_scale=1e300",
             needles=["field 'sensors.groundspeed_scale'", "[0.5, 2]"]),
    _setting("GPS noise beyond the range", "sensors.gps.horizontal_noise_std_m=1e300",
             needles=["field 'sensors.gps.horizontal_noise_std_m'", "<= 10000"]),
    # accepted: the run completed with garbage sensors
    _setting("AHRS noise of 1e300 rad", "sensors.ahrs.attitude_noise_std_rad=1e300",
             needles=["field 'sensors.ahrs.attitude_noise_std_rad'", "at most 3.14159"]),
    _setting("altimeter latency of 1e9 s", "sensors.altimeter.latency_s=1e9",
             needles=["field 'sensors.altimeter.latency_s'", "at most 10"]),
    # a sensor's own check that names its field was reported at the sensor's table
    _setting("outage window backwards", "sensors.gps.outages_s=[[130.0, 100.0]]",
             needles=["field 'sensors.gps.outages_s'", "start_s < end_s"]),
    _setting("start far off the mission", "initial.along_track_m=1e300",
             needles=["initial.along_track_m", "1e+300"]),
    _setting("turn radius of a tenth of a millimetre", "mission.turn_radius_m=0.0001",
             needles=["mission.turn_radius_m", "[1, 100000] m"]),
    # the load-factor bounds were one check reported at autopilot.loops.nz: now each its own
    _setting("load-factor floor above 1 g", "autopilot.loops.nz.nz_min_g=2",
             needles=["field 'autopilot.loops.nz.nz_min_g'", "[-1, 1) g", "2.0"]),
    _setting("load-factor ceiling above 4 g", "autopilot.loops.nz.nz_max_g=5",
             needles=["field 'autopilot.loops.nz.nz_max_g'", "(1, 4] g", "5.0"]),
    # a surface command limit of 1e9 deg was accepted (it limits nothing)
    _setting("aileron limit past 90 deg", "autopilot.loops.aileron_limit_deg=1e9",
             needles=["autopilot.loops.aileron_limit_deg", "(0, 90] deg"]),
    # an aircraft folder whose model JSBSim cannot parse was a traceback from JSBSim
    ("aircraft model JSBSim cannot load", lambda w: [
        "straight_108m", "--set", f"aircraft.path='{_bad_aircraft(w)}'"], 2,
     ["field 'aircraft.path'", "bad54.xml", "XML parse error"]),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_exit_2_and_loses_nothing(case, earlier):
    work, before = earlier
    _, argv, code, needles = case
    r = _cli("-m", "harness.cli", *argv(work), cwd=work)
    _check_one_line(r, code, needles)
    assert _digest(work / "runs" / "earlier") == before         # nothing earlier touched
    from harness.api import load_run
    assert len(load_run(work / "runs" / "earlier").telemetry) > 0


def test_vertical_wind_is_a_disturbance_after_trim(tmp_path):
    # documented in the schema and now accepted: the trim is done in the horizontal wind,
    # the 1 m/s sink starts at t = 0 and the aircraft, trimmed level, starts sinking
    r = _cli("-m", "harness.cli", "straight_108m", "--out", "run", "--set",
             "disturbances.wind_d_m_s=1.0", "--set", "guidance.enabled=false", *SHORT,
             cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    from harness.api import load_run
    df = load_run(tmp_path / "run").telemetry
    # row 0 is the trimmed state (JSBSim's total wind is updated by the first step)
    assert abs(df["wind_d_m_s"].iloc[0]) < 1e-9
    assert np.allclose(df["wind_d_m_s"].iloc[1:], 1.0, rtol=0.0, atol=1e-9)   # ft/s round trip
    # the air sinks at 1 m/s and carries the aircraft with it before the altitude loop acts
    assert df["alt_m"].iloc[10] < df["alt_m"].iloc[0]


# ---------------------------------------------------------------------------------------
# Paths and disks that cannot be written, and smc-design's options. Each builder returns the
# command (after ``python``) and the strings its one line must contain.

def _mount(target: Path, *opts: str) -> bool:
    target.mkdir(parents=True, exist_ok=True)
    try:
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", ",".join(opts), "tmpfs", str(target)],
                           capture_output=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return False
    return r.returncode == 0


@pytest.fixture(scope="module")
def mounts(tmp_path_factory):
    """A read-only folder and a 200 kB disk: tmpfs mounts (root only; skipped otherwise,
    because a root process writes into a chmod'ed read-only folder anyway)."""
    base = tmp_path_factory.mktemp("mnt")
    ro, full = base / "ro", base / "full"
    if os.geteuid() != 0 or not _mount(ro, "size=1m"):
        pytest.skip("needs root and tmpfs mounts (a chmod'ed folder is writable for root)")
    made = [ro]
    try:
        subprocess.run(["mount", "-o", "remount,ro", str(ro)], check=True, timeout=30)
        if not _mount(full, "size=200k"):
            pytest.skip("cannot mount a small tmpfs")
        made.append(full)
        yield {"ro": ro, "full": full}
    finally:
        for m in made:
            subprocess.run(["umount", str(m)], timeout=30)


def _out_is_a_file(w):
    (w / "afile").write_text("x")
    return ["-m", "harness.cli", "straight_108m", "--out", "afile", *SHORT], \
        ["--out afile", "afile is a file"]


def _out_under_a_file(w):
    (w / "afile").write_text("x")
    return ["-m", "harness.cli", "straight_108m", "--out", "afile/run", *SHORT], \
        ["--out afile/run", "afile is a file"]


def _out_name_too_long(w):
    name = "r" * 300
    return ["-m", "harness.cli", "straight_108m", "--out", name, *SHORT], \
        [f"--out {name}", "File name too long"]


def _smc(*opts):
    return lambda w: (["-m", "guidance.design.cli", *opts], [opts[1], opts[2]])


def _plot_under_a_file(w):
    (w / "afile").write_text("x")
    return ["-m", "guidance.design.cli", "tables", "--plot", "afile/figs"], \
        ["--plot afile/figs"]


def _validate_out_is_a_file(w):
    (w / "afile").write_text("x")
    return ["-m", "harness.jsbsim.validation.cli", "--out", "afile"], ["--out afile"]


def _validate_bad_aircraft(w):
    d = _bad_aircraft(w)
    return ["-m", "harness.jsbsim.validation.cli", "--no-figures", "--aircraft", str(d)], \
        [f"--aircraft {d}", "XML parse error"]


def _sweep_out_is_a_file(w):
    (w / "afile").write_text("x")
    sweep = _plain(w, "tiny_sweep.toml", TINY_SWEEP)
    return ["-m", "harness.batch", str(sweep), "--out", "afile", "--no-progress"], \
        ["--out afile", "Not a directory"]


def _scheduler(address: str, needle: str):
    def build(w):
        sweep = _plain(w, "tiny_sweep.toml", TINY_SWEEP)
        return ["-m", "harness.batch", str(sweep), "--scheduler", address,
                "--no-progress"], [f"--scheduler {address!r}", "HOST:PORT", needle]
    return build


#: A sweep of two 2 s runs (for the sweep's own bad inputs).
TINY_SWEEP = """name = "tiny"
[defaults]
"sim.duration_s" = 2.0
[[grids]]
name = "g"
scenarios = ["straight_108m"]
[grids.params]
"initial.ye_m" = [108.0, -108.0]
"""

def _sweep_wind_speed_alone(w):
    sweep = _plain(w, "wind_sweep.toml", TINY_SWEEP.replace(
        "[grids.params]", '[grids.set]\n"wind.speed_m_s" = 5.0\n[grids.params]'))
    return ["-m", "harness.batch", str(sweep), "--out", "wind_out", "--no-progress"], \
        ["wind_sweep.toml", "grid 'g'", "wind.from_deg"]


PATH_CASES = [
    ("yak54-validate --out is a file", _validate_out_is_a_file),
    ("run-sweep wind speed without direction", _sweep_wind_speed_alone),
    ("smc-design --y0 1e300", lambda w: (["-m", "guidance.design.cli", "lateral", "--y0",
                                          "1e300"], ["--y0 1e+300", "<= 100000 m"])),
    ("yak54-validate --aircraft JSBSim cannot load", _validate_bad_aircraft),
    ("run-sweep --out is a file", _sweep_out_is_a_file),
    ("run-sweep --scheduler without a port", _scheduler("not-an-address", "missing port")),
    ("run-sweep --scheduler port not a number", _scheduler("tcp://127.0.0.1:abc", "abc")),
    ("run-sweep --scheduler unknown scheme", _scheduler("foo://bar:1", "'foo'")),
    ("run-sweep --scheduler port out of range", _scheduler("tcp://h:99999", "1-65535")),
    ("--out is a file", _out_is_a_file),
    ("--out under a file", _out_under_a_file),
    ("--out name too long", _out_name_too_long),
    ("smc-design --y0 0", _smc("lateral", "--y0", "0")),
    ("smc-design --y0 nan", _smc("lateral", "--y0", "nan")),
    ("smc-design --v -35", _smc("lateral", "--v", "-35")),
    ("smc-design --v-bound 0", _smc("gains", "--v-bound", "0")),
    ("smc-design --plot under a file", _plot_under_a_file),
    # accepted before: a speed error past the slowest airspeed; a file said 'File exists'
    ("smc-design --v-err past --v-min", lambda w: (
        ["-m", "guidance.design.cli", "gains", "--v-err", "100"],
        ["--v-err 100", "below --v-min 30"])),
    ("smc-design --plot a file", lambda w: (
        ["-m", "guidance.design.cli", "lateral", "--plot", str(_a_file(w))],
        ["--plot", "expected a folder for the figures, got a file"])),
    ("smc-design longitudinal with no admissible pair", lambda w: (
        ["-m", "guidance.design.cli", "longitudinal", "--n-max", "1"],
        ["no (c3, c4) pair on the grid keeps the load factor within n_max = 1.0"])),
]


def _check_one_line(r: subprocess.CompletedProcess, code: int, needles) -> str:
    err = r.stderr.strip()
    assert r.returncode == code, (r.returncode, err)
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout
    assert len(err.splitlines()) == 1, err
    for n in needles:
        assert n in err, (n, err)
    return err


def _earlier_unchanged(work: Path, before: dict[str, str]) -> None:
    assert _digest(work / "runs" / "earlier") == before
    from harness.api import load_run
    assert len(load_run(work / "runs" / "earlier").telemetry) > 0


@pytest.mark.parametrize("case", PATH_CASES, ids=[c[0] for c in PATH_CASES])
def test_path_errors_are_one_line_exit_2(case, earlier):
    work, before = earlier
    argv, needles = case[1](work)
    r = _cli(*argv, cwd=work)
    _check_one_line(r, 2, needles)
    assert not (work / "afile").is_dir()
    _earlier_unchanged(work, before)
    (work / "afile").unlink(missing_ok=True)


def test_out_read_only_is_one_line_exit_2(earlier, mounts):
    work, before = earlier
    out = mounts["ro"] / "run"
    r = _cli("-m", "harness.cli", "straight_108m", "--out", str(out), *SHORT, cwd=work)
    _check_one_line(r, 2, [f"--out {out}", "Read-only file system"])
    _earlier_unchanged(work, before)


@pytest.mark.parametrize("module,args", [
    ("harness.thesis.report", ["--only", "straight_108m"]),
    ("harness.jsbsim.validation.cli", []),
], ids=["thesis-report", "yak54-validate"])
def test_report_out_read_only_is_one_line_exit_2(module, args, earlier, mounts):
    # a folder that cannot be made was a PermissionError / OSError traceback, and
    # yak54-validate only said so after running every check
    work, before = earlier
    out = mounts["ro"] / "report"
    r = _cli("-m", module, *args, "--out", str(out), cwd=work)
    _check_one_line(r, 2, [f"--out {out}", "Read-only file system"])
    _earlier_unchanged(work, before)


def test_smc_design_plot_to_read_only_folder(earlier, mounts):
    work, before = earlier
    r = _cli("-m", "guidance.design.cli", "tables", "--plot", str(mounts["ro"]), cwd=work)
    _check_one_line(r, 2, [f"--plot {mounts['ro']}", "Read-only file system"])
    _earlier_unchanged(work, before)


def test_disk_full_is_one_line_and_run_json_says_error(earlier, mounts):
    # 200 kB fill up in about 10 s of telemetry: the run stops with a full disk, run.json says
    # 'error' (not 'running'), no temporary file is left, and what was written reads back
    work, before = earlier
    out = mounts["full"] / "run"
    r = _cli("-m", "harness.cli", "straight_108m", "--out", str(out), "--set",
             "sim.duration_s=120", "--no-plots", cwd=work)
    _check_one_line(r, 2, [str(out), "No space left on device"])
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "error" and "No space left on device" in meta["reason"]
    assert not list(out.glob("*.tmp"))
    from harness.api import load_run
    run = load_run(out)
    assert run.cut and run.status == "error" and len(run.telemetry) >= 250   # >= 5 s kept
    assert np.all(np.diff(run.telemetry["t_s"]) > 0)
    _earlier_unchanged(work, before)


def test_a_flipped_byte_in_telemetry_is_detected(earlier, tmp_path):
    # 29 of 30 single-byte flips inside data pages read back without error before the
    # checksum; now each names the file, and verify=False still reads it
    import shutil
    from harness.api import TelemetryChecksumError, load_run
    work, before = earlier
    src = work / "runs" / "earlier"
    good = load_run(src).telemetry
    data = (src / "telemetry.parquet").read_bytes()
    footer = int.from_bytes(data[-8:-4], "little")
    positions = np.linspace(4, len(data) - footer - 9, 30).astype(int)   # the pages, not the footer
    for i, pos in enumerate(positions):
        d = tmp_path / f"flip{i}"
        shutil.copytree(src, d)
        b = bytearray(data)
        b[pos] ^= 0x01
        (d / "telemetry.parquet").write_bytes(bytes(b))
        with pytest.raises(TelemetryChecksumError, match=str(d / "telemetry.parquet")):
            load_run(d)
        try:
            df = load_run(d, verify=False).telemetry    # may or may not decode: user's choice
        except Exception:
            continue
        assert df.shape == good.shape
    _earlier_unchanged(work, before)


# ---------------------------------------------------------------------------------------
# thesis-report: --publish and --out never delete what the report did not write. A non-empty
# folder that is not an earlier report is refused (exit 2, one line, untouched); an earlier
# report there is replaced -- only the files its manifest lists -- never mixed with the new.

def _user_folder(w: Path, name: str) -> Path:
    d = w / name
    (d / "data").mkdir(parents=True, exist_ok=True)
    (d / "notes.txt").write_text("my notes, not a report\n")
    (d / "data" / "x.csv").write_text("1,2,3\n")
    return d


def _fake_earlier_report(d: Path, label: str = "old_run") -> Path:
    """A report folder as thesis-report leaves it: files, a figure, a run, the manifest."""
    import json
    (d / "figures").mkdir(parents=True, exist_ok=True)
    (d / "runs" / label).mkdir(parents=True, exist_ok=True)
    (d / "report.md").write_text(f"# old report of {label}\n")
    (d / "summary.json").write_text(json.dumps({"commit": "old", "totals": {},
                                                "runs": [{"label": label}]}))
    (d / "figures" / f"{label}__errors.png").write_bytes(b"png")
    (d / "runs" / label / "run.json").write_text("{}")
    (d / ".thesis-report-manifest.json").write_text(json.dumps({"entries": [
        "report.md", "summary.json", f"figures/{label}__errors.png", f"runs/{label}"]}))
    return d


def _a_file(w: Path) -> Path:
    p = w / "report_here.txt"
    p.write_text("a file\n")
    return p


#: (id, argv builder, the folder that must be left as it was, strings of the message)
REPORT_REFUSED = [
    ("--publish into a user's folder", lambda w: [
        "--only", "straight_108m", "--out", str(w / "rep_new"),
        "--publish", str(_user_folder(w, "mine_pub"))], "mine_pub",
     ["--publish", "mine_pub", "not empty", "no earlier report"]),
    ("--out into a user's folder", lambda w: [
        "--only", "straight_108m", "--out", str(_user_folder(w, "mine_out"))], "mine_out",
     ["--out", "mine_out", "not empty", "no earlier report"]),
    ("--publish to a file", lambda w: [
        "--only", "straight_108m", "--out", str(w / "rep_new2"), "--publish",
        str(_a_file(w))], "report_here.txt", ["--publish", "report_here.txt", "is a file"]),
    # both were a FileNotFoundError / NotADirectoryError traceback, after every flight
    ("--publish under a file", lambda w: [
        "--only", "straight_108m", "--out", str(w / "rep_new3"), "--publish",
        str(_a_file(w) / "sub" / "pub")], "report_here.txt",
     ["--publish", "report_here.txt/sub/pub", "expected a folder that can be created"]),
    ("--publish where no folder can be made", lambda w: [
        "--only", "straight_108m", "--out", str(w / "rep_new4"), "--publish",
        "/proc/no_such_folder/pub"], "report_here.txt",
     ["--publish /proc/no_such_folder/pub", "expected a folder that can be created"]),
]


@pytest.mark.parametrize("case", REPORT_REFUSED, ids=[c[0] for c in REPORT_REFUSED])
def test_thesis_report_refuses_a_folder_it_did_not_write(case, earlier):
    work, before = earlier
    _, argv, kept, needles = case
    args = argv(work)
    target = work / kept
    snap = _digest(target) if target.is_dir() else target.read_bytes()
    r = _cli("-m", "harness.thesis.report", *args, cwd=work)
    _check_one_line(r, 2, needles)
    assert (_digest(target) if target.is_dir() else target.read_bytes()) == snap
    for n in ("rep_new", "rep_new3", "rep_new4"):              # refused before anything flew
        assert not (work / n / "runs").exists()
    _earlier_unchanged(work, before)


#: Files of the user's, beside an earlier report (of another run), named as files the next
#: report of straight_108m writes; each was overwritten without a word.
CLASHES = ["figures/straight_108m__errors.png", "runs/straight_108m/run.log",
           "runs/straight_108m/errors.png"]


@pytest.mark.parametrize("option, rel", [("--out", r) for r in CLASHES] + [
    ("--publish", r) for r in CLASHES if not r.startswith("runs/")])   # published: no runs/
def test_thesis_report_refuses_to_overwrite_a_users_file_of_its_name(option, rel, earlier,
                                                                      tmp_path):
    work, before = earlier
    d = _fake_earlier_report(tmp_path / "rep")
    (d / rel).parent.mkdir(parents=True, exist_ok=True)
    (d / rel).write_bytes(b"the user's own")
    snap = _digest(d)
    args = (["--out", str(d)] if option == "--out"
            else ["--out", str(tmp_path / "new"), "--publish", str(d)])
    r = _cli("-m", "harness.thesis.report", "--only", "straight_108m", *args, cwd=work)
    _check_one_line(r, 2, [option, rel, "not the earlier report's",
                           "nothing was written or deleted"])
    assert _digest(d) == snap
    assert not (tmp_path / "new" / "runs").exists()         # refused before anything flew
    _earlier_unchanged(work, before)


def test_thesis_report_replaces_only_what_an_earlier_report_wrote(earlier, tmp_path):
    work, before = earlier
    out = _fake_earlier_report(tmp_path / "out")
    pub = _fake_earlier_report(tmp_path / "pub")
    (out / "mine.txt").write_text("the user's, beside an earlier report\n")
    (pub / "README.txt").write_text("the user's, beside a published report\n")
    keep = {p: p.read_bytes() for p in (out / "mine.txt", pub / "README.txt")}
    r = _cli("-m", "harness.thesis.report", "--only", "straight_108m", "--out", str(out),
             "--publish", str(pub), "--workers", "1", cwd=work, timeout=300)
    assert r.returncode in (0, 1), r.stderr                  # 1: a comparison FAILs
    assert "Traceback" not in r.stderr
    assert f"replacing the earlier report in {out}" in r.stdout
    for p, b in keep.items():                                 # the user's files: untouched
        assert p.read_bytes() == b
    for d in (out, pub):                                      # the old report: gone, not mixed
        assert not (d / "figures" / "old_run__errors.png").exists()
        assert not (d / "runs" / "old_run").exists()
        text = (d / "report.md").read_text()
        assert "straight_108m" in text and "old_run" not in text
        man = (d / ".thesis-report-manifest.json").read_text()
        assert "report.md" in man and "old_run" not in man
    assert (out / "runs" / "straight_108m" / "run.json").is_file()
    assert not (pub / "runs").exists()                        # publish copies no telemetry
    _earlier_unchanged(work, before)


def test_thesis_report_keeps_the_users_files_inside_its_folders_and_refuses_edited_ones(
        earlier, tmp_path):
    """Files a user put inside an earlier report's folders -- a notebook in its run folder,
    a figure named like the report's -- survive the next two reports and are never claimed
    by their manifests; a report file edited by hand is not overwritten: the report is
    refused, one line, exit 2, nothing touched. Before: the run folder was removed whole
    (the notebook with it), the figure was taken into the new manifest and deleted by the
    report after, and the edit was overwritten; all with 'nothing else touched'."""
    import json
    work, before = earlier
    out = tmp_path / "rep"
    report = ("-m", "harness.thesis.report", "--only", "straight_108m", "--workers", "1",
              "--out", str(out))
    assert _cli(*report, cwd=work, timeout=300).returncode in (0, 1)
    mine = {out / "runs" / "straight_108m" / "my_analysis.ipynb": b"{}",
            out / "figures" / "straight_108m__my_annotated.png": b"my png"}
    for f, b in mine.items():
        f.write_bytes(b)
    for _ in range(2):                         # the second report, then the third
        r = _cli(*report, cwd=work, timeout=300)
        assert r.returncode in (0, 1) and "Traceback" not in r.stderr, r.stderr
        assert all(f.read_bytes() == b for f, b in mine.items())
        listed = json.loads((out / ".thesis-report-manifest.json").read_text())["files"]
        assert not {str(f.relative_to(out)) for f in mine} & set(listed)
        assert "runs/straight_108m/telemetry.parquet" in listed       # its own, hashed
        assert (out / "runs" / "straight_108m" / "run.json").is_file()
    md = out / "report.md"
    md.write_text(md.read_text() + "\nmy note on the results\n")
    snap = _digest(out)
    r = _cli(*report, cwd=work, timeout=300)
    _check_one_line(r, 2, ["--out", "report.md changed since the earlier report wrote it",
                           "nothing was written or deleted"])
    assert _digest(out) == snap
    (out / ".thesis-report-manifest.json").write_text("{ broken")
    r = _cli(*report, cwd=work, timeout=300)
    _check_one_line(r, 2, ["--out", ".thesis-report-manifest.json cannot be read",
                           "nothing was written or deleted"])
    _earlier_unchanged(work, before)


# ---------------------------------------------------------------------------------------
# run-sweep: a sweep name that would leave runs/, --resume of a folder that holds no sweep,
# and Ctrl-C in the middle of a sweep (the table of what finished, exit 130, --resume).

def _sweep_file(w: Path, name: str, text: str) -> Path:
    p = w / name
    p.write_text(text)
    return p


SWEEP_CASES = [
    ("sweep name leaves runs/", lambda w: [str(_sweep_file(
        w, "escape.toml", 'name = "../../x"\nscenarios = ["straight_108m"]\n'))],
     ["escape.toml", "field 'name'", "'../../x'"]),
    ("--resume of a folder without a sweep", lambda w: ["--resume", str(w / "runs")],
     ["--resume", "not a sweep folder", "sweep.json"]),
    ("--resume with a sweep file too", lambda w: ["ci", "--resume", str(w / "runs")],
     ["--resume"]),
    # --cluster local --workers 1000 on 2 cores kept starting processes for minutes
    ("--workers far past the cores", lambda w: ["ci", "--cluster", "local", "--workers",
                                                "1000"], ["--workers 1000", "per core"]),
]


@pytest.mark.parametrize("case", SWEEP_CASES, ids=[c[0] for c in SWEEP_CASES])
def test_sweep_bad_input_is_one_line_exit_2(case, earlier):
    work, before = earlier
    _, argv, needles = case
    r = _cli("-m", "harness.batch", *argv(work), "--no-progress", cwd=work)
    _check_one_line(r, 2, needles)
    assert not (work.parent / "x").exists() and not list(work.glob("runs/sweep-*"))
    _earlier_unchanged(work, before)


#: Six 2 s flights: long enough to stop the sweep between runs, short enough for a test.
RESUME_SWEEP = '''
name = "resume"
[defaults]
"sim.duration_s" = 2.0
[[grids]]
name = "g"
scenarios = ["straight_108m"]
[grids.params]
"initial.ye_m" = [60.0, 80.0, 100.0, 120.0, 140.0, 160.0]
[[gates]]
name = "completes"
metric = "status"
allowed = ["completed"]
probability = 0.5
confidence = 0.9
reason = "every run flies to its end"
'''


def test_ctrl_c_pressed_again_while_a_sweep_stops_still_tables_what_finished(earlier,
                                                                            tmp_path):
    """Ctrl-C, then again every 0.05 s for 0.6 s (through the stopping of the runs, the
    table, the summary and the interpreter's exit): the sweep ends as after one Ctrl-C.
    Before, a second one either escaped the stopping (no table, and 'stopped by SIGINT
    before any run was flown') or killed the process on its way out (exit -SIGINT)."""
    import signal
    import time
    work, before = earlier
    f = _sweep_file(tmp_path, "again.toml", RESUME_SWEEP)
    stopped = tmp_path / "stopped"
    p = subprocess.Popen([sys.executable, "-m", "harness.batch", str(f), "--no-progress",
                          "--no-report", "--workers", "1", "--out", str(stopped)], cwd=work,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    journal = stopped / "results.jsonl"
    t0 = time.monotonic()
    while time.monotonic() - t0 < 180:          # once two runs have finished
        if journal.is_file() and len(journal.read_text().splitlines()) >= 2:
            break
        time.sleep(0.05)
    for _ in range(13):
        if p.poll() is not None:
            break
        p.send_signal(signal.SIGINT)
        time.sleep(0.05)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130, (p.returncode, err)
    assert "Traceback" not in err + out and len(err.strip().splitlines()) == 1, err
    assert "stopped by SIGINT: " in err and f"--resume {stopped}" in err
    assert (stopped / "metrics.parquet").is_file() and (stopped / "gates.json").is_file()
    _earlier_unchanged(work, before)


def test_a_sweep_still_flying_cannot_be_resumed_or_joined(earlier, tmp_path):
    """A second run-sweep on a sweep folder while the first flies -- --resume, or a new
    sweep given the same --out -- is refused at once, one line, exit 2, naming the process
    that holds it, and the first finishes as if alone. Before, a resume flew the same runs
    a second time, moved the first's in-flight folders aside and recorded 11 completed runs
    of 60 as errors; both exited 1."""
    import signal
    import time
    import pandas as pd
    work, before = earlier
    f = _sweep_file(tmp_path, "busy.toml", RESUME_SWEEP.replace('"sim.duration_s" = 2.0',
                                                                 '"sim.duration_s" = 20.0'))
    out = tmp_path / "busy"
    first = subprocess.Popen([sys.executable, "-m", "harness.batch", str(f), "--workers", "1",
                              "--no-progress", "--no-report", "--out", str(out)], cwd=work,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        t0 = time.monotonic()
        while not (out / "sweep.json").is_file() and time.monotonic() - t0 < 60:
            time.sleep(0.05)
        for argv, said in ((["--resume", str(out)], [f"another run-sweep (pid {first.pid} on",
                                                      "is flying this sweep now"]),
                           ([str(f), "--out", str(out)], ["already holds a sweep"])):
            r = _cli("-m", "harness.batch", *argv, "--workers", "1", "--no-progress",
                     "--no-report", cwd=work)
            _check_one_line(r, 2, [str(out), *said])
        stdout, stderr = first.communicate(timeout=300)
    finally:
        if first.poll() is None:
            first.send_signal(signal.SIGKILL)
    assert first.returncode == 0, stderr
    t = pd.read_parquet(out / "metrics.parquet")
    assert (t["status"] == "completed").all() and len(t) == 6
    assert len((out / "results.jsonl").read_text().splitlines()) == 6
    assert not (out / "interrupted").exists()
    _earlier_unchanged(work, before)


def test_sigint_tables_what_finished_and_resume_equals_an_uninterrupted_sweep(earlier,
                                                                                tmp_path):
    import pandas as pd
    import signal
    import time
    work, before = earlier
    f = _sweep_file(tmp_path, "resume.toml", RESUME_SWEEP)
    stopped = tmp_path / "stopped"
    cmd = [sys.executable, "-m", "harness.batch", str(f), "--no-progress", "--no-report"]
    p = subprocess.Popen([*cmd, "--workers", "1", "--out", str(stopped)], cwd=work,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    journal = stopped / "results.jsonl"
    t0 = time.monotonic()
    while time.monotonic() - t0 < 180:          # stop it once two runs have finished
        if journal.is_file() and len(journal.read_text().splitlines()) >= 2:
            break
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130, (p.returncode, err)
    assert "Traceback" not in err + out and len(err.strip().splitlines()) == 1, err
    assert "stopped by SIGINT" in err and f"--resume {stopped}" in err
    part = pd.read_parquet(stopped / "metrics.parquet")
    k = int((part["status"] == "completed").sum())
    assert len(part) == 6 and 2 <= k < 6
    assert set(part["status"]) <= {"completed", "not run"}
    gates = json.loads((stopped / "gates.json").read_text())
    assert gates["complete"] is False and gates["not_run"] == 6 - k
    assert gates["probabilistic"][0]["n"] == k              # judged on what finished

    r = _cli("-m", "harness.batch", "--resume", str(stopped), "--workers", "2",
             "--no-progress", "--no-report", cwd=work)
    assert r.returncode == 0, r.stderr
    assert "estimate 1.0000 (6/6)" in r.stdout and "n = 6" in r.stdout
    full = tmp_path / "full"
    r = _cli(*cmd[1:], "--workers", "2", "--out", str(full), cwd=work)
    assert r.returncode == 0, r.stderr
    a = pd.read_parquet(stopped / "metrics.parquet").drop(columns=["wall_time_s"])
    b = pd.read_parquet(full / "metrics.parquet").drop(columns=["wall_time_s"])
    assert a.shape == b.shape and list(a.columns) == list(b.columns)
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    # every run folder of the resumed sweep reads back; the stopped run's is kept aside
    from harness.api import load_run
    for d in a["run_dir"]:
        assert load_run(stopped / d).status == "completed"
    assert len(json.loads((stopped / "sweep.json").read_text())["resumed"]) == 1
    _earlier_unchanged(work, before)


# ---------------------------------------------------------------------------------------
# run-sweep --resume on a folder whose files were edited or damaged: each was a traceback
# (AttributeError, TypeError) or a message without the file's name.

@pytest.fixture(scope="module")
def finished_sweep(tmp_path_factory) -> Path:
    work = tmp_path_factory.mktemp("sweep")
    sweep = _plain(work, "tiny_sweep.toml", TINY_SWEEP)
    r = _cli("-m", "harness.batch", str(sweep), "--out", "done", "--workers", "1",
             "--no-report", "--no-progress", cwd=work)
    assert r.returncode == 0, r.stderr
    return work / "done"


def _edit_sweep_table_gates(d: Path):
    plan = json.loads((d / "sweep.json").read_text())
    plan["sweep_table"].setdefault("gates", []).append(
        {"name": "tight", "metric": "max_abs_phi_ref_deg", "max": 1.0, "reason": "x"})
    (d / "sweep.json").write_text(json.dumps(plan))


def _edit_plan(key, value):
    def edit(d: Path):
        plan = json.loads((d / "sweep.json").read_text())
        plan[key] = value
        (d / "sweep.json").write_text(json.dumps(plan))
    return edit


def _append_journal(data: bytes):
    def edit(d: Path):
        with open(d / "results.jsonl", "ab") as f:
            f.write(data)
    return edit


#: (id, edit of the copied folder, strings the one line must contain)
RESUME_CASES = [
    ("plan is a list", lambda d: (d / "sweep.json").write_text("[]"),
     ["sweep.json", "expected a JSON object", "list"]),
    ("plan runs not a list", _edit_plan("runs", 5), ["sweep.json", "field 'runs'", "5"]),
    ("plan runs of numbers", _edit_plan("runs", [5, 6]), ["sweep.json", "field 'runs'"]),
    ("journal line a list", _append_journal(b"[1, 2]\n{}\n"),
     ["results.jsonl", "line 3", "a JSON list"]),
    ("journal status a number", _append_journal(
        b'{"run_id": "x", "record": {"status": 5}}\n'), ["results.jsonl", "status 5"]),
    ("journal metrics a number", _append_journal(
        b'{"run_id": "x", "record": {"status": "completed", "metrics": 5}}\n'),
     ["results.jsonl", "metrics 5"]),
    # a gate added to the sweep_table by hand was judged, the plan's gates left unchanged
    ("plan gates edited", _edit_sweep_table_gates,
     ["sweep.json", "the gates of its sweep_table are not the plan's"]),
    ("plan runs edited", _edit_plan("runs", []),
     ["sweep.json", "runs for the plan's 0", "the first to differ"]),
]


def test_resume_says_which_completed_runs_it_flies_again(finished_sweep, tmp_path):
    # the journal deleted by hand: every completed run flown again in silence before
    import shutil
    d = tmp_path / "copy"
    shutil.copytree(finished_sweep, d)
    n = len((d / "results.jsonl").read_text().splitlines())
    (d / "results.jsonl").unlink()
    r = _cli("-m", "harness.batch", "--resume", str(d), "--workers", "1", "--no-report",
             "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert f"run-sweep: {n} run(s) had completed but have no line in results.jsonl" in r.stderr
    assert len(list((d / "interrupted").iterdir())) == n          # kept, not deleted
    plan = json.loads((d / "sweep.json").read_text())
    assert plan["resumed"][-1]["runs_left"] == n


def test_resume_of_a_finished_sweep_flies_nothing_and_keeps_its_wall_time(finished_sweep,
                                                                          tmp_path):
    # the resume wrote its own ~0 s over the sweep's wall time in gates.json
    import shutil
    d = tmp_path / "copy"
    shutil.copytree(finished_sweep, d)
    before = json.loads((d / "gates.json").read_text())
    records = (d / "results.jsonl").read_bytes()
    r = _cli("-m", "harness.batch", "--resume", str(d), "--workers", "1", "--no-report",
             "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "has a record: nothing to fly" in r.stderr
    after = json.loads((d / "gates.json").read_text())
    assert before["wall_time_s"] <= after["wall_time_s"] < before["wall_time_s"] + 1.0
    assert {k: v for k, v in after.items() if k != "wall_time_s"} == {
        k: v for k, v in before.items() if k != "wall_time_s"}
    assert (d / "results.jsonl").read_bytes() == records       # no run flown again


def test_the_report_of_a_sweep_is_rewritten_from_a_relative_folder(finished_sweep, tmp_path):
    # python -m harness.batch.report DIR with a relative DIR: a ValueError traceback
    import shutil
    shutil.copytree(finished_sweep, tmp_path / "copy")
    (tmp_path / "copy" / "report.html").unlink(missing_ok=True)
    r = _cli("-m", "harness.batch.report", "copy", cwd=tmp_path)
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    assert (tmp_path / "copy" / "report.html").is_file()


@pytest.mark.parametrize("case", RESUME_CASES, ids=[c[0] for c in RESUME_CASES])
def test_resume_of_a_damaged_sweep_folder_is_one_line_exit_2(case, finished_sweep, tmp_path):
    import shutil
    _, edit, needles = case
    d = tmp_path / "copy"
    shutil.copytree(finished_sweep, d)
    edit(d)
    before = _digest(d)
    r = _cli("-m", "harness.batch", "--resume", str(d), "--workers", "1", "--no-report",
             "--no-progress", cwd=tmp_path)
    _check_one_line(r, 2, needles)
    assert _digest(d) == before                  # nothing written, moved or deleted


@pytest.mark.parametrize("cut", [b'{"run_id": "0000-g-str', b'{"run_id": "0000-g-\xc3'],
                         ids=["mid-line", "mid-character"])
def test_resume_skips_a_line_cut_by_a_kill(cut, finished_sweep, tmp_path):
    # a kill mid-write leaves a line that is not JSON, or not even UTF-8 (a multi-byte
    # character cut: the journal read raised UnicodeDecodeError, a message naming no file)
    import shutil
    d = tmp_path / "copy"
    shutil.copytree(finished_sweep, d)
    _append_journal(cut)(d)
    r = _cli("-m", "harness.batch", "--resume", str(d), "--workers", "1", "--no-report",
             "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize("argv", [
    ["-m", "harness.cli", "straight_108m", "--out", ""],
    ["-m", "harness.batch", "tiny.toml", "--out", ""],
    ["-m", "harness.batch", "--resume", " "],
    ["-m", "harness.thesis.report", "--out", ""],
], ids=["run-scenario --out", "run-sweep --out", "run-sweep --resume", "thesis-report --out"])
def test_an_empty_folder_option_is_refused(argv, tmp_path):
    # --out "" was the current folder, and the run or sweep was written into it
    r = _cli(*argv, cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "expected a folder path, got an empty one" in r.stderr
    assert not any(tmp_path.iterdir())                 # nothing written here


def _listener(reply: bytes | None):
    """A loopback TCP server that is not a Dask scheduler: it accepts and sends ``reply``
    (None: nothing, as an HTTP server waiting for its request). Returns (port, stop)."""
    import socket
    import threading
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)
    conns = []

    def serve():
        while True:
            try:
                c, _ = srv.accept()
            except OSError:
                return
            conns.append(c)
            if reply is not None:
                c.sendall(reply)
    threading.Thread(target=serve, daemon=True).start()

    def stop():
        srv.close()
        for c in conns:
            c.close()
    return srv.getsockname()[1], stop


@pytest.mark.parametrize("reply, needle", [
    (None, "no Dask scheduler answered within 15 s"),            # held the sweep for ever
    (b"SSH-2.0-OpenSSH_9.6\r\n" * 4, "not a Dask scheduler"),    # a numpy MemoryError
], ids=["silent-port", "other-protocol"])
def test_a_scheduler_address_that_is_not_dask_is_one_line_exit_2(earlier, reply, needle):
    pytest.importorskip("distributed")
    work, before = earlier
    port, stop = _listener(reply)
    try:
        sweep = _plain(work, "tiny_sweep.toml", TINY_SWEEP)
        r = _cli("-m", "harness.batch", str(sweep), "--scheduler", f"tcp://127.0.0.1:{port}",
                 "--no-progress", "--out", "never", cwd=work, timeout=60)
    finally:
        stop()
    _check_one_line(r, 2, [f"--scheduler tcp://127.0.0.1:{port}", needle])
    assert not (work / "never").exists()
    _earlier_unchanged(work, before)
