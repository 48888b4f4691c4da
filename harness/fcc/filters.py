"""Linear time-invariant compensators of the flight control computer, as data.

A compensator is a continuous transfer function in descending powers of s
(:class:`ContinuousTF`), discretised at its loop rate by the bilinear (Tustin) transform
without pre-warping (the arithmetic of :func:`scipy.signal.cont2discrete`,
``method="bilinear"``, without importing it; the coefficients are cached per (tf, dt) in
the process), and run as a
direct-form-II-transposed filter (:class:`DiscreteFilter`) that can start in the steady
state of a constant input (a bumpless start at trim).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np


def _finite_tuple(owner: str, name: str, value) -> tuple[float, ...]:
    try:
        vals = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{owner}.{name} must be a sequence of numbers, got {value!r}") from None
    if not vals or not all(math.isfinite(v) for v in vals):
        raise ValueError(f"{owner}.{name} must be a non-empty sequence of finite numbers, "
                         f"got {value!r}")
    return vals


@dataclass(frozen=True, slots=True)
class ContinuousTF:
    """A proper continuous transfer function num(s)/den(s), coefficients in descending powers.

    Attributes
    ----------
    num, den : tuple of float
        Numerator and denominator coefficients; ``len(num) <= len(den)``, ``den[0] != 0``.
    """

    num: tuple[float, ...]
    den: tuple[float, ...]

    def __post_init__(self) -> None:
        num = _finite_tuple("ContinuousTF", "num", self.num)
        den = _finite_tuple("ContinuousTF", "den", self.den)
        if den[0] == 0.0:
            raise ValueError(f"ContinuousTF.den: leading coefficient must be non-zero, got {den}")
        if len(num) > len(den):
            raise ValueError(f"ContinuousTF must be proper: num {num} has higher order than "
                             f"den {den}")
        object.__setattr__(self, "num", num)
        object.__setattr__(self, "den", den)

    @property
    def dc_gain(self) -> float:
        """Gain at s = 0 (inf if the denominator has a pole at the origin)."""
        return self.num[-1] / self.den[-1] if self.den[-1] != 0.0 else math.inf

    def __call__(self, s: complex | np.ndarray) -> complex | np.ndarray:
        """Frequency response at complex frequency ``s`` (rad/s)."""
        return np.polyval(self.num, s) / np.polyval(self.den, s)


class DiscreteFilter:
    """Direct-form-II-transposed filter b(z)/a(z), ``a[0] == 1``.

    Parameters
    ----------
    b, a : sequence of float
        Numerator and denominator in descending powers of z, equal lengths.
    """

    __slots__ = ("b", "a", "n", "z")

    def __init__(self, b, a) -> None:
        b = [float(x) for x in b]
        a = [float(x) for x in a]
        if len(b) < len(a):
            b = [0.0] * (len(a) - len(b)) + b
        if len(b) != len(a) or a[0] == 0.0:
            raise ValueError(f"DiscreteFilter: need len(b) == len(a) and a[0] != 0, got {b}, {a}")
        self.b = [x / a[0] for x in b]
        self.a = [x / a[0] for x in a]
        self.n = len(a) - 1
        self.z = [0.0] * self.n

    @classmethod
    def from_continuous(cls, tf: ContinuousTF, dt_s: float) -> "DiscreteFilter":
        """Tustin (bilinear, no pre-warp) discretisation of ``tf`` at step ``dt_s``."""
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be > 0 s, got {dt_s!r}")
        b, a = _tustin(tf.num, tf.den, float(dt_s))
        return cls(b, a)

    @property
    def dc_gain(self) -> float:
        """Gain at z = 1."""
        den = sum(self.a)
        return sum(self.b) / den if den != 0.0 else math.inf

    def response(self, omega_rad_s: np.ndarray, dt_s: float) -> np.ndarray:
        """Frequency response at ``exp(j ω dt)``."""
        zinv = np.exp(-1j * np.asarray(omega_rad_s) * dt_s)
        num = sum(c * zinv ** k for k, c in enumerate(self.b))
        den = sum(c * zinv ** k for k, c in enumerate(self.a))
        return num / den

    def reset(self, u0: float) -> float:
        """Put the filter in its steady state for a constant input ``u0``; return the output."""
        y0 = self.dc_gain * u0
        if not math.isfinite(y0):
            raise ValueError("DiscreteFilter.reset: no finite steady state (pole at z = 1)")
        b, a = self.b, self.a
        acc = 0.0
        for i in range(self.n, 0, -1):
            acc += b[i] * u0 - a[i] * y0
            self.z[i - 1] = acc
        return y0

    def set_output(self, u: float, y: float) -> None:
        """First-order filters only: set the state so that input ``u`` now gives output ``y``."""
        if self.n != 1:
            raise ValueError("DiscreteFilter.set_output needs a first-order filter")
        self.z[0] = y - self.b[0] * u

    def step(self, u: float) -> float:
        """Advance one sample with input ``u``; return the output."""
        b, a, z = self.b, self.a, self.z
        n = self.n
        # first and second order (every compensator here) unrolled: the same arithmetic as
        # the general loop below, without its loop overhead at 50 Hz
        if n == 1:
            y = b[0] * u + z[0]
            z[0] = b[1] * u - a[1] * y
            return y
        if n == 2:
            y = b[0] * u + z[0]
            z[0] = b[1] * u - a[1] * y + z[1]
            z[1] = b[2] * u - a[2] * y
            return y
        y = b[0] * u + (z[0] if n else 0.0)
        for i in range(n - 1):
            z[i] = b[i + 1] * u - a[i + 1] * y + z[i + 1]
        if n:
            z[n - 1] = b[n] * u - a[n] * y
        return y


@functools.lru_cache(maxsize=256)
def _tustin(num: tuple[float, ...], den: tuple[float, ...],
            dt_s: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Coefficients (b, a) of the Tustin discretisation, kept per process.

    The arithmetic of ``scipy.signal.cont2discrete((num, den), dt_s, method="bilinear")``
    step by step (controller-canonical state space, the generalised bilinear transform with
    α = ½, back to a transfer function through the characteristic polynomials), so that the
    coefficients are the same to the last bit (tested against scipy on every compensator of
    the harness and on random ones) without importing ``scipy.signal``, which costs 0.8 s of
    CPU at start-up, half of a one-minute run.
    """
    d = np.trim_zeros(np.asarray(den, dtype=float), "f")
    if d.size == 0:
        raise ValueError("Tustin discretisation: the denominator is zero")
    n = np.asarray(num, dtype=float) / d[0]
    d = d / d[0]
    lead = 0                                  # scipy's normalize: numerator zeros dropped
    while lead < n.size - 1 and abs(n[lead]) <= 1e-14:
        lead += 1
    n = n[lead:]
    k = d.size
    if n.size > k:
        raise ValueError(f"Tustin discretisation: improper transfer function {num}/{den}")
    n = np.concatenate((np.zeros(k - n.size), n))
    # controller canonical form (scipy.signal.tf2ss)
    if k == 1:
        a_c, b_c, c_c = np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1))
    else:
        a_c = np.r_[-d[None, 1:], np.eye(k - 2, k - 1)]
        b_c = np.eye(k - 1, 1)
        c_c = n[None, 1:] - np.outer(n[:1], d[1:])
    d_c = np.array([[n[0]]])
    # generalised bilinear transform, alpha = 1/2 (cont2discrete's "gbt")
    eye = np.eye(a_c.shape[0])
    ima = eye - 0.5 * dt_s * a_c
    a_d = np.linalg.solve(ima, eye + 0.5 * dt_s * a_c)
    b_d = np.linalg.solve(ima, dt_s * b_c)
    c_d = np.linalg.solve(ima.transpose(), c_c.transpose()).transpose()
    d_d = d_c + 0.5 * np.dot(c_c, b_d)
    # back to b(z)/a(z) (scipy.signal.ss2tf)
    a_z = np.poly(a_d)
    b_z = np.poly(a_d - np.dot(b_d, c_d)) + (d_d[0] - 1) * a_z
    return tuple(np.ravel(b_z).tolist()), tuple(np.ravel(a_z).tolist())


# ---------------------------------------------------------------------------------------
# Parameters (every gain and transfer function is data)
# ---------------------------------------------------------------------------------------
