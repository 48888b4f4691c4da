"""``DIR/report.html``: the static report of a sweep (opens offline; its PNGs in
``DIR/report/``).

Sections: the run statuses and every gate's verdict (probabilistic gates with estimate, bound
and n); for each reported KPI (those the gates name, then the sweep's ``report_kpis``) a
histogram and an empirical CDF with the gate lines, the worst runs with links to their folders
and figures (drawn here for those runs, :func:`harness.plots.plot_run`), the KPI against each
dispersed parameter, the sensitivities (Spearman, PRCC and the correlation ratio η², :mod:`.stats`) as a table and
a bar chart, and, when a ``montecarlo`` block flies several variants on the same draws, the
paired comparison: per-draw differences, the exact sign test and the Wilcoxon signed-rank
test.

    python -m harness.batch.report DIR       # (re)write the report of a finished sweep
"""
from __future__ import annotations

import html
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import stats
from .gates import Gate, GateVerdict

REPORT_FILE = "report.html"
REPORT_DIR = "report"

#: Worst runs listed per KPI, and runs whose figures the report draws (the worst first).
WORST_PER_KPI = 5
MAX_PLOTTED_RUNS = 10


def _e(x: Any) -> str:
    return html.escape(str(x))


def _fmt(x: Any) -> str:
    if isinstance(x, (float, np.floating)):
        return "NaN" if math.isnan(x) else f"{x:.4g}"
    return _e(x)


def _kpis(sw, table) -> list[str]:
    out: list[str] = []
    for k in [g.metric for g in sw.gates] + list(sw.report_kpis):
        if k != "status" and k in table.columns and k not in out:
            out.append(k)
    return out


def _params(sw, table) -> list[str]:
    """Dispersed fields with numeric values (the axes of the scatter and sensitivities)."""
    out = []
    for g in sw.grids:
        for d in g.dispersions:
            if d.key in table.columns and d.key not in out and table[d.key].dtype.kind == "f":
                out.append(d.key)
    return out


def _worse_high(gates: Sequence[Gate], kpi: str) -> bool:
    """Whether a larger value is worse for this KPI (a max bound), else smaller."""
    gs = [g for g in gates if g.metric == kpi]
    return not gs or any(g.max is not None for g in gs) or not any(g.min is not None for g in gs)


def _abs(gates: Sequence[Gate], kpi: str) -> bool:
    """Whether the gates judge |kpi| (``use_abs``): the report then shows and ranks |kpi|."""
    return any(g.metric == kpi and g.use_abs for g in gates)


def _values(rows, kpi: str, gates: Sequence[Gate]):
    """The KPI of ``rows`` as floats, |x| where the gates judge |kpi|."""
    x = rows[kpi].astype(float)
    return x.abs() if _abs(gates, kpi) else x


def _groups(table) -> list[tuple[str, Any]]:
    """(label, rows) per variant (one unlabelled group when the sweep has none)."""
    if "variant" in table.columns and table["variant"].notna().any():
        vs = [v for v in dict.fromkeys(table["variant"]) if isinstance(v, str)]
        return [(v, table[table["variant"] == v]) for v in vs]
    return [("all runs", table)]


def _fig_dist(kpi, table, gates, verdicts, path) -> None:
    import matplotlib.pyplot as plt
    fig, (ah, ac) = plt.subplots(1, 2, figsize=(10, 3.6))
    for label, rows in _groups(table):
        rows = rows[rows["status"] != "not run"]
        # the runs with a value: completed, and defined (a run that never settled has no
        # settle time); the CDF is over every run flown, as the gates count them, so it stays
        # below 1 by the share without a value (it reached 1 over the settled runs alone)
        x = _values(rows[rows["status"] == "completed"], kpi, gates).to_numpy(float)
        x = x[np.isfinite(x)]
        if x.size == 0:
            continue
        n_all = len(rows)
        ah.hist(x, bins=min(40, max(5, x.size // 5)), alpha=0.55,
                label=f"{label}: {x.size} of {n_all} runs with a value")
        xs = np.sort(x)
        ac.step(xs, np.arange(1, xs.size + 1) / n_all, where="post",
                label=f"{label} (of {n_all} runs)")
    for g in gates:
        if g.metric != kpi:
            continue
        for b, ls in ((g.max, "--"), (g.min, ":")):
            if b is not None:
                for a in (ah, ac):
                    a.axvline(b, color="k", ls=ls, lw=1)
                only = f" ({', '.join(g.variants)})" if g.variants else ""
                ah.annotate(g.name + only, (b, ah.get_ylim()[1] * 0.95), fontsize=7,
                            rotation=90, va="top", ha="right")
        if g.probability is not None:
            ac.axhline(g.probability, color="r", ls="--", lw=0.8)
        if g.quantile is not None:
            ac.axhline(g.quantile, color="r", ls="--", lw=0.8)
    for v in verdicts:
        if v.metric == kpi and v.kind == "quantile" and math.isfinite(v.bound):
            ac.axvline(v.bound, color="r", lw=1,
                       label=f"{v.label}: {100 * v.confidence:g} % bound")
    shown = f"|{kpi}|" if _abs(gates, kpi) else kpi
    ah.set_xlabel(shown)
    ah.set_ylabel("runs")
    ac.set_xlabel(shown)
    ac.set_ylabel("empirical CDF (share of the runs flown)")
    ac.set_ylim(0, 1.02)
    for a in (ah, ac):
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _panels(n: int, max_cols: int, w_in: float, h_in: float):
    """A figure of ``n`` panels in rows of at most ``max_cols``, each ``w_in`` x ``h_in``
    inches: ``(fig, the n axes in reading order)``; the grid's spare cells are blank."""
    import matplotlib.pyplot as plt
    cols = min(max_cols, n)
    rows_n = math.ceil(n / cols)
    fig, axs = plt.subplots(rows_n, cols, figsize=(w_in * cols, h_in * rows_n), squeeze=False)
    cells = [axs[j // cols][j % cols] for j in range(rows_n * cols)]
    for a in cells[n:]:
        a.axis("off")
    return fig, cells[:n]


def _fig_scatter(kpi, params, table, path, gates: Sequence[Gate] = ()) -> None:
    import matplotlib.pyplot as plt
    n = len(params)
    fig, panels = _panels(n, 4, 3.2, 2.6)
    for j, p in enumerate(params):
        a = panels[j]
        for label, rows in _groups(table):
            ok = rows["status"] == "completed"
            a.plot(rows.loc[ok, p], _values(rows.loc[ok], kpi, gates), ".", ms=3, alpha=0.6,
                   label=label)
        a.set_xlabel(p, fontsize=7)
        a.set_ylabel(f"|{kpi}|" if _abs(gates, kpi) else kpi, fontsize=7)
        a.tick_params(labelsize=7)
        a.grid(alpha=0.3)
    if panels[0].get_legend_handles_labels()[0] and len(_groups(table)) > 1:
        panels[0].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def _sensitivities(kpi, params, rows, gates: Sequence[Gate] = ()
                   ) -> tuple[list[float], list[float], list[tuple]]:
    """Spearman, PRCC and the correlation ratio (η², its no-effect level) of ``kpi`` with
    each parameter, over the completed runs of ``rows``; of |kpi| where the gates judge it
    (``use_abs``), as the histogram and the worst runs are (the signed KPI's sensitivity
    was printed beside a gate on its magnitude: 0.985 where |kpi|'s was 0.075)."""
    ok = rows["status"] == "completed"
    y = _values(rows.loc[ok], kpi, gates).to_numpy(float)
    X = rows.loc[ok, params].to_numpy(float) if params else np.empty((len(y), 0))
    rho = [stats.spearman(X[:, j], y) for j in range(len(params))]
    pr = list(stats.prcc(X, y)) if params else []
    eta = [stats.correlation_ratio(X[:, j], y) for j in range(len(params))]
    return rho, pr, eta


def _fig_bars(kpi, params, sens, path) -> None:
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 0.35 * len(params) + 1.2), sharey=True)
    y = np.arange(len(params))
    h = 0.8 / max(1, len(sens))
    for i, (label, (rho, pr, eta)) in enumerate(sens.items()):
        a.barh(y + i * h, np.nan_to_num(pr), height=h, label=f"PRCC {label}")
        b.barh(y + i * h, np.nan_to_num([e for e, _ in eta]), height=h, label=f"η² {label}")
    null = max((z for _, (_, _, eta) in sens.items() for _, z in eta if z == z), default=None)
    if null is not None:
        b.axvline(null, color="k", lw=0.8, ls="--", label="no-effect level")
    a.set_yticks(y + h * (len(sens) - 1) / 2, params, fontsize=7)
    a.axvline(0, color="k", lw=0.6)
    a.set_xlim(-1, 1)
    a.set_xlabel(f"partial rank correlation with {kpi}")
    b.set_xlim(0, 1)
    b.set_xlabel(f"correlation ratio η² of {kpi} (any shape)")
    for ax in (a, b):
        ax.grid(alpha=0.3, axis="x")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def _paired(table, kpis, gates: Sequence[Gate] = ()) -> list[dict]:
    """Per (group, scenario) with several variants on the same draws: each later variant
    against the first, per KPI (|KPI| where the gates judge it so).

    The differences and tests are over the draws where both runs completed with a value;
    the draws where only one side has one (the other did not complete, or e.g. never
    settled) are counted apart, not dropped in silence."""
    out = []
    if "variant" not in table.columns:
        return out
    mc = table[table["variant"].notna() & (table["draw"] >= 0)]
    for (grp, sc), t in mc.groupby(["group", "scenario"], sort=False):
        vs = list(dict.fromkeys(t["variant"]))
        if len(vs) < 2:
            continue
        base = t[t["variant"] == vs[0]].set_index("draw")
        for other in vs[1:]:
            o = t[t["variant"] == other].set_index("draw")
            common = base.index.intersection(o.index)
            for k in kpis:
                va = _values(base.loc[common], k, gates)
                vb = _values(o.loc[common], k, gates)
                has_a = ((base.loc[common, "status"] == "completed")
                         & np.isfinite(va)).to_numpy()
                has_b = ((o.loc[common, "status"] == "completed")
                         & np.isfinite(vb)).to_numpy()
                d = (vb - va).to_numpy(float)[has_a & has_b]
                pos, neg, p_sign = stats.sign_test(d)
                out.append({"group": grp, "scenario": sc, "a": vs[0], "b": other, "kpi": k,
                            "draws": int(len(common)), "n": int(d.size),
                            "only_a": int((has_a & ~has_b).sum()),
                            "only_b": int((has_b & ~has_a).sum()),
                            "neither": int((~has_a & ~has_b).sum()),
                            "median": float(np.median(d)) if d.size else math.nan,
                            "mean": float(d.mean()) if d.size else math.nan,
                            "b_higher": pos, "b_lower": neg, "p_sign": p_sign,
                            "p_wilcoxon": stats.wilcoxon_test(d), "d": d})
    return out


def _fig_paired(entries, path) -> None:
    import matplotlib.pyplot as plt
    n = len(entries)
    fig, panels = _panels(n, 3, 3.6, 2.8)
    for j, e in enumerate(entries):
        a = panels[j]
        if e["d"].size:
            a.hist(e["d"], bins=min(40, max(5, e["d"].size // 5)))
        a.axvline(0, color="k", lw=0.8)
        a.set_title(f"{e['kpi']}: {e['b']} - {e['a']}", fontsize=8)
        a.tick_params(labelsize=7)
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def _run_figures(out: Path, run_dirs: Sequence[str]) -> dict[str, list[str]]:
    """Figures of the worst runs (drawn once, into each run's own folder)."""
    figs: dict[str, list[str]] = {}
    for d in run_dirs[:MAX_PLOTTED_RUNS]:
        p = out / d
        have = sorted(x.name for x in p.glob("*.png"))
        if not have and (p / "telemetry.parquet").is_file():
            try:
                from harness.plots import plot_run
                have = sorted(Path(x).name for x in plot_run(p))
            except Exception as exc:   # noqa: BLE001 - a report without that figure
                have = []
                figs[d + "#error"] = [f"{type(exc).__name__}: {exc}"]
        figs[d] = have
    return figs


def write_report(out_dir: str | Path, sw, table, verdicts: Sequence[GateVerdict]) -> Path:
    """Write ``DIR/report.html`` and its PNGs in ``DIR/report/``; returns the HTML's path."""
    import matplotlib
    matplotlib.use("Agg")
    out = Path(out_dir)
    fig_dir = out / REPORT_DIR
    fig_dir.mkdir(exist_ok=True)
    kpis, params = _kpis(sw, table), _params(sw, table)
    h: list[str] = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'>",
        f"<title>sweep {_e(sw.name)}</title><style>body{{font-family:sans-serif;margin:2em;"
        "max-width:1100px}table{border-collapse:collapse;font-size:12px}td,th{border:1px solid"
        " #bbb;padding:2px 6px}th{background:#eee}.pass{color:#060}.fail{color:#b00;"
        "font-weight:bold}img{max-width:100%}</style></head><body>",
        f"<h1>Sweep {_e(sw.name)}</h1><p>{_e(sw.description)}</p>"]
    counts = table["status"].value_counts().to_dict()
    h.append(f"<p>{len(table)} runs: " + ", ".join(f"{_e(k)} {v}" for k, v in
                                                     sorted(counts.items()))
             + ". Files: <a href='metrics.parquet'>metrics.parquet</a>, <a href='gates.json'>"
             "gates.json</a>, <a href='sweep.json'>sweep.json</a>, <a href='runs/'>runs/</a>."
             "</p>")
    # ---- gates
    h.append("<h2>Gates</h2>")
    if verdicts:
        h.append("<table><tr><th>gate</th><th>test</th><th>estimate</th><th>bound</th><th>n"
                 "</th><th>verdict</th></tr>")
        for v in verdicts:
            est = f"{v.estimate:.4f} ({v.k}/{v.n})" if v.kind == "probability" \
                else _fmt(v.estimate)
            h.append(f"<tr><td>{_e(v.label)}</td><td>{_e(v.bound_text)}</td><td>{est}</td>"
                     f"<td>{_fmt(v.bound)}</td><td>{v.n}</td><td class="
                     f"'{'pass' if v.passed else 'fail'}'>{'PASS' if v.passed else 'FAIL'}"
                     "</td></tr>")
        h.append("</table><p>Probability: exact one-sided Clopper&ndash;Pearson lower bound "
                 "beta.ppf(1&minus;c, k, n&minus;k+1). Quantile: the distribution-free "
                 "order-statistic bound (the r-th smallest run, r the least rank with "
                 "P(Binomial(n, q) &le; r&minus;1) &ge; c). A run whose status the gate does "
                 "not accept (allow_status; by default, one that did not complete) counts "
                 "against it.</p>")
    from .gates import evaluate_gates
    per_run = evaluate_gates(table, sw.gates)
    plain = [g for g in sw.gates if not g.probabilistic]
    thesis = []
    if getattr(sw, "thesis_targets", False):
        from .thesis_gate import evaluate_thesis_targets
        thesis = evaluate_thesis_targets(table)
    if plain or getattr(sw, "thesis_targets", False):
        h.append("<table><tr><th>per-run gate</th><th>bound</th><th>runs failing</th></tr>")
        for g in plain:
            nf = sum(1 for f in per_run if f.gate == g.name)
            h.append(f"<tr><td>{_e(g.name)}</td><td>{_e(g.bound_text())}</td><td class="
                     f"'{'fail' if nf else 'pass'}'>{nf}</td></tr>")
        if getattr(sw, "thesis_targets", False):
            # the thesis's targets, judged as thesis-report judges them (thesis_gate)
            h.append(f"<tr><td>thesis_targets</td><td>every target and pinned band of the "
                     f"scenario runs (harness/thesis)</td><td class='"
                     f"{'fail' if thesis else 'pass'}'>{len(thesis)}</td></tr>")
        h.append("</table>")
        if thesis:
            h.append("<ul>" + "".join(f"<li>{_e(f.text())}</li>" for f in thesis) + "</ul>")
    # ---- KPIs
    worst_dirs: list[str] = []
    worst_tables: list[tuple[str, Any]] = []
    for kpi in kpis:
        high = _worse_high(sw.gates, kpi)
        t = table[table["status"] != "not run"].copy()
        key = _values(t, kpi, sw.gates).fillna(math.inf if high else -math.inf)
        key[t["status"] != "completed"] = math.inf if high else -math.inf
        worst = t.loc[key.sort_values(ascending=not high).index[:WORST_PER_KPI]]
        worst_tables.append((kpi, worst))
        worst_dirs += [d for d in worst["run_dir"] if d not in worst_dirs]
    figs = _run_figures(out, worst_dirs)
    for i, (kpi, worst) in enumerate(worst_tables):
        h.append(f"<h2>{_e(kpi)}</h2>")
        f = f"{REPORT_DIR}/kpi{i}_dist.png"
        _fig_dist(kpi, table, sw.gates, verdicts, out / f)
        h.append(f"<img src='{f}' alt='{_e(kpi)} histogram and CDF'>")
        cols = ["run_id", "status"] + [c for c in ("variant", "draw") if c in table.columns] \
            + [kpi] + params
        h.append("<h3>Worst runs</h3><table><tr>" + "".join(f"<th>{_e(c)}</th>" for c in cols)
                 + "<th>figures</th></tr>")
        for _, r in worst.iterrows():
            d = r["run_dir"]
            cells = [f"<a href='{_e(d)}/'>{_e(r['run_id'])}</a>"] + \
                [_fmt(r[c]) for c in cols[1:]]
            fl = " ".join(f"<a href='{_e(d)}/{_e(x)}'>{_e(Path(x).stem)}</a>"
                          for x in figs.get(d, []))
            h.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + f"<td>{fl}</td></tr>")
        h.append("</table>")
        if params:
            f = f"{REPORT_DIR}/kpi{i}_vs_params.png"
            _fig_scatter(kpi, params, table, out / f, sw.gates)
            h.append(f"<h3>{_e(kpi)} against each dispersed parameter</h3>"
                     f"<img src='{f}' alt='scatter'>")
            sens = {label: _sensitivities(kpi, params, rows, sw.gates)
                    for label, rows in _groups(table)}
            nulls = sorted({f"{z:.3f}" for _, _, eta in sens.values() for _, z in eta
                            if z == z})
            h.append("<h3>Sensitivities</h3><p>Spearman and PRCC see an effect only where it "
                     "grows or falls with the parameter; the correlation ratio η² (the share "
                     "of the KPI's variance that the parameter alone explains, from "
                     f"{stats.CORRELATION_RATIO_BINS} equal-count bins) sees any shape, e.g. "
                     "a KPI that grows with |x − x<sub>0</sub>| either side of x<sub>0</sub>. "
                     "By chance alone η² is about the no-effect level "
                     f"({_e(', '.join(nulls)) or 'n/a'}).</p>"
                     "<table><tr><th>parameter</th>"
                     + "".join(f"<th>Spearman {_e(lb)}</th><th>PRCC {_e(lb)}</th>"
                               f"<th>η² {_e(lb)}</th>" for lb in sens) + "</tr>")
            for j, p in enumerate(params):
                h.append(f"<tr><td>{_e(p)}</td>" + "".join(
                    f"<td>{_fmt(rho[j])}</td><td>{_fmt(pr[j])}</td><td>{_fmt(eta[j][0])}</td>"
                    for rho, pr, eta in sens.values()) + "</tr>")
            h.append("</table>")
            f = f"{REPORT_DIR}/kpi{i}_prcc.png"
            _fig_bars(kpi, params, sens, out / f)
            h.append(f"<img src='{f}' alt='PRCC and correlation-ratio bars'>")
    # ---- paired comparison
    paired = _paired(table, kpis, sw.gates)
    if paired:
        h.append("<h2>Paired comparison (the same draws)</h2><p>Per draw, the difference "
                 "b &minus; a of each KPI (of |KPI| where its gates judge |KPI|), over the "
                 "draws where both runs completed with a value; two-sided exact sign test and "
                 "Wilcoxon signed-rank test on those pairs. The draws where only one side has "
                 "a value (the other did not complete, or has none, e.g. never settled) are "
                 "not in the tests: they are counted in <i>only a</i> / <i>only b</i>, and "
                 "often decide the comparison.</p><table><tr>"
                 + "".join(f"<th>{c}</th>" for c in ("block", "a", "b", "KPI", "draws",
                                                      "pairs tested", "only a", "only b",
                                                      "neither", "median b&minus;a",
                                                      "mean b&minus;a", "b higher", "b lower",
                                                      "p sign", "p Wilcoxon")) + "</tr>")
        for e in paired:
            h.append("<tr>" + "".join(f"<td>{c}</td>" for c in (
                _e(f"{e['group']} / {Path(e['scenario']).stem}"), _e(e["a"]), _e(e["b"]),
                _e(e["kpi"]), e["draws"], e["n"], e["only_a"], e["only_b"], e["neither"],
                _fmt(e["median"]), _fmt(e["mean"]), e["b_higher"], e["b_lower"],
                _fmt(e["p_sign"]), _fmt(e["p_wilcoxon"]))) + "</tr>")
        h.append("</table>")
        f = f"{REPORT_DIR}/paired.png"
        _fig_paired(paired, out / f)
        h.append(f"<img src='{f}' alt='paired differences'>")
    h.append("</body></html>")
    path = out / REPORT_FILE
    path.write_text("\n".join(h), encoding="utf-8")
    return path


def main(argv: list[str] | None = None) -> int:
    """``python -m harness.batch.report DIR``: rewrite the report of a sweep folder."""
    from .gates import evaluate_probabilistic
    from .journal import load_plan
    from .table import PLAN_FILE, load_sweep_result
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m harness.batch.report DIR", file=sys.stderr)
        return 2
    try:
        sw, _, _ = load_plan(Path(args[0]), PLAN_FILE)
        table = load_sweep_result(args[0])
    except ValueError as exc:
        print(f"report: error: {exc}", file=sys.stderr)
        return 2
    # load_sweep_result made run_dir absolute (resolved): back to the folder's own relative
    # form (with a relative DIR, relative_to(DIR) raised ValueError, a traceback)
    root = Path(args[0]).resolve()
    table["run_dir"] = [str(Path(d).relative_to(root)) for d in table["run_dir"]]
    print(write_report(args[0], sw, table, evaluate_probabilistic(table, sw.gates)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
