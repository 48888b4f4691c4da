"""The CI sweep (scenarios/sweeps/ci.toml): its plan, its gate bounds, and the gated run itself.

The run is marked ``sweep``: ``.ci/run`` gives ``--sweeps``, so a guidance regression that
fails a KPI gate fails CI. The fast tests check that the sweep covers the whole programme and
that its settle-time bounds are the ones its header derives (an independent integral).
"""
from __future__ import annotations

import math
import os
import time

import numpy as np
import pytest
from scipy.integrate import quad

from harness import batch as sw
from harness.api import prepare_scenario
from harness.config.scenario import (SCENARIO_DIR, initial_course_error_rad, law_params,
                                     law_surface)

CI = sw.SWEEP_DIR / "ci.toml"

#: The robustness requirement of ci.toml: settle within this many times the on-surface time.
SETTLE_FACTOR = 2.0
#: Gate values are written rounded up to 0.1 s; the recomputed bound must match to this.
BOUND_ROUNDING_S = 0.1
#: Time the CI sweep may take on a 2-core machine, s (the issue: "~6 minutes on 2 cores").
CI_BUDGET_S = 360.0


def on_surface_settle_time_s(ye0_m: float, vg_m_s: float, c1: float, c2_per_m: float,
                             band_m: float) -> float:
    """Time for (6.34) to slide on s1 = 0 from |ye0| to the band, s.

    On the surface χe = −c1 atan(c2 ye), so ẏe = Vg sin χe (3.16) and
    T = ∫ dy / (Vg sin(c1 atan(c2 y))) from band to |ye0|.
    """
    return quad(lambda y: 1.0 / (vg_m_s * math.sin(c1 * math.atan(c2_per_m * y))),
                band_m, abs(ye0_m))[0]


@pytest.fixture(scope="module")
def ci() -> sw.Sweep:
    return sw.load_sweep(CI)


def test_ci_sweep_flies_every_scenario_file(ci):
    have = sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))
    assert sorted(ci.scenarios) == have, "ci.toml must list every scenario of scenarios/"


def test_ci_robustness_covers_the_issue_grid(ci):
    runs = [r for r in ci.runs() if r.group != "scenarios"]
    ye = {prepare_scenario(r.scenario, overrides=r.scenario_overrides).initial.ye_m
          for r in runs}
    assert {100.0, -100.0, 2500.0, -2500.0} <= ye                  # 100 m to 2.5 km, both sides
    dirs = {r.overrides["wind.from_deg"] for r in runs if r.overrides.get("wind.speed_m_s") == 10}
    assert len(dirs) == 8                                            # eight directions at 10 m/s
    assert max(r.overrides.get("wind.speed_m_s", 0.0) for r in runs) == 10.0
    assert {r.overrides.get("sensors.groundspeed_scale") for r in runs} >= {0.9, 1.1}


def test_ci_settle_bounds_are_twice_the_on_surface_time(ci):
    """Each robustness settle gate = 2 T_surface(|ye0|, TAS − |wind|), worst run of its group."""
    runs = ci.runs()
    checked = 0
    for g in ci.gates:
        if g.metric != "settle_time_10m_s" or "scenarios" in g.groups:
            continue
        need = 0.0
        longest_ok = math.inf
        for r in runs:
            if not g.applies(r.group, r.scenario):
                continue
            sc = prepare_scenario(r.scenario, overrides=r.scenario_overrides)
            p = law_params(sc)
            surf = law_surface(sc)          # the (5.1) surface the law declares
            assert surf.form == "atan"
            wind = math.hypot(sc.disturbances.wind_n_m_s, sc.disturbances.wind_e_m_s)
            t = on_surface_settle_time_s(sc.initial.ye_m, sc.initial.tas_m_s - wind, surf.c1,
                                         surf.c2_per_m, sc.metrics.settle_threshold_m)
            need = max(need, SETTLE_FACTOR * t)
            longest_ok = min(longest_ok, sc.sim.duration_s)
            # the run starts on the surface, as the bound assumes
            assert sc.initial.chie_on_sliding_surface
            assert initial_course_error_rad(sc) == pytest.approx(
                -p.c1 * math.atan(p.c2 * sc.initial.ye_m))
        assert need > 0.0, f"gate {g.name} selects no run"
        assert g.max == pytest.approx(math.ceil(need / BOUND_ROUNDING_S) * BOUND_ROUNDING_S,
                                      abs=1e-9), g.name
        # the steady window (last third) starts after the bound
        assert longest_ok * (2.0 / 3.0) >= g.max, g.name
        checked += 1
    assert checked >= 7


def test_the_law_defaults_run_is_the_scenario_flown_with_the_law_s_defaults(ci):
    """The law_defaults block replaces the scenario's guidance.params by the settings in which
    it departs from the law's defaults: with the defaults as shipped it must resolve to the
    scenario's own parameters (ci.toml says "the scenario's own flight, bit for bit"), and it
    must set nothing else, or a change of a default would not fly. The law's defaults are
    section 7.5.1's gains, which the scenario writes out: a default changed on purpose, or a
    scenario gain, fails here until the block (and the bounds of its gates) are revisited."""
    import dataclasses

    from guidance.laws import LAWS
    runs = [r for r in ci.runs() if r.group == "law_defaults"]
    assert runs
    for r in runs:
        sc_own = prepare_scenario(r.scenario)
        sc_def = prepare_scenario(r.scenario, overrides=r.scenario_overrides)
        assert set(r.scenario_overrides) == {"guidance.params"}
        assert law_params(sc_def) == law_params(sc_own), r.scenario
        # what the block sets differs from the law's defaults (else it need not be set)
        defaults = LAWS[sc_own.guidance.law].params_type
        dflt = {f.name: f.default for f in dataclasses.fields(defaults)}
        for k, v in r.scenario_overrides["guidance.params"].items():
            assert dflt[k] != v, f"law_defaults sets {k} = {v}, the law's own default"


def test_on_surface_time_reproduces_the_thesis_straight_flights():
    # sections 6.4.1.1/6.4.1.2: 108 m -> 10 m in ~6.5 s, 500 m in ~19 s at about 35 m/s
    assert on_surface_settle_time_s(108.0, 35.0, 0.9, 0.012, 10.0) == pytest.approx(6.5, abs=1.0)
    assert on_surface_settle_time_s(500.0, 35.0, 0.9, 0.012, 10.0) == pytest.approx(19.0, abs=1.0)
    # and by hand near the path: sin(c1 atan(c2 y)) ~ c1 c2 y, T ~ ln(y0/10) / (Vg c1 c2)
    # (from 2 m to 1 m, c2 y <= 0.024, the small-angle error is below 0.1 %)
    approx = np.log(2.0 / 1.0) / (35.0 * 0.9 * 0.012)
    assert on_surface_settle_time_s(2.0, 35.0, 0.9, 0.012, 1.0) == pytest.approx(approx,
                                                                                 rel=1e-3)


@pytest.mark.sweep
def test_ci_sweep_passes_its_gates(tmp_path):
    t0 = time.perf_counter()
    res = sw.run_sweep(ci_sweep := sw.load_sweep(CI), out_dir=tmp_path / "ci",
                       workers=os.cpu_count() or 1, progress=False)
    wall = time.perf_counter() - t0
    print(f"ci sweep: {len(res.table)} runs, {wall:.1f} s wall on {os.cpu_count()} cores")
    assert len(res.table) == len(ci_sweep.runs())
    assert res.passed, "\n".join(f.text() for f in res.failures)
    assert wall < CI_BUDGET_S, f"the CI sweep took {wall:.0f} s, over its {CI_BUDGET_S:.0f} s budget"
