"""Kinematic point-mass simulator for fast checks of a law before it is flown in JSBSim.

The model is the thesis's design model with a first-order inner loop:

* lateral (3.16)/(3.17), coordinated turn: ψ̇ = g n sin φ / (Va cos γa), the air-relative
  form of χ̇ in (3.30); with no wind ψ = χ and this is (3.17) exactly;
* vertical (3.32): γ̇a = (g/Va)(n cos φ − cos γa);
* inner loops: φ̇ = (φ_ref − φ)/τφ and ṅ = (n_req − n)/τn. A law that gives no load factor
  (NaN) gets the level-turn value n = cos γ / cos φ, i.e. an ideal altitude-hold;
* ground velocity = air velocity (Va, ψ, γa) + a constant wind (3.1).

Positions are integrated in the tangent plane at an origin and handed to the real
:class:`guidance.path_manager.PathManager` through exact WGS-84 conversion, so the whole
guidance chain is exercised. Time is counted in integer ticks of ``dt_s``; guidance runs
every ``guidance_every`` ticks with its command held in between (zero-order hold).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import geodesy as geo
from .units import G0_M_S2
from .laws import LawSpec
from .messages import GuidanceCommand, MeasuredMotion, PathErrors
from .path_manager import PathManager


@dataclass(frozen=True)
class KinematicConfig:
    """Simulator settings.

    Attributes
    ----------
    dt_s : float
        Integration step (RK4), s.
    guidance_every : int
        Guidance period in ticks (0.02 s × 5 = 10 Hz, the mission computer's rate).
    tau_phi_s, tau_n_s : float
        First-order lags of the roll and load-factor loops, s. τφ = 0.3 s stands for a closed
        roll loop; τn = 0.1 s for the short period (Appendix B Table 9: −11.5 ± 2.1i /s).
        With τn = 0.3 s the vertical SMC gains of section 7.5.1 (kΔ2/ε2 = 3 /s) limit-cycle
        at 10 Hz guidance (tests/guidance/test_kinematic.py).
    va_m_s : float
        Constant true airspeed, m/s.
    wind_n_m_s, wind_e_m_s : float
        Constant wind towards north / east, m/s.
    g_m_s2, rho_kg_m3 : float
        Gravity and air density.
    wind_known : bool
        Hand the true wind and airspeed to the law in MeasuredMotion (for Γ of (6.6)).
    """

    dt_s: float = 0.02
    guidance_every: int = 5
    tau_phi_s: float = 0.3
    tau_n_s: float = 0.1
    va_m_s: float = 35.0
    wind_n_m_s: float = 0.0
    wind_e_m_s: float = 0.0
    g_m_s2: float = G0_M_S2
    rho_kg_m3: float = 1.1673
    wind_known: bool = False

    def __post_init__(self):
        if not (self.dt_s > 0 and self.guidance_every >= 1 and self.tau_phi_s > 0
                and self.tau_n_s > 0 and self.va_m_s > 0):
            raise ValueError("KinematicConfig: dt_s, guidance_every, tau_phi_s, tau_n_s and "
                             "va_m_s must be positive")


@dataclass
class KinematicState:
    """Point-mass state in the tangent plane at the origin (north, east, up), SI units.

    ``psi_rad`` is the air-relative heading, ``gamma_air_rad`` the air-relative
    flight-path angle, ``phi_rad`` the roll angle and ``n`` the load factor.
    """

    north_m: float
    east_m: float
    alt_m: float
    psi_rad: float
    gamma_air_rad: float = 0.0
    phi_rad: float = 0.0
    n: float = 1.0


@dataclass
class Trajectory:
    """Logged samples at every guidance step (arrays of equal length)."""

    t_s: np.ndarray
    north_m: np.ndarray
    east_m: np.ndarray
    alt_m: np.ndarray
    ye_m: np.ndarray
    chie_rad: np.ndarray
    ze_m: np.ndarray
    gammae_rad: np.ndarray
    phi_rad: np.ndarray
    phi_ref_rad: np.ndarray
    n_req: np.ndarray
    s1: np.ndarray
    s2: np.ndarray
    leg_index: np.ndarray
    extra: dict = field(default_factory=dict)

    def first_time(self, mask) -> float:
        """Time of the first sample where ``mask`` holds and keeps holding to the end, s (NaN if never)."""
        mask = np.asarray(mask, bool)
        if not mask[-1]:
            return math.nan
        bad = np.nonzero(~mask)[0]
        return float(self.t_s[0] if bad.size == 0 else self.t_s[bad[-1] + 1])


def _deriv(x, phi_ref, n_req, c: KinematicConfig):
    north, east, alt, psi, ga, phi, n = x
    va, g = c.va_m_s, c.g_m_s2
    cga = math.cos(ga)
    if math.isnan(n_req):
        n_target = cga / max(math.cos(phi), 1e-3)   # ideal altitude hold: γ̇a = 0
        n_dot = 0.0
        n_eff = n_target
    else:
        n_dot = (n_req - n) / c.tau_n_s
        n_eff = n
    return (va * cga * math.cos(psi) + c.wind_n_m_s,
            va * cga * math.sin(psi) + c.wind_e_m_s,
            va * math.sin(ga),
            g * n_eff * math.sin(phi) / (va * max(cga, 1e-3)),     # (3.30), air-relative
            0.0 if math.isnan(n_req) else g / va * (n_eff * math.cos(phi) - cga),  # (3.32)
            (phi_ref - phi) / c.tau_phi_s,
            n_dot)


def _rk4(x, phi_ref, n_req, c):
    h = c.dt_s
    k1 = _deriv(x, phi_ref, n_req, c)
    k2 = _deriv([a + 0.5 * h * b for a, b in zip(x, k1)], phi_ref, n_req, c)
    k3 = _deriv([a + 0.5 * h * b for a, b in zip(x, k2)], phi_ref, n_req, c)
    k4 = _deriv([a + h * b for a, b in zip(x, k3)], phi_ref, n_req, c)
    return [a + h / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]


def measured_motion(x, c: KinematicConfig, rotation_rad: float = 0.0) -> MeasuredMotion:
    """Ground speed, course and flight-path angle of the state (3.1), (3.26).

    ``rotation_rad`` is the angle from the origin's north to the local north at the
    vehicle (meridian convergence); the course is reported against the local north.
    """
    _, _, _, psi, ga, _, _ = x
    vn = c.va_m_s * math.cos(ga) * math.cos(psi) + c.wind_n_m_s
    ve = c.va_m_s * math.cos(ga) * math.sin(psi) + c.wind_e_m_s
    if rotation_rad:
        cr, sr = math.cos(rotation_rad), math.sin(rotation_rad)
        vn, ve = cr * vn + sr * ve, -sr * vn + cr * ve
    vu = c.va_m_s * math.sin(ga)
    vg = math.hypot(vn, ve)
    return MeasuredMotion(vg_m_s=vg, chi_rad=math.atan2(ve, vn), gamma_rad=math.atan2(vu, vg),
                          va_m_s=c.va_m_s if c.wind_known else math.nan,
                          rho_kg_m3=c.rho_kg_m3,
                          wind_n_m_s=c.wind_n_m_s if c.wind_known else 0.0,
                          wind_e_m_s=c.wind_e_m_s if c.wind_known else 0.0,
                          g_m_s2=c.g_m_s2)


def simulate(path_manager: PathManager, law: LawSpec, params, state: KinematicState,
             origin: tuple[float, float, float], t_end_s: float,
             config: KinematicConfig = KinematicConfig(), stop=None) -> Trajectory:
    """Fly ``law`` along the mission of ``path_manager`` from ``state`` for ``t_end_s``.

    Parameters
    ----------
    origin : (lat_deg, lon_deg, alt_m)
        Origin of the tangent plane the state is given in.
    stop : callable, optional
        ``stop(errors, command) -> bool`` ends the run early (checked at guidance steps).
    """
    if not t_end_s > 0:
        raise ValueError(f"t_end_s must be positive, got {t_end_s!r}")
    c = config
    lat0, lon0, h0 = origin
    basis0 = geo.enu_basis(lat0, lon0)
    x = [state.north_m, state.east_m, state.alt_m, state.psi_rad, state.gamma_air_rad,
         state.phi_rad, state.n]
    n_ticks = int(round(t_end_s / c.dt_s))
    log = {k: [] for k in ("t", "n", "e", "h", "ye", "chie", "ze", "ge", "phi", "phir", "nreq",
                           "s1", "s2", "leg")}
    cmd = GuidanceCommand(phi_ref_rad=0.0)
    phi_ref, n_req = 0.0, math.nan
    for tick in range(n_ticks + 1):
        if tick % c.guidance_every == 0:
            lat, lon, _ = geo.enu_to_geodetic(x[1], x[0], x[2] - h0, lat0, lon0, h0)
            # local north at the vehicle expressed in the origin's frame: its azimuth there
            e_v, n_v, _ = geo.enu_basis(lat, lon)
            rot = math.atan2(geo.dot(n_v, basis0[0]), geo.dot(n_v, basis0[1]))
            motion = measured_motion(x, c, rot)
            err: PathErrors = path_manager.update(lat, lon, x[2], motion)
            cmd = law.fn(err, motion, params)
            phi_ref = 0.0 if math.isnan(cmd.phi_ref_rad) else cmd.phi_ref_rad
            n_req = cmd.load_factor_req
            for k, v in (("t", tick * c.dt_s), ("n", x[0]), ("e", x[1]), ("h", x[2]),
                         ("ye", err.ye_m), ("chie", err.chie_rad), ("ze", err.ze_m),
                         ("ge", err.gammae_rad), ("phi", x[5]), ("phir", phi_ref),
                         ("nreq", n_req), ("s1", cmd.s1), ("s2", cmd.s2), ("leg", err.leg_index)):
                log[k].append(v)
            if stop is not None and stop(err, cmd):
                break
        if tick < n_ticks:
            x = _rk4(x, phi_ref, n_req, c)
    a = {k: np.asarray(v) for k, v in log.items()}
    return Trajectory(a["t"], a["n"], a["e"], a["h"], a["ye"], a["chie"], a["ze"], a["ge"],
                      a["phi"], a["phir"], a["nreq"], a["s1"], a["s2"], a["leg"])
