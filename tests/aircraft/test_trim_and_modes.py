"""Check 2 (trim 25-40 m/s against the hand solution from Tables 1-2) and check 3 (modes at
35 m/s: JSBSim FGLinearization, an independent derivative model, the thesis's Appendix B)."""
import math

import pytest

from harness.jsbsim.validation.modes import (MODE_NAMES, derivative_modes, jsbsim_modes,
                                      thesis_lateral_denominator_roots, thesis_modes)
from harness.jsbsim.validation.trim import TRIM_SPEEDS_M_S, hand_trim, trim_table

DEG = math.pi / 180
#: JSBSim's gravity (WGS-84 J2 field plus Earth rotation) and the hand solution's normal
#: gravity differ by < 1e-4 relative; that moves the trim alpha by < 1e-5 rad (CL/CL_alpha
#: x 1e-4). FGTrim's own residual tolerance (qdot < 1e-4 rad/s^2) moves delta_e by < 1e-6 rad.
TRIM_ANGLE_TOL_RAD = 0.002 * DEG
#: throttle: thrust = drag, drag known to the same 1e-4 relative
TRIM_THROTTLE_TOL = 1e-3


@pytest.fixture(scope="module")
def trims():
    return trim_table()


def test_full_trim_succeeds_and_matches_hand_trim(trims):
    assert [round(j.tas_m_s, 6) for j, _ in trims] == list(TRIM_SPEEDS_M_S)
    for jsb, hand in trims:
        assert jsb.alpha_rad == pytest.approx(hand.alpha_rad, abs=TRIM_ANGLE_TOL_RAD)
        assert jsb.elevator_pos_rad == pytest.approx(hand.elevator_rad, abs=TRIM_ANGLE_TOL_RAD)
        assert jsb.throttle_norm == pytest.approx(hand.throttle_norm, abs=TRIM_THROTTLE_TOL)
        assert 0.0 < jsb.throttle_norm < 1.0
        # level flight: theta = alpha
        assert jsb.theta_rad == pytest.approx(jsb.alpha_rad, abs=1e-5)


def test_trim_matches_thesis_map_reading_of_tables():
    """docs/thesis-readings.md: from Tables 1-2 at 500 m, alpha ~1.9 deg, delta_e ~-0.8 deg at 25 m/s and
    ~0.0/0.0 at 35 m/s without the thrust pitching terms (which move delta_e by ~0.1 deg).
    The map quotes "about" one decimal without its rho, g or e: agree to one unit of that
    digit, 0.1 deg (we get 1.85 deg at 25 m/s; the report lists the difference)."""
    h25, h35 = hand_trim(25.0, thrust_moments=False), hand_trim(35.0, thrust_moments=False)
    assert h25.alpha_rad / DEG == pytest.approx(1.9, abs=0.1)
    assert h25.elevator_rad / DEG == pytest.approx(-0.8, abs=0.1)
    assert h35.alpha_rad / DEG == pytest.approx(0.0, abs=0.1)
    assert h35.elevator_rad / DEG == pytest.approx(0.0, abs=0.1)
    shift = (hand_trim(25.0).elevator_rad - h25.elevator_rad) / DEG
    assert 0.05 < shift < 0.15


@pytest.fixture(scope="module")
def jsb_modes():
    modes, coupling = jsbsim_modes()
    return modes, coupling


#: The independent model neglects Earth rotation and curvature and uses stability axes with
#: Ixz = 0 (body and stability axes differ by alpha0 = -0.005 deg): 1e-4 relative effects.
MODE_REL_TOL = 5e-4
#: The full independent model carries Z_alphadot in (m V - Z_alphadot); JSBSim's
#: linearisation does not (modes.ALPHADOT_NOTE). Z_alphadot/(m V) = 2.3 % bounds the shift.
SHORT_PERIOD_ALPHADOT_TOL = 0.023


def test_lateral_and_longitudinal_blocks_decouple(jsb_modes):
    _, coupling = jsb_modes
    assert coupling < 1e-3     # 1/s: three orders below the slowest oscillatory mode's wn


def test_jsbsim_modes_equal_independent_model(jsb_modes):
    modes, _ = jsb_modes
    same_convention = derivative_modes(z_alphadot_implicit=False)
    full = derivative_modes()
    for name in MODE_NAMES:
        lam = modes[name].eigenvalue
        assert abs(lam - same_convention[name].eigenvalue) <= MODE_REL_TOL * abs(lam), name
        tol = SHORT_PERIOD_ALPHADOT_TOL if name == "short period" else MODE_REL_TOL
        assert abs(lam - full[name].eigenvalue) <= tol * abs(lam), name


def test_modes_against_thesis_appendix_b(jsb_modes):
    """Table 9 and docs/thesis-readings.md's expectation from the non-dimensional tables."""
    modes, _ = jsb_modes
    sp, ph = modes["short period"], modes["phugoid"]
    # Table 9: -11.5 +/- 2.08i (wn 11.7, zeta 0.984); the thesis linearised at about 36 m/s
    assert sp.wn_rad_s == pytest.approx(11.7, rel=0.02)
    assert sp.zeta == pytest.approx(0.984, abs=0.01)
    # Table 9: -0.118 +/- 0.187i (wn 0.221, zeta 0.533); depends on the thrust law
    assert ph.wn_rad_s == pytest.approx(0.221, rel=0.05)
    assert ph.zeta == pytest.approx(0.533, abs=0.05)
    # docs/thesis-readings.md: roll ~ -26 /s, Dutch roll wn ~ 6.9 rad/s zeta ~ 0.35, spiral ~ +0.006 /s
    assert modes["roll"].eigenvalue.real == pytest.approx(-26.0, rel=0.02)
    assert modes["Dutch roll"].wn_rad_s == pytest.approx(6.9, rel=0.03)
    assert modes["Dutch roll"].zeta == pytest.approx(0.35, abs=0.03)
    assert 0.0 < modes["spiral"].eigenvalue.real < 0.01


def test_printed_lateral_model_has_the_y_beta_sign_issue():
    """The printed A matrix carries Y_beta = +354.8 (CY_beta = -0.2707): its Dutch roll is
    -0.79 +/- 5.73i, and it is the root set of the printed phi/delta_a denominator."""
    printed = thesis_modes()
    dr = printed["Dutch roll"].eigenvalue
    assert dr.real == pytest.approx(-0.79, abs=0.01) and dr.imag == pytest.approx(5.73, abs=0.01)
    roots = sorted(thesis_lateral_denominator_roots(), key=lambda z: (z.real, z.imag))
    eigs = sorted([printed[n].eigenvalue for n in ("roll", "Dutch roll", "spiral")]
                  + [printed["Dutch roll"].eigenvalue.conjugate()], key=lambda z: (z.real, z.imag))
    for a, b in zip(roots, eigs):
        assert abs(a - b) < 0.01 * max(1.0, abs(a))
    # with the sign corrected the Dutch roll damps far more, towards the JSBSim model's
    corrected = thesis_modes(y_beta_sign_corrected=True)["Dutch roll"]
    assert corrected.zeta > 0.3
