"""loop_margins against an exact crossover and against python-control.

The test loop is L(s) = K e^{−sτ} / ((s + 1)(s² + 12 s + 100)), τ = 30 ms: its phase
crossover solves atan ω + atan2(12 ω, 100 − ω²) + τ ω = π exactly (one scalar equation, solved
here independently), and python-control's ``stability_margins`` gives the margins of the same
loop as an LTI with an 8th-order Padé delay and as frequency-response data.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import optimize

from harness.fcc.loop_analysis import loop_margins, servo_response, zoh_response

ct = pytest.importorskip("control")

TAU_S = 0.03
DEN = np.polymul([1.0, 1.0], [1.0, 12.0, 100.0])
#: Agreement with an exact or independent value: margins in dB and deg, frequencies relative.
DB_TOL = 1e-6
DEG_TOL = 1e-6
W_REL_TOL = 1e-7
#: Padé(8) of a 30 ms delay against the exact delay below 20 rad/s.
PADE_DB_TOL = 1e-3
PADE_W_REL_TOL = 1e-4


def _loop(gain):
    def L(w):
        s = 1j * np.asarray(w)
        return gain / np.polyval(DEN, s) * np.exp(-s * TAU_S)
    return L


def _exact_phase_crossover() -> float:
    phase_lag = lambda w: math.atan(w) + math.atan2(12.0 * w, 100.0 - w * w) + TAU_S * w - math.pi
    return optimize.brentq(phase_lag, 1.0, 50.0, xtol=1e-14)


@pytest.mark.parametrize("gain", [20.0, 200.0, 300.0])
def test_phase_crossover_is_refined_to_the_exact_value(gain):
    wp = _exact_phase_crossover()
    gm_exact = -20.0 * math.log10(abs(_loop(gain)(np.array([wp]))[0]))
    m = loop_margins(_loop(gain), omega_max=150.0)
    # The old refinement aimed at −540° and stayed on a grid point (9.0535 rad/s, 0.02 dB low).
    assert m.phase_crossover_rad_s == pytest.approx(wp, rel=W_REL_TOL)
    assert m.gain_margin_db == pytest.approx(gm_exact, abs=DB_TOL)


@pytest.mark.parametrize("gain", [20.0, 200.0, 300.0])
def test_margins_match_python_control_pade(gain):
    num, den = ct.pade(TAU_S, 8)
    sys = ct.tf([gain], list(DEN)) * ct.tf(num, den)
    gm, pm, _, wpc, wgc, _ = ct.stability_margins(sys)
    m = loop_margins(_loop(gain), omega_max=150.0)
    assert m.gain_margin_db == pytest.approx(20.0 * math.log10(gm), abs=PADE_DB_TOL)
    assert m.phase_crossover_rad_s == pytest.approx(wpc, rel=PADE_W_REL_TOL)
    if math.isfinite(m.gain_crossover_rad_s):
        assert m.phase_margin_deg == pytest.approx(pm, abs=PADE_DB_TOL)
        assert m.gain_crossover_rad_s == pytest.approx(wgc, rel=PADE_W_REL_TOL)
    else:
        assert math.isnan(wgc) and m.phase_margin_deg == math.inf


def test_sampled_data_loop_matches_python_control_frequency_data():
    # The form every autopilot loop takes: gain × 50 Hz hold × servo with its delay line ×
    # AHRS latency × plant; python-control interpolates the same response on a dense grid.
    dt = 0.02

    def L(w):
        w = np.asarray(w)
        return (_loop(150.0)(w) * zoh_response(w, dt) * servo_response(w)
                * np.exp(-1j * w * 0.01))

    w_max = 0.999 * math.pi / dt
    m = loop_margins(L, omega_max=w_max)
    w = np.logspace(-3, math.log10(w_max), 50_000)
    gm, pm, _, wpc, wgc, _ = ct.stability_margins(ct.frd(L(w), w))
    assert m.gain_margin_db == pytest.approx(20.0 * math.log10(gm), abs=1e-4)
    assert m.phase_crossover_rad_s == pytest.approx(wpc, rel=1e-5)
    assert m.phase_margin_deg == pytest.approx(pm, abs=1e-4)
    assert m.gain_crossover_rad_s == pytest.approx(wgc, rel=1e-5)

