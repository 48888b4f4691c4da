"""Random dispersions of a Monte Carlo block: distributions, samplers and the draws.

A draw is one point of the unit hypercube (one coordinate per dispersed field), from plain
random numbers, a Latin hypercube or a scrambled Sobol sequence (:mod:`scipy.stats.qmc`),
mapped through each field's inverse CDF. Everything derives from one seed in the parent
process, before any run is handed to a worker, so the same sweep file gives the same draws
(and the same table) on any machine and with any number of workers:

    SeedSequence(seed) ─ spawn ─┬─ child 0: the sampler's generator (the unit points)
                                └─ child 1: one 63-bit ``sim.seed`` per draw
                                   (every variant of a draw flies the same seed)
"""
from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Distributions a field may take, with their parameters (required, optional).
DISTRIBUTIONS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "uniform": (("low", "high"), ()),
    "normal": (("mean", "std"), ()),
    "truncnorm": (("mean", "std", "low", "high"), ()),
    "loguniform": (("low", "high"), ()),
    "choice": (("values",), ("weights",)),
}

#: Samplers of the unit hypercube.
SAMPLERS = ("random", "lhs", "sobol")

#: The unit coordinates are kept this far from 0 and 1, so that a normal's inverse CDF
#: stays finite.
_U_EPS = 1e-12


@dataclass(frozen=True)
class Dispersion:
    """One dispersed field.

    Attributes
    ----------
    key : str
        Dotted scenario field (or a sweep-derived key such as ``wind.speed_m_s``).
    dist : str
        One of :data:`DISTRIBUTIONS`.
    params : tuple of (name, value)
        ``low``/``high`` (uniform, loguniform with 0 < low, truncnorm's truncation),
        ``mean``/``std`` (normal, truncnorm; in the field's own unit), ``values`` and
        optional ``weights`` (choice).
    """

    key: str
    dist: str
    params: tuple[tuple[str, Any], ...]

    def p(self, name: str, default: Any = None) -> Any:
        return dict(self.params).get(name, default)

    def from_unit(self, u: np.ndarray) -> list[Any]:
        """Map unit coordinates in (0, 1) to values of this field (inverse CDF)."""
        u = np.clip(np.asarray(u, float), _U_EPS, 1.0 - _U_EPS)
        d = self.dist
        if d == "uniform":
            lo, hi = self.p("low"), self.p("high")
            x = lo + u * (hi - lo)
        elif d == "normal":
            from scipy.stats import norm
            x = self.p("mean") + self.p("std") * norm.ppf(u)
        elif d == "truncnorm":
            from scipy.stats import truncnorm
            mu, sd = self.p("mean"), self.p("std")
            a, b = (self.p("low") - mu) / sd, (self.p("high") - mu) / sd
            x = truncnorm.ppf(u, a, b, loc=mu, scale=sd)
            x = np.clip(x, self.p("low"), self.p("high"))
        elif d == "loguniform":
            lo, hi = math.log(self.p("low")), math.log(self.p("high"))
            x = np.exp(lo + u * (hi - lo))
        elif d == "choice":
            vals = list(self.p("values"))
            w = np.asarray(self.p("weights") or [1.0] * len(vals), float)
            edges = np.cumsum(w) / w.sum()
            idx = np.minimum(np.searchsorted(edges, u, side="right"), len(vals) - 1)
            return [vals[i] for i in idx]
        else:   # the loader only lets the names above through
            raise ValueError(f"{self.key}: unknown distribution {d!r}")
        return [float(v) for v in x]


def unit_points(sampler: str, n: int, d: int, rng: np.random.Generator) -> np.ndarray:
    """n points of the d-dimensional unit hypercube, shape (n, d)."""
    from scipy.stats import qmc
    if d == 0:
        return np.empty((n, 0))
    if sampler == "random":
        return rng.random((n, d))
    if sampler == "lhs":
        return qmc.LatinHypercube(d=d, seed=rng).random(n)
    if sampler == "sobol":
        with warnings.catch_warnings():       # balance needs n = 2^m; any n is still valid
            warnings.simplefilter("ignore", UserWarning)
            return qmc.Sobol(d=d, scramble=True, seed=rng).random(n)
    raise ValueError(f"sampler: expected one of {', '.join(SAMPLERS)}, got {sampler!r}")


def draws(dispersions: Sequence[Dispersion], samples: int, sampler: str, seed: int
          ) -> tuple[list[dict[str, Any]], list[int]]:
    """The ``samples`` draws of a block and one ``sim.seed`` per draw.

    Returns ``(values, seeds)``: ``values[i]`` maps each dispersed key to its i-th value.
    """
    ss_points, ss_seeds = np.random.SeedSequence(seed).spawn(2)
    u = unit_points(sampler, samples, len(dispersions), np.random.default_rng(ss_points))
    cols = [disp.from_unit(u[:, j]) for j, disp in enumerate(dispersions)]
    values = [{disp.key: cols[j][i] for j, disp in enumerate(dispersions)}
              for i in range(samples)]
    seeds = [int(s) for s in ss_seeds.generate_state(samples, dtype=np.uint64) >> np.uint64(1)]
    return values, seeds
