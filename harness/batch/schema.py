"""Sweep files: the schema (:class:`Sweep`, :class:`Grid`, :class:`Gate`, :class:`RunSpec`)
and the loader.

A sweep file (TOML, documented in ``docs/sweeps.md``) lists scenarios flown as their files
say, parameter grids over any scenario field by dotted path (full-factorial ``grid`` or paired
``zip``), and KPI gates. :func:`load_sweep` validates it with the engine scenarios use
(:mod:`harness.config.engine`): unknown keys and bad values raise :class:`SweepError` (a
:class:`~harness.config.engine.ConfigError`) in the one format
``FILE: field 'X': expected Y, got Z``, and every expanded run is loaded through
:func:`harness.api.prepare_scenario` before anything flies, so a bad override names the sweep
file, the grid and the run.

A grid value may be an inline table: it replaces the whole table at that key, so one ``zip``
grid can switch law and parameters together::

    [[grids]]
    name = "laws"
    scenarios = ["circle_800m_6_35"]
    mode = "zip"
    params."guidance.law" = ["smc_lateral", "park_l1"]
    params."guidance.params" = [{c1 = 0.7, c2 = 0.002, k = 0.21, eps = 0.7}, {l1_m = 150.0}]

Extra keys a grid may sweep besides scenario fields (:data:`DERIVED_KEYS`):
``wind.speed_m_s`` and ``wind.from_deg`` give a steady horizontal wind by speed and the
meteorological direction it blows *from* (deg clockwise from north), turned into
``disturbances.wind_n_m_s = -speed cos(from)`` and ``disturbances.wind_e_m_s = -speed sin(from)``.

``kpi_modules = ["mypkg.mykpis"]`` imports the user's KPI modules (see ``docs/extending.md``),
so that their KPIs can be gated.

A grid with ``mode = "montecarlo"`` is a Monte Carlo block: ``samples`` draws of the fields in
its ``dispersions`` table (:mod:`.dispersions`: uniform, normal, truncnorm, loguniform,
choice; sampler ``random``, ``lhs`` or ``sobol``), each with its own ``sim.seed``, all derived
from the block's ``seed`` (default: the sweep's ``seed``). Its ``params`` arrays are zipped
into *variants* (e.g. two laws), and every variant flies every draw, so that two laws are
compared on the same draws; the table's ``draw`` and ``variant`` columns pair them.
"""
from __future__ import annotations

import copy
import itertools
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.config.engine import ConfigError, Ctx, path_argument, plain, read_toml
from harness.kpi import load_kpi_modules
from harness.kpi import names as kpi_names

from .dispersions import DISTRIBUTIONS, SAMPLERS, Dispersion, draws
from .gates import Gate

from harness import resources

#: Folder of the sweep files shipped with the project (see harness.resources).
SWEEP_DIR = resources.sweep_dir()

#: Statuses a run can end with: the runner's own, plus the sweep's for a run it had to stop.
RUN_STATUSES = ("completed", "terminated", "interrupted", "error", "crashed", "timeout",
                "not run")

#: Sweep-only keys that expand to scenario fields (see the module docstring).
DERIVED_KEYS = ("wind.speed_m_s", "wind.from_deg")

_GRID_MODES = ("grid", "zip", "montecarlo")

#: A sweep's name: it becomes part of a folder name, so no separators and no leading dot.
_SAFE_NAME = re.compile(r"[A-Za-z0-9_\-][A-Za-z0-9_.\-]*")


class SweepError(ConfigError):
    """A sweep file is invalid; the message names the file, the field and what was expected."""


@dataclass(frozen=True)
class Grid:
    """A block of runs: each scenario × each combination of parameter values.

    Attributes
    ----------
    name : str
        Group name of the block's runs (gates select by it).
    scenarios : tuple of str
        Scenario names (or paths) the block flies.
    mode : {"grid", "zip", "montecarlo"}
        ``grid``: full factorial over ``params``; ``zip``: the i-th values of every list
        together (all lists the same length); ``montecarlo``: ``samples`` random draws of
        ``dispersions``, each flown with every variant (``params`` zipped).
    params : tuple of (dotted key, tuple of values)
        Swept fields in file order.
    fixed : tuple of (dotted key, value)
        Overrides applied to every run of the block (the ``set`` table).
    samples, sampler, seed, dispersions, variant_names
        ``montecarlo`` only: draws, sampler (:data:`.dispersions.SAMPLERS`), the seed every
        draw and run seed derives from, the dispersed fields, the variants' names (default:
        the values of the first ``params`` key).
    """

    name: str
    scenarios: tuple[str, ...]
    mode: str = "grid"
    params: tuple[tuple[str, tuple[Any, ...]], ...] = ()
    fixed: tuple[tuple[str, Any], ...] = ()
    samples: int = 0
    sampler: str = "lhs"
    seed: int = 0
    dispersions: tuple[Dispersion, ...] = ()
    variant_names: tuple[str, ...] = ()

    def variants(self) -> list[tuple[str | None, dict[str, Any]]]:
        """``montecarlo``: (name, values) of each variant, the ``params`` arrays zipped; one
        unnamed empty variant when there are none."""
        keys = [k for k, _ in self.params]
        if not keys:
            return [(None, {})]
        rows = [dict(zip(keys, r)) for r in zip(*[v for _, v in self.params])]
        names = self.variant_names or tuple(
            v if isinstance(v, str) else f"{keys[0]}={v!r}" for v in self.params[0][1])
        return list(zip(names, rows))

    def cases(self) -> list[tuple[dict[str, Any], int | None, str | None]]:
        """(swept values, draw index, variant name) of each run, in order. A ``montecarlo``
        block gives draw-major order: draw 0 of every variant, then draw 1, …"""
        if self.mode != "montecarlo":
            return [(c, None, None) for c in self.combinations()]
        values, seeds = draws(self.dispersions, self.samples, self.sampler, self.seed)
        out = []
        for i, (v, sd) in enumerate(zip(values, seeds)):
            for name, var in self.variants():
                seeded = {} if "sim.seed" in dict(self.fixed) or "sim.seed" in v \
                    else {"sim.seed": sd}
                out.append(({**var, **seeded, **v}, i, name))
        return out

    def count(self) -> int:
        """How many runs the block gives (without building them)."""
        lists = [len(v) for _, v in self.params]
        if self.mode == "montecarlo":
            per = len(self.variants())
            n = self.samples * per
        elif not lists:
            n = 1
        elif self.mode == "grid":
            n = math.prod(lists)
        else:
            n = min(lists)
        return n * len(self.scenarios)

    def combinations(self) -> list[dict[str, Any]]:
        """The swept values of each run, in order (one empty dict when nothing is swept)."""
        if self.mode == "montecarlo":
            return [c for c, _, _ in self.cases()]
        keys = [k for k, _ in self.params]
        lists = [v for _, v in self.params]
        if not keys:
            return [{}]
        rows = itertools.product(*lists) if self.mode == "grid" else zip(*lists)
        return [dict(zip(keys, r)) for r in rows]


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: what to fly and where its directory goes."""

    run_id: str
    group: str
    scenario: str
    overrides: Mapping[str, Any]          # as written in the sweep file (derived keys kept)
    scenario_overrides: Mapping[str, Any]  # what the scenario loader gets
    draw: int | None = None               # montecarlo: index of the draw (pairs the variants)
    variant: str | None = None            # montecarlo: name of the variant flown

    def to_json(self) -> dict:
        return {"run_id": self.run_id, "group": self.group, "scenario": self.scenario,
                "overrides": dict(self.overrides),
                "scenario_overrides": dict(self.scenario_overrides),
                "draw": self.draw, "variant": self.variant}


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file.

    Attributes
    ----------
    name, description : str
    scenarios : tuple of str
        Flown once each as their files say (group ``"scenarios"``), with ``defaults``.
    grids : tuple of Grid
    gates : tuple of Gate
    defaults : tuple of (dotted key, value)
        Overrides applied to every run first (a grid's ``set`` and values come after).
    run_timeout_s : float or None
        Wall-clock limit of one run, s; a run over it is stopped and recorded ``timeout``.
    source : str
        The file it came from.
    kpi_modules : tuple of str
        Modules of the user's own KPIs (:func:`harness.kpi.kpi`), imported here and in every
        worker before its runs, so that their KPIs are in each run's metrics and gateable.
    seed : int
        Default seed of the ``montecarlo`` blocks.
    run_grace_s : float
        After ``run_timeout_s`` (or a stop of the sweep) a run gets SIGTERM and this long to
        write its files as ``interrupted`` before it is killed, s.
    report_kpis : tuple of str
        KPIs of ``report.html`` besides the gated ones.
    thesis_targets : bool
        Judge the runs of ``scenarios`` (each scenario file as it is) against every target
        and pinned band of :mod:`harness.thesis.targets` / ``pins.json``, as ``thesis-report``
        does: a FAIL there is a gate failure of the sweep (:mod:`harness.batch.thesis_gate`).
    raw : mapping
        The file's table as parsed (``sweep.json`` keeps it, so ``--resume`` rebuilds this
        sweep even if the file changed since).
    """

    name: str
    description: str = ""
    scenarios: tuple[str, ...] = ()
    grids: tuple[Grid, ...] = ()
    gates: tuple[Gate, ...] = ()
    defaults: tuple[tuple[str, Any], ...] = ()
    run_timeout_s: float | None = None
    source: str = ""
    kpi_modules: tuple[str, ...] = ()
    seed: int = 0
    run_grace_s: float = 10.0
    report_kpis: tuple[str, ...] = ()
    raw: Mapping[str, Any] | None = field(default=None, compare=False, repr=False)
    thesis_targets: bool = False

    def runs(self) -> list[RunSpec]:
        """Every run, in order: the listed scenarios, then each grid's runs."""
        out: list[RunSpec] = []
        blocks = [("scenarios", self.scenarios, [({}, None, None)], ())]
        blocks += [(g.name, g.scenarios, g.cases(), g.fixed) for g in self.grids]
        for group, scenarios, cases, fixed in blocks:
            for sc in scenarios:
                for combo, draw, variant in cases:
                    # a copy per run: the scenario loader must not see another run's tables
                    ov = copy.deepcopy({**dict(self.defaults), **dict(fixed), **combo})
                    rid = f"{len(out):04d}-{group}-{Path(sc).stem}"
                    try:
                        derived = expand_derived(ov)
                    except SweepError as exc:    # the file and the block the run comes from
                        block = "scenarios" if group == "scenarios" else f"grid {group!r}"
                        raise SweepError(f"{self.source or self.name}: {block}, run {rid}: "
                                         f"{exc}") from None
                    out.append(RunSpec(rid, group, sc, ov, derived, draw, variant))
        return out

    @property
    def montecarlo(self) -> bool:
        """Whether any block is a ``montecarlo`` block."""
        return any(g.mode == "montecarlo" for g in self.grids)


def expand_derived(overrides: Mapping[str, Any]) -> dict[str, Any]:
    """Overrides for the scenario loader: the :data:`DERIVED_KEYS` turned into scenario fields.

    ``wind.speed_m_s`` (m/s, ≥ 0) and ``wind.from_deg`` (deg clockwise from north, the
    direction the wind blows from) must come together; they set
    ``disturbances.wind_n_m_s = −speed·cos(from)`` and ``disturbances.wind_e_m_s =
    −speed·sin(from)`` (the air moves away from where it comes from).
    """
    out = {k: v for k, v in overrides.items() if k not in DERIVED_KEYS}
    has = [k in overrides for k in DERIVED_KEYS]
    if any(has):
        if not all(has):
            missing = [k for k, h in zip(DERIVED_KEYS, has) if not h]
            raise SweepError(f"'{missing[0]}': expected it together with "
                             f"{', '.join(DERIVED_KEYS)}")
        for k in ("disturbances.wind_n_m_s", "disturbances.wind_e_m_s"):
            if k in out:
                raise SweepError(f"'{k}': expected either wind.speed_m_s/wind.from_deg or "
                                 f"{k}, not both")
        spd, frm = overrides["wind.speed_m_s"], overrides["wind.from_deg"]
        for k, v in (("wind.speed_m_s", spd), ("wind.from_deg", frm)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise SweepError(f"'{k}': expected a finite number, got {v!r}")
        if spd < 0:
            raise SweepError(f"'wind.speed_m_s': expected a speed >= 0 m/s, got {spd!r}")
        a = math.radians(frm)
        out["disturbances.wind_n_m_s"] = -spd * math.cos(a)
        out["disturbances.wind_e_m_s"] = -spd * math.sin(a)
    return out


# --------------------------------------------------------------------------------------------
# Loader
# --------------------------------------------------------------------------------------------

def _desc(v: Any) -> str:
    return f"{type(v).__name__} {v!r}"


def _keys(tab: Mapping, allowed: Sequence[str], required: Sequence[str], where: str,
          ctx: Ctx) -> None:
    for k in tab:
        if k not in allowed:
            ctx.fail(f"{where}{k}", f"a known key (one of {', '.join(allowed)})",
                     f"unknown key {k!r}")
    for k in required:
        if k not in tab:
            ctx.fail(f"{where}{k}", "a value (this field is required)", "nothing")


def _str(v: Any, where: str, ctx: Ctx, *, nonempty: bool = True) -> str:
    if not isinstance(v, str) or (nonempty and not v.strip()):
        ctx.fail(where, "a non-empty string" if nonempty else "a string", _desc(v))
    return v


def _str_list(v: Any, where: str, ctx: Ctx) -> tuple[str, ...]:
    if not isinstance(v, list):
        ctx.fail(where, "an array of strings", _desc(v))
    return tuple(_str(x, f"{where}.{i}", ctx) for i, x in enumerate(v))


def _number(v: Any, where: str, ctx: Ctx) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        ctx.fail(where, "a finite number", _desc(v))
    return float(v)


def _dotted(k: str, where: str, ctx: Ctx) -> str:
    if not k or any(not p for p in k.split(".")):
        ctx.fail(where, "a dotted scenario field such as initial.ye_m", repr(k))
    return k


def _value(v: Any, where: str, ctx: Ctx) -> Any:
    """A value of a scenario field: number, boolean, string, array, or an inline table that
    replaces the whole table at that key (e.g. ``"guidance.params" = {c1 = 0.9}``)."""
    if isinstance(v, dict):
        for k, x in v.items():
            _value(x, f"{where}.{k}", ctx)
    elif isinstance(v, list):
        for j, x in enumerate(v):
            _value(x, f"{where}.{j}", ctx)
    elif isinstance(v, float) and not math.isfinite(v):
        ctx.fail(where, "a finite number", repr(v))
    return v


def _overrides(tab: Any, where: str, ctx: Ctx) -> tuple[tuple[str, Any], ...]:
    if not isinstance(tab, dict):
        ctx.fail(where, "a table of dotted key = value", _desc(tab))
    return tuple((_dotted(k, f"{where}.{k}", ctx), _value(v, f"{where}.{k}", ctx))
                 for k, v in tab.items())


_MC_KEYS = ("samples", "sampler", "seed", "dispersions", "variant_names")


def _int(v: Any, where: str, ctx: Ctx, lo: int, hi: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        ctx.fail(where, f"an integer in [{lo}, {hi}]", _desc(v))
    return v


def _dispersion(k: str, spec: Any, where: str, ctx: Ctx) -> Dispersion:
    """One ``dispersions`` entry: ``"key" = {dist = "...", <parameters>}``."""
    names = ", ".join(DISTRIBUTIONS)
    if not isinstance(spec, dict):
        ctx.fail(where, f"an inline table {{dist = one of {names}, ...}}", _desc(spec))
    dist = spec.get("dist")
    if dist not in DISTRIBUTIONS:
        ctx.fail(f"{where}.dist", f"one of {names}", _desc(dist))
    req, opt = DISTRIBUTIONS[dist]
    _keys(spec, ("dist", *req, *opt), req, f"{where}.", ctx)
    if dist == "choice":
        vals = spec["values"]
        if not isinstance(vals, list) or not vals:
            ctx.fail(f"{where}.values", "a non-empty array of values", _desc(vals))
        vals = [_value(v, f"{where}.values.{j}", ctx) for j, v in enumerate(vals)]
        params: list[tuple[str, Any]] = [("values", tuple(vals))]
        if "weights" in spec:
            w = spec["weights"]
            if (not isinstance(w, list) or len(w) != len(vals)
                    or any(_number(x, f"{where}.weights.{j}", ctx) < 0
                           for j, x in enumerate(w)) or sum(w) <= 0):
                ctx.fail(f"{where}.weights", f"{len(vals)} weights >= 0, not all 0", _desc(w))
            params.append(("weights", tuple(float(x) for x in w)))
        return Dispersion(k, dist, tuple(params))
    p = {n: _number(spec[n], f"{where}.{n}", ctx) for n in req}
    if "std" in p and p["std"] <= 0:
        ctx.fail(f"{where}.std", "a standard deviation > 0", repr(p["std"]))
    if "low" in p and not p["low"] < p["high"]:
        ctx.fail(f"{where}.high", f"high > low ({p['low']:g})", repr(p["high"]))
    if dist == "loguniform" and p["low"] <= 0:
        ctx.fail(f"{where}.low", "low > 0 (log-uniform)", repr(p["low"]))
    return Dispersion(k, dist, tuple(p.items()))


def _grid(tab: Any, i: int, ctx: Ctx, sweep_seed: int = 0) -> Grid:
    w = f"grids.{i}"
    if not isinstance(tab, dict):
        ctx.fail(w, "a table ([[grids]])", _desc(tab))
    mc = tab.get("mode") == "montecarlo"
    _keys(tab, ("name", "scenarios", "mode", "params", "set") + (_MC_KEYS if mc else ()),
          ("name", "scenarios") + (("samples", "dispersions") if mc else ()), f"{w}.", ctx)
    name = _str(tab["name"], f"{w}.name", ctx)
    if not name.replace("_", "").replace("-", "").isalnum():
        ctx.fail(f"{w}.name", "a name of letters, digits, '_' and '-'", repr(name))
    scen = _str_list(tab["scenarios"], f"{w}.scenarios", ctx)
    if not scen:
        ctx.fail(f"{w}.scenarios", "at least one scenario", "an empty array")
    mode = tab.get("mode", "grid")
    if mode not in _GRID_MODES:
        ctx.fail(f"{w}.mode", f"one of {', '.join(map(repr, _GRID_MODES))}", _desc(mode))
    params_raw = tab.get("params", {})
    if not isinstance(params_raw, dict):
        ctx.fail(f"{w}.params", "a table of dotted key = [values]", _desc(params_raw))
    params = []
    for k, vals in params_raw.items():
        pw = f"{w}.params.{k}"
        _dotted(k, pw, ctx)
        if not isinstance(vals, list) or not vals:
            ctx.fail(pw, "a non-empty array of values", _desc(vals))
        params.append((k, tuple(_value(v, f"{pw}.{j}", ctx) for j, v in enumerate(vals))))
    if mode in ("zip", "montecarlo") and params:
        n = {len(v) for _, v in params}
        if len(n) > 1:
            lens = ", ".join(f"{k}: {len(v)}" for k, v in params)
            ctx.fail(f"{w}.params", f"arrays of one length in mode '{mode}'", f"lengths {lens}")
    fixed = _overrides(tab.get("set", {}), f"{w}.set", ctx)
    clash = sorted(set(dict(fixed)) & {k for k, _ in params})
    if clash:
        ctx.fail(f"{w}.set.{clash[0]}", "a key in either set or params, not both", "both")
    if not mc:
        return Grid(name, scen, mode, tuple(params), fixed)
    samples = _int(tab["samples"], f"{w}.samples", ctx, 1, MAX_RUNS)
    sampler = tab.get("sampler", "lhs")
    if sampler not in SAMPLERS:
        ctx.fail(f"{w}.sampler", f"one of {', '.join(map(repr, SAMPLERS))}", _desc(sampler))
    seed = _int(tab.get("seed", sweep_seed), f"{w}.seed", ctx, 0, 2**63 - 1)
    draws_raw = tab["dispersions"]
    if not isinstance(draws_raw, dict) or not draws_raw:
        ctx.fail(f"{w}.dispersions", "a table of dotted key = {dist = ..., ...}",
                 _desc(draws_raw))
    disps = tuple(_dispersion(_dotted(k, f"{w}.dispersions.{k}", ctx), v,
                              f"{w}.dispersions.{k}", ctx) for k, v in draws_raw.items())
    for k in (d.key for d in disps):
        if k in dict(fixed) or k in dict(params):
            ctx.fail(f"{w}.dispersions.{k}", "a key dispersed, set or in params, not two",
                     "both")
    vnames: tuple[str, ...] = ()
    if "variant_names" in tab:
        vnames = _str_list(tab["variant_names"], f"{w}.variant_names", ctx)
        nv = len(params[0][1]) if params else 0
        if len(vnames) != nv or len(set(vnames)) != len(vnames):
            ctx.fail(f"{w}.variant_names", f"{nv} distinct names (one per variant)",
                     repr(list(vnames)))
    elif params:
        firsts = [v if isinstance(v, str) else repr(v) for v in params[0][1]]
        if len(set(firsts)) != len(firsts):
            ctx.fail(f"{w}.variant_names", "names for the variants (the values of "
                     f"{params[0][0]} repeat)", "nothing")
    return Grid(name, scen, mode, tuple(params), fixed, samples, sampler, seed, disps, vnames)


def _targets_bound(tab: Mapping, w: str, ctx: Ctx, metric: str) -> float:
    """``max_from_target``: reference + tolerance of a :mod:`harness.thesis.targets` target."""
    from harness.thesis.targets import ALL_TARGETS
    sc = _str(tab["max_from_target"], f"{w}.max_from_target", ctx)
    for t in ALL_TARGETS:          # the straight-path targets first, then the programme's
        if t.scenario == sc and t.metric == metric:
            return t.reference() + t.tolerance
    have = sorted({f"{t.scenario}:{t.metric}" for t in ALL_TARGETS})
    ctx.fail(f"{w}.max_from_target", f"a scenario with a target for {metric!r} in "
             f"harness/thesis/targets.py (have {', '.join(have)})", repr(sc))


def _pins_bound(tab: Mapping, key: str, w: str, ctx: Ctx, metric: str) -> float:
    """``max_from_pin`` / ``min_from_pin``: the high / low end of our pinned band of a known
    difference (:mod:`harness.thesis.pins`, ``harness/thesis/pins.json``)."""
    from harness.thesis.pins import REGENERATE, load_pins
    sc = Path(_str(tab[key], f"{w}.{key}", ctx)).stem
    pin = load_pins().get((sc, metric))
    if pin is None:
        have = sorted(f"{s}:{m}" for s, m in load_pins())
        ctx.fail(f"{w}.{key}", f"a scenario with a pin for {metric!r} in "
                 f"harness/thesis/pins.json (have {', '.join(have) or 'none'}; "
                 f"regenerate with {REGENERATE})", repr(sc))
    return pin.high if key == "max_from_pin" else pin.low


def _gate(tab: Any, i: int, ctx: Ctx, metrics_known: set[str] | None) -> Gate:
    w = f"gates.{i}"
    if not isinstance(tab, dict):
        ctx.fail(w, "a table ([[gates]])", _desc(tab))
    _keys(tab, ("name", "metric", "reason", "max", "min", "max_from_target", "allowed",
                "groups", "scenarios", "except_scenarios", "use_abs", "max_from_pin",
                "min_from_pin", "allow_status")
          + _PROB_KEYS, ("name", "metric", "reason"), f"{w}.", ctx)
    name = _str(tab["name"], f"{w}.name", ctx)
    metric = _str(tab["metric"], f"{w}.metric", ctx)
    if metrics_known is not None and metric != "status" and metric not in metrics_known:
        ctx.fail(f"{w}.metric", f"'status' or a metric of harness.kpi "
                 f"({', '.join(sorted(metrics_known))})", repr(metric))
    reason = _str(tab["reason"], f"{w}.reason", ctx)
    use_abs = tab.get("use_abs", False)
    if not isinstance(use_abs, bool):
        ctx.fail(f"{w}.use_abs", "true or false", _desc(use_abs))
    groups = _str_list(tab.get("groups", []), f"{w}.groups", ctx)
    scen = tuple(Path(s).stem for s in _str_list(tab.get("scenarios", []), f"{w}.scenarios",
                                                 ctx))
    exc = tuple(Path(s).stem for s in _str_list(tab.get("except_scenarios", []),
                                                f"{w}.except_scenarios", ctx))
    prob = _probabilistic(tab, w, ctx, metric)
    if metric == "status":
        for k in ("max", "min", "max_from_target", "use_abs", "max_from_pin", "min_from_pin",
                  "allow_status"):
            if k in tab:
                ctx.fail(f"{w}.{k}", "no numeric bound on 'status' (use allowed)", "a bound")
        if "allowed" not in tab:
            ctx.fail(f"{w}.allowed", "the statuses that pass, e.g. [\"completed\"]", "nothing")
        allowed = _str_list(tab["allowed"], f"{w}.allowed", ctx)
        bad = [s for s in allowed if s not in RUN_STATUSES]
        if bad or not allowed:
            ctx.fail(f"{w}.allowed", f"statuses among {', '.join(RUN_STATUSES)}",
                     repr(list(allowed)))
        return Gate(name, metric, reason, allowed=allowed, groups=groups, scenarios=scen,
                    except_scenarios=exc, **prob)
    if "allowed" in tab:
        ctx.fail(f"{w}.allowed", "allowed only with metric = 'status'", "allowed")
    if "max" in tab and "max_from_target" in tab:
        ctx.fail(f"{w}.max", "either max or max_from_target, not both", "both")
    for a, b in (("max", "max_from_pin"), ("max_from_target", "max_from_pin"),
                 ("min", "min_from_pin")):
        if a in tab and b in tab:
            ctx.fail(f"{w}.{b}", f"either {a} or {b}, not both", "both")
    hi = _number(tab["max"], f"{w}.max", ctx) if "max" in tab else None
    if "max_from_target" in tab:
        hi = _targets_bound(tab, w, ctx, metric)
    if "max_from_pin" in tab:
        hi = _pins_bound(tab, "max_from_pin", w, ctx, metric)
    lo = _number(tab["min"], f"{w}.min", ctx) if "min" in tab else None
    if "min_from_pin" in tab:
        lo = _pins_bound(tab, "min_from_pin", w, ctx, metric)
    if hi is None and lo is None:
        ctx.fail(f"{w}.max", "a bound: max, min, max_from_target, max_from_pin or "
                 "min_from_pin", "none")
    # a run that did not complete fails a bounded gate unless its status is allowed here
    extra = _str_list(tab.get("allow_status", []), f"{w}.allow_status", ctx)
    bad = [s for s in extra if s not in RUN_STATUSES]
    if bad:
        ctx.fail(f"{w}.allow_status", f"statuses among {', '.join(RUN_STATUSES)}",
                 repr(list(extra)))
    allow_status = ("completed",) + tuple(s for s in extra if s != "completed")
    if hi is not None and lo is not None and lo > hi:
        ctx.fail(f"{w}.min", f"min <= max ({hi:g})", repr(lo))
    if prob.get("quantile") is not None and hi is not None and lo is not None:
        ctx.fail(f"{w}.min", "one side on a quantile gate: max (an upper bound of the "
                 "quantile) or min (a lower bound)", "both")
    return Gate(name, metric, reason, max=hi, min=lo, groups=groups, scenarios=scen,
                use_abs=use_abs, except_scenarios=exc, allow_status=allow_status, **prob)


_PROB_KEYS = ("probability", "quantile", "confidence", "variants")


def _probabilistic(tab: Mapping, w: str, ctx: Ctx, metric: str) -> dict[str, Any]:
    """``probability`` / ``quantile`` with ``confidence`` (a verdict on all the selected
    runs), and the ``variants`` selector of montecarlo blocks."""
    out: dict[str, Any] = {}
    if "variants" in tab:
        out["variants"] = _str_list(tab["variants"], f"{w}.variants", ctx)
    if "probability" in tab and "quantile" in tab:
        ctx.fail(f"{w}.quantile", "either probability or quantile, not both", "both")
    for k in ("probability", "quantile", "confidence"):
        if k in tab:
            v = _number(tab[k], f"{w}.{k}", ctx)
            if not 0.0 < v < 1.0:
                ctx.fail(f"{w}.{k}", "a number in (0, 1), e.g. 0.95", repr(tab[k]))
            out[k] = v
    has_p = "probability" in out or "quantile" in out
    if has_p and "confidence" not in out:
        ctx.fail(f"{w}.confidence", "the confidence of the bound, e.g. 0.90 (a probability "
                 "or quantile gate is judged on a one-sided confidence bound)", "nothing")
    if "confidence" in out and not has_p:
        ctx.fail(f"{w}.confidence", "confidence only with probability or quantile",
                 "confidence")
    if "quantile" in out and metric == "status":
        ctx.fail(f"{w}.quantile", "a numeric metric (status has no quantile; use "
                 "probability)", "'status'")
    return out


def known_metrics() -> set[str]:
    """Every gateable metric: each KPI of the :mod:`harness.kpi` registry (the user's
    modules already loaded) and the sweep's own ``wall_time_s``."""
    return set(kpi_names()) | {"wall_time_s"}


def sweep_from_dict(raw: Mapping[str, Any], *, file: str = "<dict>",
                    check_runs: bool = True) -> Sweep:
    """Validate a raw table (as parsed from TOML) into a :class:`Sweep`.

    With ``check_runs`` every expanded run is loaded through the scenario loader, so a bad
    scenario name, field or value fails here, before anything flies.
    """
    ctx = Ctx(file, SweepError)
    raw = plain(dict(raw)) if isinstance(raw, Mapping) else raw   # numpy values: Python's
    _keys(raw, ("name", "description", "scenarios", "grids", "gates", "defaults",
                "run_timeout_s", "kpi_modules", "seed", "run_grace_s", "report_kpis",
                "thesis_targets"),
          ("name",), "", ctx)
    kpi_modules = _str_list(raw.get("kpi_modules", []), "kpi_modules", ctx)
    try:
        load_kpi_modules(kpi_modules)      # before the gates: their KPIs become metrics
    except ValueError as exc:
        ctx.fail("kpi_modules", "importable modules (on sys.path / PYTHONPATH) whose KPIs pass "
                 "the KPI contract", str(exc))
    name = _str(raw["name"], "name", ctx)
    if not _SAFE_NAME.fullmatch(name):      # it names runs/sweep-<name>-<time>/: no paths
        ctx.fail("name", "a name of letters, digits, '_', '-' and '.', not starting with "
                 "'.' (it names the folder runs/sweep-<name>-<time>)", repr(name))
    desc = _str(raw.get("description", ""), "description", ctx, nonempty=False)
    seed = _int(raw.get("seed", 0), "seed", ctx, 0, 2**63 - 1)
    scen = _str_list(raw.get("scenarios", []), "scenarios", ctx)
    grids_raw = raw.get("grids", [])
    if not isinstance(grids_raw, list):
        ctx.fail("grids", "an array of tables ([[grids]])", _desc(grids_raw))
    grids = tuple(_grid(g, i, ctx, seed) for i, g in enumerate(grids_raw))
    names = [g.name for g in grids]
    for i, n in enumerate(names):
        if n == "scenarios" or n in names[:i]:
            ctx.fail(f"grids.{i}.name", "a grid name used once (and not 'scenarios')", repr(n))
    gates_raw = raw.get("gates", [])
    if not isinstance(gates_raw, list):
        ctx.fail("gates", "an array of tables ([[gates]])", _desc(gates_raw))
    km = known_metrics()
    gates = tuple(_gate(g, i, ctx, km) for i, g in enumerate(gates_raw))
    gnames = [g.name for g in gates]
    for i, n in enumerate(gnames):
        if n in gnames[:i]:
            ctx.fail(f"gates.{i}.name", "a gate name used once", repr(n))
    all_groups = {"scenarios", *names}
    all_scen = {Path(s).stem for s in scen} | {Path(s).stem for g in grids for s in g.scenarios}
    for i, g in enumerate(gates):
        for j, gr in enumerate(g.groups):
            if gr not in all_groups:
                ctx.fail(f"gates.{i}.groups.{j}", f"a group of this sweep "
                         f"({', '.join(sorted(all_groups))})", repr(gr))
        for key, names_ in (("scenarios", g.scenarios), ("except_scenarios", g.except_scenarios)):
            for j, s in enumerate(names_):
                if s not in all_scen:
                    ctx.fail(f"gates.{i}.{key}.{j}", f"a scenario of this sweep "
                             f"({', '.join(sorted(all_scen))})", repr(s))
    defaults = _overrides(raw.get("defaults", {}), "defaults", ctx)
    timeout = raw.get("run_timeout_s")
    if timeout is not None and (_number(timeout, "run_timeout_s", ctx) <= 0):
        ctx.fail("run_timeout_s", "a wall-clock limit > 0 s", repr(timeout))
    grace = _number(raw.get("run_grace_s", 10.0), "run_grace_s", ctx)
    if grace < 0:
        ctx.fail("run_grace_s", "a grace period >= 0 s", repr(grace))
    report_kpis = _str_list(raw.get("report_kpis", []), "report_kpis", ctx)
    for j, k in enumerate(report_kpis):
        if k not in km:
            ctx.fail(f"report_kpis.{j}", "a metric of harness.kpi", repr(k))
    variants = {v for g in grids for v, _ in g.variants() if g.mode == "montecarlo"}
    for i, g in enumerate(gates):
        for j, v in enumerate(g.variants):
            if v not in variants:
                ctx.fail(f"gates.{i}.variants.{j}", "a variant of a montecarlo block of this "
                         f"sweep ({', '.join(sorted(map(str, variants))) or 'none'})", repr(v))
    thesis = raw.get("thesis_targets", False)
    if not isinstance(thesis, bool):
        ctx.fail("thesis_targets", "true or false", _desc(thesis))
    if thesis and defaults:
        # the targets are of each scenario file as it is (thesis-report's runs); defaults
        # apply to the scenarios' runs too, and the report's verdicts would judge other flights
        ctx.fail("thesis_targets", "no [defaults] beside thesis_targets = true (the thesis's "
                 "targets judge the scenario files as they are; put the overrides in a grid)",
                 f"defaults {', '.join(k for k, _ in defaults)}")
    sw = Sweep(name, desc, scen, grids, gates, defaults,
               None if timeout is None else float(timeout), file, kpi_modules, seed, grace,
               report_kpis, raw=dict(raw), thesis_targets=thesis)
    total = len(scen) + sum(g.count() for g in grids)
    if total > MAX_RUNS:     # 200 x 200 x 200 was built and checked in silence for hours
        big = max(range(len(grids)), key=lambda i: grids[i].count())
        ctx.fail(f"grids.{big}", f"a sweep of at most {MAX_RUNS:,} runs (split it, or sample "
                 "it: mode = \"montecarlo\")", f"{total:,} runs ({grids[big].count():,} in "
                 f"grid {grids[big].name!r})")
    runs = sw.runs()
    if not runs:
        ctx.fail("scenarios", "at least one run (scenarios or grids)", "none")
    if check_runs:
        _check_runs(sw, runs)
    return sw


#: Most runs a sweep file may give (the largest Monte Carlo sample count): every run is
#: built and checked before anything flies, about 0.6 ms each.
MAX_RUNS = 1_000_000


def _check_runs(sw: Sweep, runs: Sequence[RunSpec]) -> None:
    """Load every run's scenario with its overrides; fail naming the sweep file and the run."""
    from harness.api import prepare_scenario
    where = {"scenarios": "scenarios"}
    where.update({g.name: f"grids.{i} ({g.name})" for i, g in enumerate(sw.grids)})
    # about 0.6 ms a run: a large sweep is checked for minutes before it flies, which a
    # terminal is told (every CHECK_PROGRESS_S) instead of waiting in silence
    shown = _CheckProgress(len(runs))
    for i, r in enumerate(runs):
        shown(i)
        try:
            prepare_scenario(r.scenario, overrides=expand_derived(r.overrides))
        except ValueError as exc:
            ov = ", ".join(f"{k}={v!r}" for k, v in r.overrides.items()) or "no overrides"
            shown.close()
            raise SweepError(f"{sw.source}: field '{where[r.group]}': run {r.run_id} "
                             f"({r.scenario}; {ov}): {exc}") from None
    shown.close()


#: How often the check of a sweep's runs says how far it is, on a terminal, s.
CHECK_PROGRESS_S = 2.0


class _CheckProgress:
    """"checking the sweep's runs before any flies: i of N" on a terminal's stderr, redrawn
    every :data:`CHECK_PROGRESS_S` once the check has taken that long (nothing otherwise)."""

    def __init__(self, n: int) -> None:
        from harness.log import ProgressLine
        self.n, self.line = n, ProgressLine(after_s=CHECK_PROGRESS_S)
        self.next = self.line.t0 + CHECK_PROGRESS_S

    def __call__(self, i: int) -> None:
        if (i & 255) == 0 and self.line.on and self.line.clock() >= self.next:
            self.next = self.line.clock() + CHECK_PROGRESS_S
            self.line.draw(f"checking the sweep's runs before any flies: {i:,} of {self.n:,}")

    def close(self) -> None:
        self.line.close(f"checking the sweep's runs before any flies: {self.n:,} of "
                        f"{self.n:,}, done")


def resolve_sweep_path(name_or_path: str | Path) -> Path:
    """An existing file, or a name in ``scenarios/sweeps/`` (``.toml`` optional)."""
    p = path_argument("sweep", name_or_path,
                      what=f"a name in {SWEEP_DIR} or a path to a .toml file")
    if p.is_file():
        return p
    cand = SWEEP_DIR / (p.name if p.suffix == ".toml" else f"{p.name}.toml")
    if cand.is_file():
        return cand
    raise SweepError(f"{name_or_path}: no such sweep file (looked for {p} and {cand})")


def load_sweep(name_or_path: str | Path, *, check_runs: bool = True) -> Sweep:
    """Load and validate a sweep file (see :func:`sweep_from_dict`)."""
    path = resolve_sweep_path(name_or_path)
    raw = read_toml(path, SweepError)
    return sweep_from_dict(raw, file=str(path), check_runs=check_runs)
