"""The thesis's flight numbers that our runs are compared with, and the tolerances, with reasons.

One place for every comparison with the thesis (extend it for the whole programme). Each
:class:`Target` names a scenario, a metric of :mod:`harness.metrics`, the thesis's value and
where it is printed, the tolerance and why that tolerance. Where our result differs from the
thesis and we know why, the target says so (``reproduced=False``), gives the cause and an
independent value that our result is checked against instead; the thesis number is still
reported beside ours.

The independent values of the straight-path law come from (6.34) evaluated on its own sliding
surface, χe = −c1 atan(c2 ye): the equivalent control there is
u(ye) = c1 c2 / (1 + c2² ye²) · Vg²/g · sin(c1 atan(c2 ye)), largest at ye ≈ 59.8 m with
φ = atan(u) = 25.3° for Vg = 35 m/s; the thesis's Fig. 6.10 is this curve. It is within 2 % of
its maximum from ye ≈ 50 m to 71 m (:func:`on_surface_roll_peak` computes all of it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

G_M_S2 = 9.80665

#: |s1| the thesis designs the straight law to keep near the origin (section 6.3.3, "sliding
#: accuracy of 0.1"); used to bound how far a real run's φ_ref can sit above the on-surface one.
S1_ACCURACY = 0.1


def on_surface_roll_peak(c1: float, c2_per_m: float, k: float, eps: float, vg_m_s: float,
                         s1_dev: float = 0.0) -> tuple[float, float, float, float]:
    """Peak roll reference of law (6.34) along the sliding surface, shifted by ``s1_dev``.

    Parameters
    ----------
    c1, c2_per_m, k, eps : float
        Law parameters of (6.34).
    vg_m_s : float
        Ground speed, m/s.
    s1_dev : float
        Distance from the surface, χe = −c1 atan(c2 ye) − s1_dev (0: on it). A negative s1
        (course turned further towards the path, as in our runs) raises the roll command.

    Returns
    -------
    (phi_peak_deg, ye_at_peak_m, ye_lo_m, ye_hi_m)
        The largest φ_ref = atan(u), deg, the ye where it occurs, m, and the ye band, m,
        where u is within 2 % of its maximum.
    """
    y = np.linspace(0.5, 1000.0, 200_000)
    chie = -c1 * np.arctan(c2_per_m * y) - s1_dev
    s1 = chie + c1 * np.arctan(c2_per_m * y)
    u = (-c1 * c2_per_m / (1.0 + (c2_per_m * y) ** 2) * vg_m_s ** 2 / G_M_S2 * np.sin(chie)
         - k * s1 / (np.abs(s1) + eps))
    i = int(np.argmax(u))
    band = y[u >= 0.98 * u[i]]
    return math.degrees(math.atan(u[i])), float(y[i]), float(band.min()), float(band.max())


@dataclass(frozen=True)
class Target:
    """One number of the thesis to compare a run with.

    Attributes
    ----------
    scenario, metric : str
        Scenario name and key of ``metrics.json``.
    thesis_value : float
        The thesis's value (its unit is the metric's).
    source : str
        Where the thesis gives it.
    tolerance : float
        Accepted |ours − reference|, same unit.
    reason : str
        Why that tolerance.
    reproduced : bool
        False when our value is known to differ from the thesis's; then ``reference_value``
        (an independent computation) is what the test checks, and ``difference`` says why.
    reference_value : float or None
        Independent value for a non-reproduced target.
    difference : str
        Cause of the difference with the thesis.
    use_abs : bool
        Compare |ours| (for signed metrics such as ``ye_at_max_phi_ref_m``).
    """

    scenario: str
    metric: str
    thesis_value: float
    source: str
    tolerance: float
    reason: str
    reproduced: bool = True
    reference_value: float | None = None
    difference: str = ""
    use_abs: bool = False

    def reference(self) -> float:
        """The value our run is checked against."""
        return self.thesis_value if self.reproduced else float(self.reference_value)

    def check(self, ours: float) -> bool:
        """Whether our value is within tolerance of the reference."""
        v = abs(ours) if self.use_abs else ours
        return math.isfinite(v) and abs(v - self.reference()) <= self.tolerance


_PEAK_35, _, _, _ = on_surface_roll_peak(0.9, 0.012, 0.24, 0.7, 35.0)
_PEAK_35_S1, _, _, _ = on_surface_roll_peak(0.9, 0.012, 0.24, 0.7, 35.0, s1_dev=S1_ACCURACY)

_SETTLE_REASON = ("the thesis reads the time off a figure ('~') and its ground speed varied "
                  "31-35 m/s (section 6.5): time on the surface scales with 1/Vg, so about "
                  "+/-6 %, plus half a second of reading")
_PEAK_REASON = (f"on the surface (6.34) gives {_PEAK_35:.1f} deg at 35 m/s; a run within the "
                f"design's sliding accuracy |s1| <= {S1_ACCURACY} (section 6.3.3) can sit up "
                f"to {_PEAK_35_S1 - _PEAK_35:.1f} deg above it")
_YE_PEAK_REASON = ("the on-surface effort is flat: within 2 % of its maximum from ye = 50 to "
                   "71 m (Fig. 6.10), so sensor noise moves the sample of the peak across "
                   "that band")

TARGETS: tuple[Target, ...] = (
    # ---- section 6.4.1.2, large track error: 500 m
    Target("straight_500m", "settle_time_10m_s", 19.0, "section 6.4.1.2, Fig. 6.16",
           2.0, _SETTLE_REASON),
    Target("straight_500m", "overshoot_m", 0.0, "section 6.4.1.2 ('no overshoot')",
           3.0, "default GPS noise is 1.7 m (1 sigma) per axis with a 60 s correlation time: "
           "a crossing of less than ~2 sigma is the sensor's, not the law's"),
    Target("straight_500m", "ye_at_max_phi_ref_m", 55.0, "section 6.4.1.2; Fig. 6.10",
           15.0, _YE_PEAK_REASON, use_abs=True),
    Target("straight_500m", "max_abs_phi_ref_deg", 35.0, "section 6.4.1.2, Fig. 6.18",
           _PEAK_35_S1 - _PEAK_35 + 0.5, _PEAK_REASON + " (+0.5 deg for sensor noise)",
           reproduced=False, reference_value=_PEAK_35,
           difference=(f"(6.34) cannot command 35 deg on or near its surface at 35 m/s: its "
                       f"maximum there is {_PEAK_35:.1f} deg (Fig. 6.10 is that curve, and "
                       "the thesis's own 108 m flight peaks at 25 deg). 35 deg needs "
                       "u = tan 35 deg = 0.70, i.e. Vg = 42.6 m/s on the surface or a run "
                       "far off it; the flight's ground speed or its distance from the "
                       "surface at that moment is not given, so the 35 deg is reported, not "
                       "matched")),
    # ---- section 6.4.1.1, small track error: 108 m
    Target("straight_108m", "settle_time_10m_s", 6.5, "section 6.4.1.1, Fig. 6.13",
           1.0, _SETTLE_REASON),
    Target("straight_108m", "max_abs_phi_ref_deg", 25.0, "section 6.4.1.1, Fig. 6.15",
           _PEAK_35_S1 - _PEAK_35 + 0.5, _PEAK_REASON + " (+0.5 deg for sensor noise)"),
    Target("straight_108m", "ye_at_max_phi_ref_m", 55.0, "section 6.4.1.1; Fig. 6.10",
           15.0, _YE_PEAK_REASON, use_abs=True),
)


def targets_for(scenario: str) -> tuple[Target, ...]:
    """The targets of one scenario."""
    return tuple(t for t in TARGETS if t.scenario == scenario)
