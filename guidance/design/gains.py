"""Gain bounds: reachability (6.17), control boundedness (6.20), (6.27), (6.29), and the
3-D reachability bounds (7.11).

All are closed forms of the thesis; :func:`boundedness_check` evaluates (6.20) on a grid
of y_e (Approach-1 of section 6.2.4, Fig. 6.10).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Velocity-measurement error assumed in (6.16)-(6.17) and (6.27): V̂ = 1.1 V.
VEL_ERR = 0.1


def k_min_reachability(c1: float, c2: float, v_m_s: float, g_m_s2: float = 9.8,
                       chipdot_rad_s: float = 0.0) -> float:
    """Lower bound on k from (6.16)-(6.17): k > 0.21 V² c1 c2 / g + 0.1 V |χ̇p| / g.

    With χ̇p = V/R this is the printed (6.17), 0.21 V² c1c2/g + 0.1 V²/(g R); χ̇p = 0 on a
    straight path. The factors 0.21 = 1.1² − 1 and 0.1 = 1.1 − 1 come from the 10 %
    velocity error, 1/τ = 1 and the worst point (χe, y) = (±π/2, 0).
    """
    return (((1 + VEL_ERR) ** 2 - 1) * v_m_s ** 2 * c1 * c2 / g_m_s2
            + VEL_ERR * v_m_s * abs(chipdot_rad_s) / g_m_s2)


def k_max_conservative(c1: float, c2: float, v_m_s: float, chipdot_rad_s: float = 0.0,
                       phi_max_rad: float = math.radians(35.0), g_m_s2: float = 9.8) -> float:
    """Upper bound on k from (6.29): k ≤ tan φmax − V̂/ĝ |χ̇p| − V̂²/ĝ c1 c2 (Approach-3)."""
    return math.tan(phi_max_rad) - v_m_s / g_m_s2 * abs(chipdot_rad_s) - v_m_s ** 2 / g_m_s2 * c1 * c2


def k_max_c1_one(c2: float, v_m_s: float, chipdot_rad_s: float = 0.0,
                 phi_max_rad: float = math.radians(35.0), g_m_s2: float = 9.8) -> float:
    """Upper bound on k from (6.27) (c1 = 1, Approach-2, V̂ = 1.1 V):
    k ≤ tan φmax − V/g |χ̇p| − 0.4657 V² c2 / g.

    0.4657 = 1.21 × 0.3849, where 0.3849 = max of h(y) = c2 sin(atan(c2 y))/(1 + c2² y²)
    over y divided by c2, reached at y = 1/(c2 √2) (6.25).
    """
    h_max = math.sin(math.atan(1 / math.sqrt(2))) / 1.5      # 0.3849
    return (math.tan(phi_max_rad) - v_m_s / g_m_s2 * abs(chipdot_rad_s)
            - (1 + VEL_ERR) ** 2 * h_max * v_m_s ** 2 * c2 / g_m_s2)


@dataclass(frozen=True)
class BoundednessCheck:
    """Condition (6.20) on a grid of y_e: lhs(y) ≤ rhs for all y.

    ``ye_m`` and ``lhs`` are arrays; ``ye_at_max_m`` is where the sliding control is largest
    (≈55 m for (0.9, 0.012), section 6.3.2).
    """

    ye_m: np.ndarray
    lhs: np.ndarray
    rhs: float
    ye_at_max_m: float
    holds: bool


def boundedness_check(c1: float, c2: float, k: float, v_m_s: float = 35.0,
                      chipdot_rad_s: float = 0.0, phi_max_rad: float = math.radians(35.0),
                      g_m_s2: float = 9.8, ye_max_m: float = 1000.0,
                      dy_m: float = 0.25) -> BoundednessCheck:
    """Approach-1 of section 6.2.4 (Fig. 6.10): both sides of (6.20) over y_e ∈ [0, ye_max].

    lhs = c1c2/(1 + c2² y²) |sin(c1 atan(c2 y))|, rhs = ĝ/V̂² (tan φmax − k − V̂/ĝ |χ̇p|).
    """
    y = np.arange(0.0, ye_max_m + dy_m / 2, dy_m)
    lhs = c1 * c2 / (1 + (c2 * y) ** 2) * np.abs(np.sin(c1 * np.arctan(c2 * y)))
    rhs = g_m_s2 / v_m_s ** 2 * (math.tan(phi_max_rad) - k - v_m_s / g_m_s2 * abs(chipdot_rad_s))
    i = int(np.argmax(lhs))
    return BoundednessCheck(y, lhs, rhs, float(y[i]), bool(np.all(lhs <= rhs)))


def k_delta_min(ca: float, cb: float, v_min_m_s: float = 30.0, v_max_m_s: float = 40.0,
                v_err_m_s: float = 5.0, path_rate: float = 0.0) -> float:
    """3-D reachability bound (7.11):
    kΔ > 0.707 (2 Vmax + Ṽ) Ṽ / Vmin · ca cb + Ṽ / Vmin |rate|,

    with (ca, cb) = (c1, c2) and rate = χ̇p for kΔ1, (c3, c4) and γ̇p for kΔ2. The 0.707 is
    the thesis's worst case of cos γ |sin χe| (resp. |sin γe|) that it uses in (7.11).
    """
    return (0.707 * (2 * v_max_m_s + v_err_m_s) * v_err_m_s / v_min_m_s * ca * cb
            + v_err_m_s / v_min_m_s * abs(path_rate))


def reachability_gain_map(c1: float, c2: float, ye_m: np.ndarray, chie_rad: np.ndarray,
                          g_m_s2: float = 9.8) -> np.ndarray:
    """State-dependent factor of (6.15) shown in Fig. 6.2: c1c2/(g (1 + c2² y²)) |sin χe|,
    on the mesh ``ye_m × chie_rad`` (shape (len(chie), len(ye)))."""
    y, x = np.meshgrid(np.asarray(ye_m, float), np.asarray(chie_rad, float))
    return c1 * c2 / (g_m_s2 * (1 + (c2 * y) ** 2)) * np.abs(np.sin(x))
