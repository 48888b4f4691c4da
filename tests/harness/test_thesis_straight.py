"""straight_500m and straight_108m against the thesis's flights (section 6.4.1.1-2).

Values, tolerances and reasons are in :mod:`harness.thesis.targets`; where our result is
known to differ from the thesis, the target says why and gives the independent value checked.
"""
import math

import pytest
from scipy.optimize import brentq

from guidance.units import G0_M_S2 as G_M_S2
from harness.thesis.oracles import on_surface_roll_peak
from harness.thesis.targets import TARGETS, targets_for
from tests.harness.run_helpers import fly


@pytest.fixture(scope="module")
def straight_runs(tmp_path_factory):
    out = {}
    for name in ("straight_500m", "straight_108m"):
        run, res = fly(tmp_path_factory.mktemp(name), scenario=name,
                       duration_s=60.0 if name == "straight_500m" else 40.0)
        assert res.status == "completed", res.reason
        out[name] = run.metrics
    return out


@pytest.mark.parametrize("target", TARGETS, ids=lambda t: f"{t.scenario}:{t.metric}")
def test_straight_path_against_thesis(straight_runs, target):
    ours = straight_runs[target.scenario][target.metric]
    ref = target.reference()
    assert target.check(ours), (f"{target.scenario} {target.metric}: ours {ours:.3g}, "
                                f"checked against {ref:.3g} +/- {target.tolerance:.3g} "
                                f"(thesis {target.thesis_value:g}, {target.source}); "
                                f"{target.reason}")
    if not target.reproduced:
        # the documented difference is real: the thesis's value is outside our tolerance
        assert abs(ours - target.thesis_value) > target.tolerance


def test_every_straight_scenario_has_targets():
    assert {t.metric for t in targets_for("straight_500m")} >= {
        "settle_time_10m_s", "overshoot_m", "max_abs_phi_ref_deg", "ye_at_max_phi_ref_m"}
    assert {t.metric for t in targets_for("straight_108m")} >= {
        "settle_time_10m_s", "max_abs_phi_ref_deg", "ye_at_max_phi_ref_m"}


def test_on_surface_peak_is_fig_6_10():
    # (6.34) on s1 = 0 at 35 m/s: maximum effort near 55-60 m (thesis: ~55 m, Fig. 6.10)
    phi, ye, lo, hi = on_surface_roll_peak(0.9, 0.012, 0.24, 0.7, 35.0)
    assert 50.0 < ye < 65.0 and lo < 55.0 < hi
    # independent: on s1 = 0, with x = atan(c2 ye), u = c1 c2 V²/g cos²x sin(c1 x), whose
    # maximum solves tan x tan(c1 x) = c1 / 2 (du/dx = 0); the grid search must agree to its
    # 0.005 m step, far below 0.01 deg.
    c1, c2, v = 0.9, 0.012, 35.0
    x = brentq(lambda x: math.tan(x) * math.tan(c1 * x) - c1 / 2.0, 1e-6, math.pi / 2 - 1e-6)
    u = c1 * c2 * v * v / G_M_S2 * math.cos(x) ** 2 * math.sin(c1 * x)
    assert phi == pytest.approx(math.degrees(math.atan(u)), abs=0.01)
    assert ye == pytest.approx(math.tan(x) / c2, abs=0.05)
    # and it is the 108 m flight's ~25 deg peak (section 6.4.1.1), read off a plot to ~1 deg
    assert phi == pytest.approx(25.0, abs=1.0)
