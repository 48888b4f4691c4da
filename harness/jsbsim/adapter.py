"""The one adapter between the harness and JSBSim's property tree.

Every read and write of a JSBSim property outside :mod:`harness.jsbsim.airframe` goes through here.
Properties are looked up once and kept as cached property nodes
(``fdm.get_property_manager().get_node(name)``), which the hot loop reads far faster than
``fdm[name]``; values are converted to SI on the way out and from SI on the way in. Past this
module nothing speaks feet, slugs, knots or property strings.
"""
from __future__ import annotations

import math

import jsbsim

from guidance.geodesy import enu_basis, geodetic_to_ecef
from guidance.units import DEG2RAD, FT_M, G0_M_S2, IN_M, LB_KG, PSF_PA, SLUG_FT3_KG_M3
from harness.messages import SurfaceCommand, Truth


#: Point mass that carries a mass/CG fault (index 0 of the aircraft's <pointmass> list).
POINTMASS_WEIGHT = "inertia/pointmass-weight-lbs"
POINTMASS_X = "inertia/pointmass-location-X-inches"
#: Failure mode -> the servo actuator's JSBSim malfunction property (hs5645mg-servos.xml).
ACTUATOR_FAILURE_MODES = {"stuck": "fail_stuck", "hardover": "fail_hardover", "zero": "fail_zero"}

#: Command a hard-over failure holds (its sign is what matters: the actuator goes to its stop).
HARDOVER_PIN_RAD = 25.0 * DEG2RAD

#: Surface command / position properties the aircraft model exposes (aircraft/yak54/README.md).
SURFACES = ("aileron", "elevator", "rudder")
#: The kinds of flight-control property per surface (harness.jsbsim.airframe.fcs_properties).
FCS_KINDS = ("cmd-rad", "servo-cmd-rad", "servo-filter-rad", "pos-rad")
#: The throttle command, normalised 0..1.
THROTTLE_CMD = "fcs/throttle-cmd-norm"


def fcs_property(surface: str, kind: str) -> str:
    """``fcs/<surface>-<kind>``: the one spelling of a surface's flight-control property
    (``kind`` one of :data:`FCS_KINDS`)."""
    return f"fcs/{surface}-{kind}"

#: The YAK-54 model's fault hooks (aircraft/yak54/yak54.xml): the side force at zero
#: sideslip, and one multiplier per aerodynamic coefficient. An airframe of one's own may
#: have none (harness.sim.disturbances.apply_aircraft_faults).
CY0_PROPERTY = "aero/Cy0"


def aero_factor_property(coefficient: str) -> str:
    """The model's multiplier on one coefficient (CL, CD, CY, Cl, Cm, Cn)."""
    return f"aero/uncertainty/{coefficient}-factor"


class JSBSimIO:
    """Cached-node access to one ``FGFDMExec``, in SI.

    Parameters
    ----------
    fdm : jsbsim.FGFDMExec
        A loaded model.
    origin_lat_deg, origin_lon_deg, origin_alt_msl_m : float
        Origin of the local north/east frame in which :class:`Truth` reports position.
    """

    def __init__(self, fdm: jsbsim.FGFDMExec, origin_lat_deg: float, origin_lon_deg: float,
                 origin_alt_msl_m: float = 0.0):
        self.fdm = fdm
        self.origin = (origin_lat_deg, origin_lon_deg, origin_alt_msl_m)
        # tangent frame at the origin, computed once (exact WGS-84 ENU, as guidance.geodesy)
        self._o_ecef = geodetic_to_ecef(*self.origin)
        self._o_east, self._o_north, _ = enu_basis(origin_lat_deg, origin_lon_deg)
        self._pm = fdm.get_property_manager()
        self._nodes: dict[str, object] = {}
        n = self.node
        # reads used by truth(): bound getters, in Truth's field order
        self._lat = n("position/lat-geod-deg").get_double_value
        self._lon = n("position/long-gc-deg").get_double_value
        self._h = n("position/h-sl-ft").get_double_value
        self._agl = n("position/h-agl-ft").get_double_value
        self._phi = n("attitude/phi-rad").get_double_value
        self._theta = n("attitude/theta-rad").get_double_value
        self._psi = n("attitude/psi-rad").get_double_value
        self._p = n("velocities/p-rad_sec").get_double_value
        self._q = n("velocities/q-rad_sec").get_double_value
        self._r = n("velocities/r-rad_sec").get_double_value
        self._vn = n("velocities/v-north-fps").get_double_value
        self._ve = n("velocities/v-east-fps").get_double_value
        self._vd = n("velocities/v-down-fps").get_double_value
        self._vt = n("velocities/vtrue-fps").get_double_value
        self._alpha = n("aero/alpha-rad").get_double_value
        self._beta = n("aero/beta-rad").get_double_value
        self._wn = n("atmosphere/total-wind-north-fps").get_double_value
        self._we = n("atmosphere/total-wind-east-fps").get_double_value
        self._wd = n("atmosphere/total-wind-down-fps").get_double_value
        self._rho = n("atmosphere/rho-slugs_ft3").get_double_value
        self._qbar = n("aero/qbar-psf").get_double_value
        self._nz = n("accelerations/Nz").get_double_value
        self._nx = n("accelerations/Nx").get_double_value   # body specific force / g0
        self._ny = n("accelerations/Ny").get_double_value
        self._t = n("simulation/sim-time-sec").get_double_value
        # writes at the inner-loop rate
        self._cmd_set = tuple(n(fcs_property(s, "cmd-rad")).set_double_value for s in SURFACES)
        self._thr_set = n(THROTTLE_CMD).set_double_value
        self._pos_get = tuple(n(fcs_property(s, "pos-rad")).get_double_value for s in SURFACES)
        self._thr_get = n(THROTTLE_CMD).get_double_value
        self._pinned: dict[int, float] = {}   # surface index -> command held by a hard-over

    # ---------------------------------------------------------------- generic access
    def node(self, name: str):
        """The cached property node ``name`` (created if JSBSim allows; ValueError if not)."""
        nd = self._nodes.get(name)
        if nd is None:
            nd = self._pm.get_node(name, False)
            if nd is None:
                raise ValueError(f"JSBSim property {name!r} does not exist on this model")
            self._nodes[name] = nd
        return nd

    def has(self, name: str) -> bool:
        """Whether the model has property ``name``."""
        return self._pm.hasNode(name)

    def get(self, name: str) -> float:
        """Raw value of a property, in JSBSim's own units (for the adapter's helpers)."""
        return self.node(name).get_double_value()

    def set(self, name: str, value: float) -> None:
        """Set a property, in JSBSim's own units."""
        self.node(name).set_double_value(float(value))

    # ---------------------------------------------------------------- state
    def sim_time_s(self) -> float:
        """JSBSim's own clock, s (for checks only: the scheduler counts ticks)."""
        return self._t()

    def truth(self, t_s: float) -> Truth:
        """The true state now, SI (see :class:`harness.messages.Truth`)."""
        lat, lon, h_ft = self._lat(), self._lon(), self._h()
        alt = h_ft * FT_M
        x, y, z = geodetic_to_ecef(lat, lon, alt)
        x0, y0, z0 = self._o_ecef
        dx, dy, dz = x - x0, y - y0, z - z0
        ue, un = self._o_east, self._o_north
        e = dx * ue[0] + dy * ue[1] + dz * ue[2]
        nrt = dx * un[0] + dy * un[1] + dz * un[2]
        vn, ve, vd = self._vn() * FT_M, self._ve() * FT_M, self._vd() * FT_M
        vg = math.hypot(vn, ve)
        # positional, in Truth's field order (cheaper than keywords at 50-100 Hz)
        return Truth(
            t_s, lat, lon, alt, nrt, e,
            self._phi(), self._theta(), self._psi(),
            self._p(), self._q(), self._r(),
            vn, ve, vd, self._vt() * FT_M,
            self._alpha(), self._beta(),
            self._wn() * FT_M, self._we() * FT_M, self._wd() * FT_M,
            vg, math.atan2(ve, vn), math.atan2(-vd, vg),
            -vd, self._rho() * SLUG_FT3_KG_M3,
            self._qbar() * PSF_PA, self._nz(),
            *self.specific_force_body_m_s2())

    def position(self) -> tuple[float, float, float]:
        """The true position now: geodetic latitude and longitude, deg, and altitude MSL, m
        (the ``lat_deg``, ``lon_deg``, ``alt_msl_m`` of :meth:`truth`, without the rest)."""
        return self._lat(), self._lon(), self._h() * FT_M

    def specific_force_body_m_s2(self) -> tuple[float, float, float]:
        """Body-axis specific force at the CG, m/s² (x forward, y right, z down): JSBSim's
        ``accelerations/N{x,y,z}`` (total non-gravitational force over weight, Nz along −z)
        times g0. Checked: Nx, Ny = ``forces/fb{x,y}-total-lbs`` / weight, Nz = −fbz / weight."""
        return self._nx() * G0_M_S2, self._ny() * G0_M_S2, -self._nz() * G0_M_S2

    def ahrs_truth(self) -> tuple[float, float, float, float, float, float, float, float, float]:
        """What the AHRS measures, now: the fields of :meth:`truth` it reads, nothing else.

        Returns
        -------
        tuple of 9 float
            φ, θ, ψ (rad), p, q, r (rad/s, body) and v_N, v_E, v_D (m/s, NED), each equal
            to the same field of :meth:`truth` at this instant.
        """
        return (self._phi(), self._theta(), self._psi(), self._p(), self._q(), self._r(),
                self._vn() * FT_M, self._ve() * FT_M, self._vd() * FT_M)

    def imu_truth(self) -> tuple[float, float, float, float, float, float, float, float, float,
                                 float, float, float]:
        """What the AHRS and the IMU accelerometer measure, now, and nothing else.

        Returns
        -------
        tuple of 12 float
            The nine values of :meth:`ahrs_truth`, then the body specific force a_x, a_y,
            a_z (m/s², x forward, y right, z down) of :meth:`specific_force_body_m_s2`; each
            equal to the same field of :meth:`truth` at this instant.
        """
        return (self._phi(), self._theta(), self._psi(), self._p(), self._q(), self._r(),
                self._vn() * FT_M, self._ve() * FT_M, self._vd() * FT_M,
                self._nx() * G0_M_S2, self._ny() * G0_M_S2, -self._nz() * G0_M_S2)

    def state_finite(self) -> bool:
        """Whether position, attitude, rates, airspeed, α and β are all finite now.

        The same sum, term for term, as ``Runner._state_finite`` on :meth:`truth` (a sum is
        finite only if every term is), without building a :class:`Truth`.
        """
        return math.isfinite(self._lat() + self._lon() + self._h() * FT_M + self._phi()
                             + self._theta() + self._psi() + self._p() + self._q()
                             + self._r() + self._vt() * FT_M + self._alpha() + self._beta())

    def alt_agl_m(self) -> float:
        """Height above the terrain, m."""
        return self._agl() * FT_M

    # ---------------------------------------------------------------- commands
    def write_surfaces(self, cmd: SurfaceCommand) -> None:
        """Write servo commands (rad of surface, normalised throttle)."""
        a, e, r = self._cmd_set
        a(cmd.aileron_rad)
        e(cmd.elevator_rad)
        r(cmd.rudder_rad)
        self._thr_set(cmd.throttle_norm)
        if self._pinned:          # a hard-over failure holds its side (actuator_failure)
            for i, v in self._pinned.items():
                self._cmd_set[i](v)

    def surfaces(self) -> tuple[float, float, float]:
        """Surface positions read back (aileron, elevator, rudder), rad."""
        a, e, r = self._pos_get
        return a(), e(), r()

    def throttle_cmd(self) -> float:
        """Throttle command in JSBSim, 0..1."""
        return self._thr_get()

    # ---------------------------------------------------------------- environment
    def set_wind_ned(self, n_m_s: float, e_m_s: float, d_m_s: float) -> None:
        """Steady wind, m/s, NED (the velocity of the air)."""
        self.set("atmosphere/wind-north-fps", n_m_s / FT_M)
        self.set("atmosphere/wind-east-fps", e_m_s / FT_M)
        self.set("atmosphere/wind-down-fps", d_m_s / FT_M)

    def set_terrain_elevation(self, alt_msl_m: float) -> None:
        """Terrain elevation under the aircraft, m MSL."""
        self.set("position/terrain-elevation-asl-ft", alt_msl_m / FT_M)

    def set_turbulence(self, model: str, severity: int, wind_at_20ft_m_s: float) -> None:
        """JSBSim turbulence: ``none``, ``milspec`` (Dryden, turb-type 3) or ``tustin`` (4)."""
        kind = {"none": 0, "milspec": 3, "tustin": 4}[model]
        self.set("atmosphere/turb-type", kind)
        if kind:
            self.set("atmosphere/turbulence/milspec/severity", severity)
            self.set("atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps",
                     wind_at_20ft_m_s / FT_M)

    def start_cosine_gust(self, rise_s: float, steady_s: float, fall_s: float,
                          magnitude_m_s: float, north: float, east: float, down: float) -> None:
        """Start a one-minus-cosine gust now, direction in the local NED frame."""
        self.set("atmosphere/cosine-gust/startup-duration-sec", rise_s)
        self.set("atmosphere/cosine-gust/steady-duration-sec", steady_s)
        self.set("atmosphere/cosine-gust/end-duration-sec", fall_s)
        self.set("atmosphere/cosine-gust/magnitude-ft_sec", magnitude_m_s / FT_M)
        self.set("atmosphere/cosine-gust/frame", 3)   # FGWinds::gfLocal, NED
        self.set("atmosphere/cosine-gust/X-velocity-ft_sec", north)
        self.set("atmosphere/cosine-gust/Y-velocity-ft_sec", east)
        self.set("atmosphere/cosine-gust/Z-velocity-ft_sec", down)
        self.set("atmosphere/cosine-gust/start", 1)

    def set_random_seed(self, seed: int) -> None:
        """JSBSim's random seeds (simulation and atmosphere), non-negative int < 2**31."""
        self.set("simulation/randomseed", seed)
        if self.has("atmosphere/randomseed"):
            self.set("atmosphere/randomseed", seed)

    def set_initial_terrain_elevation(self, alt_msl_m: float) -> None:
        """Terrain elevation of the initial conditions (before trim), m MSL."""
        self.set("ic/terrain-elevation-ft", alt_msl_m / FT_M)

    # ---------------------------------------------------------------- model errors and faults
    def set_side_force_cy0(self, cy0: float) -> None:
        """Side-force coefficient at zero sideslip (``aero/Cy0``; section 6.5's −0.013)."""
        self.set(CY0_PROPERTY, cy0)

    def set_aero_factor(self, coefficient: str, factor: float) -> None:
        """Multiplicative uncertainty on one aerodynamic coefficient (CL, CD, CY, Cl, Cm, Cn)."""
        self.set(aero_factor_property(coefficient), factor)

    def has_payload_point_mass(self) -> bool:
        """Whether the model has the payload point mass that carries mass/CG faults."""
        return self.has(POINTMASS_WEIGHT)

    def set_payload(self, mass_kg: float, x_aft_of_cg_m: float) -> None:
        """Payload point mass: ``mass_kg`` at ``x_aft_of_cg_m`` aft (+) of the current CG."""
        cg_x_in = self.get("inertia/cg-x-in")
        self.set(POINTMASS_WEIGHT, mass_kg / LB_KG)
        self.set(POINTMASS_X, cg_x_in + x_aft_of_cg_m / IN_M)

    def actuator_failure(self, surface: str, mode: str):
        """A callable that fails the ``surface`` servo in ``mode`` (stuck, hardover, zero).

        The property is looked up now, so a model without it fails at set-up, not mid-run.

        ``hardover``: JSBSim's ``fail_hardover`` drives the actuator to the stop on the side of
        its *current* input, every frame, so a command that changes sign flips the surface
        from stop to stop. A real hard-over stays on the side it failed to; so at the failure
        the adapter also pins that surface's command to the side the surface was deflected to
        (+ when exactly centred), and :meth:`write_surfaces` keeps it there.
        """
        prop = f"fcs/{surface}-actuator/malfunction/{ACTUATOR_FAILURE_MODES[mode]}"
        node = self.node(prop)
        if mode != "hardover":
            return lambda: node.set_double_value(1.0)
        index = SURFACES.index(surface)
        position = self._pos_get[index]

        def hardover() -> None:
            side = -1.0 if position() < 0.0 else 1.0
            self._pinned[index] = side * HARDOVER_PIN_RAD
            self._cmd_set[index](self._pinned[index])
            node.set_double_value(1.0)
        return hardover

    # ---------------------------------------------------------------- mass
    def mass_kg(self) -> float:
        """Total mass, kg."""
        return self.get("inertia/weight-lbs") * LB_KG

    def cg_x_m(self) -> float:
        """CG x position in the structural frame, m (JSBSim: inches, aft positive)."""
        return self.get("inertia/cg-x-in") * IN_M
