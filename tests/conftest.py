"""Shared pytest options: long thesis runs are opt-in with ``--sweeps`` (CI passes it)."""
import pytest


def pytest_addoption(parser):
    parser.addoption("--sweeps", action="store_true", default=False,
                     help="also run the tests marked 'sweep' (thesis programme, CI sweep)")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--sweeps"):
        return
    skip = pytest.mark.skip(reason="long run: give --sweeps to include it")
    for item in items:
        if "sweep" in item.keywords:
            item.add_marker(skip)
