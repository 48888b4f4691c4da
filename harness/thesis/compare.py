"""The comparison of our runs with the thesis: one row per target (thesis, ours, tolerance,
independent value, our pinned band, verdict, source, cause), the ordering claims and the
Cy0 effect, from the runs' records (:mod:`harness.thesis.programme`) and the targets
(:mod:`harness.thesis.targets`, :mod:`harness.thesis.pins`). The writers and the
``thesis-report`` command are :mod:`harness.thesis.report`.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from harness.thesis import pins as tp
from harness.thesis import targets as tt


def _pins_sentence() -> str:
    try:
        doc = tp.pins_document()
    except (OSError, ValueError):
        return f" No pins file: regenerate it with `{tp.REGENERATE}`."
    return (f" Pins: commit `{doc.get('commit', '?')}`, {doc.get('rule', '')}; regenerate "
            f"with `{tp.REGENERATE}`.")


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
    pinned: str = "-"


def _fmt(v: Any, unit: str = "") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    if isinstance(v, float):
        s = f"{v:.3g}" if abs(v) < 0.1 and v != 0 else f"{v:.1f}" if abs(v) < 1000 else f"{v:.0f}"
        if not unit and 0.1 <= abs(v) < 10:
            s = f"{v:.3g}"      # a ratio: 1.17 against 1.15 must not both read 1.2
    else:
        s = str(v)
    return f"{s} {unit}".strip()


def _tol_text(t: tt.Target) -> str:
    if t.kind == "report":
        return "-"
    sym = {"abs": "±", "le": "≤ ref +", "ge": "≥ ref −"}[t.comparison]
    return f"{sym}{_fmt(float(t.tolerance), t.unit_text)}"


#: The start of the verdict of a known difference whose value is back within the thesis's
#: tolerance or precision (:meth:`harness.thesis.targets.Target.verdict`).
STALE = "FAIL (listed as a difference but within"


def pinned_verdict(t: tt.Target, ours: float, verdict: str,
                   pins: Mapping[tuple[str, str], tp.Pin]) -> tuple[str, str]:
    """(verdict, pinned band text): a known difference also holds our own pinned band.

    A ``differs`` verdict becomes ``FAIL`` when our value leaves the band of
    :mod:`harness.thesis.pins` (a regression, or an improvement that the pins have not been
    regenerated for), or when the difference has no pin at all. A value back within the
    thesis's tolerance is ``FAIL`` (the difference is closed: the targets file is stale)
    unless it lies inside our pinned seeds' own range and some of those seeds are outside
    the tolerance: then it is one seed on the near side of the spread, and ``differs``.
    """
    if t.reproduced or t.kind != "compare":
        return verdict, "-"
    pin = pins.get((t.scenario, t.metric))
    if pin is None:
        return (f"FAIL (a known difference without a pinned band; regenerate the pins: "
                f"{tp.REGENERATE})" if verdict.startswith("differs") else verdict), "none"
    v = tp.compared_value(t, ours)
    seeds = list(pin.values.values())
    if (verdict.startswith(STALE) and min(seeds) <= v <= max(seeds)
            and not all(t.verdict(x).startswith(STALE) for x in seeds)):
        # this run is within the thesis's tolerance, but so is only part of our own seeds'
        # spread, and the run lies inside that spread: one seed on the near side, the
        # difference not closed. It failed as "stale" on seed 4 of lon_p200m_gp10 (1.96 m
        # against <= 2 m, seeds 1.96-2.45): a seed change alone turned the report and CI
        # red. A value past the seeds' spread towards the thesis is still stale (a FAIL)
        return (f"differs: {t.difference} (this run is within the thesis's tolerance, but "
                f"inside our seeds' spread {_fmt(min(seeds))}-{_fmt(max(seeds))}, most of "
                "which is not: not closed)"), pin.text()
    if verdict.startswith("differs") and not pin.holds(v):
        side = ("above" if v > pin.high else "below") if math.isfinite(v) else "undefined, not in"
        return (f"FAIL (a known difference, but ours is {side} our pinned band "
                f"{pin.text()} of seeds {min(pin.values)}-{max(pin.values)}; if the change is "
                f"meant, regenerate the pins: {tp.REGENERATE})"), pin.text()
    return verdict, pin.text()


def compare(records: Sequence[Mapping[str, Any]],
            pins: Mapping[tuple[str, str], tp.Pin] | None = None) -> dict[str, list[Row]]:
    """The comparison rows of every run that has targets, by run label.

    ``pins`` (default: ``harness/thesis/pins.json``) are our own values of the known
    differences with their bands (:func:`pinned_verdict`).
    """
    pins = tp.load_pins() if pins is None else pins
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
            u = t.unit_text
            ref = ("-" if t.reproduced or t.reference_value is None
                   else _fmt(float(t.reference_value), u))
            verdict, band = pinned_verdict(t, ours, t.verdict(ours), pins)
            rr.append(Row(t.metric + (" (|.|)" if t.use_abs else ""), t.source,
                          _fmt(t.thesis_value, u), _fmt(ours, u), _tol_text(t), ref,
                          verdict, t.reason, band if band in ("-", "none") else
                          f"{band} {u}".strip()))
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
