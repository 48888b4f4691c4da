"""Disturbances and aircraft faults of a scenario, applied through the JSBSim adapter.

What each becomes in JSBSim (the adapter, :mod:`harness.jsbsim.adapter`, writes it):

* Before trim (they are part of the aircraft the trim finds an equilibrium for): ``Cy0``
  (``aero/Cy0``, the side force of section 6.5), aerodynamic uncertainty factors
  (``aero/uncertainty/<C>-factor``), extra mass and its position (a payload point mass,
  ``inertia/pointmass-*``).
* Steady wind: given to the trim as its initial-condition wind and written again after it
  (``atmosphere/wind-*-fps``).
* After trim: JSBSim turbulence (``atmosphere/turb-type`` 3 = MIL-F-8785C Dryden,
  4 = Tustin, with ``turbulence/milspec/severity`` and the 20 ft wind), seeded through
  ``simulation/randomseed``.
* Timed events during the run: one-minus-cosine gusts (``atmosphere/cosine-gust/*``) and
  actuator failures (``fcs/<surface>-actuator/malfunction/fail_{stuck,hardover,zero}``,
  documented with the servo chain in ``aircraft/yak54/Systems/hs5645mg-servos.xml``).

Sensor faults (GPS outages and dropouts, bias steps, the ground-speed error) belong to
:mod:`harness.fcc.sensors` and are configured in the scenario's ``[sensors]`` table.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields

from harness.config.scenario import Scenario
from harness.jsbsim.adapter import CY0_PROPERTY, JSBSimIO, aero_factor_property


@dataclass(frozen=True, slots=True)
class TimedEvent:
    """Something that happens at a base tick: ``action()`` runs before JSBSim steps it."""

    tick: int
    name: str
    action: Callable[[], None]


def apply_aircraft_faults(io: JSBSimIO, sc: Scenario) -> None:
    """Cy0, aerodynamic factors and mass/CG: written before trim.

    Raises
    ------
    ValueError
        If a mass/CG fault is asked for and the aircraft has no payload point mass.
    """
    f = sc.faults
    # the hooks of aircraft/yak54/yak54.xml (the side force, the coefficient factors): an
    # airframe of the user's own may have none, and then flies as long as no fault is asked
    # of it (neutral values: Cy0 0, factors 1); a fault it cannot carry names itself
    hooks = [("faults.cy0", f.cy0, 0.0, CY0_PROPERTY, io.set_side_force_cy0)]
    hooks += [(f"faults.aero_factors.{fld.name}", getattr(f.aero_factors, fld.name), 1.0,
               aero_factor_property(fld.name),
               lambda v, c=fld.name: io.set_aero_factor(c, v)) for fld in fields(f.aero_factors)]
    for where, value, neutral, prop, apply in hooks:
        if io.has(prop):
            apply(value)
        elif value != neutral:
            raise ValueError(f"{sc.source}: field '{where}': expected an aircraft whose model "
                             f"declares {prop} (as aircraft/yak54/yak54.xml does), got "
                             f"{where.split('.')[-1]} = {value:g} on one without it")
    if f.mass_delta_kg != 0.0 or f.cg_shift_x_m != 0.0:
        if not io.has_payload_point_mass():
            raise ValueError(f"{sc.source}: field 'faults.mass_delta_kg': the aircraft has no "
                             "payload point mass, so mass/CG faults cannot be applied")
        io.set_payload(f.mass_delta_kg, f.cg_shift_x_m)


def apply_after_trim(io: JSBSimIO, sc: Scenario) -> None:
    """Steady wind (again: trim resets it to the IC wind) and turbulence."""
    d = sc.disturbances
    io.set_wind_ned(d.wind_n_m_s, d.wind_e_m_s, d.wind_d_m_s)
    t = d.turbulence
    io.set_turbulence(t.model, t.severity, t.wind_at_20ft_m_s)


def timed_events(io: JSBSimIO, sc: Scenario, dt_s: float, stride: int) -> list[TimedEvent]:
    """Gusts and actuator failures as events on the scheduler's grid, sorted by tick.

    An event time is rounded up to the next multiple of ``stride`` ticks (the loop only
    stops between strides), so it happens at most ``stride * dt_s`` late.
    """
    def tick_of(t_s: float) -> int:
        k = int(math.ceil(t_s / dt_s - 1e-9))
        return -(-k // stride) * stride

    ev: list[TimedEvent] = []
    for i, g in enumerate(sc.disturbances.gusts):
        def gust(g=g):
            io.start_cosine_gust(g.rise_s, g.steady_s, g.fall_s, g.magnitude_m_s,
                                 g.north, g.east, g.down)
        ev.append(TimedEvent(tick_of(g.start_s), f"gust {i}", gust))
    for i, a in enumerate(sc.faults.actuators):
        fail = io.actuator_failure(a.surface, a.mode)   # fails now if the model lacks it
        ev.append(TimedEvent(tick_of(a.start_s), f"actuator {i}: {a.surface} {a.mode}", fail))
    ev.sort(key=lambda e: e.tick)
    return ev


def wind_triangle_heading_rad(course_rad: float, tas_m_s: float, wind_n_m_s: float,
                              wind_e_m_s: float) -> float:
    """Heading ψ that makes good the course χ at airspeed V in a horizontal wind, rad.

    From V (cos ψ, sin ψ) = Vg (cos χ, sin χ) − W: the air velocity's component across the
    course must cancel the wind's, V sin(ψ − χ) = −W⊥ with W⊥ = −Wn sin χ + We cos χ.
    """
    w_perp = -wind_n_m_s * math.sin(course_rad) + wind_e_m_s * math.cos(course_rad)
    if abs(w_perp) >= tas_m_s:
        raise ValueError(f"a cross-wind of {abs(w_perp):.4g} m/s cannot be flown at "
                         f"{tas_m_s:.1f} m/s airspeed")
    return course_rad + math.asin(-w_perp / tas_m_s)


__all__ = ["TimedEvent", "apply_aircraft_faults", "apply_after_trim", "timed_events",
           "wind_triangle_heading_rad"]
