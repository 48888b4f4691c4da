"""Linear models of the JSBSim YAK-54 for inner-loop design and checking.

:func:`linearise` trims a throw-away JSBSim instance with :func:`harness.jsbsim.airframe.trim_level`
and takes the state matrix A from :class:`jsbsim.FGLinearization`. The input matrix is
taken per **surface position** instead of JSBSim's normalised commands: on this model every
command passes through the HS-5645MG servo chain (second-order filter, 25 ms delay line), so
a perturbed command has not reached the surface when FGLinearization reads the derivatives
(its aileron and rudder columns come out zero; the elevator column agrees with ours). The
surface columns are central differences of JSBSim's own body accelerations with the
aircraft state frozen (``suspend_integration``) while the servo chain settles onto the
perturbed deflection. The servo (Appendix A: 729/(s²+48s+729), 25 ms delay) is then put
back explicitly in the loop analysis.

Units: SI. States ``x = [V (m/s), α, θ, q, β, φ, p, ψ, r, h (m)]`` (rad, rad/s); inputs
``u = [δa, δe, δr (rad, JSBSim signs), throttle (0..1)]``.

The loop analysis on these models (margins, steps, the report of ``docs/inner_loops.md``) is
:mod:`harness.fcc.loop_analysis`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import jsbsim
import numpy as np

from guidance.units import DEG2RAD, FT_M
from harness.jsbsim import airframe

STATE_NAMES = ("V_m_s", "alpha_rad", "theta_rad", "q_rad_s", "beta_rad", "phi_rad", "p_rad_s",
               "psi_rad", "r_rad_s", "h_m")
INPUT_NAMES = ("aileron_rad", "elevator_rad", "rudder_rad", "throttle_norm")
#: JSBSim's FGLinearization state order and the rows/columns we keep (drop lat, lon).
_JSBSIM_STATES = ("Vt", "Alpha", "Theta", "Q", "Beta", "Phi", "P", "Psi", "R", "Alt")

#: Surface perturbation for the central differences, rad (0.5°: well above the servo's
#: ±0.1° dead zone, small enough for the aerodynamics, which are linear in δ here).
SURFACE_STEP_RAD = 0.5 * DEG2RAD
THROTTLE_STEP = 0.05
#: Frozen-state FCS frames for the servo to settle on a perturbed command (1.5 s, as the
#: trim hand-over uses).
SETTLE_S = 1.5

#: HS-5645MG servo of Appendix A and the effective delay of its JSBSim delay line.
SERVO_NUM = (729.0,)
SERVO_DEN = (1.0, 48.0, 729.0)
SERVO_DELAY_S = 0.025


@dataclass(frozen=True)
class LinearModel:
    """x' = A x + B u about a trim point (SI units; see module docstring).

    Attributes
    ----------
    A : ndarray (10, 10)
    B : ndarray (10, 4)
    trim : harness.jsbsim.airframe.TrimResult
    B_fglin_elevator : ndarray (10,)
        FGLinearization's own elevator column converted per rad (a cross-check).
    """

    A: np.ndarray
    B: np.ndarray
    trim: object
    B_fglin_elevator: np.ndarray

    def index(self, name: str) -> int:
        return STATE_NAMES.index(name)

    def eig(self) -> np.ndarray:
        """Eigenvalues of the rigid-body dynamics without ψ and h (always 0), 1/s."""
        keep = [i for i, n in enumerate(STATE_NAMES) if n not in ("psi_rad", "h_m")]
        return np.linalg.eigvals(self.A[np.ix_(keep, keep)])


def _scale_vectors() -> np.ndarray:
    """Factor from JSBSim's state units to SI, per kept state."""
    return np.array([FT_M, 1, 1, 1, 1, 1, 1, 1, 1, FT_M])


def _state_derivative(fdm) -> np.ndarray:
    """[V', α', θ', q', β', φ', p', ψ', r', h'] from JSBSim's accelerations (SI)."""
    u, v, w = (fdm[f"velocities/{c}-aero-fps"] * FT_M for c in "uvw")
    ud, vd, wd = (fdm[f"accelerations/{c}dot-ft_sec2"] * FT_M for c in "uvw")
    vt = math.sqrt(u * u + v * v + w * w)
    vtd = (u * ud + v * vd + w * wd) / vt
    alphad = (u * wd - w * ud) / (u * u + w * w)
    betad = (vt * vd - v * vtd) / (vt * vt * math.sqrt(1.0 - (v / vt) ** 2))
    return np.array([vtd, alphad, 0.0, fdm["accelerations/qdot-rad_sec2"], betad, 0.0,
                     fdm["accelerations/pdot-rad_sec2"], 0.0,
                     fdm["accelerations/rdot-rad_sec2"], 0.0])


def _surface_column(fdm, trim, which: str) -> np.ndarray:
    """Central difference of the accelerations for one input, state frozen.

    The difference is divided by the change of the surface *position* (the servo's ±0.1°
    dead zone makes it smaller than the change of command) or of the throttle command.
    """
    dt = fdm.get_delta_t()
    n = math.ceil(SETTLE_S / dt)
    out, pos = [], []
    for sign in (1.0, -1.0):
        if which == "throttle":
            fdm[airframe.THROTTLE_CMD] = trim.throttle_norm + sign * THROTTLE_STEP
        else:
            fdm[f"fcs/{which}-cmd-rad"] = getattr(trim, f"{which}_rad") + sign * SURFACE_STEP_RAD
        fdm.set_trim_status(True)      # actuators skip rate limit and fill their delay line
        fdm.suspend_integration()
        try:
            for _ in range(n):
                fdm.run()
        finally:
            fdm.resume_integration()
            fdm.set_trim_status(False)
        out.append(_state_derivative(fdm))
        pos.append(fdm["fcs/throttle-pos-norm"] if which == "throttle"
                   else fdm[f"fcs/{which}-pos-rad"])
    if which == "throttle":
        fdm[airframe.THROTTLE_CMD] = trim.throttle_norm
    else:
        fdm[f"fcs/{which}-cmd-rad"] = getattr(trim, f"{which}_rad")
    return (out[0] - out[1]) / (pos[0] - pos[1])


def linearise(tas_m_s: float = 35.0, alt_msl_m: float = airframe.DEFAULT_ALT_MSL_M,
              dt_s: float = 0.005) -> LinearModel:
    """Trim the YAK-54 in level flight and linearise it (a throw-away JSBSim instance).

    Parameters
    ----------
    tas_m_s : float
        True airspeed, m/s.
    alt_msl_m : float
        Altitude MSL, m.
    dt_s : float
        JSBSim time step of the throw-away instance, s.
    """
    fdm = airframe.new_fdm(dt_s)
    trim = airframe.trim_level(fdm, tas_m_s, alt_msl_m)
    # Input columns first: FGLinearization leaves the instance with dt = 0.
    cols = [_surface_column(fdm, trim, s) for s in ("aileron", "elevator", "rudder", "throttle")]
    lin = jsbsim.FGLinearization(fdm)
    names = list(lin.x_names)
    idx = [names.index(n) for n in _JSBSIM_STATES]
    a_js, b_js = (np.asarray(m) for m in lin.state_space[:2])
    scale = _scale_vectors()
    A = a_js[np.ix_(idx, idx)] * scale[:, None] / scale[None, :]
    # Kinematic rows (θ', φ', ψ', h') are exact in A; the surfaces act on the others.
    B = np.column_stack(cols)
    for i, n in enumerate(STATE_NAMES):
        if n in ("theta_rad", "phi_rad", "psi_rad", "h_m"):
            B[i, :] = 0.0
    u_names = list(lin.u_names)
    de_norm_rad = 25.0 * DEG2RAD   # servo input per unit of elevator-cmd-norm
    b_de = b_js[idx, u_names.index("DeCmd")] * scale / de_norm_rad
    return LinearModel(A=A, B=B, trim=trim, B_fglin_elevator=b_de)


# ---------------------------------------------------------------------------------------
# Frequency-domain loop analysis
# ---------------------------------------------------------------------------------------
