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


def vertical_reach_length_m(z0_m: float, gammap_rad: float, c3: float, c4_per_m: float,
                            k_delta: float, k_prop: float, eps: float, v_m_s: float,
                            n_min: float = 0.0, n_max: float = 2.0, z_end_m: float = 1.0,
                            dt_s: float = 0.001, t_max_s: float = 200.0) -> float:
    """Length flown by the longitudinal law (5.5) on the design model (3.25) from a start
    parallel to the path (γe = 0) at normal error ``z0_m`` until |z| ≤ ``z_end_m``, m.

    A point mass at constant speed with an ideal lift response: że = −V sin γe,
    γ̇ = (g/V)(n − cos γ), γ = γp + γe, and the law's load factor
    n = [g cos γ − c3c4/(1 + c4²z²) V² sin γe − V (kΔ sat(s2/ε) + k s2)] / g within
    [n_min, n_max], s2 = γe − c3 atan(c4 z), integrated by RK4. Unlike (7.12), which starts
    on the surface, this includes the reaching phase: turning from γe = 0 onto the surface
    at no more than n_max g is what a start parallel to the path costs, whatever the inner
    loops. Returns NaN if the end is not reached within ``t_max_s``.
    """
    g = G0_M_S2

    def deriv(z, ge):
        s2 = ge - c3 * math.atan(c4_per_m * z)
        sat = max(-1.0, min(1.0, s2 / eps))
        a = (g * math.cos(gammap_rad + ge) - c3 * c4_per_m / (1.0 + (c4_per_m * z) ** 2)
             * v_m_s ** 2 * math.sin(ge) - v_m_s * (k_delta * sat + k_prop * s2))
        n = max(n_min, min(n_max, a / g))
        return -v_m_s * math.sin(ge), g / v_m_s * (n - math.cos(gammap_rad + ge))

    z, ge = float(z0_m), 0.0
    for i in range(int(round(t_max_s / dt_s))):
        if abs(z) <= z_end_m:
            return v_m_s * i * dt_s
        k1 = deriv(z, ge)
        k2 = deriv(z + 0.5 * dt_s * k1[0], ge + 0.5 * dt_s * k1[1])
        k3 = deriv(z + 0.5 * dt_s * k2[0], ge + 0.5 * dt_s * k2[1])
        k4 = deriv(z + dt_s * k3[0], ge + dt_s * k3[1])
        z += dt_s / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        ge += dt_s / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return math.nan
