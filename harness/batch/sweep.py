"""Former single-module home of the sweeps, kept so that ``harness.batch.sweep`` imports go
on working: everything is in :mod:`harness.batch` (schema, executor, gates, table, cli)."""
from harness.batch import *  # noqa: F401,F403
from harness.batch import __all__  # noqa: F401
