"""Each law's sliding motion in the kinematic simulator (3.16)/(3.17)/(3.32), flown through
the real path manager. Expected numbers are the thesis's flight/simulation figures quoted in
the text; the tolerances say how far a point-mass model with a 0.3 s roll lag may be from a
6-DoF aircraft or a flight."""
import math

import numpy as np
import pytest

from guidance.kinematic import KinematicConfig, KinematicState, simulate
from guidance.design.tables import YAK54_AIRFRAME
from guidance.laws import LAWS, PRESETS, make_params
from guidance.path_manager import Loiter, Mission, PathManager, Waypoint, mission_from_local

O = (45.0, 7.0, 500.0)
DEG = math.pi / 180


def fly_straight(law, params, y0, chie0=0.0, t_end=60.0, alt0=500.0, cfg=KinematicConfig()):
    pm = PathManager(mission_from_local(*O, [(-1000, 0, 500), (30000, 0, 500)]))
    return simulate(pm, LAWS[law], params, KinematicState(0.0, y0, alt0, chie0), O, t_end, cfg)


def fly_circle(law, params, radius, wind_e=5.0, t_end=400.0):
    pm = PathManager(Mission(loiter=Loiter(Waypoint(*O), radius, True)))
    st = KinematicState(0.0, -radius, 500.0, 0.0)   # on the circle, west of the centre, heading north
    tr = simulate(pm, LAWS[law], params, st, O, t_end, KinematicConfig(wind_e_m_s=wind_e))
    return tr, float(np.abs(tr.ye_m[tr.t_s > 150.0]).max())


@pytest.mark.parametrize("y0,t10_thesis", [(500.0, 19.0), (108.0, 6.5)])
def test_6_34_from_the_surface_matches_the_flights(y0, t10_thesis):
    """Sections 6.4.1.1-2: 108 m → 10 m in ≈6.5 s, 500 m → 10 m in ≈19 s, peak roll command
    at |ye| ≈ 55 m. Started on the surface χe(0) = −c1 atan(c2 y0) at 35 m/s (docs/thesis-readings.md)."""
    p = make_params(*PRESETS["straight_6_34"])
    tr = fly_straight("smc_lateral", p, y0, -0.9 * math.atan(0.012 * y0), t_end=40.0)
    assert tr.first_time(np.abs(tr.ye_m) < 10.0) == pytest.approx(t10_thesis, rel=0.10)
    i = int(np.argmax(np.abs(tr.phi_ref_rad)))
    assert tr.ye_m[i] == pytest.approx(55.0, abs=8.0)
    assert np.abs(tr.phi_ref_rad).max() <= 35 * DEG
    # sliding: the state stays near s1 = 0 and reaches the origin
    assert np.abs(tr.s1[tr.t_s > 2.0]).max() < 0.1
    assert abs(tr.ye_m[-1]) < 1.0 and abs(tr.chie_rad[-1]) < 0.01


def test_6_34_from_parallel_flight_is_slower():
    """docs/thesis-readings.md: started parallel to the track, k = 0.24 gives a gentle reaching phase."""
    p = make_params(*PRESETS["straight_6_34"])
    on = fly_straight("smc_lateral", p, 500.0, -0.9 * math.atan(6.0), t_end=80.0)
    par = fly_straight("smc_lateral", p, 500.0, 0.0, t_end=80.0)
    assert par.first_time(np.abs(par.ye_m) < 10) > 1.5 * on.first_time(np.abs(on.ye_m) < 10)


@pytest.mark.parametrize("radius", [800.0, 400.0])
def test_6_35_holds_circles_in_wind(radius):
    """Section 6.4.2: with the feed-forward term the flights held ≈2 m (800 m) and ≈5 m
    (400 m) in a ≈5 m/s wind; the point-mass model holds a few metres."""
    tr, err = fly_circle("smc_lateral", make_params(*PRESETS["circle_6_35"]), radius)
    assert err < 6.0
    assert np.abs(tr.phi_ref_rad).max() <= 35 * DEG
    # without the feed-forward term the standing offset is far larger (flights: 55 m, 80 m;
    # the equations give more, see docs/guidance)
    _, err_noff = fly_circle("smc_lateral", make_params(*PRESETS["circle_no_ff"]), radius)
    assert err_noff > 10 * err


#: Both baselines carry the circle's curvature feed-forward (Park: the L1 geometry gives
#: a = V²/R on track; PD: φ = atan(V²/(g R))), so in the point-mass model only the 0.3 s roll
#: lag and the 5 m/s wind leave an error: "a few metres", the bound the (6.35) test uses.
#: (The flights: Park within a 3 m band on 800 m, ≈20 m on 400 m, section 6.4.2; the
#: point-mass model gives 0.5 m and 1.1 m.)
BASELINE_CIRCLE_ERR_M = 5.0


@pytest.mark.parametrize("law", ["park_l1", "pd_crosstrack"])
def test_baselines_hold_a_circle(law):
    _, err = fly_circle(law, make_params(law, {}), 400.0)
    assert err < BASELINE_CIRCLE_ERR_M


def test_linear_surface_runs_of_4_2_1():
    """Section 4.2.1 (6-DoF): 1000 m → 10 m in 65 s (λ = 0.003) and 85 s (λ = 0.002). The
    kinematic model has no airframe lag beyond τφ, so it is faster; the ordering and the
    ratio (85/65 = 1.31) are what it must keep."""
    t = {}
    for lam in (0.003, 0.002):
        tr = fly_straight("smc_linear", make_params("smc_linear", {"lam_per_m": lam}), 1000.0, t_end=150.0)
        t[lam] = tr.first_time(np.abs(tr.ye_m) < 10)
    assert t[0.003] == pytest.approx(65.0, rel=0.15) and t[0.002] == pytest.approx(85.0, rel=0.15)
    assert t[0.002] / t[0.003] == pytest.approx(85 / 65, rel=0.05)


@pytest.mark.parametrize("y0", [-1000.0, -1500.0])
def test_piecewise_surface_arrives_at_the_corner(y0):
    """Section 4.3.4: from −1000 m and −1500 m the state slides along χe = 1.4 rad and
    arrives at (ye, χe) = (−400 m, 80.2°)."""
    tr = fly_straight("smc_piecewise", make_params(*PRESETS["piecewise_4_27"]), y0, t_end=90.0)
    i = int(np.argmax(tr.ye_m > -400.0))
    assert math.degrees(tr.chie_rad[i]) == pytest.approx(80.2, abs=0.5)
    assert np.abs(tr.chie_rad).max() < math.pi / 2
    assert abs(tr.ye_m[-1]) < 10.0


def test_3d_law_recovers_vertical_and_lateral_errors():
    """Section 7.5.3: an 80 m vertical error is removed in ≈12 s. The lateral recovery from
    500 m is slower with the circle surface (c2 = 0.002); we check convergence only."""
    tr = fly_straight("smc_3d", make_params(*PRESETS["mimo_7_5"]), 500.0, alt0=420.0, t_end=150.0)
    assert tr.ze_m[0] == pytest.approx(80.0, abs=0.5)
    assert tr.first_time(np.abs(tr.ze_m) < 2.0) == pytest.approx(12.0, abs=4.0)
    assert abs(tr.ye_m[-1]) < 10.0 and abs(tr.ze_m[-1]) < 1.0
    assert np.nanmax(tr.n_req) <= 2.0 and np.abs(tr.phi_ref_rad).max() <= 35 * DEG


def test_longitudinal_law_climbs_back_onto_the_path():
    tr = fly_straight("smc_longitudinal", make_params("smc_longitudinal", YAK54_AIRFRAME), 0.0, alt0=420.0, t_end=40.0)
    assert abs(tr.ze_m[-1]) < 1.0
    # on the surface s2 = γe − c3 atan(c4 ze): |s2| small once reached
    assert np.abs(tr.s2[tr.t_s > 15.0]).max() < 0.01     # thesis 7.5.2: "less than 0.01"


def test_vertical_gains_need_a_fast_load_factor_loop():
    """Found here: with the section 7.5.1 gains (kΔ2/ε2 + k2 = 3.5 /s) and 10 Hz guidance, a
    0.3 s load-factor lag limit-cycles (n swings up to its 2 g limit); the short period's
    0.1 s does not. The inner pitch loop must be that fast for these gains."""
    p = make_params("smc_longitudinal", YAK54_AIRFRAME)
    slow = fly_straight("smc_longitudinal", p, 0.0, alt0=420.0, t_end=40.0,
                        cfg=KinematicConfig(tau_n_s=0.3))
    fast = fly_straight("smc_longitudinal", p, 0.0, alt0=420.0, t_end=40.0,
                        cfg=KinematicConfig(tau_n_s=0.1))
    late = slow.t_s > 15.0
    assert np.abs(slow.s2[late]).max() > 0.02 and np.nanmax(slow.n_req[late]) > 1.5
    assert np.abs(fast.s2[late]).max() < 1e-3


def test_simulation_is_deterministic():
    p = make_params(*PRESETS["straight_6_34"])
    a = fly_straight("smc_lateral", p, 300.0, t_end=10.0)
    b = fly_straight("smc_lateral", p, 300.0, t_end=10.0)
    assert np.array_equal(a.ye_m, b.ye_m) and np.array_equal(a.phi_ref_rad, b.phi_ref_rad)
