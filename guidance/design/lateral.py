"""Lateral sliding-surface design: the path-length criterion (6.30)/(6.31) and (6.33).

Along the sliding motion χe = −c1 atan(c2 y) the path length from y0 to the stop width is
``∫ dy / sin(c1 atan(c2 y))`` (5.14)-(5.16), subject at every point to the roll budget of
the equivalent control: ``c1 c2 / (1 + c2² y²) V²/g sin(c1 atan(c2 y)) < budget``
(0.5 in (6.31): 27° of roll less margins at 35 m/s, g = 9.8).

For a circle (6.33) the element ``sin θ dr + r cos θ dη`` with the polar kinematics
ṙ = −V sin χe, r η̇ = V cos χe reduces to ``|dr| / sin θ`` (θ = c1 atan(c2 (R − r))),
so the length is the same integral in y = R − r, stopped at Δ = 20 m, with the tighter
budget 0.1. It is therefore the same for +y0 and −y0; the thesis says the two differ
(section 6.3.1.2), which (6.33) as printed does not give: see ``docs/guidance``.

Everything is vectorised over the (c1, c2) grid: a 51 × 71 grid at 1 m steps for
y0 = 2500 m takes well under a second.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Thesis Table 6.2: y0 [m] → (path-length range [m], best (c1, c2), near-optimum range).
TABLE_6_2 = {
    200.0: dict(length_range_m=(470.0, 2300.0), best=(0.53, 0.0350),
                near=((0.5, 0.7), (0.020, 0.035))),
    500.0: dict(length_range_m=(800.0, 2800.0), best=(0.70, 0.0200),
                near=((0.6, 0.9), (0.013, 0.027))),
    1000.0: dict(length_range_m=(1390.0, 3700.0), best=(0.90, 0.0125),
                 near=((0.7, 1.0), (0.011, 0.020))),
    2500.0: dict(length_range_m=(2900.0, 5900.0), best=(0.97, 0.0110),
                 near=((0.8, 1.0), (0.011, 0.015))),
}

#: Grid of Figs. 6.4-6.5: c1 0.5..1.0, c2 0.005..0.04 (steps fine enough for Table 6.2's
#: printed digits: 0.01 and 0.0005).
C1_GRID_STRAIGHT = np.round(np.arange(0.50, 1.0 + 1e-9, 0.01), 4)
C2_GRID_STRAIGHT = np.round(np.arange(0.005, 0.04 + 1e-9, 0.0005), 5)
#: Circle grid (Figs. 6.7-6.8 do not print their axes): c1 0.1..1.0, c2 0.0005..0.03.
C1_GRID_CIRCLE = np.round(np.arange(0.10, 1.0 + 1e-9, 0.01), 4)
C2_GRID_CIRCLE = np.round(np.arange(0.0005, 0.03 + 1e-9, 0.0005), 5)
#: Relative excess over the best length that still counts as "near optimum". The thesis
#: does not define Table 6.2's last column; 3 % gives ranges close to the printed ones.
NEAR_OPTIMUM_REL = 0.03


@dataclass(frozen=True)
class PathLengthMap:
    """Path length over a grid of two surface coefficients; NaN where the constraint fails.

    Attributes
    ----------
    a, b : ndarray
        Grid axes (c1, c2 lateral; c3, c4 vertical), b in 1/m.
    length_m : ndarray, shape (len(a), len(b))
        Path length, m.
    """

    a: np.ndarray
    b: np.ndarray
    length_m: np.ndarray
    meta: dict = field(default_factory=dict)

    def best(self) -> tuple[float, float, float]:
        """(a, b, length_m) of the shortest admissible path; ValueError if none is admissible."""
        if not np.isfinite(self.length_m).any():
            m = self.meta
            if m.get("kind") == "vertical":
                what = ("(c3, c4) pair on the grid keeps the load factor within n_max = "
                        f"{m.get('n_max')} and the flight path within the gamma bounds")
            elif m.get("kind") == "lateral":
                what = (f"(c1, c2) pair on the grid meets the bank budget {m.get('budget')}")
            else:
                what = "coefficient pair on the grid satisfies the design's constraint"
            raise ValueError(f"no {what}: loosen the constraint or widen the grid")
        i, j = np.unravel_index(np.nanargmin(self.length_m), self.length_m.shape)
        return float(self.a[i]), float(self.b[j]), float(self.length_m[i, j])

    def length_range(self) -> tuple[float, float]:
        """(shortest, longest) admissible path length, m."""
        return float(np.nanmin(self.length_m)), float(np.nanmax(self.length_m))

    def near_optimum(self, rel: float = NEAR_OPTIMUM_REL) -> tuple[tuple[float, float], tuple[float, float]]:
        """Ranges of a and of b over the pairs within ``rel`` of the best length."""
        best = np.nanmin(self.length_m)
        ii, jj = np.nonzero(self.length_m <= best * (1.0 + rel))
        return ((float(self.a[ii].min()), float(self.a[ii].max())),
                (float(self.b[jj].min()), float(self.b[jj].max())))

    def at(self, a: float, b: float) -> float:
        """Length at the grid point nearest (a, b), m (NaN if dropped)."""
        i = int(np.argmin(np.abs(self.a - a)))
        j = int(np.argmin(np.abs(self.b - b)))
        return float(self.length_m[i, j])


def _check_grid(name, g):
    g = np.asarray(g, dtype=float)
    if g.ndim != 1 or g.size == 0 or not np.all(np.isfinite(g)) or np.any(g <= 0):
        raise ValueError(f"{name} must be a non-empty 1-D array of positive numbers")
    return g


def lateral_path_length_map(y0_m: float, *, c1=C1_GRID_STRAIGHT, c2=C2_GRID_STRAIGHT,
                            v_m_s: float = 35.0, g_m_s2: float = 9.8, budget: float = 0.5,
                            y_end_m: float = 1.0, dy_m: float = 1.0,
                            chunk: int = 2_000_000) -> PathLengthMap:
    """Path length (6.30) under the roll budget of (6.31) over a (c1, c2) grid.

    Parameters
    ----------
    y0_m : float
        Initial cross-track error, m (the length is even in y0, so |y0| is used).
    c1, c2 : array_like
        Grid axes; c2 in 1/m.
    v_m_s, g_m_s2 : float
        Speed and gravity of the constraint (35 m/s and 9.8 m/s² in (6.31)).
    budget : float
        Bound on ``c1c2/(1+c2²y²) V²/g sin(c1 atan(c2 y))``: 0.5 in (6.31), 0.1 in (6.33).
    y_end_m : float
        Integration stops at |y| = y_end (1 m in (6.31), Δ = 20 m for circles).
    dy_m : float
        Integration step, m (trapezoidal rule; the constraint is checked at every node).
    """
    y0 = abs(float(y0_m))
    if not np.isfinite(y0) or y0 <= y_end_m:
        raise ValueError(f"y0_m must satisfy |y0| > y_end_m = {y_end_m}, got {y0_m!r}")
    if dy_m <= 0 or budget <= 0 or v_m_s <= 0 or g_m_s2 <= 0:
        raise ValueError("dy_m, budget, v_m_s and g_m_s2 must be positive")
    c1 = _check_grid("c1", c1)
    c2 = _check_grid("c2", c2)
    n = int(np.ceil((y0 - y_end_m) / dy_m))
    y = np.linspace(y_end_m, y0, n + 1)
    out = np.empty((c1.size, c2.size))
    rows = max(1, chunk // (c2.size * y.size))
    k = v_m_s * v_m_s / g_m_s2
    for i0 in range(0, c1.size, rows):
        a = c1[i0:i0 + rows, None, None]
        b = c2[None, :, None]
        by = b * y[None, None, :]
        sin_t = np.sin(a * np.arctan(by))
        ok = np.all(a * b / (1.0 + by * by) * k * sin_t < budget, axis=2)
        length = np.trapezoid(1.0 / sin_t, y, axis=2)
        out[i0:i0 + rows] = np.where(ok, length, np.nan)
    return PathLengthMap(c1, c2, out, dict(kind="lateral", y0_m=float(y0_m), v_m_s=v_m_s,
                                           g_m_s2=g_m_s2, budget=budget, y_end_m=y_end_m))


def circle_path_length_map(y0_m: float, radius_m: float = 400.0, *, c1=C1_GRID_CIRCLE,
                           c2=C2_GRID_CIRCLE, v_m_s: float = 35.0, g_m_s2: float = 9.8,
                           budget: float = 0.1, stop_m: float = 20.0,
                           dy_m: float = 1.0) -> PathLengthMap:
    """Circle criterion (6.33): initial error y0 = R − r0 (positive inside), stop at Δ.

    The polar element of (6.33) is evaluated as |dr| / sin θ (see the module notes), so
    this is :func:`lateral_path_length_map` with Δ and the circle's budget; it rejects
    an initial error that puts the start beyond the centre.
    """
    if not (np.isfinite(radius_m) and radius_m > 0):
        raise ValueError(f"radius_m must be positive, got {radius_m!r}")
    if y0_m >= radius_m:
        raise ValueError(f"y0_m = R − r0 must be < R = {radius_m} (r0 > 0), got {y0_m!r}")
    m = lateral_path_length_map(y0_m, c1=c1, c2=c2, v_m_s=v_m_s, g_m_s2=g_m_s2, budget=budget,
                                y_end_m=stop_m, dy_m=dy_m)
    m.meta.update(kind="circle", radius_m=radius_m)
    return m


@dataclass(frozen=True)
class LateralDesign:
    """Summary of one y0 row, as in Table 6.2."""

    y0_m: float
    best_c1: float
    best_c2: float
    best_length_m: float
    length_range_m: tuple
    near_c1: tuple
    near_c2: tuple

    def as_dict(self) -> dict:
        return dict(y0_m=self.y0_m, best=[self.best_c1, self.best_c2],
                    best_length_m=round(self.best_length_m, 1),
                    length_range_m=[round(v, 1) for v in self.length_range_m],
                    near_optimum=dict(c1=list(self.near_c1), c2=list(self.near_c2)))


def summarise(m: PathLengthMap, rel: float = NEAR_OPTIMUM_REL) -> LateralDesign:
    """Best pair, length range and near-optimum ranges of a lateral map."""
    a, b, length = m.best()
    na, nb = m.near_optimum(rel)
    return LateralDesign(m.meta["y0_m"], a, b, length, m.length_range(), na, nb)


def table_6_2(y0s=(200.0, 500.0, 1000.0, 2500.0), **kw) -> list[LateralDesign]:
    """Our Table 6.2: one :class:`LateralDesign` per y0 (straight path, (6.31))."""
    return [summarise(lateral_path_length_map(y0, **kw)) for y0 in y0s]
