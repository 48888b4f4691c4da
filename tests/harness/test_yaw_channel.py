"""The coordinated yaw channel on the linearised and the nonlinear JSBSim YAK-54, and the
IMU accelerometer it reads (docs/inner_loops.md, "Yaw channel")."""
from __future__ import annotations

import math

import numpy as np
import pytest

from guidance.units import DEG2RAD, G0_M_S2
from harness.fcc import loop_analysis as la
from harness.fcc import loop_flights as lf
from harness.fcc.autopilot import InnerLoopParams, YawLoopParams
from harness.jsbsim.linear_model import linearise

pytest.importorskip("control")

#: Requirements (issue 10): linearised Dutch-roll ζ, rudder-loop margins (MIL-F-9490D).
ZETA_MIN = 0.45
GM_MIN_DB = 6.0
PM_MIN_DEG = 45.0
#: Steady 30° bank: lateral specific force and the coordinated-turn relation.
AY_MAX_G = 0.01
TURN_REL_TOL = 0.01
#: A flown 5° rudder doublet against the linearised ζ (the servo's ±0.1° dead zone lowers ζ
#: for small doublets: 2° gives 0.42 / 0.47 / 0.39 at 30 / 35 / 40 m/s).
FLOWN_ZETA_TOL = 0.1
#: Without the servo's dead zone, the spread of the flown ζ over 2°, 5° and 10° doublets:
#: a linear system's is 0 (measured ≤ 0.001, the fit's own scatter); the dead zone's effect
#: it stands against is 0.14-0.19 between 2° and 10°.
AMPLITUDE_ZETA_SPREAD = 0.005
#: Our flown ζ without the dead zone, pinned (measured at 30 / 35 / 40 m/s); it lies 0.021 /
#: 0.039 / 0.040 below the linearised fit, the linear model's own difference (its Padé delays
#: and half-sample hold against JSBSim's discrete servo chain).
NO_DEAD_ZONE_ZETA = {30.0: 0.615, 35.0: 0.574, 40.0: 0.517}
NO_DEAD_ZONE_PIN = 0.01


@pytest.mark.parametrize("tas", [30.0, 35.0, 40.0])
def test_linearised_dutch_roll_damping_and_rudder_margins(tas):
    m = linearise(tas)
    p = InnerLoopParams()
    _, zeta_open = la.dutch_roll(m, InnerLoopParams(yaw=YawLoopParams(mode="off")))
    _, zeta = la.dutch_roll(m, p)
    assert zeta_open < 0.4 < ZETA_MIN <= zeta
    w_max = 0.999 * math.pi / 0.02
    for yaw in (p.yaw, YawLoopParams(mode="damper", yaw_damper_gain_rad_per_rad_s=p.yaw.
                                     yaw_damper_gain_rad_per_rad_s)):
        mg = la.loop_margins(la.yaw_loop(m, InnerLoopParams(yaw=yaw), 0.02), omega_max=w_max)
        assert mg.gain_margin_db >= GM_MIN_DB
        assert mg.phase_margin_deg >= PM_MIN_DEG or math.isinf(mg.phase_margin_deg)


def test_turn_feedforward_matches_the_default_schedule():
    p = YawLoopParams()
    for tas, k in zip(p.schedule_tas_m_s, p.turn_feedforward_rad_per_rad_s):
        assert la.turn_feedforward(linearise(tas)) == pytest.approx(k, abs=1e-3)


@pytest.mark.parametrize("tas", [35.0, 40.0])
def test_flown_rudder_doublet_confirms_the_damping(tas):
    p = InnerLoopParams()
    _, zeta_lin = la.dutch_roll(linearise(tas), p)
    run = lf.fly_lateral(p, 5.0, doublet=(1.0, 0.15, 5.0 * DEG2RAD), tas_m_s=tas)
    keep = run.t_s >= 1.35
    _, zeta = la.damping_from_free_response(run.t_s[keep][:150], run.beta_rad[keep][:150])
    assert zeta >= ZETA_MIN
    assert abs(zeta - zeta_lin) <= FLOWN_ZETA_TOL


def test_steady_30_deg_bank_is_coordinated():
    run = lf.fly_lateral(InnerLoopParams(), 45.0, phi_ref_rad=30.0 * DEG2RAD)
    k = run.t_s > 30.0
    chidot = np.gradient(run.chi_rad, run.t_s)
    assert np.abs(run.ay_m_s2[k]).max() / G0_M_S2 < AY_MAX_G
    ratio = np.tan(run.phi_rad[k]).mean() / (run.vg_m_s[k] * chidot[k] / G0_M_S2).mean()
    assert ratio == pytest.approx(1.0, abs=TURN_REL_TOL)
    # without the yaw channel the same turn skids: a_y ≈ −0.02 g, tan φ 4 % above Vg χ̇ / g
    off = lf.fly_lateral(InnerLoopParams(yaw=YawLoopParams(mode="off")), 45.0,
                         phi_ref_rad=30.0 * DEG2RAD)
    assert np.abs(off.ay_m_s2[off.t_s > 30.0]).mean() / G0_M_S2 > AY_MAX_G


@pytest.mark.parametrize("tas", [30.0, 35.0, 40.0])
def test_flown_10_deg_doublet_matches_the_linearised_doublet(tas):
    """Like for like: the flown β response to the 10° doublet (la.DOUBLET) and the linearised
    closed loop's response to the same doublet, fitted the same way, within FLOWN_ZETA_TOL.

    The ζ of dutch_roll's eigenvalue (0.76 at 30 m/s) is not what one fitted damped sinusoid
    of β shows: β is a sum of the 10-13 rad/s Dutch roll, a washout/sideslip mode near 3.5
    rad/s and the roll loop's modes. Measured: linearised fit 0.636 / 0.612 / 0.557, flown
    0.560 / 0.556 / 0.482 at 30 / 35 / 40 m/s (ωn 6.4 / 8.2 / 9.2 against 6.5 / 8.3 / 9.5 rad/s).
    """
    p = InnerLoopParams()
    m = linearise(tas)
    wn_lin, zeta_lin = la.linear_doublet_damping(m, p)
    run = lf.fly_lateral(p, 5.0, doublet=la.DOUBLET, tas_m_s=tas)
    keep = run.t_s >= la.DOUBLET_FIT_FROM_S
    wn, zeta = la.damping_from_free_response(run.t_s[keep][:la.DOUBLET_FIT_SAMPLES],
                                             run.beta_rad[keep][:la.DOUBLET_FIT_SAMPLES])
    assert zeta >= ZETA_MIN and zeta_lin >= ZETA_MIN
    assert abs(zeta - zeta_lin) <= FLOWN_ZETA_TOL
    assert wn == pytest.approx(wn_lin, rel=0.1)


@pytest.fixture(scope="module")
def no_dead_zone(tmp_path_factory):
    """The shipped YAK-54 with its servos' ±0.1° dead zone removed (nothing else changed)."""
    return lf.without_servo_dead_zone(tmp_path_factory.mktemp("no_dead_zone"))


@pytest.mark.parametrize("tas", [30.0, 35.0, 40.0])
def test_the_servo_dead_zone_is_why_small_doublets_fly_less_damped(tas, no_dead_zone):
    """The flown 5° doublet's ζ lies 0.114 / 0.076 / 0.101 below the linearised fit at
    30 / 35 / 40 m/s, where the 10° doublet's lies within 0.075. A linear system's fitted ζ
    does not depend on the amplitude, so the difference is a nonlinearity: the HS-5645MG's
    ±0.1° dead zone (Appendix A), whose describing-function gain falls with the amplitude
    and swallows part of the damper's small commands in the tail of the response.

    Shown by removing it alone (:func:`loop_flights.without_servo_dead_zone`): the flown ζ
    of 2°, 5° and 10° doublets then agree within AMPLITUDE_ZETA_SPREAD, at our pinned value,
    within FLOWN_ZETA_TOL of the linearised fit (which has no dead zone); with it, ζ rises
    with the amplitude and stays below the dead-zone-free value.
    """
    p = InnerLoopParams()
    _, zeta_lin = la.linear_doublet_damping(linearise(tas), p)

    def flown(amplitude_deg, aircraft_dir=None):
        run = lf.fly_lateral(p, 5.0, doublet=(1.0, 0.15, amplitude_deg * DEG2RAD),
                             tas_m_s=tas, aircraft_dir=aircraft_dir)
        keep = run.t_s >= la.DOUBLET_FIT_FROM_S
        return la.damping_from_free_response(run.t_s[keep][:la.DOUBLET_FIT_SAMPLES],
                                             run.beta_rad[keep][:la.DOUBLET_FIT_SAMPLES])[1]

    amplitudes = (2.0, 5.0, 10.0)
    free = [flown(a, no_dead_zone) for a in amplitudes]
    assert max(free) - min(free) <= AMPLITUDE_ZETA_SPREAD
    assert all(z == pytest.approx(NO_DEAD_ZONE_ZETA[tas], abs=NO_DEAD_ZONE_PIN) for z in free)
    assert all(abs(z - zeta_lin) <= FLOWN_ZETA_TOL for z in free)
    shipped = [flown(a) for a in amplitudes]
    assert shipped[0] < shipped[1] < shipped[2] < min(free)
