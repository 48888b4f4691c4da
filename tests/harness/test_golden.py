"""Golden telemetry of one short run of each law family (tests/golden/), shape and index first,
then values with named tolerances. Regenerate with ``python -m tests.golden --write``."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tests import golden as gd


@pytest.mark.parametrize("case", gd.CASES, ids=[c.name for c in gd.CASES])
def test_golden_telemetry(case, tmp_path):
    path = gd.golden_path(case)
    assert path.is_file(), f"no golden file {path}: write it with {gd.REGENERATE}"
    golden = pd.read_parquet(path)
    got = gd.fly(case, tmp_path / case.name)
    # the run engaged guidance and the file is what the case says: 5 Hz for duration_s
    assert golden["guidance_engaged"].any()
    assert len(golden) == int(case.duration_s * 50 / gd.DECIMATE) + 1
    diffs = gd.compare(golden, got, case.name)
    assert not diffs, "\n".join(diffs)


@pytest.fixture(scope="module")
def frame():
    return pd.read_parquet(gd.golden_path(gd.CASES[0]))


def test_compare_catches_a_truncated_run_by_its_shape(frame):
    d = gd.compare(frame, frame.iloc[:-1].reset_index(drop=True))
    assert len(d) == 1 and "shape" in d[0] and gd.REGENERATE in d[0]


def test_compare_checks_the_time_index_before_the_values(frame):
    shifted = frame.copy()
    shifted.loc[5:, "t_s"] += 0.02
    d = gd.compare(frame, shifted)
    assert len(d) == 1 and "time index differs first at row 5" in d[0]


def test_compare_values_with_named_tolerances(frame):
    ok = frame.copy()
    ok["ye_m"] += 0.5 * gd.DIST_ATOL_M                         # inside the tolerance
    ok["phi_rad"] += 0.5 * gd.ANGLE_ATOL_RAD
    assert gd.compare(frame, ok) == []
    bad = frame.copy()
    bad.loc[len(bad) - 1, "ye_m"] += 1e-3                      # a millimetre, one row: caught
    bad.loc[3, "leg"] += 1                                     # integers compared exactly
    d = gd.compare(frame, bad)
    assert any(x.startswith("ye_m: 1 of") for x in d) and any("leg:" in x for x in d)
    nan = frame.copy()
    nan.loc[2, "s1"] = np.nan                                  # a NaN where there was a value
    assert any("s1:" in x for x in gd.compare(frame, nan))
