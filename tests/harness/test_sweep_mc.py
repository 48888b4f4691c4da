"""Monte Carlo sweeps: dispersions, probabilistic gates, the report, timeouts with a grace.

The statistics are checked against values that do not come from the code under test: the
closed forms of the Clopper-Pearson bound at k = 0 and k = n, the binomial tail that defines
it, and the two-sided 95 % intervals of the published tables (e.g. 9/10: 0.555-0.9975). The
machinery uses stand-in jobs (module-level, so spawn workers import them); the small real
Monte Carlo (mc_lateral.toml cut to 10 draws x 2 laws) runs under ``--sweeps``.
"""
from __future__ import annotations

import math
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import binom

from harness import batch as sw
from harness.batch import stats
from harness.batch.dispersions import Dispersion, draws

#: Agreement with a closed form or a table value printed to 4 digits.
TABLE_TOL = 5e-4
#: Agreement of two evaluations of the same exact formula.
EXACT_TOL = 1e-9


# ------------------------------------------------------------------------------ statistics
@pytest.mark.parametrize("n, c", [(10, 0.9), (45, 0.9), (250, 0.9), (59, 0.95), (1000, 0.99)])
def test_clopper_pearson_closed_forms_at_k_0_and_n(n, c):
    # k = n: P(Binomial(n, p) >= n) = p^n = 1 - c  ->  p_L = (1 - c)^(1/n)
    assert stats.clopper_pearson_lower(n, n, c) == pytest.approx((1 - c) ** (1 / n),
                                                                 abs=EXACT_TOL)
    # k = 0: P(Binomial(n, p) <= 0) = (1 - p)^n = 1 - c  ->  p_U = 1 - (1 - c)^(1/n)
    assert stats.clopper_pearson_upper(0, n, c) == pytest.approx(1 - (1 - c) ** (1 / n),
                                                                 abs=EXACT_TOL)
    assert stats.clopper_pearson_lower(0, n, c) == 0.0


def test_clopper_pearson_against_table_values_and_the_binomial_tail():
    # two-sided 95 % Clopper-Pearson intervals (each side 97.5 %) as tabulated
    for k, n, lo, hi in [(9, 10, 0.5550, 0.9975), (5, 10, 0.1871, 0.8129),
                         (0, 10, 0.0, 0.3085), (10, 10, 0.6915, 1.0)]:
        assert stats.clopper_pearson_lower(k, n, 0.975) == pytest.approx(lo, abs=TABLE_TOL)
        assert stats.clopper_pearson_upper(k, n, 0.975) == pytest.approx(hi, abs=TABLE_TOL)
    # the definition: at p_L the chance of k or more successes is exactly 1 - c
    for k, n, c in [(237, 250, 0.9), (48, 50, 0.95), (3, 7, 0.8)]:
        p = stats.clopper_pearson_lower(k, n, c)
        assert binom.sf(k - 1, n, p) == pytest.approx(1 - c, abs=1e-7)
    with pytest.raises(ValueError, match="confidence"):
        stats.clopper_pearson_lower(3, 5, 1.0)


def _rows(values, variant=None, status="completed"):
    return [{"run_id": f"{i:04d}", "group": "mc", "scenario": "s", "status": status,
             "variant": variant, "x": v} for i, v in enumerate(values)]


@pytest.mark.parametrize("n, k", [(45, 45), (44, 44), (100, 99), (100, 98), (200, 196),
                                  (200, 195), (500, 485), (500, 484)])
def test_probability_gate_passes_exactly_when_the_binomial_tail_says_so(n, k):
    gate = sw.Gate("p", "x", "r", max=25.0, probability=0.95, confidence=0.90)
    rows = _rows([10.0] * k + [30.0] * (n - k))
    (v,) = sw.evaluate_probabilistic(rows, [gate])
    # independent verdict: p_L >= 0.95 iff P(Binomial(n, 0.95) >= k) <= 0.10
    expected = binom.sf(k - 1, n, 0.95) <= 0.10
    assert (v.n, v.k, v.passed) == (n, k, expected)
    assert v.estimate == pytest.approx(k / n)
    assert v.text().startswith(f"GATE {'PASS' if expected else 'FAIL'} p: P(x <= 25")
    assert ">= 0.95 at 90 % confidence: estimate" in v.text()
    assert f"({k}/{n})" in v.text() and f"n = {n}" in v.text() and "lower 90 % bound" in v.text()


def test_45_clean_runs_pass_and_44_do_not():
    gate = sw.Gate("p", "x", "r", max=25.0, probability=0.95, confidence=0.90)
    assert sw.evaluate_probabilistic(_rows([1.0] * 45), [gate])[0].passed      # 0.9501
    assert not sw.evaluate_probabilistic(_rows([1.0] * 44), [gate])[0].passed  # 0.9490
    assert stats.min_samples_upper(0.95, 0.90) == 45


def _mc_rows(xs, variant, scenario="c.toml", group="mc"):
    return [{"run_id": f"{variant}{i}", "group": group, "scenario": scenario,
             "status": "completed", "variant": variant, "draw": i, "x": x}
            for i, x in enumerate(xs)]


def test_a_gate_over_runs_that_share_their_draws_is_judged_on_each_set():
    # two laws fly the same 250 draws: pooled, 249/250 + 250/250 = 499/500 gave the bound
    # 0.9922 >= 0.99 and a PASS for the law that alone fails (0.9845)
    gate = sw.Gate("p", "x", "r", max=25.0, probability=0.99, confidence=0.90)
    rows = _mc_rows([1.0] * 249 + [30.0], "a") + _mc_rows([1.0] * 250, "b")
    va, vb = sw.evaluate_probabilistic(rows, [gate])
    # independent: one-sided Clopper-Pearson lower bound = beta.ppf(1 - c, k, n - k + 1)
    from scipy.stats import beta
    assert (va.label, va.n, va.k) == ("p [variant a]", 250, 249)
    assert va.bound == pytest.approx(beta.ppf(0.10, 249, 2), rel=1e-9) and not va.passed
    assert (vb.label, vb.n, vb.k, vb.passed) == ("p [variant b]", 250, 250, True)
    assert va.text().startswith("GATE FAIL p [variant a]: ")
    # the scenarios of one block share their draws too; distinct draws stay one set
    rows = _mc_rows([1.0] * 45, "a", "c400.toml") + _mc_rows([1.0] * 45, "a", "c800.toml")
    assert [v.label for v in sw.evaluate_probabilistic(rows, [gate])] == [
        "p [scenario c400]", "p [scenario c800]"]
    (one,) = sw.evaluate_probabilistic(_mc_rows([1.0] * 45, "a"), [gate])
    assert one.label == "p" and one.n == 45
    # grid runs (no draw index) stay pooled, as before: without a draw column, or with the
    # -1 the table writes outside Monte Carlo blocks of a sweep that has one
    (grid,) = sw.evaluate_probabilistic(_rows([1.0] * 45), [gate])
    assert grid.label == "p" and grid.n == 45
    rows = [{**r, "draw": -1, "scenario": sc} for sc in ("a.toml", "b.toml")
            for r in _rows([1.0] * 45)]
    (grid,) = sw.evaluate_probabilistic(rows, [gate])
    assert grid.label == "p" and grid.n == 90


def test_quantile_gate_is_the_order_statistic_and_agrees_with_the_probability_gate():
    rng = np.random.default_rng(7)
    x = rng.lognormal(1.0, 0.5, size=200)
    q, c = 0.95, 0.90
    r = stats.quantile_rank_upper(200, q, c)
    # independent: the least r with P(Binomial(200, 0.95) <= r - 1) >= 0.9
    assert r == next(j for j in range(1, 201) if binom.cdf(j - 1, 200, q) >= c)
    assert stats.quantile_upper_bound(x, q, c) == np.sort(x)[r - 1]
    for b in np.quantile(x, [0.9, 0.94, 0.95, 0.96, 0.97, 0.98, 0.99]):
        qg = sw.Gate("q", "x", "r", max=float(b), quantile=q, confidence=c)
        pg = sw.Gate("p", "x", "r", max=float(b), probability=q, confidence=c)
        vq, vp = sw.evaluate_probabilistic(_rows(x), [qg, pg])
        assert vq.passed == vp.passed, b
    # a run that did not complete is the worst value: one terminated run among 45 fails it
    g = sw.Gate("q", "x", "r", max=100.0, quantile=0.95, confidence=0.90)
    rows = _rows([1.0] * 44) + _rows([1.0], status="terminated")
    (v,) = sw.evaluate_probabilistic(rows, [g])
    assert not v.passed and v.bound == math.inf and v.k == 45
    (v,) = sw.evaluate_probabilistic(_rows([1.0] * 44), [g])      # too few for 90 %
    assert not v.passed and v.k == 0 and "too small" in v.text()


def test_paired_tests_and_rank_sensitivities():
    assert stats.sign_test([1.0, 2.0, -1.0, 0.0, 3.0]) == (3, 1, pytest.approx(0.625))
    rng = np.random.default_rng(1)
    X = rng.random((300, 3))
    y = 5 * X[:, 0] - 2 * X[:, 1] + 0.05 * rng.standard_normal(300)
    pr = stats.prcc(X, y)
    assert pr[0] > 0.9 and pr[1] < -0.8 and abs(pr[2]) < 0.2
    assert stats.spearman(X[:, 0], y) > 0.8
    assert stats.wilcoxon_test(rng.normal(1.0, 0.3, 40)) < 1e-6


def test_correlation_ratio_sees_what_rank_correlations_miss():
    rng = np.random.default_rng(3)
    x = rng.uniform(0.9, 1.1, 250)            # e.g. a ground-speed scale about 1
    v_shape = np.abs(x - 1.0) + 0.002 * rng.standard_normal(250)
    eta, null = stats.correlation_ratio(x, v_shape)
    assert abs(stats.spearman(x, v_shape)) < 0.2 and abs(stats.prcc(x[:, None], v_shape)[0]) < 0.2
    assert eta > 0.8 and null == pytest.approx(9 / 249)      # 10 bins, 250 points
    # no effect: with y independent of x, (n - 1) eta^2 is about chi-square with b - 1 = 9
    # degrees of freedom, so eta^2 has mean 9/249 = 0.036 and sd sqrt(2*9)/249 = 0.017. The
    # mean of 50 draws then has an sd of 0.0024 (rel 0.067): rel 0.35 is 5 of those; and
    # 5 x the level is chi-square 45 on 9 degrees of freedom, p ~ 1e-6 per draw
    etas = [stats.correlation_ratio(rng.random(250), rng.random(250))[0] for _ in range(50)]
    assert np.mean(etas) == pytest.approx(null, rel=0.35) and max(etas) < 5 * null
    # independent value: with a two-valued x the bins are its two groups, and the ratio is
    # the squared (point-biserial) Pearson correlation of y with x
    g = np.repeat([0.0, 1.0], 125)
    y = g + rng.standard_normal(250)
    eta2, _ = stats.correlation_ratio(g, y, bins=2)
    assert eta2 == pytest.approx(np.corrcoef(g, y)[0, 1] ** 2, rel=1e-12)
    assert stats.correlation_ratio(np.ones(50), y[:50]) == (pytest.approx(np.nan, nan_ok=True),
                                                         pytest.approx(np.nan, nan_ok=True))


# ------------------------------------------------------------------------------ dispersions
def test_distributions_samplers_and_seeds():
    ds = [Dispersion("a", "uniform", (("low", -2.0), ("high", 3.0))),
          Dispersion("b", "normal", (("mean", 1.0), ("std", 0.5))),
          Dispersion("c", "truncnorm", (("mean", 0.0), ("std", 1.0), ("low", -0.5),
                                         ("high", 2.0))),
          Dispersion("d", "loguniform", (("low", 0.1), ("high", 10.0))),
          Dispersion("e", "choice", (("values", ("x", "y")), ("weights", (3.0, 1.0))))]
    n = 2000
    for sampler in ("random", "lhs", "sobol"):
        vals, seeds = draws(ds, n, sampler, 5)
        a = np.array([v["a"] for v in vals])
        b = np.array([v["b"] for v in vals])
        c = np.array([v["c"] for v in vals])
        d = np.array([v["d"] for v in vals])
        assert a.min() >= -2 and a.max() <= 3
        assert b.mean() == pytest.approx(1.0, abs=0.05) and b.std() == pytest.approx(0.5, rel=0.08)
        assert c.min() >= -0.5 and c.max() <= 2.0
        assert np.median(np.log10(d)) == pytest.approx(0.0, abs=0.1)
        assert sum(v["e"] == "x" for v in vals) / n == pytest.approx(0.75, abs=0.04)
        assert len(set(seeds)) == n and all(0 <= s < 2**63 for s in seeds)
        assert draws(ds, n, sampler, 5) == (vals, seeds)        # same seed, same draws
        assert draws(ds, n, sampler, 6)[0] != vals
    vals, _ = draws(ds[:1], 10, "lhs", 3)                      # one draw per stratum
    strata = sorted(int((v["a"] + 2) / 5 * 10) for v in vals)
    assert strata == list(range(10))


def _mc(**grid):
    g = {"name": "mc", "mode": "montecarlo", "scenarios": ["circle_400m_6_35"], "samples": 3,
         "dispersions": {"initial.ye_m": {"dist": "uniform", "low": 50.0, "high": 150.0},
                         "wind.speed_m_s": {"dist": "uniform", "low": 0.0, "high": 5.0},
                         "wind.from_deg": {"dist": "uniform", "low": 0.0, "high": 360.0}},
         "set": {"sim.duration_s": 3.0}}
    g.update(grid)
    return g


def test_montecarlo_block_flies_every_variant_on_the_same_draws():
    s = sw.sweep_from_dict({"name": "m", "seed": 11, "grids": [_mc(
        params={"guidance.law": ["smc_lateral", "park_l1"],
                "guidance.params": [{"c1": 0.9, "c2": 0.012, "k": 0.24, "eps": 0.7},
                                    {"l1_m": 100.0}]},
        variant_names=["smc", "park"])]}, file="m.toml")
    runs = s.runs()
    assert [(r.draw, r.variant) for r in runs] == [(i, v) for i in range(3)
                                                   for v in ("smc", "park")]
    for a, b in zip(runs[::2], runs[1::2]):
        keys = ("initial.ye_m", "wind.speed_m_s", "wind.from_deg", "sim.seed")
        assert [a.overrides[k] for k in keys] == [b.overrides[k] for k in keys]
        assert a.overrides["guidance.law"] != b.overrides["guidance.law"]
        # the derived wind keys were dispersed and became the NED components
        spd, frm = a.overrides["wind.speed_m_s"], math.radians(a.overrides["wind.from_deg"])
        assert a.scenario_overrides["disturbances.wind_n_m_s"] == pytest.approx(
            -spd * math.cos(frm))
    assert len({r.overrides["sim.seed"] for r in runs}) == 3
    again = sw.sweep_from_dict(s.raw, file="m.toml").runs()
    assert [r.to_json() for r in again] == [r.to_json() for r in runs]
    other = sw.sweep_from_dict(dict(s.raw, seed=12), file="m.toml").runs()
    assert other[0].overrides["initial.ye_m"] != runs[0].overrides["initial.ye_m"]


@pytest.mark.parametrize("grid, match", [
    ({"samples": 0}, r"grids\.0\.samples': expected an integer in \[1,"),
    ({"sampler": "halton"}, r"grids\.0\.sampler': expected one of 'random', 'lhs', 'sobol'"),
    ({"dispersions": {"initial.ye_m": {"dist": "gauss"}}},
     r"grids\.0\.dispersions\.initial\.ye_m\.dist': expected one of uniform"),
    ({"dispersions": {"initial.ye_m": {"dist": "normal", "mean": 0.0}}},
     r"grids\.0\.dispersions\.initial\.ye_m\.std': expected a value"),
    ({"dispersions": {"initial.ye_m": {"dist": "uniform", "low": 5.0, "high": 1.0}}},
     r"grids\.0\.dispersions\.initial\.ye_m\.high': expected high > low"),
    ({"dispersions": {"initial.ye_m": {"dist": "loguniform", "low": 0.0, "high": 1.0}}},
     r"grids\.0\.dispersions\.initial\.ye_m\.low': expected low > 0"),
    ({"dispersions": {"initial.ye_typo": {"dist": "uniform", "low": 0.0, "high": 1.0}}},
     r"field 'initial\.ye_typo': expected a known key"),
    ({"set": {"initial.ye_m": 3.0, "sim.duration_s": 3.0}},
     r"grids\.0\.dispersions\.initial\.ye_m': expected a key dispersed, set or in params"),
])
def test_bad_montecarlo_fields_name_the_field(grid, match):
    with pytest.raises(ValueError, match=match):
        sw.sweep_from_dict({"name": "m", "grids": [_mc(**grid)]}, file="m.toml")


@pytest.mark.parametrize("gate, match", [
    ({"probability": 0.95, "max": 1.0}, r"gates\.0\.confidence': expected the confidence"),
    ({"probability": 1.5, "max": 1.0, "confidence": 0.9}, r"gates\.0\.probability': expected a "
                                                         r"number in \(0, 1\)"),
    ({"quantile": 0.95, "max": 1.0, "min": 0.0, "confidence": 0.9}, r"gates\.0\.min': expected "
                                                                    r"one side"),
    ({"max": 1.0, "confidence": 0.9}, r"gates\.0\.confidence': expected confidence only"),
    ({"max": 1.0, "variants": ["nope"]}, r"gates\.0\.variants\.0': expected a variant"),
])
def test_bad_probabilistic_gates_name_the_field(gate, match):
    raw = {"name": "m", "grids": [_mc()],
           "gates": [{"name": "g", "metric": "settle_time_10m_s", "reason": "r", **gate}]}
    with pytest.raises(ValueError, match=match):
        sw.sweep_from_dict(raw, file="m.toml")


@pytest.mark.parametrize("name", ["../../x", "a/b", ".hidden", "..", "x\\y"])
def test_sweep_name_cannot_leave_runs(name):
    with pytest.raises(ValueError, match=r"field 'name': expected a name of letters"):
        sw.sweep_from_dict({"name": name, "scenarios": ["straight_108m"]}, file="n.toml")


# ------------------------------------------------------------------------------ machinery
def job_from_draw(scenario, overrides, out_dir):
    """Stand-in run: a metric that is a deterministic function of the draw."""
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    ye = overrides["initial.ye_m"]
    seed = overrides["sim.seed"]
    return {"status": "completed", "reason": "", "wall_time_s": time.perf_counter() % 1,
            "metrics": {"settle_time_10m_s": ye / 10.0 + (seed % 1000) / 1e4,
                        "steady_ye_max_m": math.sqrt(ye)}}


def _table_without_wall(res):
    return res.table.drop(columns=list(sw.table.WALL_COLUMNS))


def test_same_table_with_one_and_two_workers(tmp_path):
    raw = {"name": "m", "seed": 3, "grids": [_mc(samples=12)],
           "gates": [{"name": "p", "metric": "settle_time_10m_s", "max": 20.0,
                      "probability": 0.8, "confidence": 0.9, "reason": "r"},
                     {"name": "q", "metric": "steady_ye_max_m", "max": 13.0,
                      "quantile": 0.8, "confidence": 0.9, "reason": "r"}]}
    s = sw.sweep_from_dict(raw, file="m.toml")
    a = sw.run_sweep(s, out_dir=tmp_path / "a", workers=1, progress=False, run_fn=job_from_draw,
                     report=False)
    b = sw.run_sweep(s, out_dir=tmp_path / "b", workers=2, progress=False, run_fn=job_from_draw,
                     report=False)
    assert _table_without_wall(a).equals(_table_without_wall(b))
    assert [v.to_json() for v in a.verdicts] == [v.to_json() for v in b.verdicts]
    assert list(a.table.columns[7:9]) == ["draw", "variant"]
    import json
    g = json.loads((tmp_path / "a" / "gates.json").read_text())
    assert [p["gate"] for p in g["probabilistic"]] == ["p", "q"]
    assert all({"estimate", "bound", "n", "passed", "text"} <= set(p) for p in g["probabilistic"])


def job_slow(scenario, overrides, out_dir):
    """Stand-in run that takes ``overrides['sleep']`` s; with ``term = 'write'`` a SIGTERM
    makes it return as the runner does (files written, ``interrupted``), with
    ``term = 'ignore'`` it ignores SIGTERM (so only SIGKILL ends it)."""
    class _Term(Exception):
        pass

    def _raise(signum, frame):
        raise _Term()
    if overrides.get("term") == "write":
        signal.signal(signal.SIGTERM, _raise)
    elif overrides.get("term") == "ignore":
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        time.sleep(overrides["sleep"])
    except _Term:
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        (Path(out_dir) / "run.json").write_text('{"status": "interrupted"}')
        return {"status": "interrupted", "reason": "SIGTERM", "wall_time_s": 0.0,
                "metrics": {"settle_time_10m_s": 1.5}}
    return {"status": "completed", "reason": "", "wall_time_s": 0.0, "metrics": {}}


def test_timeout_sends_sigterm_waits_the_grace_then_kills(tmp_path):
    jobs = [("s", {"sleep": 60.0, "term": "write"}, str(tmp_path / "w")),
            ("s", {"sleep": 60.0, "term": "ignore"}, str(tmp_path / "i")),
            ("s", {"sleep": 0.1}, str(tmp_path / "ok"))]
    t0 = time.monotonic()
    res = sw.execute(jobs, workers=2, run_timeout_s=3.0, grace_s=1.0, run_fn=job_slow)
    assert time.monotonic() - t0 < 30.0
    assert [r["status"] for r in res] == ["timeout", "timeout", "completed"]
    assert "the run wrote its files (interrupted)" in res[0]["reason"]
    assert res[0]["metrics"] == {"settle_time_10m_s": 1.5}          # what it wrote is kept
    assert (tmp_path / "w" / "run.json").is_file()
    assert "still running, worker killed" in res[1]["reason"]
    assert all("run_timeout_s = 3 s" in r["reason"] for r in res[:2])


# ------------------------------------------------------------------------------ real runs
@pytest.mark.sweep
def test_small_mc_lateral_sweep_report_and_bounds(tmp_path, capsys):
    # mc_lateral.toml cut to 10 draws x 2 laws = 20 runs, flown as the file says otherwise
    import tomllib
    raw = tomllib.loads((sw.SWEEP_DIR / "mc_lateral.toml").read_text())
    raw["grids"][0]["samples"] = 10
    s = sw.sweep_from_dict(raw, file="mc_lateral_small.toml")
    res = sw.run_sweep(s, out_dir=tmp_path / "mc", workers=2, progress=False)
    t = res.table
    assert len(t) == 20 and set(t["variant"]) == {"smc_6_35", "ardupilot_l1"}
    assert (t["status"] == "completed").all(), t[["run_id", "status", "reason"]]
    # 'completes' selects both laws, which fly the same draws: judged on each law's runs
    assert [v.label for v in res.verdicts] == [
        "completes [variant smc_6_35]", "completes [variant ardupilot_l1]", "settle_25s",
        "band_p95_8m", "band_p95_l1_20m"]
    assert [v.n for v in res.verdicts] == [10] * 5
    for v in res.verdicts:
        assert f"n = {v.n}" in v.text() and "bound" in v.text()
    # 10 runs cannot show p >= 0.95 at 90 % (needs 45): the bound says so
    settle = next(v for v in res.verdicts if v.gate == "settle_25s")
    assert settle.n == 10 and not settle.passed and settle.bound < 0.95
    html = (tmp_path / "mc" / "report.html").read_text()
    for part in ("Gates", "Worst runs", "Sensitivities", "η²", "Paired comparison",
                 "settle_time_10m_s", "wind.speed_m_s", "faults.aero_factors.Cm"):
        assert part in html, part
    pngs = sorted(p.name for p in (tmp_path / "mc" / "report").glob("*.png"))
    assert "paired.png" in pngs and "kpi0_dist.png" in pngs
    worst = t.sort_values("settle_time_10m_s").iloc[-1]
    assert f"href='{worst['run_dir']}/'" in html


def _paired_table():
    """Two laws on the same 6 draws: b settles on every draw and beats a on the 3 where a
    settles too; a never settles on the other 3 (NaN), and the signed KPI y is gated |y|."""
    import pandas as pd
    rows = []
    for d in range(6):
        a_settle = 30.0 + d if d < 3 else math.nan
        rows.append({"run_id": f"{2 * d:04d}", "group": "mc", "scenario": "c.toml",
                     "status": "completed", "variant": "a", "draw": d, "run_dir": "runs/x",
                     "settle_time_10m_s": a_settle, "y_m": -10.0 - d})
        rows.append({"run_id": f"{2 * d + 1:04d}", "group": "mc", "scenario": "c.toml",
                     "status": "completed", "variant": "b", "draw": d, "run_dir": "runs/x",
                     "settle_time_10m_s": 5.0 + d, "y_m": 2.0})
    return pd.DataFrame(rows)


def test_the_paired_comparison_counts_the_draws_only_one_law_has_a_value_on():
    # the draws where one side never settled were dropped without a word: "n pairs 3,
    # p = 0.25" for a law that did better on all 6 draws
    from harness.batch.gates import Gate
    from harness.batch.report import _paired
    gates = [Gate("y", "y_m", "r", max=5.0, use_abs=True)]
    got = {e["kpi"]: e for e in _paired(_paired_table(), ["settle_time_10m_s", "y_m"], gates)}
    s = got["settle_time_10m_s"]
    assert (s["draws"], s["n"], s["only_a"], s["only_b"], s["neither"]) == (6, 3, 0, 3, 0)
    assert s["b_lower"] == 3 and s["median"] == -25.0      # (5 + d) - (30 + d), d = 0..2
    # |y| is what the gate judges: b's |2| against a's |-10 - d|, lower on all 6
    y = got["y_m"]
    assert y["n"] == 6 and y["b_lower"] == 6 and y["median"] == 2.0 - 12.5


def test_the_cdf_is_over_every_run_flown_and_abs_gates_rank_by_abs(tmp_path):
    # the CDF reached 1 over the runs with a value alone, and a use_abs gate's worst runs
    # were ranked by the signed value (the runs that failed |y| <= 5 left out of the list)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from harness.batch import report
    from harness.batch.gates import Gate
    seen = {}
    real_step = matplotlib.axes.Axes.step

    def step(self, x, y, *a, **k):
        seen[k.get("label")] = (list(x), list(y))
        return real_step(self, x, y, *a, **k)
    matplotlib.axes.Axes.step = step
    try:
        report._fig_dist("settle_time_10m_s", _paired_table(), [], [], tmp_path / "d.png")
    finally:
        matplotlib.axes.Axes.step = real_step
        plt.close("all")
    xa, ya = seen["a (of 6 runs)"]
    assert xa == [30.0, 31.0, 32.0] and ya[-1] == 0.5        # 3 of 6 runs with a value
    assert seen["b (of 6 runs)"][1][-1] == 1.0
    t = _paired_table()
    gates = [Gate("y", "y_m", "r", max=5.0, use_abs=True)]
    assert report._values(t, "y_m", gates).tolist() == t["y_m"].abs().tolist()
    assert report._values(t, "y_m", []).tolist() == t["y_m"].tolist()


def test_allow_status_counts_in_probabilistic_gates_as_its_text_says():
    # "(of a run that completed or terminated)" was printed over a count of completed runs
    rows = _rows([1.0] * 44) + _rows([1.0], status="terminated")
    p = sw.Gate("p", "x", "r", max=2.0, probability=0.95, confidence=0.90,
                allow_status=("completed", "terminated"))
    (v,) = sw.evaluate_probabilistic(rows, [p])
    assert (v.k, v.n, v.passed) == (45, 45, True) and "(45/45)" in v.text()
    q = sw.Gate("q", "x", "r", max=2.0, quantile=0.95, confidence=0.90,
                allow_status=("completed", "terminated"))
    (v,) = sw.evaluate_probabilistic(rows, [q])
    assert v.passed and v.bound == 1.0
    # by default a terminated run still fails the event and is the worst value
    (v,) = sw.evaluate_probabilistic(rows, [sw.Gate("p", "x", "r", max=2.0, probability=0.95,
                                                    confidence=0.90)])
    assert (v.k, v.passed) == (44, False)


def test_sensitivities_are_of_the_magnitude_a_use_abs_gate_judges():
    # y = x + noise: the signed y rises with x, |y| does not (symmetric x); the report printed
    # the signed KPI's Spearman beside a gate on |y|
    import pandas as pd
    from scipy.stats import spearmanr
    from harness.batch.report import _sensitivities
    rng = np.random.default_rng(3)
    x = rng.uniform(-1.0, 1.0, 400)
    y = x + 0.1 * rng.standard_normal(400)
    rows = pd.DataFrame({"status": "completed", "p": x, "y_m": y})
    gate = sw.Gate("g", "y_m", "r", max=5.0, quantile=0.95, confidence=0.9, use_abs=True)
    (rho,), _, _ = _sensitivities("y_m", ["p"], rows, [gate])
    assert rho == pytest.approx(spearmanr(x, np.abs(y)).statistic, abs=1e-12)
    (signed,), _, _ = _sensitivities("y_m", ["p"], rows)
    assert signed == pytest.approx(spearmanr(x, y).statistic, abs=1e-12) and signed > 0.9
