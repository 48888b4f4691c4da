"""Shared pytest options: long thesis runs are opt-in with ``--sweeps`` (CI passes it)."""
import signal

import pytest


def pytest_addoption(parser):
    parser.addoption("--sweeps", action="store_true", default=False,
                     help="also run the tests marked 'sweep' (thesis programme, CI sweep)")


def pytest_configure(config):
    # A shell starts its background jobs (`cmd &` without job control) with SIGINT ignored,
    # and every process they start inherits that: the Ctrl-C tests then saw no interrupt,
    # in this process or in the commands they start, and failed. A terminal's Ctrl-C is
    # what they test: Python's own handler is put back (a child then starts with the default).
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


def pytest_collection_modifyitems(config, items):
    if config.getoption("--sweeps"):
        return
    skip = pytest.mark.skip(reason="long run: give --sweeps to include it")
    for item in items:
        if "sweep" in item.keywords:
            item.add_marker(skip)
