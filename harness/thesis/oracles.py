"""Independent computations the thesis targets are checked against: the laws evaluated on
their own sliding surfaces and equilibria, with no JSBSim and no guidance library.

The straight-path law (6.34) on its surface χe = −c1 atan(c2 ye) commands
u(ye) = c1 c2 / (1 + c2² ye²) · Vg²/g · sin(c1 atan(c2 ye)), largest at ye ≈ 59.8 m with
φ = atan(u) = 25.3° for Vg = 35 m/s; the thesis's Fig. 6.10 is this curve. It is within 2 % of
its maximum from ye ≈ 50 m to 71 m (:func:`on_surface_roll_peak` computes all of it).
"""
from __future__ import annotations

import math

import numpy as np

from guidance.units import G0_M_S2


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
    u = (-c1 * c2_per_m / (1.0 + (c2_per_m * y) ** 2) * vg_m_s ** 2 / G0_M_S2 * np.sin(chie)
         - k * s1 / (np.abs(s1) + eps))
    i = int(np.argmax(u))
    band = y[u >= 0.98 * u[i]]
    return math.degrees(math.atan(u[i])), float(y[i]), float(band.min()), float(band.max())


def on_surface_time_s(y_from_m: float, y_to_m: float, c1: float, c2_per_m: float,
                      vg_m_s: float) -> float:
    """Time to slide on s1 = χe + c1 atan(c2 ye) = 0 from |ye| = y_from to y_to, s.

    On the surface ẏe = −Vg sin(c1 atan(c2 ye)) (3.16 with (5.1)), so
    T = ∫ dy / (Vg sin(c1 atan(c2 y))) from y_to to y_from.
    """
    from scipy.integrate import quad
    return float(quad(lambda y: 1.0 / (vg_m_s * math.sin(c1 * math.atan(c2_per_m * y))),
                      y_to_m, y_from_m)[0])


def circle_offset_no_ff_m(radius_m: float, vg_m_s: float, c1: float, c2_per_m: float,
                          k: float, eps: float) -> float:
    """Standing offset outside a circle of law (6.6) without its feed-forward term, m.

    Flying a concentric circle at |ye| outside (χe = 0, still air) needs
    u = Vg² / (g (R + |ye|)); the law gives u = k sat(c1 atan(c2 |ye|)). Returns the |ye|
    where they balance, or NaN if the law's largest u, k·(c1 π/2)/(c1 π/2 + ε), is short of
    even the outermost need (no equilibrium: the law cannot hold the circle).
    """
    from scipy.optimize import brentq

    def gap(y):
        s = c1 * math.atan(c2_per_m * y)
        return k * s / (s + eps) - vg_m_s ** 2 / (G0_M_S2 * (radius_m + y))
    hi = 20.0 * radius_m
    if gap(hi) < 0.0:
        return math.nan
    return float(brentq(gap, 1e-6, hi))
