"""Vertical sliding-surface design: the path-length criterion (7.12)-(7.17), Table 7.1.

On the surface γe = c3 atan(c4 z) (s2 of (7.2); z = z_e > 0 below the path) the length
from z0 to |z| = 1 m is ``|∫ dz / sin(c3 atan(c4 z))|`` (7.12), subject at every point to

* the flight-path bounds, read as ``γmin ≤ γp + γe ≤ γmax`` (the printed (7.17) has the
  sign of γp flipped; that reading does not reproduce Table 7.1, see ``READINGS``), with
  γmin = −20°, γmax = 30° (section 7.3.1);
* the load factor of the equivalent control (7.14)-(7.15),
  ``|cos(γe + γp) − V²/g c3c4/(1 + c4² z²) sin γe| ≤ n_max``. The text gives "a maximum
  allowable structural loading of 2 g" and prints the bound as 1.6; the rows of Table 7.1
  with negative z0 are matched with 2.0, which is the default here (``n_max=1.6`` gives
  the printed form).

V = 35 m/s and g = 9.8 m/s² as in the lateral design (the chapter does not restate them).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .lateral import PathLengthMap, _check_grid
from ..units import DEG2RAD, G0_M_S2


#: Thesis Table 7.1 rows: (z0 m, γp deg, best (c3, c4), best length m, length with (0.17, 0.69) m).
TABLE_7_1 = (
    (-200.0, 10.0, (0.34, 0.17), 445.0, 789.0),
    (-200.0, 0.0, (0.22, 0.39), 608.0, 789.0),
    (-200.0, -5.0, (0.17, 0.69), 789.0, 789.0),
    (-100.0, 10.0, (0.35, 0.16), 240.0, 398.0),
    (-100.0, 0.0, (0.23, 0.37), 313.0, 398.0),
    (-100.0, -5.0, (0.17, 0.69), 398.0, 398.0),
    (200.0, 10.0, (0.22, 0.75), 594.0, 789.0),
    (200.0, 0.0, (0.37, 0.34), 418.0, 789.0),
    (200.0, -10.0, (0.45, 0.19), 338.0, 789.0),
    (100.0, 10.0, (0.22, 0.75), 300.0, 398.0),
    (100.0, 0.0, (0.34, 0.32), 216.0, 398.0),
    (100.0, -10.0, (0.46, 0.18), 181.0, 398.0),
)
#: The pair chosen for implementation (section 7.3.1).
CHOSEN_C3_C4 = (0.17, 0.69)
#: Readings of the flight-path bound of (7.17).
READINGS = ("corrected", "printed")

#: Flight-path bounds of the YAK-54 case study, deg (section 7.3.1: γmin = −20°, γmax = 30°).
GAMMA_MIN_DEG = -20.0
GAMMA_MAX_DEG = 30.0

C3_GRID = np.round(np.arange(0.01, 1.0 + 1e-9, 0.01), 3)
C4_GRID = np.round(np.arange(0.01, 1.0 + 1e-9, 0.01), 3)


def vertical_path_length_map(z0_m: float, gammap_deg: float, *, c3=C3_GRID, c4=C4_GRID,
                             v_m_s: float = 35.0, g_m_s2: float = 9.8, n_max: float = 2.0,
                             gamma_min_deg: float = GAMMA_MIN_DEG,
                             gamma_max_deg: float = GAMMA_MAX_DEG,
                             reading: str = "corrected", z_end_m: float = 1.0,
                             dz_m: float = 1.0, constrained: bool = True) -> PathLengthMap:
    """Path length (7.12) over a (c3, c4) grid under the constraints of (7.16)/(7.17).

    Parameters
    ----------
    z0_m : float
        Initial normal error, m, positive below the path (Fig. 3.7).
    gammap_deg : float
        Path flight-path angle γp, deg, positive climbing.
    reading : {"corrected", "printed"}
        ``"corrected"``: γmin ≤ γp + γe ≤ γmax. ``"printed"``: γmin + γp ≤ γe ≤ γmax + γp,
        as typeset in (7.17).
    constrained : bool
        False gives the unconstrained length (for the "length with (0.17, 0.69)" column).
    """
    if reading not in READINGS:
        raise ValueError(f"reading must be one of {READINGS}, got {reading!r}")
    z0 = float(z0_m)
    if not np.isfinite(z0) or abs(z0) <= z_end_m:
        raise ValueError(f"z0_m must satisfy |z0| > {z_end_m} m, got {z0_m!r}")
    c3 = _check_grid("c3", c3)
    c4 = _check_grid("c4", c4)
    sgn = 1.0 if z0 > 0 else -1.0
    n = int(np.ceil((abs(z0) - z_end_m) / dz_m))
    z = sgn * np.linspace(z_end_m, abs(z0), n + 1)
    gp = gammap_deg * DEG2RAD
    a = c3[:, None, None]
    b = c4[None, :, None]
    bz = b * z[None, None, :]
    ge = a * np.arctan(bz)                                   # on the surface γe = c3 atan(c4 z)
    length = np.abs(np.trapezoid(1.0 / np.sin(ge), z, axis=2))
    if constrained:
        if reading == "corrected":
            ok_g = (ge + gp >= gamma_min_deg * DEG2RAD) & (ge + gp <= gamma_max_deg * DEG2RAD)
        else:
            ok_g = (ge >= gamma_min_deg * DEG2RAD + gp) & (ge <= gamma_max_deg * DEG2RAD + gp)
        n_load = np.abs(np.cos(ge + gp) - v_m_s ** 2 / g_m_s2 * a * b / (1.0 + bz * bz) * np.sin(ge))
        ok = np.all(ok_g & (n_load <= n_max), axis=2)
        length = np.where(ok, length, np.nan)
    return PathLengthMap(c3, c4, length, dict(kind="vertical", z0_m=z0, gammap_deg=gammap_deg,
                                              v_m_s=v_m_s, g_m_s2=g_m_s2, n_max=n_max,
                                              reading=reading))


def table_7_1(*, n_max: float = 2.0, reading: str = "corrected", **kw) -> list[dict]:
    """Our Table 7.1 next to the thesis's, row by row."""
    rows = []
    for z0, gp, best, length, length_chosen in TABLE_7_1:
        m = vertical_path_length_map(z0, gp, n_max=n_max, reading=reading, **kw)
        a, b, ours = m.best()
        free = vertical_path_length_map(z0, gp, c3=np.array([CHOSEN_C3_C4[0]]),
                                        c4=np.array([CHOSEN_C3_C4[1]]), constrained=False, **kw)
        chosen_ok = np.isfinite(vertical_path_length_map(
            z0, gp, c3=np.array([CHOSEN_C3_C4[0]]), c4=np.array([CHOSEN_C3_C4[1]]),
            n_max=n_max, reading=reading, **kw).length_m[0, 0])
        chosen_len = float(free.length_m[0, 0])
        rows.append(dict(z0_m=z0, gammap_deg=gp, best=[a, b], best_length_m=round(ours, 1),
                         length_chosen_m=round(chosen_len, 1), chosen_admissible=bool(chosen_ok),
                         ratio=round(ours / chosen_len, 2),
                         thesis=dict(best=list(best), best_length_m=length,
                                     length_chosen_m=length_chosen,
                                     ratio=round(length / length_chosen, 2))))
    return rows


def designed_length_m(z0_m: float, c3: float, c4: float, *, z_end_m: float = 1.0,
                      dz_m: float = 1.0) -> float:
    """The (7.12) length of one pair: ``|∫ dz / sin(c3 atan(c4 z))|`` from z0 to |z| = 1 m.

    The integrand is ds/dz on the surface γe = c3 atan(c4 z) (że = −V sin γe), so this is the
    arc length of the path flown on the surface, the same for every γp (γp enters only the
    constraints that choose the pair). Same grid and rule as :func:`vertical_path_length_map`.
    """
    m = vertical_path_length_map(z0_m, 0.0, c3=np.array([float(c3)]), c4=np.array([float(c4)]),
                                 z_end_m=z_end_m, dz_m=dz_m, constrained=False)
    return float(m.length_m[0, 0])


@dataclass(frozen=True)
class ThetaRefLimits:
    """Pitch-reference limits from the envelope of section 7.3.1 (:func:`theta_ref_limits`).

    Attributes
    ----------
    theta_min_rad, theta_max_rad : float
        θ_ref limits, rad: γmin + α(n_min) and γmax + α(n_max).
    alpha_at_n_min_rad, alpha_at_n_max_rad : float
        Angle of attack of the lift curve at the load-factor bounds, rad, within ±α_max.
    """

    theta_min_rad: float
    theta_max_rad: float
    alpha_at_n_min_rad: float
    alpha_at_n_max_rad: float


def theta_ref_limits(*, mass_kg: float, s_ref_m2: float, cl_alpha_per_rad: float, cl0: float,
                     qbar_pa: float, n_min: float, n_max: float, alpha_max_rad: float,
                     gamma_min_deg: float = GAMMA_MIN_DEG, gamma_max_deg: float = GAMMA_MAX_DEG,
                     g_m_s2: float = G0_M_S2) -> ThetaRefLimits:
    """θ_ref limits that let the vertical laws reach the envelope Table 7.1 is designed in.

    θ = α + γ (section 7.5). The designs of Table 7.1 fly γ within [γmin, γmax] (section
    7.3.1) at a load factor within [n_min, n_max] ((7.15), 2 g); the angle of attack at load
    factor n is that of the lift curve, α(n) = (n m g / (q̄ S) − CL0) / CLα, within
    ±α_max (stall). So θ_max = γmax + α(n_max) and θ_min = γmin + α(n_min): a tighter θ_ref
    limit clips a climb or a dive the design assumes.

    Parameters
    ----------
    mass_kg, s_ref_m2, cl_alpha_per_rad, cl0 : float
        The airframe's mass and lift curve L = (CL0 + CLα α) q̄ S.
    qbar_pa : float
        Dynamic pressure the limits are computed at, Pa (the lower, the larger α(n_max)).
    n_min, n_max : float
        Load-factor bounds, g.
    alpha_max_rad : float
        Largest |α|, rad.
    """
    for name, v in (("mass_kg", mass_kg), ("s_ref_m2", s_ref_m2),
                    ("cl_alpha_per_rad", cl_alpha_per_rad), ("qbar_pa", qbar_pa),
                    ("alpha_max_rad", alpha_max_rad)):
        if not (math.isfinite(v) and v > 0.0):
            raise ValueError(f"theta_ref_limits: {name} must be a finite number > 0, got {v!r}")
    if not (math.isfinite(cl0) and math.isfinite(n_min) and math.isfinite(n_max)
            and n_min < n_max):
        raise ValueError(f"theta_ref_limits: need finite cl0 and n_min < n_max, got cl0 {cl0!r},"
                         f" n [{n_min!r}, {n_max!r}]")
    if not gamma_min_deg < 0.0 < gamma_max_deg:
        raise ValueError(f"theta_ref_limits: need gamma_min_deg < 0 < gamma_max_deg, got "
                         f"[{gamma_min_deg!r}, {gamma_max_deg!r}]")

    def alpha(n: float) -> float:
        a = (n * mass_kg * g_m_s2 / (qbar_pa * s_ref_m2) - cl0) / cl_alpha_per_rad
        return max(-alpha_max_rad, min(alpha_max_rad, a))

    a_lo, a_hi = alpha(n_min), alpha(n_max)
    return ThetaRefLimits(gamma_min_deg * DEG2RAD + a_lo, gamma_max_deg * DEG2RAD + a_hi,
                          a_lo, a_hi)
