"""Short JSBSim runs shared by the harness tests (each a few simulated seconds)."""
from __future__ import annotations

from pathlib import Path

from harness.api import Run, load_run, run_scenario

#: Perfect sensors: no noise, bias, quantisation or latency (physical effects stand out).
IDEAL_SENSORS = {
    "sensors.ahrs.attitude_noise_std_rad": 0.0, "sensors.ahrs.heading_noise_std_rad": 0.0,
    "sensors.ahrs.rate_noise_std_rad_s": 0.0, "sensors.ahrs.velocity_noise_std_m_s": 0.0,
    "sensors.ahrs.latency_s": 0.0,
    "sensors.gps.horizontal_noise_std_m": 0.0, "sensors.gps.vertical_noise_std_m": 0.0,
    "sensors.gps.latency_s": 0.0,
    "sensors.altimeter.noise_std_m": 0.0, "sensors.altimeter.climb_rate_noise_std_m_s": 0.0,
    "sensors.airspeed.noise_std_m_s": 0.0,
}


def fly(tmp: Path, scenario: str = "straight_108m", duration_s: float = 8.0,
        ideal: bool = False, **overrides) -> tuple[Run, object]:
    """Run ``scenario`` for ``duration_s`` with dotted overrides (``a__b`` for ``a.b``)."""
    ov = {k.replace("__", "."): v for k, v in overrides.items()}
    ov.setdefault("sim.duration_s", duration_s)
    if ideal:
        ov = {**IDEAL_SENSORS, **ov}
    # a Ctrl-C landing in the run (the stop tests raise one) returns, as run-scenario's does
    res = run_scenario(scenario, out_dir=tmp, plots=False, overrides=ov, on_ctrl_c="return")
    return load_run(tmp), res
