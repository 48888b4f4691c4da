"""``python -m tests.golden --write``: fly the golden cases and rewrite their files;
without ``--write``, compare a fresh flight with them."""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import pandas as pd

from tests.golden import CASES, compare, fly, golden_path, write


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tests.golden", description=__doc__)
    p.add_argument("--write", action="store_true", help="rewrite the golden files")
    a = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="golden-") as tmp:
        if a.write:
            for path in write(tmp):
                df = pd.read_parquet(path)
                print(f"wrote {path} ({df.shape[0]} rows x {df.shape[1]} columns, "
                      f"{path.stat().st_size} bytes)")
            return 0
        bad = []
        for case in CASES:
            bad += compare(pd.read_parquet(golden_path(case)), fly(case, Path(tmp) / case.name),
                           case.name)
        print("\n".join(bad) if bad else "golden telemetry: equal")
        return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
