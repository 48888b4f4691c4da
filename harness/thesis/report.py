"""``thesis-report``: fly the thesis's flight-test programme and compare it with the thesis.

    thesis-report [--out DIR] [--workers N] [--only NAME ...] [--publish DIR]

Every scenario in ``scenarios/`` (chapters 4, 6 and 7) is flown, plus the variants the
comparison needs (:data:`VARIANTS`: ``sim_vs_flight_straight`` again with Cy0 = 0), each in
its own worker process (an ``FGFDMExec`` cannot be pickled, so each process builds its own).
For each run the numbers the thesis states (:mod:`harness.thesis.targets`, the one place that
holds them and their tolerances) are put beside ours with the tolerance, the verdict and the
known cause of a difference, and the run's figures are linked. ``DIR`` receives
``report.md``, ``report.html``, ``summary.json``, ``figures/`` (a small copy of each run's
figure set) and ``runs/<label>/`` (each run's directory). ``--publish`` copies the report and
its figures (not the telemetry) to another folder, e.g. ``docs/thesis-report``.

Metrics that ``metrics.json`` does not carry are computed here from the telemetry by
:func:`programme_metrics` (reach points of the chapter-4 runs, the circles' standing offset,
the 3-D runs' manoeuvre, steady and recovery figures).
"""
from __future__ import annotations

import argparse
import html
import json
import math
import multiprocessing as mp
import os
import shutil
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from harness.thesis import targets as tt
from harness.config.scenario import list_scenarios
from guidance.units import RAD2DEG

#: Extra runs the comparison needs: (label, scenario, overrides, why).
VARIANTS: tuple[tuple[str, str, dict, str], ...] = (
    ("sim_vs_flight_straight_cy0_0", "sim_vs_flight_straight", {"faults.cy0": 0.0},
     "section 6.5 without its Cy0 = -0.013, to show what the coefficient changes"),
)
#: Figures of each run copied into the report (the thesis's figure set for that scenario).
REPORT_FIGURES = ("ground_track.png", "errors.png", "phase_portrait.png", "roll.png",
                  "vertical.png")
#: Figures kept per run when the report is published (keeps the committed set small).
PUBLISH_FIGURES = ("ground_track.png", "errors.png", "vertical.png")
#: Band of the ``converged`` outcome: |ye| at the end of the run below this, m (the 10 m band
#: of the thesis's straight-path flights, section 6.4.1).
CONVERGED_BAND_M = 10.0


@dataclass(frozen=True)
class ProgrammeRun:
    """One run of the programme: a label (unique), its scenario and overrides."""

    label: str
    scenario: str
    overrides: Mapping[str, Any] = field(default_factory=dict)
    note: str = ""


def programme(only: Sequence[str] | None = None) -> list[ProgrammeRun]:
    """Every scenario file, then the variants; ``only`` keeps the labels (or scenarios) named."""
    runs = [ProgrammeRun(name, name, {}, desc) for name, desc in list_scenarios()]
    runs += [ProgrammeRun(lbl, sc, dict(ov), why) for lbl, sc, ov, why in VARIANTS]
    if only:
        want = set(only)
        unknown = want - {r.label for r in runs} - {r.scenario for r in runs}
        if unknown:
            raise ValueError(f"thesis-report --only: no run named {sorted(unknown)}; "
                             f"expected some of {[r.label for r in runs]}")
        runs = [r for r in runs if r.label in want or r.scenario in want]
    return runs


# --------------------------------------------------------------------------------------------
# Metrics from the telemetry
# --------------------------------------------------------------------------------------------

def _finite_max(a) -> float:
    a = np.asarray(a, dtype=float)
    a = a[np.isfinite(a)]
    return float(a.max()) if len(a) else math.nan


def _finite_min(a) -> float:
    a = np.asarray(a, dtype=float)
    a = a[np.isfinite(a)]
    return float(a.min()) if len(a) else math.nan


def _leg_change_times(e: pd.DataFrame) -> np.ndarray:
    """Run times at which the active segment changed (engaged rows), s."""
    leg = e["leg"].to_numpy()
    idx = np.flatnonzero(np.diff(leg) != 0) + 1
    return e["t_s"].to_numpy()[idx]


def reach_point(t_s, ye_m, chie_rad, lam_per_m: float, s1_max: float = tt.REACH_S1):
    """First sample where the linear surface |χe + λ ye| <= ``s1_max`` (χe unwrapped), or None.

    χe is unwrapped along the run so that a course error beyond 180° stays beyond it, as
    the thesis's phase portraits show it (Fig. 4.8: 209°). Returns (t_s, ye_m, chie_deg).
    """
    chi = np.unwrap(np.asarray(chie_rad, dtype=float))
    ye = np.asarray(ye_m, dtype=float)
    hit = np.flatnonzero(np.abs(chi + lam_per_m * ye) <= s1_max)
    if not len(hit):
        return None
    i = int(hit[0])
    return float(t_s[i]), float(ye[i]), float(chi[i] * RAD2DEG)


def programme_metrics(df: pd.DataFrame, meta: Mapping[str, Any],
                      base: Mapping[str, Any] | None = None) -> dict[str, float]:
    """The programme's metrics of one run: ``metrics.json`` plus what the targets need.

    Parameters
    ----------
    df : DataFrame
        Telemetry of the run (:mod:`harness.sim.runner` columns).
    meta : mapping
        run.json (the scenario as run).
    base : mapping, optional
        metrics.json of the run (copied into the result).

    Returns
    -------
    dict
        ``base`` plus: ``vg_min_m_s``/``vg_max_m_s`` (truth ground speed), ``max_chie_deg``
        (largest |χe| along the unwrapped course error), ``converged`` (1 if the final |ye| is
        below :data:`CONVERGED_BAND_M`), ``steady_ye_mean_abs_m`` (|mean ye| over the steady
        window), ``last_leg_ye_max_m``; for the linear law ``reach_time_s``, ``reach_ye_m``,
        ``reach_chie_deg``; for the piece-wise law ``chie_at_ye_m400_deg``; for the 3-D law
        ``manoeuvre_peak_err_m``, ``steady_pos_err_m``, ``steady_angle_err_deg``,
        ``steady_s_max``, ``max/min_theta_ref_deg``, ``max/min_phi_ref_deg`` and, with a GPS
        outage, ``gps_return_ye_m``, ``gps_return_ze_m``, ``ze_recovery_s``, ``ye_recovery_s``.
    """
    from harness.kpi import engage_time_s, steady_window
    out: dict[str, float] = dict(base or {})
    sc = meta.get("scenario", {})
    law = sc.get("guidance", {}).get("law", "")
    params = sc.get("guidance", {}).get("params", {})
    e = df[df["guidance_engaged"]] if "guidance_engaged" in df.columns else df
    nan = math.nan
    if not len(e):
        return out
    t = e["t_s"].to_numpy(dtype=float)
    t0 = engage_time_s(df)
    ye = e["ye_m"].to_numpy(dtype=float)
    chi_u = np.unwrap(e["chie_rad"].to_numpy(dtype=float))
    out["vg_min_m_s"] = _finite_min(e["vg_m_s"])
    out["vg_max_m_s"] = _finite_max(e["vg_m_s"])
    out["max_chie_deg"] = _finite_max(np.abs(chi_u)) * RAD2DEG
    out["converged"] = 1.0 if abs(ye[-1]) < CONVERGED_BAND_M else 0.0
    win = sc.get("metrics", {}).get("steady_window_s")
    st = steady_window(df, win)
    out["steady_ye_mean_abs_m"] = abs(float(st["ye_m"].mean())) if len(st) else nan
    legs = _leg_change_times(e)
    last = legs[-1] if len(legs) else t[0]
    sel = (e["leg"].to_numpy() == e["leg"].to_numpy()[-1]) & (t >= last + tt.STEADY_AFTER_LEG_S)
    out["last_leg_ye_max_m"] = _finite_max(np.abs(ye[sel])) if sel.any() else nan
    if law == "smc_linear":
        lam = float(params.get("lam_per_m", 0.003))
        rp = reach_point(t, ye, e["chie_rad"].to_numpy(dtype=float), lam)
        out["reach_time_s"], out["reach_ye_m"], out["reach_chie_deg"] = (
            (rp[0] - t0, rp[1], rp[2]) if rp is not None else (nan, nan, nan))
    if law == "smc_piecewise":
        lim = float(params.get("ye_lim_m", 400.0))
        cross = np.flatnonzero(ye >= -lim)
        out["chie_at_ye_m400_deg"] = (float(chi_u[cross[0]] * RAD2DEG)
                                      if ye[0] < -lim and len(cross) else nan)
    if law == "smc_3d":
        out.update(_metrics_3d(e, t, legs, sc))
    return out


def _metrics_3d(e: pd.DataFrame, t: np.ndarray, legs: np.ndarray,
                sc: Mapping[str, Any]) -> dict[str, float]:
    ye = e["ye_m"].to_numpy(dtype=float)
    ze = e["ze_m"].to_numpy(dtype=float)
    pos = np.maximum(np.abs(ye), np.abs(ze))
    ang = np.maximum(np.abs(e["chie_rad"].to_numpy(dtype=float)),
                     np.abs(e["gammae_rad"].to_numpy(dtype=float))) * RAD2DEG
    sm = np.maximum(np.abs(e["s1"].to_numpy(dtype=float)), np.abs(e["s2"].to_numpy(dtype=float)))
    out: dict[str, float] = {}
    outages = sc.get("sensors", {}).get("gps", {}).get("outages_s", [])
    t_ret = max((w[1] for w in outages), default=math.nan)
    # peaks in the window after each leg change (a manoeuvre start), outside the GPS event
    peaks = []
    for tk in legs:
        w = (t >= tk) & (t < tk + tt.STEADY_AFTER_LEG_S)
        if math.isfinite(t_ret) and tk + tt.STEADY_AFTER_LEG_S > t_ret - 5.0:
            continue
        if w.any():
            peaks.append(_finite_max(pos[w]))
    out["manoeuvre_peak_err_m"] = max(peaks) if peaks else math.nan
    since = np.full_like(t, np.inf)
    for tk in legs:
        since = np.where(t >= tk, t - tk, since)
    since = np.where(np.isinf(since), t - t[0], since)
    steady = since >= tt.STEADY_AFTER_LEG_S
    if math.isfinite(t_ret):
        i_ret = np.flatnonzero(t >= t_ret)
        if len(i_ret):
            j = (t >= t_ret) & (t < t_ret + 2.0)      # the first fix and the step after it
            ky = int(np.nanargmax(np.abs(np.where(j, ye, np.nan))))
            kz = int(np.nanargmax(np.abs(np.where(j, ze, np.nan))))
            out["gps_return_ye_m"], out["gps_return_ze_m"] = float(ye[ky]), float(ze[kz])
            rec = {}
            for name, err, k in (("ye", ye, ky), ("ze", ze, kz)):
                ok = np.flatnonzero((t > t[k]) &
                                    (np.abs(err) <= tt.RECOVERY_FRACTION * abs(err[k])))
                rec[name] = float(t[ok[0]] - t_ret) if len(ok) else math.nan
            out["ye_recovery_s"], out["ze_recovery_s"] = rec["ye"], rec["ze"]
            both = max(rec.values())
            steady &= t >= t_ret + (both if math.isfinite(both) else np.inf)
    out["steady_pos_err_m"] = _finite_max(pos[steady]) if steady.any() else math.nan
    out["steady_angle_err_deg"] = _finite_max(ang[steady]) if steady.any() else math.nan
    out["steady_s_max"] = _finite_max(sm[steady]) if steady.any() else math.nan
    th = e["theta_ref_rad"].to_numpy(dtype=float) * RAD2DEG
    ph = e["phi_ref_rad"].to_numpy(dtype=float) * RAD2DEG
    out["max_theta_ref_deg"], out["min_theta_ref_deg"] = _finite_max(th), _finite_min(th)
    out["max_phi_ref_deg"], out["min_phi_ref_deg"] = _finite_max(ph), _finite_min(ph)
    return out


# --------------------------------------------------------------------------------------------
# Running the programme
# --------------------------------------------------------------------------------------------

def fly(run: ProgrammeRun, out_dir: str | Path, plots: bool = True) -> dict[str, Any]:
    """Fly one programme run into ``out_dir`` and return its record (status, metrics, figures).

    A run that raises is recorded with status ``error`` and the exception as its reason.
    """
    from harness.api import load_run, run_scenario
    rec: dict[str, Any] = {"label": run.label, "scenario": run.scenario,
                           "overrides": dict(run.overrides), "note": run.note,
                           "out_dir": str(out_dir)}
    t0 = time.perf_counter()
    try:
        res = run_scenario(run.scenario, out_dir=out_dir, overrides=dict(run.overrides),
                           plots=plots)
        loaded = load_run(res.out_dir)
        rec.update(status=res.status, reason=res.reason,
                   description=res.scenario.description,
                   thesis_section=res.scenario.thesis_section,
                   metrics=_plain(programme_metrics(loaded.telemetry, loaded.meta,
                                                    res.metrics)),
                   figures=[p.name for p in res.plots])
    except Exception as exc:    # recorded, the programme goes on
        rec.update(status="error", reason=f"{type(exc).__name__}: {exc}", metrics={},
                   figures=[], description="", thesis_section="")
    rec["wall_time_s"] = time.perf_counter() - t0
    return rec


def _plain(d: Mapping[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in d.items():
        if isinstance(v, (np.floating, np.integer)):
            v = v.item()
        out[k] = v
    return out


def _fly_star(args) -> dict[str, Any]:
    run, out_dir, plots = args
    return fly(run, out_dir, plots)


def run_programme(runs: Sequence[ProgrammeRun], out_dir: str | Path, workers: int | None = None,
                  plots: bool = True, progress=None) -> list[dict[str, Any]]:
    """Fly the runs in parallel, one fresh process per run; records in programme order.

    Parameters
    ----------
    workers : int, optional
        Worker processes (default: the machine's cores).
    progress : callable, optional
        ``progress(done, total, record)`` after each run.
    """
    out = Path(out_dir)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    jobs = [(r, out / "runs" / r.label, plots) for r in runs]
    for _, d, _ in jobs:
        if d.exists():
            shutil.rmtree(d)
    workers = max(1, min(workers or os.cpu_count() or 1, len(jobs)))
    by_label: dict[str, dict] = {}
    ctx = mp.get_context("spawn")     # a clean interpreter per worker: no JSBSim state shared
    with ctx.Pool(workers, maxtasksperchild=1) as pool:
        # longest first, so that the long 3-D and circle runs do not finish last
        order = sorted(jobs, key=lambda j: -_expected_cost(j[0]))
        for rec in pool.imap_unordered(_fly_star, order):
            by_label[rec["label"]] = rec
            if progress is not None:
                progress(len(by_label), len(jobs), rec)
    return [by_label[r.label] for r in runs]


def _expected_cost(run: ProgrammeRun) -> float:
    try:
        from harness.api import prepare_scenario
        return prepare_scenario(run.scenario, overrides=dict(run.overrides)).sim.duration_s
    except ValueError:
        return 0.0


# --------------------------------------------------------------------------------------------
# Comparison
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Row:
    """One line of a scenario's comparison table."""

    quantity: str
    source: str
    thesis: str
    ours: str
    tolerance: str
    reference: str
    verdict: str
    reason: str


def _fmt(v: Any, unit: str = "") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    if isinstance(v, float):
        s = f"{v:.3g}" if abs(v) < 0.1 and v != 0 else f"{v:.1f}" if abs(v) < 1000 else f"{v:.0f}"
    else:
        s = str(v)
    return f"{s} {unit}".strip()


def _unit(t: tt.Target) -> str:
    """The target's unit, or the one its metric name ends with."""
    if t.unit:
        return t.unit
    for suffix, unit in (("_m_s", "m/s"), ("_deg", "deg"), ("_s", "s"), ("_m", "m")):
        if t.metric.endswith(suffix):
            return unit
    return ""


def _tol_text(t: tt.Target) -> str:
    if t.kind == "report":
        return "-"
    sym = {"abs": "±", "le": "≤ ref +", "ge": "≥ ref −"}[t.comparison]
    return f"{sym}{_fmt(float(t.tolerance), _unit(t))}"


def compare(records: Sequence[Mapping[str, Any]]) -> dict[str, list[Row]]:
    """The comparison rows of every run that has targets, by run label."""
    rows: dict[str, list[Row]] = {}
    for rec in records:
        targets = tt.targets_for(rec["scenario"]) if rec["label"] == rec["scenario"] else ()
        rr = []
        status = rec.get("status")
        rr.append(Row("run status", "", "completed", status or "n/a", "-", "-",
                      "pass" if status == "completed" else "FAIL", rec.get("reason", "")))
        for t in targets:
            ours = rec.get("metrics", {}).get(t.metric, math.nan)
            ours = math.nan if ours is None else float(ours)
            u = _unit(t)
            ref = ("-" if t.reproduced or t.reference_value is None
                   else _fmt(float(t.reference_value), u))
            rr.append(Row(t.metric + (" (|.|)" if t.use_abs else ""), t.source,
                          _fmt(t.thesis_value, u), _fmt(ours, u), _tol_text(t), ref,
                          t.verdict(ours), t.reason))
        rows[rec["label"]] = rr
    return rows


def compare_orderings(records: Sequence[Mapping[str, Any]]) -> list[Row]:
    """Rows of the ordering claims (the circle laws, the chapter-4 lambdas)."""
    by = {r["label"]: r for r in records}
    out = []
    for c in tt.ORDERING_CLAIMS:
        if c.smaller not in by or c.larger not in by:
            continue
        a = by[c.smaller].get("metrics", {}).get(c.metric, math.nan)
        b = by[c.larger].get("metrics", {}).get(c.metric, math.nan)
        a = math.nan if a is None else float(a)
        b = math.nan if b is None else float(b)
        holds = c.holds(a, b)
        if c.reproduced:
            verdict = "pass" if holds else "FAIL"
        else:
            verdict = ("FAIL (listed as a difference but the order holds)" if holds
                       else f"differs: {c.difference}")
        out.append(Row(c.name, c.source, "holds", f"{_fmt(a)} vs {_fmt(b)} ({c.metric})", "-",
                       "-", verdict, ""))
    return out


def cy0_effect(records: Sequence[Mapping[str, Any]]) -> list[tuple[str, str, str, str]]:
    """(quantity, with Cy0 = −0.013, with Cy0 = 0, note) for the section 6.5 comparison."""
    by = {r["label"]: r for r in records}
    pairs = (("straight", "sim_vs_flight_straight", "sim_vs_flight_straight_cy0_0"),
             ("circle 800 m (6.35)", "sim_vs_flight_circle", "circle_800m_6_35"))
    out = []
    for name, a, b in pairs:
        if a not in by or b not in by:
            continue
        ma, mb = by[a].get("metrics", {}), by[b].get("metrics", {})
        for key, unit in (("steady_ye_mean_abs_m", "m"), ("steady_ye_max_m", "m"),
                          ("max_abs_phi_ref_deg", "deg"), ("vg_min_m_s", "m/s"),
                          ("vg_max_m_s", "m/s")):
            out.append((f"{name}: {key}", _fmt(ma.get(key), unit), _fmt(mb.get(key), unit),
                        f"{a} against {b}"))
    return out


def _count(rows: Sequence[Row]) -> dict[str, int]:
    c = {"pass": 0, "differs": 0, "FAIL": 0, "reported": 0}
    for r in rows:
        key = r.verdict.split(":")[0].split(" ")[0]
        c[key if key in c else "FAIL"] += 1
    return c


# --------------------------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------------------------

def _copy_figures(records, out: Path, names: Sequence[str]) -> dict[str, list[str]]:
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    got: dict[str, list[str]] = {}
    for rec in records:
        lst = []
        for f in rec.get("figures", []):
            if f not in names:
                continue
            src = Path(rec["out_dir"]) / f
            if src.is_file():
                dst = figs / f"{rec['label']}__{f}"
                shutil.copyfile(src, dst)
                lst.append(f"figures/{dst.name}")
        got[rec["label"]] = lst
    return got


def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    esc = lambda s: str(s).replace("|", "\\|").replace("\n", " ")
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(esc(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _html_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    h = "".join(f"<th>{html.escape(str(c))}</th>" for c in header)
    body = ""
    for r in rows:
        cells = ""
        for c in r:
            cls = ""
            s = str(c)
            if s.startswith("pass"):
                cls = ' class="pass"'
            elif s.startswith("FAIL"):
                cls = ' class="fail"'
            elif s.startswith("differs"):
                cls = ' class="differs"'
            cells += f"<td{cls}>{html.escape(s)}</td>"
        body += f"<tr>{cells}</tr>\n"
    return f"<table><thead><tr>{h}</tr></thead><tbody>\n{body}</tbody></table>"


_ROW_HEADER = ("quantity", "thesis", "ours", "tolerance", "independent value", "verdict",
               "source", "why this tolerance")


def write_report(records: Sequence[Mapping[str, Any]], out_dir: str | Path,
                 figures: Sequence[str] = REPORT_FIGURES, wall_time_s: float = math.nan
                 ) -> tuple[Path, Path]:
    """Write report.md, report.html and summary.json into ``out_dir``; returns the two paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs = _copy_figures(records, out, figures)
    rows = compare(records)
    orders = compare_orderings(records)
    cy0 = cy0_effect(records)
    from harness.sim.logs import git_commit
    commit = git_commit()
    summary_rows = []
    totals = {"pass": 0, "differs": 0, "FAIL": 0, "reported": 0}
    for rec in records:
        c = _count(rows[rec["label"]])
        for k in totals:
            totals[k] += c[k]
        summary_rows.append((rec["label"], rec.get("thesis_section", ""), rec.get("status", ""),
                             str(c["pass"]), str(c["differs"]), str(c["FAIL"]),
                             str(c["reported"])))
    oc = _count(orders)
    for k in totals:
        totals[k] += oc[k]
    summary_rows.append(("orderings (6.4.2, 4.2.1)", "", "", str(oc["pass"]), str(oc["differs"]),
                         str(oc["FAIL"]), str(oc["reported"])))
    sum_header = ("run", "section", "status", "pass", "differs (known cause)", "FAIL",
                  "reported")

    md: list[str] = []
    ht: list[str] = []

    def both(m: str, h: str) -> None:
        md.append(m)
        ht.append(h)

    title = "Thesis flight-test programme: our runs against the thesis"
    both(f"# {title}\n", f"<h1>{html.escape(title)}</h1>")
    intro = (f"Generated by `thesis-report` from commit `{commit}`; {len(records)} runs"
             + (f", {wall_time_s:.0f} s wall time" if math.isfinite(wall_time_s) else "")
             + ". Numbers, tolerances and the causes of known differences are stated once, in "
             "`harness/thesis/targets.py`; a verdict is `pass` (within tolerance of the "
             "thesis), `differs: <cause>` (a known difference: checked against the "
             "independent value when there is one), `reported` (the thesis's number belongs "
             "to something our scenario cannot share) or `FAIL`.")
    both(intro + "\n", f"<p>{html.escape(intro)}</p>")
    tot = (f"Totals: {totals['pass']} pass, {totals['differs']} differ with a known cause, "
           f"{totals['FAIL']} FAIL, {totals['reported']} reported.")
    both("## Summary\n\n" + tot + "\n\n" + _md_table(sum_header, summary_rows) + "\n",
         f"<h2>Summary</h2><p>{html.escape(tot)}</p>" + _html_table(sum_header, summary_rows))
    both("## Orderings\n\n" + _md_table(("claim", "thesis", "ours", "verdict", "source"),
                                        [(r.quantity, r.thesis, r.ours, r.verdict, r.source)
                                         for r in orders]) + "\n",
         "<h2>Orderings</h2>" + _html_table(("claim", "thesis", "ours", "verdict", "source"),
                                            [(r.quantity, r.thesis, r.ours, r.verdict,
                                              r.source) for r in orders]))
    if cy0:
        hdr = ("quantity", "Cy0 = -0.013", "Cy0 = 0", "runs")
        note = ("Section 6.5 set Cy0 = -0.013 to match the flights. Here it is a side force "
                "of 0.013 q S (0.09 g at 35 m/s) that neither (6.34) nor (6.35) has an "
                "integral to cancel, so it shows as a standing cross-track offset.")
        both("## Effect of Cy0 (section 6.5)\n\n" + note + "\n\n" + _md_table(hdr, cy0) + "\n",
             f"<h2>Effect of Cy0 (section 6.5)</h2><p>{html.escape(note)}</p>"
             + _html_table(hdr, cy0))
    for rec in records:
        lbl = rec["label"]
        head = f"{lbl}" + (f" (section {rec['thesis_section']})"
                           if rec.get("thesis_section") else "")
        desc = rec.get("description") or rec.get("note", "")
        if rec["label"] != rec["scenario"]:
            desc = (f"Variant of `{rec['scenario']}` with {rec['overrides']}: "
                    f"{rec.get('note', '')}")
        table_rows = [(r.quantity, r.thesis, r.ours, r.tolerance, r.reference, r.verdict,
                       r.source, r.reason) for r in rows[lbl]]
        m = f"## {head}\n\n{desc}\n\n" + _md_table(_ROW_HEADER, table_rows) + "\n"
        h = (f"<h2 id=\"{html.escape(lbl)}\">{html.escape(head)}</h2><p>{html.escape(desc)}</p>"
             + _html_table(_ROW_HEADER, table_rows))
        if figs.get(lbl):
            m += "\nFigures: " + " · ".join(f"[{Path(f).name.split('__')[1]}]({f})"
                                            for f in figs[lbl]) + "\n"
            m += "\n" + " ".join(f"![{lbl} {Path(f).name}]({f})" for f in figs[lbl][:2]) + "\n"
            h += "<p>" + " ".join(f'<a href="{html.escape(f)}"><img src="{html.escape(f)}" '
                                  f'width="360" alt="{html.escape(f)}"></a>'
                                  for f in figs[lbl]) + "</p>"
        both(m, h)
    md_path = out / "report.md"
    md_path.write_text("\n".join(md))
    style = ("body{font-family:sans-serif;max-width:1200px;margin:auto;padding:1em}"
             "table{border-collapse:collapse;margin:0.5em 0;font-size:0.85em}"
             "td,th{border:1px solid #bbb;padding:3px 6px;vertical-align:top}"
             ".pass{background:#dfd}.fail{background:#fbb}.differs{background:#ffd}")
    html_path = out / "report.html"
    html_path.write_text(f"<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>"
                         f"{html.escape(title)}</title><style>{style}</style></head><body>\n"
                         + "\n".join(ht) + "\n</body></html>\n")
    summary = {"commit": commit, "totals": totals, "wall_time_s": wall_time_s,
               "runs": [{k: v for k, v in r.items()} for r in records]}
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=_json_default))
    return md_path, html_path


def _json_default(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return str(v)


def publish(out_dir: str | Path, dest: str | Path,
            figures: Sequence[str] = PUBLISH_FIGURES) -> None:
    """Copy report.md/html and a small figure set of ``out_dir`` to ``dest`` (no telemetry)."""
    src, dst = Path(out_dir), Path(dest)
    summary = json.loads((src / "summary.json").read_text())
    if dst.exists():
        shutil.rmtree(dst)
    dst.mkdir(parents=True)
    records = summary["runs"]
    write_report(records, dst, figures=figures, wall_time_s=summary.get("wall_time_s") or math.nan)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``thesis-report``; returns 0 when no comparison FAILs, else 1."""
    p = argparse.ArgumentParser(prog="thesis-report", description=(
        "Fly the thesis's flight-test programme (chapters 4, 6, 7) in parallel and write a "
        "Markdown and an HTML comparison with the thesis."))
    p.add_argument("--out", default="runs/thesis-report", metavar="DIR",
                   help="output folder (default runs/thesis-report)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes (default: the machine's cores)")
    p.add_argument("--only", nargs="+", metavar="NAME", help="fly only these runs")
    p.add_argument("--publish", metavar="DIR", help="also copy the report and a small "
                   "figure set to DIR (e.g. docs/thesis-report)")
    from harness import log
    log.add_log_level_option(p)
    a = p.parse_args(argv)
    log.configure(a.log_level)
    if a.workers is not None and a.workers < 1:
        print("thesis-report: error: --workers must be >= 1", file=sys.stderr)
        return 2
    try:
        runs = programme(a.only)
    except ValueError as exc:
        print(f"thesis-report: error: {exc}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()

    def progress(done, total, rec):
        print(f"[{done:>2}/{total}] {rec['label']:<30} {rec['status']:<10} "
              f"{rec['wall_time_s']:6.1f} s", flush=True)
    records = run_programme(runs, a.out, a.workers, progress=progress)
    md, htm = write_report(records, a.out, wall_time_s=time.perf_counter() - t0)
    if a.publish:
        publish(a.out, a.publish)
    print(f"report    {md}\n          {htm}")
    fails = sum(_count(r)["FAIL"] for r in compare(records).values())
    fails += _count(compare_orderings(records))["FAIL"]
    return 0 if fails == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
