"""The KPI contract (harness.kpi.check_kpi) on every registered KPI, and the registry's rules."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from harness import kpi


@pytest.mark.parametrize("spec", kpi.all_kpis(), ids=lambda s: "/".join(s.names))
def test_every_registered_kpi_passes_the_contract(spec):
    kpi.check_kpi(spec)


def test_contract_catches_a_kpi_that_breaks_it():
    def not_nan_when_empty(df, run, st):
        return 0.0
    spec = kpi.KpiSpec(("zero_always",), ("",), ("d",), not_nan_when_empty, ("ye_m",), None, "t")
    with pytest.raises(AssertionError, match="zero_always = 0.0 on an empty log"):
        kpi.check_kpi(spec)

    def returns_an_int(df, run, st):
        return {"n_rows": len(df)}
    spec = kpi.KpiSpec(("n_rows",), ("",), ("d",), returns_an_int, (), None, "t")
    with pytest.raises(AssertionError, match="n_rows = 0.0 on an empty log"):
        kpi.check_kpi(spec)


def test_every_kpi_has_a_unit_slot_and_a_description_and_one_name():
    rows = kpi.describe()
    names = [n for n, _, _ in rows]
    assert len(names) == len(set(names))
    assert all(d for _, _, d in rows)


def test_a_name_registered_twice_by_another_function_is_refused():
    with pytest.raises(ValueError, match="'overshoot_m': already registered by harness.kpi"):
        @kpi.kpi("overshoot_m", doc="again")
        def _again(df, run, st):
            return 0.0


def test_registered_kpi_lands_in_compute_metrics_and_can_be_removed():
    @kpi.kpi("test_rows_after_engage", unit="", doc="engaged rows", columns=("ye_m",))
    def _rows(df, run, st):
        e = df[df["guidance_engaged"]]
        return float(len(e)) if len(e) else math.nan
    try:
        t = np.arange(5.0)
        df = pd.DataFrame({"t_s": t, "ye_m": t, "phi_ref_rad": t * 0.0,
                           "guidance_engaged": t >= 2.0})
        assert kpi.compute_metrics(df)["test_rows_after_engage"] == 3.0
        assert "ye_m" in kpi.columns_needed()
    finally:
        kpi.unregister_kpi("test_rows_after_engage")
    assert "test_rows_after_engage" not in kpi.names()


def test_metrics_read_back_only_the_declared_columns():
    need = set(kpi.columns_needed())
    # the built-ins read 13 of the ~60 telemetry columns (issue 11: 9 columns take a tenth of
    # the time and memory of all of them)
    assert {"t_s", "ye_m", "chie_rad", "s1", "s2", "leg", "vg_m_s"} <= need
    assert not need & {"north_m", "east_m", "p_rad_s", "aileron_cmd_rad", "nav_lat_deg"}


def test_check_kpi_takes_a_name_and_says_an_unknown_one():
    # check_kpi("my_kpi") was AttributeError: 'str' object has no attribute 'columns'
    kpi.check_kpi("settle_time_10m_s")
    with pytest.raises(ValueError, match="no KPI named 'no_such_kpi' is registered"):
        kpi.check_kpi("no_such_kpi")


def test_a_kpi_that_returns_none_gets_a_note_saying_so():
    # null in metrics.json with no metrics_notes entry: a gate on it said "no reason recorded"
    from harness.kpi.registry import KpiSettings, RunInfo
    spec = kpi.KpiSpec(("gives_none",), ("",), ("d",), lambda df, run, st: None, (), None, "t")
    vals, notes = spec.compute_noted(pd.DataFrame({"t_s": [0.0]}), RunInfo(), KpiSettings())
    assert math.isnan(vals["gives_none"])
    assert "returned None, with no reason" in notes["gives_none"]
