"""The sliding surfaces a law declares: the lateral s1 = 0 as a curve χe(ye) in the phase
plane (:class:`SlidingSurface`), and the vertical s2 = 0 of (5.5) as γe(ze)
(:class:`VerticalSurface`).

A law that has a sliding surface says so on its :class:`guidance.laws.LawSpec`
(``surface=fn(params) -> SlidingSurface | None``); the harness uses the declared surface to
start a run on it (``initial.chie_on_sliding_surface``), to draw it in the phase portrait and
to record it in ``run.json``. Nothing guesses a surface from parameter names.

Forms (signs of :class:`guidance.messages.PathErrors`):

* ``"atan"``: s1 = χe + c1 atan(c2 ye) (5.1)/(6.1), c2 in 1/m;
* ``"linear"``: s1 = χe + c1 c2 ye (4.1), i.e. λ = c1 c2 in 1/m (built with c1 = 1);

either one limited to |ye| ≤ ``ye_lim_m``, beyond which the surface is χe = ∓``chie_lim_rad``
(the piece-wise surface (4.7): χe = +χlim below −ye_lim, −χlim above +ye_lim).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np

FORMS = ("atan", "linear")


class _Surface:
    """What both surfaces give run.json: their fields and the equation text."""

    def to_dict(self) -> dict[str, Any]:
        """Plain values for run.json (with the equation text)."""
        return {**asdict(self), "equation": self.equation}


@dataclass(frozen=True)
class SlidingSurface(_Surface):
    """A lateral sliding surface s1(ye, χe) = χe − χe_s(ye).

    Attributes
    ----------
    c1 : float
        Gain on the cross-track term (dimensionless; 1 for the linear form).
    c2_per_m : float
        c2 of (5.1), 1/m, or λ of (4.1) for the linear form.
    form : {"atan", "linear"}
    ye_lim_m : float
        Half-width of the band where the form above holds, m (inf: everywhere).
    chie_lim_rad : float
        |χe| of the surface outside the band, rad (used only when ``ye_lim_m`` is finite).
    """

    c1: float
    c2_per_m: float
    form: Literal["atan", "linear"] = "atan"
    ye_lim_m: float = math.inf
    chie_lim_rad: float = math.nan

    def __post_init__(self):
        if self.form not in FORMS:
            raise ValueError(f"SlidingSurface.form must be one of {FORMS}, got {self.form!r}")
        for name in ("c1", "c2_per_m"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"SlidingSurface.{name} must be a finite number, got {v!r}")
        if not self.ye_lim_m > 0:
            raise ValueError(f"SlidingSurface.ye_lim_m must be > 0 m, got {self.ye_lim_m!r}")
        if math.isfinite(self.ye_lim_m) and not math.isfinite(self.chie_lim_rad):
            raise ValueError("SlidingSurface.chie_lim_rad must be finite when ye_lim_m is")

    @classmethod
    def linear(cls, lam_per_m: float, **kw) -> "SlidingSurface":
        """The linear surface s1 = χe + λ ye (4.1)."""
        return cls(1.0, lam_per_m, "linear", **kw)

    def _inner(self, y):
        if self.form == "linear":
            return -(self.c1 * self.c2_per_m * y)
        return -self.c1 * (math.atan(self.c2_per_m * y) if isinstance(y, float)
                           else np.arctan(self.c2_per_m * y))

    def chie_rad(self, ye_m):
        """Course error on the surface (s1 = 0) at cross-track ``ye_m`` (float or array), rad."""
        if np.ndim(ye_m) == 0:
            y = float(ye_m)
            if y > self.ye_lim_m:
                return -self.chie_lim_rad
            if y < -self.ye_lim_m:
                return self.chie_lim_rad
            return self._inner(y)
        y = np.asarray(ye_m, dtype=float)
        out = self._inner(y)
        if math.isfinite(self.ye_lim_m):
            out = np.where(y > self.ye_lim_m, -self.chie_lim_rad,
                           np.where(y < -self.ye_lim_m, self.chie_lim_rad, out))
        return out

    def s1(self, ye_m: float, chie_rad: float) -> float:
        """The sliding variable s1 = χe − χe_s(ye)."""
        return chie_rad - self.chie_rad(ye_m)

    @property
    def equation(self) -> str:
        """The surface as text, e.g. ``s1 = chi_e + 0.9 atan(0.012 y_e)``."""
        if self.form == "atan":
            text = f"s1 = chi_e + {self.c1:g} atan({self.c2_per_m:g} y_e)"
        else:
            text = f"s1 = chi_e + {self.c1 * self.c2_per_m:g} y_e"
        if math.isfinite(self.ye_lim_m):
            text += (f" for |y_e| <= {self.ye_lim_m:g} m, chi_e = -/+{self.chie_lim_rad:g} rad "
                     "beyond")
        return text

    @classmethod
    def from_dict(cls, d: dict[str, Any] | None) -> "SlidingSurface | None":
        """Inverse of :meth:`to_dict` (JSON null for inf / NaN accepted); None gives None."""
        if not d:
            return None
        lim = d.get("ye_lim_m")
        chi = d.get("chie_lim_rad")
        return cls(float(d["c1"]), float(d["c2_per_m"]), d.get("form", "atan"),
                   math.inf if lim is None else float(lim), math.nan if chi is None else float(chi))


@dataclass(frozen=True)
class VerticalSurface(_Surface):
    """The vertical sliding surface s2 = γe − c3 atan(c4 ze) (5.5), (7.2): z_e > 0 below the
    path, where the surface asks for a climb (γe > 0).

    Attributes
    ----------
    c3 : float
        Gain of the arctangent (dimensionless, 0 < c3 ≤ 1).
    c4_per_m : float
        c4, 1/m.
    """

    c3: float
    c4_per_m: float

    def __post_init__(self):
        for name in ("c3", "c4_per_m"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"VerticalSurface.{name} must be a finite number, got {v!r}")

    def gammae_rad(self, ze_m):
        """Flight-path error on the surface (s2 = 0) at normal error ``ze_m``, rad."""
        return self.c3 * np.arctan(self.c4_per_m * np.asarray(ze_m, dtype=float))

    @property
    def equation(self) -> str:
        """The surface as text, e.g. ``s2 = gamma_e - 0.17 atan(0.69 z_e)``."""
        return f"s2 = gamma_e - {self.c3:g} atan({self.c4_per_m:g} z_e)"

    @classmethod
    def from_dict(cls, d: dict[str, Any] | None) -> "VerticalSurface | None":
        """Inverse of :meth:`to_dict`; None gives None."""
        if not d:
            return None
        return cls(float(d["c3"]), float(d["c4_per_m"]))
