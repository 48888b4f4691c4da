"""Diagnostics through logging: JSBSim's messages forwarded, workers' records in run.log."""
from __future__ import annotations

import logging

import jsbsim
import pytest

from harness import log
from harness.jsbsim import airframe
from harness.jsbsim.console import LEVELS, LoggingForwarder, forward_jsbsim_messages


def test_forwarder_assembles_a_record_and_maps_its_level(caplog):
    fwd = LoggingForwarder(logging.getLogger("harness.jsbsim.test"))
    with caplog.at_level(logging.DEBUG, logger="harness.jsbsim.test"):
        fwd.set_level(jsbsim.LogLevel.WARN)
        fwd.file_location("yak54.xml", 12)
        fwd.message("two ")
        fwd.message("pieces\n")
        fwd.flush()
        fwd.set_level(jsbsim.LogLevel.FATAL)
        fwd.message("")
        fwd.flush()                      # an empty record is dropped
    assert [(r.levelno, r.getMessage()) for r in caplog.records] == [
        (logging.WARNING, "yak54.xml:12: two pieces")]
    assert LEVELS[jsbsim.LogLevel.ERROR] == logging.ERROR
    assert LEVELS[jsbsim.LogLevel.FATAL] == logging.CRITICAL


def test_jsbsim_load_messages_reach_logging_not_stdout(caplog, capfd):
    forward_jsbsim_messages()
    assert isinstance(jsbsim.get_logger(), LoggingForwarder)
    with caplog.at_level(logging.INFO, logger=log.JSBSIM_LOGGER):
        airframe.new_fdm(0.01)
    # the direct thruster: JSBSim notes that the engine's location is not used
    got = [r for r in caplog.records if r.name == log.JSBSIM_LOGGER]
    assert any(r.levelno == logging.WARNING and "thruster location" in r.getMessage()
               for r in got)
    assert "thruster" not in capfd.readouterr().out


def test_run_log_writes_records_from_the_inherited_level(tmp_path, monkeypatch):
    monkeypatch.setenv(log.ENV_LEVEL, "info")
    with log.run_log(tmp_path / "r"):
        logging.getLogger("harness.test").info("in the run")
        logging.getLogger("harness.test").debug("below the level")
        logging.getLogger(log.JSBSIM_LOGGER).info("jsbsim says")
    logging.getLogger("harness.test").warning("after the run")
    text = (tmp_path / "r" / log.RUN_LOG_FILE).read_text()
    assert "in the run" in text and "jsbsim says" in text
    assert "below the level" not in text and "after the run" not in text
    assert logging.getLogger(log.JSBSIM_LOGGER).level == log.JSBSIM_DEFAULT_LEVEL


def test_configure_levels(monkeypatch):
    monkeypatch.delenv(log.ENV_LEVEL, raising=False)
    root = logging.getLogger()
    before = root.level, list(root.handlers)
    try:
        log.configure("warning")
        assert logging.getLogger(log.JSBSIM_LOGGER).level == logging.ERROR
        log.configure("debug")
        assert logging.getLogger(log.JSBSIM_LOGGER).level == logging.DEBUG
        assert sum(isinstance(h, log._StderrHandler) for h in root.handlers) == 1
        with pytest.raises(ValueError):
            log.configure("loud")
    finally:
        for h in [h for h in root.handlers if h not in before[1]]:
            root.removeHandler(h)
        root.setLevel(before[0])
        logging.getLogger(log.JSBSIM_LOGGER).setLevel(log.JSBSIM_DEFAULT_LEVEL)


def _scripts() -> dict[str, str]:
    import tomllib
    from pathlib import Path
    py = Path(__file__).resolve().parents[2] / "pyproject.toml"
    return tomllib.loads(py.read_text())["project"]["scripts"]


@pytest.mark.parametrize("main", sorted(_scripts().values()))
def test_every_cli_refuses_a_bad_log_level(main, capsys):
    # every console script of pyproject.toml (run-scenario, run-sweep, thesis-report,
    # smc-design, yak54-validate): --log-level exists and takes the standard names only
    import importlib
    mod, fn = main.split(":")
    with pytest.raises(SystemExit) as exc:
        getattr(importlib.import_module(mod), fn)(["--log-level", "loud"])
    assert exc.value.code == 2
    assert "--log-level" in capsys.readouterr().err


def test_models_loaded_in_other_threads_keep_jsbsim_quiet(capfd):
    # JSBSim's logger is per thread: installed only in the first thread that loaded a model,
    # every other thread's loads printed the banner and each model's warnings (a notebook's
    # thread pool of runs); the records of two loads at once also crossed
    import threading
    from harness.jsbsim.airframe import new_fdm
    capfd.readouterr()
    threads = [threading.Thread(target=lambda: [new_fdm(0.005) for _ in range(4)])
               for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    out, err = capfd.readouterr()
    assert out == "" and err == "", (out[:200], err[:200])
