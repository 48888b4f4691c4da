"""The aircraft's true path errors beside the errors guidance saw (telemetry ``true_ye_m``,
``true_ze_m``; KPIs ``steady_true_ye_*``, ``steady_true_pos_err_m``).

``ye_m`` / ``ze_m`` are the path manager's errors of the navigation solution, so a law is
judged on what it was shown; a navigation error that guidance cannot see (a GPS bias, an
altimeter's wrong pressure setting) moves the aircraft off the path while they stay small.
The true errors are the same segment's errors of the true position at the same instants, so
their difference is the navigation's own error, which the tests derive from the biases.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from guidance.units import DEG2RAD, G0_M_S2
from harness.fcc.sensors.altimeter import AltimeterParams
from harness.fcc.sensors.gps import GpsParams
from tests.harness.run_helpers import fly

#: GPS bias east (m) and altimeter bias (m, reads high) flown on the northbound straight_500m.
GPS_EAST_BIAS_M = 5.0
ALTIMETER_BIAS_M = 4.0
#: Ideal sensors at zero latency: the navigated position is the last fix (rounded to its
#: 1e-7 deg) carried forward with the true velocity, held over each 50 Hz navigation step.
#: Holding a velocity that turns with a lateral acceleration a for a step dt misses ½ a dt²,
#: so over the 0.25 s between 4 Hz fixes ½ a dt T; a is at most g tan(35°), the scenarios'
#: roll limit. Bound: ½ g tan 35° · 0.02 s · 0.25 s + half the fix's quantum (0.023 m; the
#: flights below measure 0.011 m).
DEAD_RECKONING_TOL_M = (0.5 * G0_M_S2 * math.tan(math.radians(35.0)) * 0.02 * 0.25
                        + 0.5 * GpsParams().latlon_quantum_deg * DEG2RAD * 6.4e6)
#: The navigated altitude is the altimeter's last sample, rounded to its quantum and held
#: between its 10 Hz samples (a 4 Hz lateral-guidance tick between two reads one 0.05 s old):
#: |seen − true| ≤ quantum / 2 + |climb rate| · age, plus this much for the rest.
ALT_SLACK_M = 0.01


def _alt_bound_m(df, rows):
    """Per row, the altitude error the altimeter's quantum and sample-and-hold allow, m."""
    t_update = np.fmax(df["lat_guidance_t_s"], df["lon_guidance_t_s"]).to_numpy(float)[rows]
    age = t_update - df["altimeter_sample_t_s"].to_numpy(float)[rows]
    assert (age >= -1e-9).all()
    climb = np.abs(df["tas_m_s"] * np.sin(df["gamma_rad"])).to_numpy(float)[rows]
    return AltimeterParams().quantum_m / 2 + climb * age + ALT_SLACK_M


@pytest.fixture(scope="module")
def biased(tmp_path_factory):
    return fly(tmp_path_factory.mktemp("biased"), "straight_500m", 60.0, ideal=True,
               **{"sensors.gps.bias_ned_m": [0.0, GPS_EAST_BIAS_M, 0.0],
                  "sensors.altimeter.bias_m": ALTIMETER_BIAS_M,
                  "sensors.altimeter.latency_s": 0.0})


def test_true_minus_seen_errors_are_the_navigation_errors(biased):
    run, res = biased
    assert res.status == "completed"
    df = run.telemetry
    rows = np.isfinite(df["ye_m"].to_numpy(float))
    assert rows.sum() > 0.9 * len(df)
    # a north-bound leg: east is right of the path, so the GPS 5 m east of the truth puts
    # the navigated position 5 m further right (ye_seen = ye_true + 5); the altimeter 4 m
    # high puts it 4 m above (z_e positive below: ze_seen = ze_true - 4 cos γp, γp = 0)
    dy = (df["true_ye_m"] - df["ye_m"]).to_numpy(float)[rows]
    dz = (df["true_ze_m"] - df["ze_m"]).to_numpy(float)[rows]
    assert np.abs(dy + GPS_EAST_BIAS_M).max() <= DEAD_RECKONING_TOL_M
    assert (np.abs(dz - ALTIMETER_BIAS_M) <= _alt_bound_m(df, rows)).all()


def test_the_true_kpis_show_what_the_seen_ones_cannot(biased):
    """Row by row true ye = seen ye − b (b the 5 m bias, within DEAD_RECKONING_TOL_M), so over
    the same steady window the triangle inequality bounds the true KPIs by the seen ones:
    |max|true| − b| ≤ max|seen| and rms(true) ≥ b − rms(seen) (Minkowski), each + the
    tolerance. The law holds the navigated path (seen max 0.7 m here) while the aircraft
    flies the bias beside it."""
    _, res = biased
    m, b, tol = res.metrics, GPS_EAST_BIAS_M, DEAD_RECKONING_TOL_M
    assert abs(m["steady_true_ye_max_m"] - b) <= m["steady_ye_max_m"] + tol
    assert b - m["steady_ye_rms_m"] - tol <= m["steady_true_ye_rms_m"] \
        <= b + m["steady_ye_rms_m"] + tol
    assert m["steady_ye_max_m"] < b / 2            # the seen error does not show the bias


def test_without_navigation_errors_true_and_seen_errors_agree(tmp_path):
    run, _ = fly(tmp_path, "straight_108m", 12.0, ideal=True,
                 **{"sensors.altimeter.latency_s": 0.0})
    df = run.telemetry
    rows = np.isfinite(df["ye_m"].to_numpy(float))
    assert np.abs((df["true_ye_m"] - df["ye_m"]).to_numpy(float)[rows]).max() \
        <= DEAD_RECKONING_TOL_M
    dz = (df["true_ze_m"] - df["ze_m"]).to_numpy(float)[rows]
    assert (np.abs(dz) <= _alt_bound_m(df, rows)).all()
    # before the first path-manager update there is no segment: NaN, as ye_m
    assert math.isnan(df["true_ye_m"].iloc[0]) == math.isnan(df["ye_m"].iloc[0])
