"""Our own value of every known difference with the thesis, pinned with a band (and of the
regression guards, :data:`GUARDS`: quantities with no thesis number that a mutation pass
showed a regression moves).

A target listed as a difference (``reproduced=False``) has a cause in words; most have no
independent value, so on their own they could only fail by moving *towards* the thesis. As
python-control's margin tests pin python-control's own value where MATLAB differs, every such
target also pins *our* value here: seeds 1-5 of its scenario (default sensors, the scenario
as its file says, only ``sim.seed`` changed) are flown and the band below is stored in
``harness/thesis/pins.json`` with the seeds' values and the commit they were flown on.
Leaving the band is a ``FAIL`` in ``thesis-report`` (:func:`harness.thesis.report.compare`)
and in the CI sweep (``max_from_pin`` / ``min_from_pin`` gates of ``scenarios/sweeps/ci.toml``).

Band rule (:func:`band`): the seeds' ``[min, max]`` widened on each side by a margin
``m = max(max - min, floor)``. Five draws of a normal spread have an expected range of
2.33 sigma, so ``[min - range, max + range]`` is about mean +/- 3.5 sigma: another seed lands
outside it with a probability well under 1 %, so leaving it is a change of the code, not of
the seed. The floor (:data:`FLOORS`, by unit) keeps a band open where the seeds happen to
agree (a metric the sensor noise barely moves); it is the resolution the metric has anyway
(:func:`floor_for`).

Regenerate (every pinned number moves when the inner loops, the airframe or a law change)::

    python -m harness.thesis.pins            # flies 5 seeds of each pinned scenario, writes
                                             # harness/thesis/pins.json
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.thesis import targets as tt

#: The file of pins, beside this module.
PINS_FILE = Path(__file__).with_name("pins.json")
#: The command that writes :data:`PINS_FILE` (named by every failure that asks for it).
REGENERATE = "python -m harness.thesis.pins"
#: Seeds flown for each pinned scenario.
PIN_SEEDS = (1, 2, 3, 4, 5)
#: Widening of the seeds' [min, max] on each side, in units of their range.
RANGE_MARGIN = 1.0
#: Relative floor of the margin: 5 % of |mean| (the margin never falls below it).
REL_FLOOR = 0.05
#: Absolute floor of the margin by unit, with its reason.
FLOORS: dict[str, tuple[float, str]] = {
    "m": (2.0, "about the GPS noise (1.7 m 1-sigma): a distance is not resolved below it"),
    "deg": (0.5, "half a degree: the rounding of the thesis's angles and about the AHRS "
                 "noise of a course or roll"),
    "s": (0.5, "two steps of the 4 Hz lateral guidance: an event time is not resolved "
               "below it"),
    "": (0.005, "half the thesis's own 0.01 sliding-variable bound (Fig. 7.11)"),
    # read on the truth, or a fit to the log, with no sensor resolution in them: the 5 %
    # relative floor is their only floor. The Table 7.1 load-factor differences had a 0.5 g
    # fallback here (a unit missing from this table): +-0.5 g around seeds that agree to
    # 0.02-0.05 g, so an n_z loop that overshot 0.5 g more stayed green
    "g": (0.0, "read on the true specific force: no resolution floor"),
    "m/s": (0.0, "read on the true airspeed: no resolution floor"),
    "1/s": (0.0, "a least-squares fit over the log: no resolution floor"),
}
RULE = (f"band = [min - m, max + m] of seeds {PIN_SEEDS[0]}-{PIN_SEEDS[-1]}, "
        f"m = max({RANGE_MARGIN:g} x (max - min), {REL_FLOOR:.0%} of |mean|, unit floor); "
        "about mean +/- 3.5 sigma of the seed spread")


def pinned_targets() -> tuple[tt.Target, ...]:
    """Every known difference with a verdict (``reproduced=False``, ``kind="compare"``)."""
    return tuple(t for t in tt.ALL_TARGETS if not t.reproduced and t.kind == "compare")


@dataclass(frozen=True)
class Guard:
    """A quantity of ours pinned with no thesis number beside it: a regression guard.

    Each was found by a mutation pass, where a regression of one block moved it clearly
    beyond the seeds' spread while every thesis comparison stayed inside its band; the CI
    sweep gates it with ``min_from_pin`` / ``max_from_pin`` like a known difference.

    Attributes
    ----------
    scenario, metric : str
        The scenario file, flown as written, and the KPI.
    unit_text : str
        The KPI's unit (its floor in :data:`FLOORS`).
    why : str
        What a regression of which block does to it (the pass's figures).
    use_abs : bool
        Pin |value|.
    floor : float or None
        The margin's absolute floor when the unit's (:data:`FLOORS`) would hide the guarded
        change: an rms over the steady window, whose seeds agree to a few tenths of a metre,
        under the 2 m floor of a single distance. None: the unit's.
    """

    scenario: str
    metric: str
    unit_text: str
    why: str
    use_abs: bool = False
    floor: float | None = None


#: The regression guards (:class:`Guard`).
GUARDS: tuple[Guard, ...] = (
    Guard("circle_400m_6_35", "max_abs_ay_g", "g",
          "peak side force of the turn entries: 0.064-0.066 g with the yaw channel's turn "
          "feed-forward removed"),
    Guard("3d_nominal", "max_abs_ay_g", "g",
          "peak side force of the 3-D path's turns: 0.050-0.052 g without the turn "
          "feed-forward, 0.036-0.037 g without the path manager's turn anticipation"),
    Guard("3d_nominal", "steady_ye_max_m", "m",
          "|ye| after the first leg (issue 10's 3 m target is not met): 6.41-7.32 m without "
          "the path manager's turn anticipation"),
    Guard("sim_vs_flight_circle", "steady_ye_max_m", "m",
          "the Cy0 circle's standing offset, held by the yaw channel: 80.9-82.2 m without the "
          "turn feed-forward"),
    Guard("3d_disturbance", "s2_reaching_rate_per_s", "1/s",
          "the vertical reaching rate after the GPS return: 0.223-0.229 /s with (7.5)'s k2 x "
          "0.7 (flown by the CI sweep's law_defaults run, the same flight as the scenario's)"),
    Guard("3d_disturbance", "max_abs_tas_err_m_s", "m/s",
          "the airspeed excursion of the GPS-return recovery: 5.24-5.38 m/s with the airspeed "
          "loop's proportional gain halved"),
    Guard("lon_m200m_gp10", "max_abs_tas_err_m_s", "m/s",
          "the airspeed excursion of the Table 7.1 climb with the largest one: 8.47-8.49 m/s "
          "with the airspeed loop's proportional gain halved"),
    # a second mutation pass (26 regressions of the laws, loops, sensors and rates; these
    # five passed every thesis comparison and gate). Seeds 1 / 2 / 3, unchanged -> mutated:
    Guard("circle_400m_6_35", "steady_ye_rms_m", "m",
          "the steady band's rms, which the 8 m target and the 20 m gate are too wide to see: "
          "2.67 / 2.69 / 2.00 -> 3.67 / 3.75 / 2.98 m with (6.35)'s k halved", floor=0.0),
    Guard("circle_400m_park", "steady_ye_rms_m", "m",
          "Park's L1 band's rms (the thesis's ~20 m says nothing of it): 0.64 / 0.55 / 0.45 -> "
          "1.13 / 0.98 / 0.71 m with L1 150 -> 250 m", floor=0.0),
    Guard("piecewise_m500m", "settle_time_10m_s", "s",
          "the piecewise law's reaching time (its targets are course bounds only): 38.5 / "
          "39.2 / 38.5 -> 45.2 / 45.9 / 45.5 s with k_centre and k_outer halved"),
    Guard("sharp_turn_135", "settle_time_10m_s", "s",
          "the settle after the 135 deg turn (gated only on its bank and last-leg band): "
          "105 -> 112 s with c1 0.9 -> 0.6"),
    Guard("sim_vs_flight_straight", "steady_ye_max_m", "m",
          "the Cy0 straight's standing offset, held by the yaw channel's a_y integrator "
          "(its targets are reported, not gated): 10 -> 34 m without the integrator"),
)


def pinned_quantities() -> tuple[tt.Target | Guard, ...]:
    """Everything :data:`PINS_FILE` pins: the known differences, then the regression guards."""
    return pinned_targets() + GUARDS


def floor_for(t: tt.Target | Guard) -> float:
    """Absolute floor of a pin's margin: the guard's own, else :data:`FLOORS` of its unit (a
    unit without one is an error, not a fallback)."""
    if isinstance(t, Guard) and t.floor is not None:
        return t.floor
    if t.unit_text not in FLOORS:
        raise ValueError(f"pins: {t.scenario} {t.metric}: no margin floor for the unit "
                         f"{t.unit_text!r} in harness.thesis.pins.FLOORS")
    return FLOORS[t.unit_text][0]


def compared_value(t: tt.Target | Guard, v: Any) -> float:
    """The value a target's verdict looks at (|v| for a ``use_abs`` target), NaN if none."""
    x = math.nan if v is None else float(v)
    return abs(x) if t.use_abs else x


def band(values: Sequence[float], floor: float) -> tuple[float, float, float]:
    """(low, high, margin) of the pin rule (module docstring) for the seeds' values."""
    lo, hi = min(values), max(values)
    mean = sum(values) / len(values)
    m = max(RANGE_MARGIN * (hi - lo), REL_FLOOR * abs(mean), floor)
    return lo - m, hi + m, m


@dataclass(frozen=True)
class Pin:
    """Our pinned value of one known difference.

    Attributes
    ----------
    scenario, metric : str
    values : mapping of int to float
        The compared value of each seed.
    low, high : float
        The band (inclusive), the metric's unit.
    margin : float
        The widening of [min, max] on each side.
    """

    scenario: str
    metric: str
    values: Mapping[int, float]
    low: float
    high: float
    margin: float

    def holds(self, ours: float) -> bool:
        """Whether ``ours`` (the compared value) is inside the band."""
        return math.isfinite(ours) and self.low <= ours <= self.high

    def text(self) -> str:
        return f"[{_g(self.low)}, {_g(self.high)}]"


def _g(v: float) -> str:
    return f"{v:.3g}" if abs(v) < 1 else f"{v:.1f}" if abs(v) < 1000 else f"{v:.0f}"


def scenario_digest(name: str) -> str:
    """sha256 of a scenario file (a pinned scenario edited since the pins were flown)."""
    from harness.config.scenario import SCENARIO_DIR
    return hashlib.sha256((SCENARIO_DIR / f"{name}.toml").read_bytes()).hexdigest()


def load_pins(path: str | Path = PINS_FILE) -> dict[tuple[str, str], Pin]:
    """The pins of ``pins.json`` by (scenario, metric); {} when there is no file."""
    p = Path(path)
    if not p.is_file():
        return {}
    raw = json.loads(p.read_text())
    return {(d["scenario"], d["metric"]): Pin(d["scenario"], d["metric"],
                                              {int(k): float(v) for k, v in d["values"].items()},
                                              float(d["low"]), float(d["high"]),
                                              float(d["margin"]))
            for d in raw["pins"]}


def pins_document(path: str | Path = PINS_FILE) -> dict[str, Any]:
    """The whole ``pins.json`` (commit, rule, scenario digests, pins)."""
    return json.loads(Path(path).read_text())


def fly_seeds(scenarios: Sequence[str], out_dir: str | Path, workers: int | None = None,
              seeds: Sequence[int] = PIN_SEEDS, progress=None) -> dict[str, dict[int, dict]]:
    """Fly every scenario at every seed; the metrics by scenario then seed."""
    from harness.thesis.programme import ProgrammeRun, run_programme
    runs = [ProgrammeRun(f"{sc}__seed{s}", sc, {"sim.seed": s}) for sc in scenarios
            for s in seeds]
    recs = run_programme(runs, out_dir, workers, plots=False, progress=progress)
    out: dict[str, dict[int, dict]] = {}
    for run, rec in zip(runs, recs):
        if rec["status"] != "completed":
            raise RuntimeError(f"pins: {run.label} ended {rec['status']} ({rec['reason']}); "
                               "a pin needs completed runs")
        out.setdefault(run.scenario, {})[int(run.overrides["sim.seed"])] = rec["metrics"]
    return out


def make_pins(metrics: Mapping[str, Mapping[int, Mapping[str, Any]]]) -> list[dict[str, Any]]:
    """The pins of every pinned quantity from the seeds' metrics (raises on a missing value)."""
    pins = []
    for t in pinned_quantities():
        vals = {s: compared_value(t, m.get(t.metric)) for s, m in metrics[t.scenario].items()}
        bad = [s for s, v in vals.items() if not math.isfinite(v)]
        if bad:
            raise RuntimeError(f"pins: {t.scenario} {t.metric} is undefined for seeds {bad}")
        lo, hi, m = band(list(vals.values()), floor_for(t))
        pins.append({"scenario": t.scenario, "metric": t.metric, "unit": t.unit_text,
                     "values": {str(s): v for s, v in sorted(vals.items())},
                     "mean": sum(vals.values()) / len(vals), "spread": max(vals.values())
                     - min(vals.values()), "low": lo, "high": hi, "margin": m,
                     "floor": floor_for(t)})
    return pins


def write_pins(path: str | Path = PINS_FILE, workers: int | None = None,
               out_dir: str | Path | None = None, progress=None) -> dict[str, Any]:
    """Fly the seeds and write ``pins.json``; returns the document."""
    from harness.sim.logs import code_state, git_commit
    scen = sorted({t.scenario for t in pinned_quantities()})
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="pins-") as tmp:
        metrics = fly_seeds(scen, out_dir or tmp, workers, progress=progress)
    state = code_state()
    doc = {"generated_by": REGENERATE, "commit": git_commit(),
           "code_dirty": bool(state.get("code_dirty", False)),
           "seeds": list(PIN_SEEDS), "rule": RULE,
           "floors": {u: {"value": v, "reason": r} for u, (v, r) in FLOORS.items()},
           "wall_time_s": round(time.perf_counter() - t0, 1),
           "scenario_sha256": {s: scenario_digest(s) for s in scen},
           "pins": make_pins(metrics)}
    Path(path).write_text(json.dumps(doc, indent=1) + "\n")
    return doc


def main(argv: list[str] | None = None) -> int:
    """``python -m harness.thesis.pins``: fly seeds 1-5 of each pinned scenario, write pins."""
    p = argparse.ArgumentParser(prog="python -m harness.thesis.pins", description=(
        "Fly seeds 1-5 of every scenario with a known difference from the thesis and write "
        "our values and their bands to harness/thesis/pins.json."))
    p.add_argument("--out", metavar="FILE", default=str(PINS_FILE),
                   help="pins file (default harness/thesis/pins.json)")
    p.add_argument("--workers", type=int, default=None, metavar="N")
    p.add_argument("--keep-runs", metavar="DIR", default=None,
                   help="keep the seeds' runs in DIR (default: a temporary folder)")
    a = p.parse_args(argv)

    def progress(done, total, rec):
        print(f"[{done:>2}/{total}] {rec['label']:<34} {rec['status']:<10} "
              f"{rec['wall_time_s']:6.1f} s", flush=True)
    doc = write_pins(a.out, a.workers, a.keep_runs, progress)
    for d in doc["pins"]:
        vals = ", ".join(_g(v) for v in d["values"].values())
        print(f"{d['scenario']:<22} {d['metric']:<22} seeds [{vals}] -> "
              f"[{_g(d['low'])}, {_g(d['high'])}] {d['unit']}")
    print(f"pins      {a.out} (commit {doc['commit']}, {doc['wall_time_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
