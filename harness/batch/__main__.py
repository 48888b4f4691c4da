"""``python -m harness.batch ...`` is ``run-sweep ...``."""
import sys

from harness.batch.cli import main

sys.exit(main())
