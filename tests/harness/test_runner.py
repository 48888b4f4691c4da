"""The loop on the JSBSim YAK-54: rates measured from the log, columns, run.json,
termination, interruption and determinism."""
import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from harness.sim import runner as runner_mod
from harness.jsbsim.adapter import JSBSimIO
from tests.harness.run_helpers import fly

#: Times in the log are tick * dt; intervals agree with the period to rounding only.
TIME_TOL_S = 1e-9

#: The telemetry columns the issue requires.
REQUIRED = ("t_s north_m east_m alt_m lat_deg lon_deg phi_rad theta_rad psi_rad p_rad_s "
            "q_rad_s r_rad_s tas_m_s vg_m_s chi_rad gamma_rad alpha_rad beta_rad wind_n_m_s "
            "wind_e_m_s wind_d_m_s ye_m chie_rad ze_m gammae_rad s1 s2 leg phi_ref_rad "
            "theta_ref_rad aileron_cmd_rad elevator_cmd_rad rudder_cmd_rad throttle_cmd "
            "aileron_rad elevator_rad rudder_rad").split()
UNITS = ("_s", "_m", "_deg", "_rad", "_rad_s", "_m_s", "_m_s2", "_g", "_pa")
UNITLESS = {"s1", "s2", "leg", "throttle_cmd", "guidance_engaged", "nav_gps_valid"}


def _intervals(col: pd.Series) -> np.ndarray:
    """Distinct successive values of a 'time of last update' column, differenced."""
    v = col.dropna().to_numpy()
    u = v[np.concatenate(([True], np.diff(v) != 0))]
    return np.diff(u)


@pytest.fixture(scope="module")
def fast_log(tmp_path_factory):
    """5 s with telemetry at the base rate (200 Hz), so every block's steps are visible."""
    run, res = fly(tmp_path_factory.mktemp("rates"), duration_s=5.0,
                   rates__telemetry_hz=200.0)
    assert res.status == "completed"
    return run


@pytest.mark.parametrize("column, period_s", [
    ("lat_guidance_t_s", 0.25),       # Table 7: LATCONT() every 0.25 s
    ("lon_guidance_t_s", 0.1),        # Table 7: LONGCONT() every 0.1 s
    ("inner_loop_t_s", 0.02),         # Table 7: CONTROL() every 20 ms
    ("ahrs_sample_t_s", 0.01),        # Table 6: AHRS 100 Hz
    ("gps_fix_t_s", 0.25),            # Table 6: GPS 4 Hz
    ("altimeter_sample_t_s", 0.1),    # RC-ALTPro3 10 Hz
    ("airspeed_sample_t_s", 0.02),    # harness.fcc.sensors default 50 Hz
])
def test_block_rates_measured_from_telemetry(fast_log, column, period_s):
    iv = _intervals(fast_log.telemetry[column])
    assert len(iv) >= 3
    assert np.all(np.abs(iv - period_s) < TIME_TOL_S), np.unique(iv)


def test_outputs_change_only_at_their_block_rate(fast_log):
    df = fast_log.telemetry
    t = df["t_s"].to_numpy()
    assert np.all(np.abs(np.diff(t) - 0.005) < TIME_TOL_S)   # one row per base tick here
    for col, period in (("aileron_cmd_rad", 0.02), ("phi_ref_rad", 0.25),
                        ("theta_ref_rad", 0.1)):
        changed = t[1:][np.diff(df[col].to_numpy()) != 0]
        assert len(changed) > 3, col
        k = changed / period
        assert np.all(np.abs(k - np.round(k)) < 1e-6), col   # only on the block's own ticks


def test_default_telemetry_is_50_hz_with_required_columns(tmp_path):
    run, res = fly(tmp_path, duration_s=2.0)
    df = run.telemetry
    assert np.all(np.abs(np.diff(df["t_s"]) - 0.02) < TIME_TOL_S)   # Table 7: TELMS() 50 Hz
    assert len(df) == 2.0 * 50 + 1
    for c in REQUIRED:
        assert c in df.columns, c
    for c in df.columns:
        assert c in UNITLESS or c.endswith(UNITS), f"column {c} has no unit suffix"
    meta = run.meta
    assert meta["status"] == "completed" and meta["seed"] == 1
    assert meta["scenario"]["sim"]["duration_s"] == 2.0          # as run, after --set
    assert meta["code_commit"] and meta["versions"]["jsbsim"].startswith("1.")
    assert meta["wall_time_s"] > 0
    assert (tmp_path / "metrics.json").is_file()
    # the IC is where the scenario put it: 108 m right of the northbound leg, 200 m along it
    pose = meta["initial_pose"]
    assert (pose["north_m"], pose["east_m"]) == (200.0, 108.0)
    assert df["north_m"].iloc[0] == pytest.approx(200.0, abs=0.05)
    assert df["east_m"].iloc[0] == pytest.approx(108.0, abs=0.05)
    assert df["ye_m"].dropna().iloc[0] == pytest.approx(108.0, abs=5.0)   # GPS noise, 0.25 s of flight


@pytest.mark.parametrize("overrides, reason", [
    ({"limits__ye_max_m": 50.0}, "divergence"),
    ({"limits__alt_min_agl_m": 97.0, "initial__gamma_deg": -10.0},  # 100 m AGL, descending
     "ground impact"),
    ({"initial__tas_m_s": 22.0, "limits__alpha_max_deg": 3.0}, "stall"),
    ({"limits__nz_max_g": 1.05}, "load factor"),                   # a 28 deg turn pulls 1.13 g
])
def test_termination_reasons(tmp_path, overrides, reason):
    run, res = fly(tmp_path, duration_s=8.0, **overrides)
    assert res.status == "terminated" and res.reason.startswith(reason), res.reason
    assert run.meta["status"] == "terminated" and run.meta["reason"] == res.reason
    assert len(run.telemetry) >= 1                               # what it had is written
    assert run.telemetry["t_s"].iloc[-1] < 8.0


def test_nan_state_terminates(tmp_path, monkeypatch):
    real = JSBSimIO.truth

    def poisoned(self, t_s):
        tr = real(self, t_s)
        if t_s >= 1.0:
            from dataclasses import replace
            tr = replace(tr, phi_rad=math.nan)
        return tr
    monkeypatch.setattr(JSBSimIO, "truth", poisoned)
    run, res = fly(tmp_path, duration_s=4.0)
    assert res.status == "terminated" and res.reason.startswith("nan"), res.reason
    assert abs(run.telemetry["t_s"].iloc[-1] - 1.0) < 0.021


@pytest.mark.parametrize("stop", ["sigint", "sigterm"])
def test_a_stop_inside_a_jsbsim_callback_mid_flight_is_interrupted_not_error(
        tmp_path, monkeypatch, stop):
    # a stop signal raised inside JSBSim's message callback comes out of fdm.run() as a
    # SystemError ('returned a result with an exception set'): the run was recorded 'error'
    real_setup = runner_mod.Runner._setup

    class Fdm:                         # the trimmed FGFDMExec, whose run() the signal hits
        def __init__(self, fdm):
            self._fdm, self.n = fdm, 0

        def __getattr__(self, name):
            return getattr(self._fdm, name)

        def run(self):
            self.n += 1
            if self.n == 400:          # 2 s of 200 Hz steps
                try:
                    raise (KeyboardInterrupt() if stop == "sigint"
                           else runner_mod.RunInterrupted("SIGTERM"))
                except BaseException as inner:
                    raise SystemError("<built-in method run> returned a result with an "
                                      "exception set") from inner
            return self._fdm.run()
    def setup(self):
        real_setup(self)
        self.fdm = Fdm(self.fdm)
    monkeypatch.setattr(runner_mod.Runner, "_setup", setup)
    run, res = fly(tmp_path, duration_s=4.0)
    assert res.status == "interrupted", (res.status, res.reason)
    assert res.reason == ("keyboard interrupt (SIGINT)" if stop == "sigint" else "SIGTERM")
    assert json.loads((tmp_path / "run.json").read_text())["status"] == "interrupted"
    assert 1.9 < run.telemetry["t_s"].iloc[-1] < 2.0


def test_imu_fast_path_reads_the_truth_field_for_field(tmp_path, monkeypatch):
    # the 100 Hz AHRS + accelerometer slots read imu_truth(), not a whole Truth: each of its
    # values must be the same field of truth() at that instant, exactly
    names = ("phi_rad", "theta_rad", "psi_rad", "p_rad_s", "q_rad_s", "r_rad_s",
             "v_north_m_s", "v_east_m_s", "v_down_m_s", "ax_m_s2", "ay_m_s2", "az_m_s2")
    real, seen = JSBSimIO.imu_truth, []

    def checked(self):
        values = real(self)
        truth = self.truth(0.0)
        seen.append((values, tuple(getattr(truth, n) for n in names)))
        return values
    monkeypatch.setattr(JSBSimIO, "imu_truth", checked)
    fly(tmp_path, duration_s=2.0)
    assert len(seen) > 50                        # the fast path flew
    assert all(v == ref for v, ref in seen)


def test_ctrl_c_interrupts_and_keeps_telemetry(tmp_path):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "harness.cli", "straight_500m", "--out", str(out),
           "--no-plots", "--set", "sim.duration_s=3000"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.time() + 60
        while time.time() < deadline:              # wait until the loop is flying
            time.sleep(0.5)
            rj = out / "run.json"
            if rj.is_file() and "heartbeat" in json.loads(rj.read_text()):
                time.sleep(1.0)                    # the first journal batch is written
                break
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert rc == 130
    # one line on stderr, as run-sweep and thesis-report say a stop (it said nothing there)
    err = proc.stderr.read().decode()
    assert err.strip().splitlines() == [
        f"run-scenario: stopped (keyboard interrupt (SIGINT)); the run's files, status "
        f"interrupted, are in {out}"], err
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "interrupted"
    df = pd.read_parquet(out / "telemetry.parquet")
    assert len(df) > 10 and len(df) == meta["telemetry_rows"]
    assert json.loads((out / "metrics.json").read_text())["status"] == "interrupted"


@pytest.mark.parametrize("plots", [False, True], ids=["no-plots", "plots"])
def test_ctrl_c_pressed_again_while_the_run_closes_is_ignored(tmp_path, plots):
    """Ctrl-C, then again every 0.1 s for 1.5 s (through the journal's conversion, the
    metrics, the figures and the command's exit): the run still ends 'interrupted' with its
    whole telemetry, its metrics, every figure and exit 130. Before, the second one killed
    the process in the middle of it: telemetry.parquet.tmp and the journal left, run.json
    still 'running', or a figure missing; exit -SIGINT."""
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "harness.cli", "straight_500m", "--out", str(out),
           "--set", "sim.duration_s=3000", *([] if plots else ["--no-plots"])]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.time() + 60
        while time.time() < deadline:
            time.sleep(0.5)
            rj = out / "run.json"
            if rj.is_file() and "heartbeat" in json.loads(rj.read_text()):
                time.sleep(1.0)
                break
        for _ in range(16):
            if proc.poll() is not None:
                break
            proc.send_signal(signal.SIGINT)
            time.sleep(0.1)
        rc = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    err = proc.stderr.read().decode()
    assert rc == 130, err[-2000:]
    assert "Traceback" not in err, err[-2000:]
    figures = ["errors.png", "ground_track.png", "phase_portrait.png", "roll.png"]
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["metrics.json", "run.json", "telemetry.parquet", *(figures if plots else [])])
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "interrupted"
    assert len(pd.read_parquet(out / "telemetry.parquet")) == meta["telemetry_rows"] > 10


def _noisy(tmp, seed):
    # default (noisy) sensors plus JSBSim turbulence: every random source is in play
    return fly(tmp, duration_s=5.0, sim__seed=seed,
               disturbances__turbulence__model="milspec",
               disturbances__turbulence__severity=4,
               disturbances__turbulence__wind_at_20ft_m_s=10.0)


def test_same_seed_same_bytes_other_seed_other_bytes(tmp_path):
    _noisy(tmp_path / "a", 11)
    _noisy(tmp_path / "b", 11)
    run_c, _ = _noisy(tmp_path / "c", 12)
    a = (tmp_path / "a" / "telemetry.parquet").read_bytes()
    b = (tmp_path / "b" / "telemetry.parquet").read_bytes()
    c = (tmp_path / "c" / "telemetry.parquet").read_bytes()
    assert a == b
    assert a != c
    da = pd.read_parquet(tmp_path / "a" / "telemetry.parquet")
    # the seed reaches both the sensors and JSBSim's turbulence
    assert not np.allclose(da["nav_phi_rad"], run_c.telemetry["nav_phi_rad"])
    assert not np.allclose(da["wind_n_m_s"], run_c.telemetry["wind_n_m_s"])


def test_seed_streams_are_fixed():
    s = runner_mod.seeds_for(5)
    assert list(s) == ["sensors", "jsbsim"]          # the streams the runner draws from
    assert runner_mod.jsbsim_seed(s["jsbsim"]) == runner_mod.jsbsim_seed(runner_mod.seeds_for(5)["jsbsim"])
    assert 0 <= runner_mod.jsbsim_seed(s["jsbsim"]) < 2**31
    # independent streams: each stream's draws differ from the other's and from another seed's
    draw = lambda seq: tuple(seq.generate_state(4))
    assert draw(s["sensors"]) != draw(s["jsbsim"])
    assert draw(s["sensors"]) != draw(runner_mod.seeds_for(6)["sensors"])
    assert runner_mod.jsbsim_seed(s["jsbsim"]) != runner_mod.jsbsim_seed(runner_mod.seeds_for(6)["jsbsim"])


def test_airspeed_schedule_steps_the_reference(tmp_path):
    run, res = fly(tmp_path, duration_s=12.0, ideal=True, guidance__enabled=False,
                   autopilot__tas_schedule=[{"start_s": 2.0, "tas_m_s": 30.0}])
    df = run.telemetry.set_index("t_s")
    assert df.loc[:1.9, "tas_m_s"].sub(35.0).abs().max() < 0.3
    assert df.loc[2.1:4.0, "throttle_cmd"].mean() < df.loc[:1.9, "throttle_cmd"].mean()
    assert df["tas_m_s"].iloc[-1] < 32.0        # on its way from 35 to 30 m/s


@pytest.mark.parametrize("interval_s, expected", [
    (0.0, "every batch"),      # no wall-time bound: one heartbeat per journal batch
    (1e9, "first only"),       # a bound no run reaches: the first batch's heartbeat alone
])
def test_heartbeats_are_bounded_by_wall_time(tmp_path, monkeypatch, interval_s, expected):
    # run.json's heartbeat is rewritten at most every HEARTBEAT_MIN_INTERVAL_S of wall time,
    # the first journal batch's always; the journal itself gets every batch either way
    from harness.sim import logs
    beats = []
    monkeypatch.setattr(logs, "HEARTBEAT_MIN_INTERVAL_S", interval_s)
    monkeypatch.setattr(logs.HeartbeatRecord, "write",
                        lambda self, value: beats.append(value["sim_time_s"]))
    duration_s = 4 * logs.JOURNAL_PERIOD_S + 1.0
    run, res = fly(tmp_path, duration_s=duration_s)
    rows = round(duration_s * 50) + 1                      # 50 Hz telemetry, both ends
    assert res.status == "completed" and len(run.telemetry) == rows
    batch_rows = round(logs.JOURNAL_PERIOD_S * 50)
    if expected == "every batch":                          # the last, partial one too
        assert len(beats) == math.ceil(rows / batch_rows)
    else:
        assert beats == [run.telemetry["t_s"].iloc[batch_rows - 1]]


def test_a_second_stop_signal_while_the_first_is_handled_is_dropped(tmp_path):
    # a terminal's SIGHUP to a sweep, then the sweep's own SIGTERM to its worker: the second
    # landed in the runner's handling of the first and raised again (seen in a sweep: the
    # run's files closed as 'completed' with the telemetry cut where the first had stopped
    # it, 2343 of 3001 rows; the sweep recorded 'error' and --resume never flew it again).
    # The handler is called here as the signals would call it, the second inside the first's
    # unwinding, where a real signal lands at random
    import json
    import signal

    from harness.api import run_scenario

    def on_progress(t_s, duration_s):
        if t_s >= 3.0:
            handler = signal.getsignal(signal.SIGTERM)
            try:
                handler(signal.SIGHUP, None)
            finally:
                handler(signal.SIGTERM, None)     # dropped: the run is already stopping
    res = run_scenario("straight_108m", out_dir=tmp_path / "run", plots=False,
                       overrides={"sim.duration_s": 8.0}, on_progress=on_progress)
    meta = json.loads((tmp_path / "run" / "run.json").read_text())
    assert res.status == meta["status"] == "interrupted"
    assert meta["reason"] == "SIGHUP (hangup: the terminal closed)"
    assert meta["telemetry_rows"] < 8 * 50


def test_a_base_exception_out_of_the_flight_closes_the_files_as_error_not_completed(tmp_path):
    # anything the runner's handlers do not name (SystemExit from a law's sys.exit(), a stop
    # raised inside the handling of another) closed the files as 'completed', cut short
    import json

    from harness.api import run_scenario

    def on_progress(t_s, duration_s):
        if t_s >= 3.0:
            raise SystemExit(7)
    with pytest.raises(SystemExit):
        run_scenario("straight_108m", out_dir=tmp_path / "run", plots=False,
                     overrides={"sim.duration_s": 8.0}, on_progress=on_progress)
    meta = json.loads((tmp_path / "run" / "run.json").read_text())
    assert (meta["status"], meta["reason"]) == ("error", "SystemExit: 7")
    assert meta["telemetry_rows"] < 8 * 50


def test_a_stop_between_the_runners_first_record_and_its_handlers_is_marked(tmp_path,
                                                                            monkeypatch):
    # run.json said 'running' (read later as 'cut') for a run stopped as it opened its
    # telemetry, before it took the signals itself
    import json

    from harness.api import run_scenario
    from harness.sim import logs

    def stopped(*a, **kw):
        raise KeyboardInterrupt
    monkeypatch.setattr(logs, "TelemetryWriter", stopped)
    with pytest.raises(KeyboardInterrupt):
        run_scenario("straight_108m", out_dir=tmp_path / "run", plots=False,
                     overrides={"sim.duration_s": 2.0})
    meta = json.loads((tmp_path / "run" / "run.json").read_text())
    assert (meta["status"], meta["reason"]) == (
        "interrupted", "stopped by SIGINT before its flight began (set-up)")
