"""The KPI registry: :func:`kpi` registers a function once; :func:`compute_metrics` runs
every registered KPI (see :mod:`harness.kpi`)."""
from __future__ import annotations

import importlib
import inspect
import logging
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .measures import COMPLETED, SETTLE_MIN_S, Undefined, _engaged

_log = logging.getLogger(__name__)

#: Columns read for every KPI when the log has them (engagement and its instant).
ALWAYS_READ = ("t_s", "guidance_engaged", "lat_guidance_t_s")
#: Entry-point group through which an installed package registers its KPI modules.
ENTRY_POINT_GROUP = "yak54_harness.kpis"


# --------------------------------------------------------------------------------------------
# The registry
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class KpiSettings:
    """Settings of the KPIs (the scenario's ``[metrics]`` table).

    Attributes
    ----------
    settle_threshold_m : float
        Band of ``settle_time_10m_s``, m (10 m in the thesis's flights).
    steady_window_s : (start, end) or None
        Steady-state window in run time, s; None is the last third of the engaged run.
    settle_min_s : float
        A settle time needs the run inside its band for at least this long before the end, s
        (:data:`harness.kpi.measures.SETTLE_MIN_S`).
    """

    settle_threshold_m: float = 10.0
    steady_window_s: tuple[float, float] | None = None
    settle_min_s: float = SETTLE_MIN_S


@dataclass(frozen=True)
class RunInfo:
    """What a KPI may know about the run besides its telemetry.

    Attributes
    ----------
    scenario : mapping
        The scenario as run, plain data (``run.json``'s ``scenario``; radians as stored).
    law_params : mapping
        The guidance law's resolved parameters (``run.json``'s ``law_params``; the
        scenario's ``guidance.params`` when the run has none recorded).
    vertical : bool
        Whether the run had vertical guidance (a law on the longitudinal axis, or a finite
        ``s2`` in the log).
    status : str
        How the run ended (``completed``, ``terminated``, ``interrupted``, ``error``...).
    surface : guidance.laws.SlidingSurface or None
        The lateral sliding surface the law declares (``run.json``'s
        ``law.sliding_surface``), None for a law without one: KPIs about a surface read it
        here, never from parameter names.
    vertical_surface : guidance.laws.VerticalSurface or None
        The vertical sliding surface s2 = 0 the law declares (``run.json``'s
        ``law.vertical_sliding_surface``), None for a law without one.
    """

    scenario: Mapping[str, Any] = field(default_factory=dict)
    law_params: Mapping[str, Any] = field(default_factory=dict)
    vertical: bool = False
    status: str = COMPLETED
    surface: Any = None
    vertical_surface: Any = None


@dataclass(frozen=True)
class KpiSpec:
    """A registered KPI (or a family of KPIs computed together).

    Attributes
    ----------
    names : tuple of str
        Keys it writes to ``metrics.json``.
    units, docs : tuple of str
        Unit and one-line description of each name.
    fn : callable
        ``fn(df, run, settings)`` -> float (one name) or mapping of name -> float.
    columns : tuple of str or None
        Telemetry columns it reads (None: all).
    when : callable or None
        ``when(run)``: whether it applies to the run (None: always).
    module : str
        Module that registered it.
    steady : tuple of str
        Names that measure the run's steady state or its end (steady window, settle time,
        final error): NaN for a run that did not complete (a crash has no steady window).
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    docs: tuple[str, ...]
    fn: Callable[[pd.DataFrame, RunInfo, KpiSettings], Any]
    columns: tuple[str, ...] | None
    when: Callable[[RunInfo], bool] | None
    module: str
    steady: tuple[str, ...] = ()

    def compute(self, df: pd.DataFrame, run: RunInfo, settings: KpiSettings) -> dict[str, float]:
        """The KPI's values, one float per name (checked: a missing name is an error)."""
        return self.compute_noted(df, run, settings)[0]

    def compute_noted(self, df: pd.DataFrame, run: RunInfo, settings: KpiSettings
                      ) -> tuple[dict[str, float], dict[str, str]]:
        """(values, reasons): the values as :meth:`compute`, and why each undefined one is
        (a value returned as :func:`harness.kpi.measures.undefined`, or a steady name of a
        run that did not complete)."""
        notes: dict[str, str] = {}
        if run.status != COMPLETED and set(self.steady) == set(self.names):
            why = f"run {run.status}: no steady state"
            return {n: math.nan for n in self.names}, {n: why for n in self.names}
        got = self.fn(df, run, settings)
        if len(self.names) == 1 and not isinstance(got, Mapping):
            got = {self.names[0]: got}
        if not isinstance(got, Mapping) or set(got) != set(self.names):
            raise ValueError(f"KPI {'/'.join(self.names)} ({self.module}): expected values "
                             f"for {list(self.names)}, got {got!r}")
        out = {n: _as_float(got[n], n, self.module) for n in self.names}
        for n in self.names:
            if isinstance(got[n], Undefined):
                notes[n] = got[n].reason
            elif math.isinf(out[n]):       # metrics.json holds it as null, like NaN: say so
                notes[n] = f"the KPI returned {out[n]}"
            elif got[n] is None:           # a null in metrics.json, and no word of why
                notes[n] = ("the KPI returned None, with no reason (a KPI says why with "
                            "harness.kpi.measures.undefined(reason))")
            if n in self.steady and run.status != COMPLETED:
                out[n] = math.nan
                notes[n] = f"run {run.status}: no steady state"
        return out, notes


def _as_float(v: Any, name: str = "?", module: str = "?") -> float:
    """A KPI's value as a float: a real number (Python or numpy), or None for NaN. A bool
    or a string is refused, not converted: True gated as 1.0 and "1.5" as 1.5 passed gates."""
    if v is None:
        return math.nan
    if isinstance(v, (np.floating, np.integer)):
        v = v.item()
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ValueError(f"KPI {name} ({module}): expected a number (or None), got "
                         f"{type(v).__name__} {v!r:.60}")
    return float(v)


_REGISTRY: dict[str, KpiSpec] = {}        # name -> spec (a family under each of its names)
_ORDER: list[KpiSpec] = []                 # registration order = metrics.json order
_LOADED_MODULES: set[str] = set()
_ENTRY_POINTS_LOADED = False


def kpi(name: str | Mapping[str, tuple[str, str]], *, unit: str = "", doc: str = "",
        columns: Sequence[str] | None = None,
        when: Callable[[RunInfo], bool] | None = None,
        steady: bool | Sequence[str] = False):
    """Decorator: register ``fn(df, run, settings)`` as the KPI ``name``.

    Parameters
    ----------
    name : str or mapping
        The KPI's name (a key of ``metrics.json``), or for a family computed together a
        mapping ``{name: (unit, doc)}`` (the function returns a mapping of those names).
    unit, doc : str
        Unit and one-line description (a single KPI; ``doc`` is required).
    columns : sequence of str, optional
        Telemetry columns it reads; None reads all of them.
    when : callable, optional
        ``when(run: RunInfo) -> bool``: the KPI applies to the run (else its names are left
        out of ``metrics.json``).
    steady : bool or sequence of str
        True (every name) or the names that measure the run's steady state or its end:
        they are NaN when the run did not complete (terminated, interrupted, error).

    Registering a name twice raises ValueError, unless it is the same function of the same
    module registered again (a module imported twice).
    """
    if isinstance(name, str):
        outs = {name: (unit, doc)}
    elif isinstance(name, Mapping) and name:
        outs = dict(name)
    else:
        raise ValueError(f"kpi: expected a name or a mapping of name -> (unit, doc), "
                         f"got {name!r}")
    for n, ud in outs.items():
        if not isinstance(n, str) or not n.isidentifier():
            raise ValueError(f"kpi: expected a name of letters, digits and '_', got {n!r}")
        if not (isinstance(ud, tuple) and len(ud) == 2 and ud[1]):
            raise ValueError(f"kpi {n!r}: expected a unit and a one-line description")

    st_names = tuple(outs) if steady is True else () if steady is False else tuple(steady)
    if set(st_names) - set(outs):
        raise ValueError(f"kpi: steady names {sorted(set(st_names) - set(outs))} are not "
                         f"among {list(outs)}")

    def register(fn):
        where = f"kpi {next(iter(outs))!r} ({getattr(fn, '__module__', '?')}." \
                f"{getattr(fn, '__qualname__', '?')})"
        if not callable(fn):
            raise ValueError(f"{where}: expected a function of (df, run, settings), got "
                             f"{type(fn).__name__} {fn!r:.40}")
        try:
            sig = inspect.signature(fn)
        except (TypeError, ValueError):   # a builtin without a signature: called as it comes
            sig = None
        if sig is not None:
            try:
                sig.bind(None, None, None)
            except TypeError:
                raise ValueError(f"{where}: expected a function of (df, run, settings), got "
                                 f"{getattr(fn, '__name__', type(fn).__name__)}{sig}") from None
        spec = KpiSpec(tuple(outs), tuple(u for u, _ in outs.values()),
                       tuple(d for _, d in outs.values()), fn,
                       None if columns is None else tuple(columns), when,
                       getattr(fn, "__module__", "?"), st_names)
        for n in spec.names:
            old = _REGISTRY.get(n)
            if old is not None and not (old.module == spec.module
                                        and old.fn.__qualname__ == fn.__qualname__):
                raise ValueError(f"kpi {n!r}: already registered by {old.module}")
        for n in spec.names:
            old = _REGISTRY.get(n)
            if old is not None and old in _ORDER:
                _ORDER.remove(old)
        for n in spec.names:
            _REGISTRY[n] = spec
        _ORDER.append(spec)
        return fn
    return register


def load_kpi_modules(modules: Sequence[str] = ()) -> None:
    """Import the named modules (their :func:`kpi` decorators register their KPIs) and the
    modules of the :data:`ENTRY_POINT_GROUP` entry points; each only once per process.

    A module that cannot be imported raises ValueError naming it.
    """
    global _ENTRY_POINTS_LOADED
    if not _ENTRY_POINTS_LOADED:
        from importlib.metadata import entry_points
        # marked loaded only once every entry point has loaded: one refused used to leave
        # the rest unloaded, and every later call silent about it
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            where = f"KPI entry point {ep.name} = {ep.value!r} ({ENTRY_POINT_GROUP})"
            before = set(_ORDER)
            try:
                ep.load()
            except (Exception, SystemExit) as exc:   # noqa: BLE001 - named, not swallowed
                raise ValueError(f"{where}: {type(exc).__name__}: {exc}") from None
            _check_new(before, where)
        _ENTRY_POINTS_LOADED = True
    for m in modules:
        if m in _LOADED_MODULES:
            continue
        before = set(_ORDER)
        try:
            importlib.import_module(m)
        except (Exception, SystemExit) as exc:       # noqa: BLE001 - named, not swallowed
            from guidance.laws.registry import import_failure
            raise ValueError(f"KPI module {m!r}: cannot import it: "
                             f"{import_failure(exc, m)}") from None
        _check_new(before, f"KPI module {m!r}", m)
        _LOADED_MODULES.add(m)


def _check_new(before: set, where: str, module: str | None = None) -> None:
    """Hold the KPIs an import registered to the contract (:func:`check_kpi`), before
    anything flies: one that breaks it used to be flown and gated, its fault found only by
    the tests of the project's own KPIs. When one breaks it, every KPI of that import is
    unregistered again and the module forgotten (``sys.modules``), so that the corrected
    module loads afresh in the same notebook instead of Python's cached, refused one."""
    new = [s for s in _ORDER if s not in before]
    for spec in new:
        try:
            check_kpi(spec)
        except Exception as exc:     # the contract's AssertionError, or its `when` raising
            for other in new:
                if other in _ORDER:
                    unregister_kpi(other.names[0])
            if module is not None:
                import sys
                sys.modules.pop(module, None)
            raise ValueError(f"{where}: {exc} (the contract of harness.kpi.check_kpi, "
                             "docs/extending.md 'Your own KPI')") from None


def unregister_kpi(name: str) -> None:
    """Remove the KPI (family) registered under ``name`` (for tests and notebooks)."""
    spec = _REGISTRY.get(name)
    if spec is None:
        raise ValueError(f"kpi {name!r}: not registered")
    for n in spec.names:
        _REGISTRY.pop(n, None)
    _ORDER.remove(spec)
    _LOADED_MODULES.discard(spec.module)


def check_kpi(spec: "KpiSpec | str") -> None:
    """The KPI contract every built-in and user KPI must pass; raises AssertionError.

    ``spec``: the KPI's :class:`KpiSpec` or one of its names (``check_kpi("my_kpi")``).
    On a synthetic 60 s run (every declared column present, vertical, a GPS outage) each
    name gives a float, the same twice and on a copy of the frame (deterministic, the frame
    unchanged); on an empty log and on a run that never engaged, every name is NaN.
    """
    if isinstance(spec, str):
        if spec not in _REGISTRY:
            raise ValueError(f"check_kpi: no KPI named {spec!r} is registered (import its "
                             "module first: harness.kpi.load_kpi_modules([...]))")
        spec = _REGISTRY[spec]
    n = 601
    t = np.arange(n) * 0.1
    cols = {"t_s": t, "guidance_engaged": t >= 1.0, "lat_guidance_t_s": t,
            "ye_m": 100.0 * np.exp(-t / 10.0) * np.cos(t), "chie_rad": -0.3 * np.exp(-t / 10.0),
            "ze_m": 20.0 * np.exp(-t / 5.0), "gammae_rad": 0.05 * np.sin(t),
            "s1": 0.2 * np.exp(-t / 3.0), "s2": 0.1 * np.sin(t), "leg": (t >= 30.0).astype(int),
            "vg_m_s": 35.0 + np.sin(t), "phi_ref_rad": 0.4 * np.sin(t / 4.0),
            "theta_ref_rad": 0.1 * np.cos(t / 4.0)}
    for c in spec.columns or ():
        cols.setdefault(c, np.linspace(-1.0, 1.0, n))
    # the frame compute_metrics gives it: its declared columns and ALWAYS_READ's, no other
    # (a KPI reading ye_m without declaring it passed here, where ye_m was always present)
    df = pd.DataFrame(cols if spec.columns is None else {
        c: cols[c] for c in dict.fromkeys([*ALWAYS_READ, *spec.columns])})
    scenario = {"sensors": {"gps": {"outages_s": [[20.0, 25.0]]}},
                "metrics": {"settle_threshold_m": 10.0, "steady_window_s": None}}
    # runs of several kinds, so that every KPI's `when` selects at least one
    from guidance.laws.surface import SlidingSurface, VerticalSurface
    metas = [{"scenario": scenario, "law_params": lp,
              "law": {"sliding_surface": None if surf is None else surf.to_dict()}}
             for lp, surf in (
                 ({"lam_per_m": 0.0035}, SlidingSurface.linear(0.0035)),
                 ({"lam_per_m": 0.0035, "ye_lim_m": 40.0},
                  SlidingSurface.linear(0.0035, ye_lim_m=40.0, chie_lim_rad=1.4)),
                 ({"c1": 0.7, "c2": 0.002}, SlidingSurface(0.7, 0.002)),
                 ({"l1_m": 150.0}, None))]
    # a vertical law on one straight leg (the Table 7.1 runs)
    metas.append({"scenario": {**scenario, "mission": {"waypoints": [{}, {}]}},
                  "law_params": {"c3": 0.34, "c4": 0.32},
                  "law": {"sliding_surface": None,
                          "vertical_sliding_surface": VerticalSurface(0.34, 0.32).to_dict()}})
    st = KpiSettings()
    who = f"KPI {'/'.join(spec.names)} ({spec.module})"
    ran = 0
    for meta in metas:
        run = run_info(meta, df, True)
        if spec.when is not None and not spec.when(run):
            continue
        ran += 1
        before = df.copy()
        try:
            a = spec.compute(df, run, st)
            b = spec.compute(df.copy(), run, st)
        except Exception as exc:   # the contract's own verdict, with what the KPI raised
            raise AssertionError(f"{who}: raised on the contract's run: "
                                 f"{type(exc).__name__}: {exc}") from exc
        assert df.equals(before), f"{who}: changed the telemetry frame"
        for k in spec.names:
            assert isinstance(a[k], float), f"{who}: {k} is {type(a[k]).__name__}, not a float"
            assert a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])), \
                f"{who}: {k} not deterministic ({a[k]} then {b[k]})"
        for label, frame in (("an empty log", df.iloc[0:0]),
                             ("a run that never engaged", df.assign(guidance_engaged=False))):
            try:
                got = spec.compute(frame, run_info(meta, frame, True), st)
            except Exception as exc:
                raise AssertionError(f"{who}: raised on {label}: {type(exc).__name__}: "
                                     f"{exc}") from exc
            for k in spec.names:
                if k in SETTING_ECHOES:
                    continue
                assert math.isnan(got[k]), f"{who}: {k} = {got[k]} on {label}, expected NaN"
    assert ran, f"{who}: its `when` selects none of the contract's runs"


#: KPI names that echo a setting rather than measure the run (not NaN on an empty run).
SETTING_ECHOES = frozenset({"settle_threshold_m"})


def all_kpis() -> tuple[KpiSpec, ...]:
    """Every registered KPI (family), in registration order (entry points loaded)."""
    load_kpi_modules()
    return tuple(_ORDER)


def names() -> list[str]:
    """Every KPI name that can appear in ``metrics.json``."""
    return [n for s in all_kpis() for n in s.names]


def describe() -> list[tuple[str, str, str]]:
    """(name, unit, description) of every KPI, for documentation and ``--list`` output."""
    return [(n, u, d) for s in all_kpis() for n, u, d in zip(s.names, s.units, s.docs)]


def columns_needed(available: Sequence[str] | None = None) -> list[str] | None:
    """Telemetry columns the registered KPIs read (None: some KPI reads every column).

    With ``available`` (the file's columns), only those are returned.
    """
    need: list[str] = list(ALWAYS_READ)
    for s in all_kpis():
        if s.columns is None:
            return None
        need += [c for c in s.columns if c not in need]
    if available is not None:
        have = set(available)
        need = [c for c in need if c in have]
    return need


def run_info(meta: Mapping[str, Any] | None, df: pd.DataFrame | None = None,
             vertical: bool | None = None, status: str = COMPLETED) -> RunInfo:
    """:class:`RunInfo` from ``run.json`` (``meta``) and, for ``vertical=None``, the log."""
    meta = meta or {}
    sc = meta.get("scenario") or {}
    lp = meta.get("law_params")
    if not isinstance(lp, Mapping):
        lp = (sc.get("guidance") or {}).get("params") or {}
    if vertical is None:
        e = _engaged(df) if df is not None else None
        vertical = (e is not None and "s2" in e.columns
                    and bool(np.isfinite(e["s2"].to_numpy(dtype=float)).any()))
    from guidance.laws.surface import SlidingSurface, VerticalSurface
    law = meta.get("law")
    surface = SlidingSurface.from_dict(law.get("sliding_surface")) if isinstance(law, Mapping) \
        else None
    vsurface = (VerticalSurface.from_dict(law.get("vertical_sliding_surface"))
                if isinstance(law, Mapping) else None)
    return RunInfo(sc, dict(lp), bool(vertical), str(status), surface, vsurface)


#: Key of ``metrics.json`` that says why each undefined KPI is undefined (a string
#: ``"name: reason; ..."``, present only when some KPI has a reason).
NOTES_KEY = "metrics_notes"
_NOTE_START = re.compile(r"; (?=[A-Za-z_][A-Za-z0-9_]*: )")


def join_notes(notes: Mapping[str, str]) -> str:
    """:data:`NOTES_KEY`'s text: ``"name: reason; name: reason"`` (a string, so that a
    sweep's table holds it in one column)."""
    return "; ".join(f"{n}: {r}" for n, r in notes.items())


def split_notes(text: Any) -> dict[str, str]:
    """KPI name -> reason, from :data:`NOTES_KEY`'s text (:func:`join_notes`); {} for
    anything that is not a string (no notes, or NaN in a sweep's table)."""
    if not isinstance(text, str) or not text:
        return {}
    out = {}
    for part in _NOTE_START.split(text):
        name, _, reason = part.partition(": ")
        out[name] = reason
    return out


def compute_metrics(df: pd.DataFrame, *, settle_threshold_m: float = 10.0,
                    steady_window_s: Sequence[float] | None = None,
                    vertical: bool | None = None,
                    meta: Mapping[str, Any] | None = None,
                    status: str = COMPLETED,
                    settle_min_s: float | None = None) -> dict[str, Any]:
    """Every registered KPI of one run.

    Parameters
    ----------
    df : DataFrame
        Telemetry with at least ``t_s``, ``ye_m``, ``phi_ref_rad`` (and the columns each KPI
        declares; a KPI whose column is missing gives NaN).
    settle_threshold_m : float
        Band of ``settle_time_10m_s``, m.
    steady_window_s : [start, end] or None
        Steady-state window in run time, s; None is the last third of the engaged run.
    vertical : bool or None
        Whether the run had vertical guidance (adds the vertical KPIs); None: when ``s2``
        has finite values.
    meta : mapping, optional
        ``run.json`` of the run (the scenario as run, ``law_params``), for the KPIs that
        depend on the scenario.
    status : str
        How the run ended; a run that did not complete (terminated, interrupted, error) has
        no steady window: its steady KPIs (:func:`kpi` ``steady``) are NaN.
    settle_min_s : float, optional
        Least time inside the band before the end for a settle time, s; None: the
        scenario's ``metrics.settle_min_s`` in ``meta``, else
        :data:`harness.kpi.measures.SETTLE_MIN_S`.

    Returns
    -------
    dict
        name -> float, in registration order (see :func:`describe`), and
        :data:`NOTES_KEY` (a string) when some value is undefined for a stated reason.
    """
    if settle_min_s is None:
        sc_metrics = ((meta or {}).get("scenario") or {}).get("metrics") or {}
        settle_min_s = float(sc_metrics.get("settle_min_s", SETTLE_MIN_S))
    st = KpiSettings(float(settle_threshold_m),
                     None if steady_window_s is None else tuple(steady_window_s),
                     float(settle_min_s))
    run = run_info(meta, df, vertical, status)
    out: dict[str, Any] = {}
    notes: dict[str, str] = {}
    for spec in all_kpis():
        if spec.when is not None and not spec.when(run):
            continue
        missing = [] if spec.columns is None else [c for c in spec.columns
                                                    if c not in df.columns]
        if missing:
            out.update({n: math.nan for n in spec.names})
            notes.update({n: f"a column it reads is not in the log ({', '.join(missing)})"
                          for n in spec.names})
            continue
        # a KPI sees the columns it declares (and ALWAYS_READ's) and no others: one reading
        # an undeclared column worked while another KPI happened to declare it, not after
        view = df if spec.columns is None else df[list(dict.fromkeys(
            [c for c in ALWAYS_READ if c in df.columns] + list(spec.columns)))]
        try:
            vals, why = spec.compute_noted(view, run, st)
        except Exception as exc:   # noqa: BLE001 - one KPI's failure costs only its values
            # a KPI that raises, or returns what is not a number, is NaN with the reason in
            # the notes (and a warning), not the end of the run's metrics: every other
            # value is kept, and run.json and metrics.json are finished
            why_text = (f"the KPI ({spec.module}.{getattr(spec.fn, '__qualname__', '?')}) "
                        f"failed: {type(exc).__name__}: {exc}")
            if (isinstance(exc, KeyError) and spec.columns is not None and exc.args
                    and isinstance(exc.args[0], str) and exc.args[0] not in view.columns):
                why_text += (f" (a column it does not declare: add {exc.args[0]!r} to its "
                             f"columns=, which are {list(spec.columns)})")
            _log.warning("KPI %s: %s", "/".join(spec.names), why_text)
            vals, why = {n: math.nan for n in spec.names}, {n: why_text for n in spec.names}
        out.update(vals)
        notes.update(why)
    if notes:
        out[NOTES_KEY] = join_notes(notes)
    return out


def metrics_of_telemetry_file(path: str | Path, **kw) -> dict[str, float]:
    """:func:`compute_metrics` of a ``telemetry.parquet``, reading only the columns needed."""
    import pyarrow.parquet as pq
    have = pq.read_schema(path).names
    df = pd.read_parquet(path, columns=columns_needed(have))
    return compute_metrics(df, **kw)


def is_vertical(run: RunInfo) -> bool:
    """``when`` of the vertical KPIs: the run had vertical guidance."""
    return run.vertical
