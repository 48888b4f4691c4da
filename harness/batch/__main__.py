"""``python -m harness.batch ...`` is ``run-sweep ...``."""
from harness.commands import run_sweep

run_sweep()
