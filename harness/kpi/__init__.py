"""KPIs of a run: one registry, every KPI a pure function of the telemetry, registered once.

A KPI (or a family computed together) is a function ``fn(df, run, settings)`` of

* ``df`` -- the telemetry DataFrame (:mod:`harness.sim.runner` columns; only the columns
  the KPI declares are read back from ``telemetry.parquet`` at the end of a run),
* ``run`` -- :class:`RunInfo`: the scenario as run (``run.json``'s ``scenario``), the law's
  resolved parameters and whether the run had vertical guidance,
* ``settings`` -- :class:`KpiSettings` (settle band, steady window),

returning a float (a family: a mapping of each of its names to a float), NaN when there is
nothing to measure (``null`` in ``metrics.json``). It is registered with :func:`kpi`::

    @kpi("settle_time_10m_s", unit="s", doc="...", columns=("t_s", "ye_m"))
    def _settle(df, run, settings): ...

:func:`compute_metrics` (called by the runner at the end of every run) computes every
registered KPI, so each lands in ``metrics.json``, is a gateable metric of sweeps
(:func:`names`) and is what ``thesis-report`` reads. A KPI may say when it applies
(``when``: a predicate on :class:`RunInfo`, e.g. :func:`is_vertical`); where it does not,
its names are left out of ``metrics.json``.

User KPIs live in the user's own module, registered with the same decorator; the module is
imported by :func:`load_kpi_modules` (a sweep file's ``kpi_modules``, ``thesis-report
--kpi-module``) or found through the entry-point group :data:`ENTRY_POINT_GROUP`
(see ``docs/extending.md``).

All built-in KPIs use the errors as guidance saw them (columns ``ye_m``, ``chie_rad``,
``ze_m``, ``s1``, ``s2``), from the instant guidance engaged (first row with
``guidance_engaged`` true; the first row if the column is absent). Times are seconds since
engagement unless the name says otherwise.
"""
from __future__ import annotations

from .measures import (COMPLETED, CONVERGED_BAND_M, REACH_S1, RECOVERY_FRACTION, S1_ACCURACY,
                       SETTLE_MIN_S, STEADY_AFTER_LEG_S, STEADY_FRACTION, engage_time_s,
                       leg_change_times, overshoot_m, reach_point, settle_time_s,
                       steady_window, undefined)
from .registry import (ALWAYS_READ, ENTRY_POINT_GROUP, NOTES_KEY, SETTING_ECHOES, KpiSettings,
                       KpiSpec,
                       RunInfo, all_kpis, check_kpi, columns_needed, compute_metrics, describe,
                       is_vertical, kpi, load_kpi_modules, metrics_of_telemetry_file, names,
                       run_info, unregister_kpi)
from . import run_kpis, programme_kpis  # noqa: E402,F401  (register the built-ins, in order)

__all__ = ["kpi", "KpiSpec", "KpiSettings", "RunInfo", "compute_metrics", "names", "describe",
           "all_kpis", "check_kpi", "unregister_kpi", "load_kpi_modules", "columns_needed", "metrics_of_telemetry_file",
           "run_info", "is_vertical", "engage_time_s", "settle_time_s", "overshoot_m",
           "steady_window", "reach_point", "leg_change_times", "ALWAYS_READ",
           "ENTRY_POINT_GROUP", "CONVERGED_BAND_M", "REACH_S1", "RECOVERY_FRACTION",
           "S1_ACCURACY", "STEADY_AFTER_LEG_S", "STEADY_FRACTION", "SETTLE_MIN_S", "COMPLETED",
           "NOTES_KEY", "undefined"]
