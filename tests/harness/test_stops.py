"""The stop-signal stretches of harness.stops, in this process (the commands' tests send real
signals to real processes: tests/harness/test_runner.py, tests/test_bad_input.py)."""
import signal

import pytest

from harness import stops


@pytest.fixture
def stops_restored():
    before = {s: signal.getsignal(s) for s in stops.STOP_SIGNALS}
    yield
    stops.restore(before)


def test_the_first_ctrl_c_raises_and_the_rest_are_dropped(stops_restored):
    stops.first_stop_raises()
    with pytest.raises(KeyboardInterrupt):
        signal.raise_signal(signal.SIGINT)
    signal.raise_signal(signal.SIGINT)            # dropped: no exception
    # also after a stretch that swapped the handlers and put this one back
    with stops.ignored():
        signal.raise_signal(signal.SIGINT)
    with stops.held():
        signal.raise_signal(signal.SIGINT)        # held, raised again at the end: dropped
    signal.raise_signal(signal.SIGINT)


def test_held_raises_a_first_ctrl_c_at_the_end_of_its_stretch(stops_restored):
    stops.first_stop_raises()
    done = []
    with pytest.raises(KeyboardInterrupt):
        with stops.held():
            signal.raise_signal(signal.SIGINT)
            done.append("the stretch finished")
    assert done == ["the stretch finished"]


def test_first_stop_raises_once_for_all_three(stops_restored):
    stops.first_stop_raises()
    with pytest.raises(stops.StopRequested, match="SIGHUP"):
        signal.raise_signal(signal.SIGHUP)
    signal.raise_signal(signal.SIGTERM)           # dropped: the command is already stopping
    signal.raise_signal(signal.SIGINT)


def test_blocked_holds_a_signal_until_its_end_and_drops_nothing(stops_restored):
    stops.first_stop_raises()
    import threading
    done = []
    with pytest.raises(KeyboardInterrupt):
        with stops.blocked((signal.SIGINT,)):
            # to this thread: the mask is a thread's (a signal to the process goes to any
            # thread that does not block it, and a test process has pyarrow's and others')
            signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)
            done.append("the block finished")
    assert done == ["the block finished"]
    assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, [])


# --------------------------------------------------------------- the commands, real signals
import os          # noqa: E402
import subprocess  # noqa: E402
import sys         # noqa: E402
import time        # noqa: E402


def _in_interpreter_start(code, sig, err) -> bool:
    """The signal came while the interpreter itself started, before any code of the command
    ran (under load, tens of ms are inside Python's start-up): killed with nothing said, or
    Python's own "Fatal Python error: init_import_site" of a Ctrl-C in its site import."""
    return (code == -sig and not err) or "Fatal Python error: init_import_site" in err


def _stopped_early(argv, sig, after_s, cwd):
    """Start ``python -m <argv>`` (or ``python -c ...`` for argv starting with -c) in its own
    process group, send ``sig`` to the group (as a terminal does) ``after_s`` after the
    start, and return (exit code, stderr)."""
    cmd = [sys.executable, *argv] if argv[0] == "-c" else [sys.executable, "-m", *argv]
    p = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, start_new_session=True)
    time.sleep(after_s)
    try:
        os.killpg(p.pid, sig)
    except ProcessLookupError:
        pass
    out, err = p.communicate(timeout=120)
    return p.returncode, err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("after_s", [0.05, 0.2, 0.4])
def test_a_stop_in_run_scenarios_start_up_is_one_line_and_leaves_no_claim(
        tmp_path, sig, after_s):
    # in the imports it was Python's traceback; a SIGTERM once the folder was claimed killed
    # the command with run.json 'running/claimed' left (the folder refused for ever after)
    out = tmp_path / "run"
    # as the console script starts it (python -m harness.cli: runpy's own frames around the
    # command left the process killed by SIGINT after the command had said its line, now and
    # then; the script's form never, 24 of 24 at 0.2 s)
    code, err = _stopped_early(["-c", "from harness.commands import run_scenario; "
                                "run_scenario()", "straight_500m", "--no-plots", "--out",
                                str(out)], sig, after_s, tmp_path)
    if _in_interpreter_start(code, sig, err):
        assert not out.exists()                      # nothing of the command had run
        return
    assert "Traceback" not in err, err
    assert code in (0, 130), (code, err)            # 0: it flew before the signal came
    if code == 130:
        assert len(err.strip().splitlines()) <= 1, err
    if out.exists() and (out / "run.json").exists():
        import json
        status = json.loads((out / "run.json").read_text())["status"]
        assert status in ("interrupted", "completed"), status


@pytest.mark.parametrize("after_s", [0.1, 0.3, 0.6])
def test_a_ctrl_c_in_run_sweeps_start_up_is_one_line(tmp_path, after_s):
    # a traceback from the imports of harness.batch (pandas, pyarrow)
    # as the console script does (python -m harness.batch imports the package first, by runpy)
    code, err = _stopped_early(["-c", "from harness.commands import run_sweep; run_sweep()",
                                "ci", "--workers", "1", "--no-progress", "--no-report",
                                "--out", str(tmp_path / "sw")], signal.SIGINT, after_s,
                               tmp_path)
    if _in_interpreter_start(code, signal.SIGINT, err):
        assert not (tmp_path / "sw").exists()
        return
    assert "Traceback" not in err, err
    assert code == 130 and len(err.strip().splitlines()) == 1, (code, err)
