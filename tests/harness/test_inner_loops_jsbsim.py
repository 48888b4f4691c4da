"""Inner loops on the JSBSim YAK-54: linear model, signs, margins, nonlinear closed-loop steps."""
import math
from dataclasses import replace

import numpy as np
import pytest

from harness.fcc.autopilot import InnerLoopParams, thesis_pitch_loop, thesis_roll_loop
from harness.fcc.loop_analysis import all_margins, step_metrics
from harness.fcc.loop_flights import nonlinear_step
from harness.jsbsim.linear_model import INPUT_NAMES, STATE_NAMES, linearise

DEG = math.pi / 180.0
#: Usual flight-control stability requirement (MIL-F-9490D): 6 dB gain, 45° phase margin.
MIN_GAIN_MARGIN_DB = 6.0
MIN_PHASE_MARGIN_DEG = 45.0
#: docs/thesis-readings.md's modal numbers (from Tables 1-2 at 35 m/s) and Table 9 are printed to
#: two or three significant figures; accept 5 % on rates and frequencies, 0.03 on damping.
MODE_REL_TOL = 0.05
ZETA_ABS_TOL = 0.03


@pytest.fixture(scope="module")
def model():
    return linearise(35.0)


def _b(model, state, inp):
    return model.B[STATE_NAMES.index(state), INPUT_NAMES.index(inp)]


def test_modes_match_the_thesis_derivatives(model):
    ev = model.eig()
    real = sorted(e.real for e in ev if abs(e.imag) < 1e-9)
    roll_mode, spiral = real[0], real[-1]
    assert roll_mode == pytest.approx(-26.0, rel=MODE_REL_TOL)        # docs/thesis-readings.md: ≈ −26 /s
    assert 0.0 < spiral < 0.01                                         # ≈ +0.006 /s, unstable
    cplx = sorted((e for e in ev if e.imag > 1e-9), key=abs)
    phugoid, dutch_roll, short_period = cplx
    assert abs(dutch_roll) == pytest.approx(6.9, rel=MODE_REL_TOL)     # ωn ≈ 6.9 rad/s
    assert -dutch_roll.real / abs(dutch_roll) == pytest.approx(0.35, abs=ZETA_ABS_TOL)
    assert abs(short_period) == pytest.approx(11.7, rel=MODE_REL_TOL)  # Table 9: 11.7 rad/s
    assert abs(phugoid) == pytest.approx(0.221, rel=MODE_REL_TOL)      # Table 9: 0.221 rad/s


def test_surface_signs_and_control_power(model):
    # Positive aileron rolls right, positive elevator pitches nose down, positive rudder
    # yaws nose left: the JSBSim model's convention, which the loops' signs assume.
    assert _b(model, "p_rad_s", "aileron_rad") > 0.0
    assert _b(model, "q_rad_s", "elevator_rad") < 0.0
    assert _b(model, "r_rad_s", "rudder_rad") < 0.0
    # Table 10: L_δa = 482.4 /s² per rad at the thesis's condition.
    assert _b(model, "p_rad_s", "aileron_rad") == pytest.approx(482.4, rel=MODE_REL_TOL)


def test_elevator_column_agrees_with_fglinearization(model):
    # FGLinearization's own elevator column (the one input it sees through the servo chain)
    # leaves out the Cm_α̇ α̇ term that our frozen-state difference includes; that term is a
    # couple of percent of M_δe (|Mα̇ Zδe/V| ≈ 3 × 0.7 against ≈ 98 /s²).
    ours = _b(model, "q_rad_s", "elevator_rad")
    theirs = model.B_fglin_elevator[STATE_NAMES.index("q_rad_s")]
    assert ours == pytest.approx(theirs, rel=0.03)


#: The cruise envelope of section 6.3 ("cruising speed is in the range of 30-40 m/s").
CRUISE_TAS_M_S = (30.0, 35.0, 40.0)


@pytest.fixture(scope="module")
def cruise_models():
    return {tas: linearise(tas) for tas in CRUISE_TAS_M_S}


def test_margins_of_the_default_loops_over_the_cruise_envelope(cruise_models):
    for tas, model in cruise_models.items():
        for name, m in all_margins(model, InnerLoopParams()).items():
            assert m.gain_margin_db >= MIN_GAIN_MARGIN_DB, (tas, name, m)
            assert m.phase_margin_deg >= MIN_PHASE_MARGIN_DEG, (tas, name, m)


def test_thesis_attitude_gains_lack_gain_margin_on_this_airframe(cruise_models):
    # The reason for the retune (docs/inner_loops.md): with the 25 ms servo delay, the 10 ms
    # AHRS latency and a 50 Hz loop, Klag_φ = (s+1)/(s+0.1) leaves less than 6 dB already at
    # 35 m/s, and Klag_θ = (1.5s+1.5)/(s+0.05) at 40 m/s.
    thesis = replace(InnerLoopParams(), roll=thesis_roll_loop(), pitch=thesis_pitch_loop())
    assert all_margins(cruise_models[35.0], thesis)["roll"].gain_margin_db < MIN_GAIN_MARGIN_DB
    assert all_margins(cruise_models[40.0], thesis)["pitch"].gain_margin_db < MIN_GAIN_MARGIN_DB


# Closed-loop steps on the nonlinear model: requirements, with the reason for each.
#: Steady value within 5 % of the step (the lag compensators have finite DC gain).
FINAL_TOL = 0.05
#: Overshoot for a phase margin near 60° in a second-order-like loop is about 10 %;
#: allow up to 20 %.
MAX_OVERSHOOT_PCT = 20.0
#: Roll and pitch must be much faster than the 4 Hz / 10 Hz guidance (0.25 s / 0.1 s steps
#: and guidance time constants of seconds): 10-90 % rise within 0.5 s.
MAX_ATTITUDE_RISE_S = 0.5


@pytest.mark.parametrize("channel, step, duration_s, max_rise_s", [
    ("roll", 20 * DEG, 8.0, MAX_ATTITUDE_RISE_S),
    ("pitch", 3 * DEG, 8.0, MAX_ATTITUDE_RISE_S),
    # Altitude and airspeed loops are slow by design (crossovers ≈ 0.4 rad/s): 10-90 % rise
    # in about 2.2/ωc ≈ 6 s for a first-order loop; the lags stretch it, allow 20 s.
    ("altitude", 20.0, 40.0, 20.0),
    ("airspeed", 3.0, 40.0, 20.0),
])
def test_nonlinear_step(channel, step, duration_s, max_rise_s):
    run = nonlinear_step(InnerLoopParams(), channel, step, duration_s=duration_s)
    m = step_metrics(run.t_s, run.y, run.y0)
    assert (m.final_value - run.y0) / step == pytest.approx(1.0, abs=FINAL_TOL)
    assert m.overshoot_pct <= MAX_OVERSHOOT_PCT
    assert m.rise_time_s <= max_rise_s
