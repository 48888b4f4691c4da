"""Our own value of every known difference with the thesis is pinned, and leaving the pin
fails -- in ``thesis-report`` and in the CI sweep. The regressions of issue 9 fly here.

Pins are regenerated with ``python -m harness.thesis.pins`` (every failure below says so).
"""
from __future__ import annotations

import math
import os

import pytest

from harness import batch as sw
from harness.thesis import pins as tp
from harness.thesis import report as rp
from harness.thesis.programme import ProgrammeRun, run_programme

CI = sw.SWEEP_DIR / "ci.toml"
#: A pinned scenario flown again on the same platform and code is deterministic (one seed
#: spawns every noise source): seed 1 must give back its pinned value to the last digits.
SAME_RUN_REL = 1e-9
REGEN = f"the pins are stale: regenerate them with `{tp.REGENERATE}` and commit pins.json"


@pytest.fixture(scope="module")
def pins():
    p = tp.load_pins()
    assert p, f"no harness/thesis/pins.json: {REGEN}"
    return p


def test_every_known_difference_has_a_current_pin(pins):
    want = {(t.scenario, t.metric) for t in tp.pinned_quantities()}
    assert set(pins) == want, (f"pinned {sorted(set(pins) - want)} are no longer differences, "
                               f"{sorted(want - set(pins))} have no pin: {REGEN}")
    doc = tp.pins_document()
    assert doc["seeds"] == list(tp.PIN_SEEDS), REGEN
    for sc, digest in doc["scenario_sha256"].items():
        assert tp.scenario_digest(sc) == digest, f"scenarios/{sc}.toml changed: {REGEN}"


def test_pin_bands_follow_the_stated_rule(pins):
    for t in tp.pinned_quantities():
        pin = pins[(t.scenario, t.metric)]
        assert sorted(pin.values) == list(tp.PIN_SEEDS)
        lo, hi, m = tp.band(list(pin.values.values()), tp.floor_for(t))
        assert (pin.low, pin.high, pin.margin) == pytest.approx((lo, hi, m), rel=1e-12)
        vals = list(pin.values.values())
        assert m >= max(vals) - min(vals) and m >= tp.floor_for(t)    # never narrower


def test_ci_sweep_gates_every_pin_on_both_sides(pins):
    ci = sw.load_sweep(CI)
    for (sc, metric), pin in pins.items():
        g = [g for g in ci.gates if g.metric == metric and g.scenarios == (sc,)
             and g.min == pin.low and g.max == pin.high]
        assert len(g) == 1, (f"ci.toml has no gate min_from_pin/max_from_pin = {sc!r} on "
                             f"{metric} (add it next to the others)")
        assert g[0].allow_status == ("completed",)


def _target(sc, metric):
    return next(t for t in tp.pinned_quantities() if (t.scenario, t.metric) == (sc, metric))


def test_leaving_the_pin_fails_on_either_side(pins):
    (sc, metric), pin = next(iter(pins.items()))
    t = _target(sc, metric)
    mid = 0.5 * (pin.low + pin.high)
    base = f"differs: {t.difference}"
    assert rp.pinned_verdict(t, mid, base, pins)[0] == base
    for v, side in ((pin.high + 1.0, "above"), (pin.low - 1.0, "below")):
        verdict, band = rp.pinned_verdict(t, v, base, pins)
        assert verdict.startswith("FAIL") and side in verdict and tp.REGENERATE in verdict
        assert band == pin.text()
    assert rp.pinned_verdict(t, math.nan, base, pins)[0].startswith("FAIL")
    # no pin at all is a FAIL too: a known difference must have our value beside its cause
    assert rp.pinned_verdict(t, mid, base, {})[0].startswith("FAIL")


def test_circle_800m_6_34_tolerance_is_below_its_own_value():
    # a tolerance above the independent value itself would pass a run sitting on the circle
    for t in tp.pinned_targets():
        if t.reference_value is not None and t.comparison == "abs" and t.reference_value:
            assert t.tolerance < abs(t.reference_value), (t.scenario, t.metric)


# ---- flown: seed 1 still gives its pin; the regressions of issue 9 turn red ----------------

def _fly(tmp_path, scenario, overrides):
    rec = run_programme([ProgrammeRun(scenario, scenario, overrides)], tmp_path,
                        workers=1, plots=False)
    return rec


def _verdicts(recs):
    return {r.quantity: r.verdict for r in rp.compare(recs)[recs[0]["label"]]}


def _ci_failures(recs):
    """The CI sweep's failures of these runs: its gates, and (``thesis_targets``) every
    report verdict; each as "gate" or "thesis_targets: metric"."""
    from harness.batch.thesis_gate import evaluate_thesis_targets
    ci = sw.load_sweep(CI)
    assert ci.thesis_targets
    rows = [{"run_id": "r", "group": "scenarios", "scenario": r["scenario"],
             "status": r["status"], **r["metrics"]} for r in recs]
    return ({f.gate for f in sw.evaluate_gates(rows, ci.gates)}
            | {f"{f.gate}: {f.metric}" for f in evaluate_thesis_targets(rows)})


_ci_pin_failures = _ci_failures


@pytest.mark.sweep
def test_pins_are_current_seed_1_flies_its_pinned_value(pins, tmp_path):
    scen = sorted({sc for sc, _ in pins})
    got = tp.fly_seeds(scen, tmp_path, workers=os.cpu_count() or 1, seeds=(1,))
    for (sc, metric), pin in pins.items():
        v = tp.compared_value(_target(sc, metric), got[sc][1].get(metric))
        assert v == pytest.approx(pin.values[1], rel=SAME_RUN_REL), \
            f"{sc} {metric}: seed 1 flies {v}, pinned {pin.values[1]}: {REGEN}"


@pytest.mark.sweep
def test_feedforward_off_on_circle_800m_6_35_fails(tmp_path):
    """Regression (a): without the feed-forward term the steady band grows from a few metres
    to hundreds. The yaw channel closed this target (a pass: the thesis's ~2 m within 3 m), so
    the report fails it against the thesis's tolerance and the CI sweep's target gate fails."""
    recs = _fly(tmp_path, "circle_800m_6_35", {"guidance.params.feedforward": False})
    assert recs[0]["status"] == "completed"
    v = recs[0]["metrics"]["steady_ye_max_m"]
    assert v > 100.0
    verdict = _verdicts(recs)["steady_ye_max_m"]
    assert verdict.startswith("FAIL"), verdict
    assert "target_circle_800m_6_35_steady_ye_max_m" in _ci_pin_failures(recs)


@pytest.mark.sweep
def test_cut_3d_lateral_reaching_gains_fail(tmp_path):
    """Regression (b): kDelta1 = 0, k1 = 0.005 on 3d_nominal raises the manoeuvre peak and the
    steady error (lateral); their targets are differences without independent values, the
    pins fail them. The vertical ones (angle, sliding variables) are the vertical channel's
    and stay inside their bands."""
    recs = _fly(tmp_path, "3d_nominal", {"guidance.params.k_delta1": 0.0,
                                         "guidance.params.k1": 0.005})
    assert recs[0]["status"] == "completed"
    v = _verdicts(recs)
    fails = _ci_pin_failures(recs)
    for metric in ("manoeuvre_peak_err_m", "steady_pos_err_m"):
        assert v[metric].startswith("FAIL") and "above our pinned band" in v[metric], \
            (metric, recs[0]["metrics"][metric], v[metric])
        assert f"pin_3d_nominal_{metric}" in fails


@pytest.mark.sweep
def test_a_weaker_roll_loop_fails_the_ci_sweep_through_the_thesis_targets(tmp_path):
    """Regression (c), in the inner loops: the roll loop's lead gain halved. straight_108m
    settles 0.5 s later and peaks at 30.6 deg of bank against the thesis's 25 deg (+4.6 deg
    tolerance, targets.py). The report failed it; every CI gate passed it, since none held
    that target: the CI sweep now judges every target (``thesis_targets = true``)."""
    recs = _fly(tmp_path, "straight_108m", {"autopilot.loops.roll.lead.num": [1.323, 10.0]})
    assert recs[0]["status"] == "completed"
    v = _verdicts(recs)["max_abs_phi_ref_deg"]
    assert v.startswith("FAIL"), v
    fails = _ci_failures(recs)
    assert "thesis_targets: max_abs_phi_ref_deg" in fails, fails
    # the unchanged loop passes the same checks (the test can fail both ways)
    base = _fly(tmp_path / "base", "straight_108m", {})
    assert not {f for f in _ci_failures(base) if f.startswith("thesis_targets")}


#: Regressions of a second mutation pass that passed every thesis comparison and CI gate
#: (the guards of harness/thesis/pins.py GUARDS hold them now): scenario, override, guard.
SECOND_PASS = [
    ("circle_400m_6_35", {"guidance.params.k": 0.105}, "steady_ye_rms_m"),
    ("circle_400m_park", {"guidance.params.l1_m": 250.0}, "steady_ye_rms_m"),
    ("piecewise_m500m", {"guidance.params.k_centre": None, "guidance.params.k_outer": None},
     "settle_time_10m_s"),
    ("sharp_turn_135", {"guidance.params.c1": 0.6}, "settle_time_10m_s"),
    ("sim_vs_flight_straight", {"autopilot.loops.yaw.ay_integral_gain_rad_per_m_s":
                                [0.0, 0.0, 0.0]}, "steady_ye_max_m"),
    # a known difference, not a guard: the Table 7.1 load factor's pin had a 0.5 g fallback
    # floor ([2.10, 3.12] g around seeds of 2.60-2.62 g), inside which this n_z loop change
    # (2.35 g) passed; its floor is now the 5 % relative one
    ("lon_p200m_gp0", {"autopilot.loops.nz.command_gain": 0.8}, "steady_nz_max_g"),
]


@pytest.mark.sweep
@pytest.mark.parametrize("scenario, overrides, metric", SECOND_PASS,
                         ids=[f"{s}-{m}" for s, _, m in SECOND_PASS])
def test_a_guarded_regression_fails_the_ci_sweep(tmp_path, scenario, overrides, metric):
    from harness.config.scenario import load_scenario
    params = dict(load_scenario(scenario).guidance.params)
    ov = {k: (params[k.split(".")[-1]] / 2.0 if v is None else v)   # None: the file's, halved
          for k, v in overrides.items()}
    recs = _fly(tmp_path, scenario, ov)
    assert recs[0]["status"] == "completed"
    fails = _ci_failures(recs)
    assert f"pin_{scenario}_{metric}" in fails, (recs[0]["metrics"][metric], fails)
