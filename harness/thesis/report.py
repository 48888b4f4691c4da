"""``thesis-report``: fly the thesis's flight-test programme and compare it with the thesis.

    thesis-report [--out DIR] [--workers N] [--only NAME ...] [--publish DIR]
                  [--run-timeout S] [--kpi-module MOD ...]

The runs (:mod:`harness.thesis.programme`: every scenario in ``scenarios/``, chapters 4, 6
and 7, plus the variants the comparison needs) fly through the project's one executor
(:mod:`harness.batch.executor`), each on a worker process. For each run the numbers the thesis
states (:mod:`harness.thesis.targets`, the one place that holds them and their tolerances)
are put beside ours (the run's ``metrics.json``: every KPI of :mod:`harness.kpi`) with the
tolerance, the verdict and the known cause of a difference, and the run's figures are
linked. ``DIR`` receives ``report.md``, ``report.html``, ``summary.json``, ``figures/`` (a
small copy of each run's figure set) and ``runs/<label>/`` (each run's directory).
``--publish`` copies the report and its figures (not the telemetry) to another folder, e.g.
``docs/thesis-report``.

Nothing of the user's is deleted. Each report writes a manifest (:data:`MANIFEST`: every file
it wrote, with its sha256). ``--out`` or ``--publish`` into a folder that holds an earlier
report replaces that report: the files its manifest lists are removed first (so old and new
never mix), and nothing else in the folder is touched, inside its run folders and
``figures/`` too; a file the user put there is never taken into the next manifest, whatever
its name, and one that has the name of a file the report writes (its own
``figures/<label>__errors.png``, a ``run.log`` in a run folder) makes the report refuse the
folder rather than overwrite it. A listed file whose sha256 has changed (a ``report.md`` edited by hand) makes the
report refuse the folder, as does a non-empty folder that is not an earlier report or a
manifest that cannot be read: one line, exit 2, the folder left as it was. A report written
before manifests existed is recognised by its ``summary.json`` and its files are the ones it
names; one whose manifest lists no hashes replaces its files as listed.
"""
from __future__ import annotations

import argparse
import html
import json
import math
import shutil
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

# the comparison (re-exported: the report's API is compare + write_report)
from harness.thesis.compare import (Row, _count, _pins_sentence, compare,  # noqa: F401
                                    compare_orderings, cy0_effect, pinned_verdict)
from harness.sim.logs import RUN_FIGURES, RUN_FOLDER_FILES
from harness.thesis.programme import programme, run_programme

#: Figures of each run copied into the report (the thesis's figure set for that scenario).
REPORT_FIGURES = RUN_FIGURES
#: Figures kept per run when the report is published (keeps the committed set small).
PUBLISH_FIGURES = ("ground_track.png", "errors.png", "vertical.png")
#: The manifest a report writes into its folder: what it wrote, so that only that is replaced.
MANIFEST = ".thesis-report-manifest.json"
#: Files of a report at the top of its folder.
REPORT_FILES = ("report.md", "report.html", "summary.json")


class ReportFolderError(ValueError):
    """A folder the report must not write into (not empty and not an earlier report)."""


def _copy_figures(records, out: Path, names: Sequence[str]) -> dict[str, list[str]]:
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    got: dict[str, list[str]] = {}
    for rec in records:
        lst = []
        for f in rec.get("figures", []):
            if f not in names:
                continue
            if not rec.get("out_dir"):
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


_ROW_HEADER = ("quantity", "thesis", "ours", "tolerance", "independent value",
               "our pinned band", "verdict", "source", "why this tolerance")


def _run_dir_in(run_dir: str | None, report_dir: Path) -> str | None:
    """A run's folder as the report's summary.json records it: relative to the report's
    folder when it is inside it (``runs/<label>``), else None (a published report holds no
    runs: it recorded the temporary folder it was made in, /tmp/... )."""
    if not run_dir:
        return None
    try:
        return Path(run_dir).resolve().relative_to(report_dir.resolve()).as_posix()
    except ValueError:
        return None


def _run_dir_of(rec: Mapping[str, Any], report_dir: Path) -> Path | None:
    """Where a summary.json record's run folder is (relative ones: from the report's folder)."""
    d = rec.get("out_dir")
    if not d:
        return None
    return Path(d) if Path(d).is_absolute() else report_dir / d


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
             "independent value when there is one, and always against our own value pinned "
             "from seeds 1-5 in `harness/thesis/pins.json`, so that getting worse fails), "
             "`reported` (the thesis's number belongs to something our scenario cannot share) "
             "or `FAIL`." + _pins_sentence())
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
        table_rows = [(r.quantity, r.thesis, r.ours, r.tolerance, r.reference, r.pinned,
                       r.verdict, r.source, r.reason) for r in rows[lbl]]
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
               "runs": [dict(r, out_dir=_run_dir_in(r.get("out_dir"), out)) for r in records]}
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=_json_default))
    return md_path, html_path


def _json_default(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return str(v)


# --------------------------------------------------------------------------------------------
# The report's folder: what it wrote (manifest), and only that replaced
# --------------------------------------------------------------------------------------------

#: Version of the manifest's layout: 2 lists every file with its sha256.
MANIFEST_FORMAT = 2


def _manifest(folder: Path) -> dict[str, str | None] | None:
    """The files the folder's manifest lists, ``{rel: sha256 or None}``; None without one. A
    manifest that cannot be read raises :class:`ReportFolderError` (it is there, so the
    folder is a report's, but what it wrote is unknown: nothing may be replaced)."""
    man = folder / MANIFEST
    if not man.is_file():
        return None
    try:
        doc = json.loads(man.read_text())
        if doc.get("format") == MANIFEST_FORMAT:
            files = {str(k): (None if v is None else str(v)) for k, v in doc["files"].items()}
        else:                        # the first layout: a list of entries, no hashes
            files = {str(e): None for e in doc["entries"]}
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ReportFolderError(
            f"{folder}: its {MANIFEST} cannot be read ({type(exc).__name__}: {exc}), so what "
            "the earlier report wrote is unknown; nothing was written or deleted -- give an "
            "empty or new folder") from None
    return files


def earlier_report_entries(folder: str | Path) -> dict[str, str | None] | None:
    """What an earlier report wrote into ``folder``: relative POSIX path -> its sha256 when
    the report recorded one (None: a report older than hashes); None if the folder holds no
    earlier report. From its :data:`MANIFEST`; a report older than manifests is recognised by
    its ``summary.json`` (commit, totals, runs) and its files are the ones it names (report
    files, ``figures/<label>__<figure>``, the run files of ``runs/<label>``). A directory
    entry of the first manifest layout (``runs/<label>``) stands for the run files in it
    (:data:`harness.sim.logs.RUN_FOLDER_FILES`), not for whatever else is there."""
    d = Path(folder)
    files = _manifest(d)
    if files is None:
        try:
            summary = json.loads((d / "summary.json").read_text())
            labels = [str(r["label"]) for r in summary["runs"]]
            if not {"commit", "totals"} <= set(summary):
                return None
        except (OSError, ValueError, KeyError, TypeError):
            return None
        files = {f: None for f in REPORT_FILES if (d / f).is_file()}
        files.update({f"figures/{lbl}__{f}": None for lbl in labels for f in REPORT_FIGURES
                      if (d / "figures" / f"{lbl}__{f}").is_file()})
        files.update({f"runs/{lbl}": None for lbl in labels if (d / "runs" / lbl).is_dir()})
    out: dict[str, str | None] = {}
    for rel, digest in files.items():
        p = _inside(d, rel)
        if p is not None and p.is_dir() and not p.is_symlink():
            out.update({f"{rel}/{n}": None for n in RUN_FOLDER_FILES if (p / n).is_file()})
        else:
            out[rel] = digest
    out[MANIFEST] = None
    return out


def _inside(folder: Path, rel: str) -> Path | None:
    """``folder / rel`` if it stays inside ``folder`` (a manifest is data, not trusted)."""
    p = Path(rel)
    if p.is_absolute() or ".." in p.parts or not p.parts:
        return None
    return folder / p


def _check_can_make(folder: str | Path, option: str) -> None:
    """ReportFolderError unless ``folder`` exists or can be created: a folder that is made to
    check is removed again (with its parents made for it), so that nothing is left when the
    runs are stopped, and an impossible ``--publish`` is said before an hour of flights."""
    from harness.sim.logs import describe_os_error
    d = Path(folder)
    if d.is_dir():
        return
    made, p = [], d
    while not p.exists() and p != p.parent:
        made.append(p)
        p = p.parent
    try:
        d.mkdir(parents=True)
    except OSError as exc:
        raise ReportFolderError(f"{option} {d}: expected a folder that can be created "
                                f"({describe_os_error(exc)})") from None
    for q in made:                 # innermost first: only what this check created
        try:
            q.rmdir()
        except OSError:
            break


def check_report_folder(folder: str | Path, option: str) -> dict[str, str | None]:
    """What writing a report into ``folder`` will replace; raises :class:`ReportFolderError`
    for a non-empty folder that is not an earlier report, or one whose files the user has
    changed since the report wrote them (their sha256 differs): nothing is touched."""
    from harness.sim.logs import file_sha256
    d = Path(folder)
    if d.exists() and not d.is_dir():
        raise ReportFolderError(f"{option} {d}: is a file, not a folder")
    if not d.exists() or not any(d.iterdir()):
        return {}
    try:
        entries = earlier_report_entries(d)
    except ReportFolderError as exc:
        raise ReportFolderError(f"{option} {exc}") from None
    if entries is None:
        raise ReportFolderError(
            f"{option} {d}: the folder is not empty and holds no earlier report (no {MANIFEST} "
            "or summary.json); nothing was written or deleted -- give an empty or new folder")
    changed = [rel for rel, digest in entries.items() if digest is not None
               and (p := _inside(d, rel)) is not None and p.is_file()
               and file_sha256(p) != digest]
    if changed:
        raise ReportFolderError(
            f"{option} {d}: {', '.join(changed[:3])}{' ...' if len(changed) > 3 else ''} "
            f"changed since the earlier report wrote {'it' if len(changed) == 1 else 'them'} "
            "(sha256 differs from its manifest); nothing was written or deleted -- move the "
            "changed file(s) away to keep them, then run again")
    return entries


def check_no_clash(folder: str | Path, option: str, entries: Mapping[str, str | None],
                   labels: Sequence[str], figures: Sequence[str] = REPORT_FIGURES,
                   with_runs: bool = True) -> None:
    """Raise :class:`ReportFolderError` if a file of the user's in ``folder`` (one the earlier
    report, ``entries``, did not write) has the name of a file this report writes: the
    report files, ``figures/<label>__<figure>`` and (``with_runs``) the files a run writes
    into ``runs/<label>/``. Such a file was overwritten; now nothing is touched."""
    d = Path(folder)
    theirs = files_in(d) - set(entries)
    ours = set(REPORT_FILES) | {MANIFEST} | {f"figures/{lbl}__{f}" for lbl in labels
                                            for f in figures}
    if with_runs:
        ours |= {f"runs/{lbl}/{f}" for lbl in labels for f in RUN_FOLDER_FILES}
    clash = sorted(theirs & ours)
    if clash:
        raise ReportFolderError(
            f"{option} {d}: {', '.join(clash[:3])}{' ...' if len(clash) > 3 else ''} "
            f"{'is' if len(clash) == 1 else 'are'} not the earlier report's (not in its "
            f"{MANIFEST}) but named as a file this report writes; nothing was written or "
            "deleted -- move the file(s) away, or give another folder")


def clear_earlier_report(folder: str | Path, entries: Mapping[str, str | None]) -> int:
    """Remove the files an earlier report wrote (``entries``, from
    :func:`check_report_folder`) from ``folder``; returns how many.

    Only listed files go, never a folder with anything of the user's in it: ``runs/<label>``,
    ``runs/`` and ``figures/`` are removed only when nothing else is left in them.
    """
    d = Path(folder)
    n = 0
    dirs: set[Path] = set()
    for rel in entries:
        p = _inside(d, rel)
        if p is None:
            continue
        if p.is_symlink() or p.is_file():
            p.unlink()
            n += 1
            dirs.update(q for q in p.parents if q != d and d in q.parents)
    for s in sorted(dirs, key=lambda q: len(q.parts), reverse=True):   # deepest first
        if s.is_dir() and not s.is_symlink() and not any(s.iterdir()):
            s.rmdir()
    return n


def files_in(folder: str | Path) -> set[str]:
    """Every file under ``folder``, relative POSIX paths (what a report must not claim)."""
    d = Path(folder)
    return {p.relative_to(d).as_posix() for p in d.rglob("*") if p.is_file()} if d.is_dir() \
        else set()


def write_manifest(folder: str | Path, records: Sequence[Mapping[str, Any]],
                   with_runs: bool, not_ours: set[str] = frozenset()) -> Path:
    """Write :data:`MANIFEST`: every file the report wrote, with its sha256: the report
    files, its figures (``figures/<label>__<figure>``) and (``with_runs``) the files of its
    run folders; ``not_ours`` (files that were in the folder before the report wrote, from
    :func:`files_in`) are never listed, whatever their name."""
    from harness.sim.logs import file_sha256, git_commit
    d = Path(folder)
    labels = [str(r["label"]) for r in records]
    rels = [f for f in REPORT_FILES if (d / f).is_file()]
    rels += [f"figures/{lbl}__{f}" for lbl in labels for f in REPORT_FIGURES
             if (d / "figures" / f"{lbl}__{f}").is_file()]
    if with_runs:
        here = files_in(d)
        rels += sorted(r for r in here if any(r.startswith(f"runs/{lbl}/") for lbl in labels))
    files = {r: file_sha256(d / r) for r in rels if r not in not_ours}
    doc = {"written_by": "thesis-report", "commit": git_commit(), "format": MANIFEST_FORMAT,
           "note": "thesis-report replaces only these files, and only while their sha256 is "
                   "the one below, when it writes here again",
           "files": files}
    path = d / MANIFEST
    path.write_text(json.dumps(doc, indent=1) + "\n")
    return path


def publish(out_dir: str | Path, dest: str | Path,
            figures: Sequence[str] = PUBLISH_FIGURES) -> int:
    """Copy report.md/html and a small figure set of ``out_dir`` to ``dest`` (no telemetry).

    An earlier report in ``dest`` is replaced (only what its manifest lists); a non-empty
    ``dest`` that is not an earlier report raises :class:`ReportFolderError`, untouched.
    Returns how many entries of the earlier report were replaced.
    """
    src, dst = Path(out_dir), Path(dest)
    summary = json.loads((src / "summary.json").read_text())
    for rec in summary["runs"]:               # its run folders, wherever src is now
        d = _run_dir_of(rec, src)
        rec["out_dir"] = None if d is None else str(d)
    entries = check_report_folder(dst, "--publish")
    check_no_clash(dst, "--publish", entries, [str(r["label"]) for r in summary["runs"]],
                   figures, with_runs=False)
    n = clear_earlier_report(dst, entries)
    theirs = files_in(dst)            # what is left is the user's: never claimed
    dst.mkdir(parents=True, exist_ok=True)
    records = summary["runs"]
    write_report(records, dst, figures=figures, wall_time_s=summary.get("wall_time_s") or math.nan)
    write_manifest(dst, records, with_runs=False, not_ours=theirs)
    return n


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``thesis-report``; returns 0 when no comparison FAILs, else 1."""
    from harness import log
    p = argparse.ArgumentParser(prog="thesis-report", description=(
        "Fly the thesis's flight-test programme (chapters 4, 6, 7) in parallel and write a "
        "Markdown and an HTML comparison with the thesis."))
    p.add_argument("--out", default="runs/thesis-report", metavar="DIR", type=log.folder_option,
                   help="output folder (default runs/thesis-report)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes (default: the machine's cores)")
    p.add_argument("--only", nargs="+", metavar="NAME", help="fly only these runs")
    p.add_argument("--publish", metavar="DIR", type=log.folder_option, help="also copy the report and a small "
                   "figure set to DIR (e.g. docs/thesis-report)")
    p.add_argument("--run-timeout", type=float, default=None, metavar="S",
                   help="wall-clock limit of one run, s (a run over it is recorded 'timeout')")
    p.add_argument("--kpi-module", nargs="+", default=[], metavar="MOD",
                   help="modules of your own KPIs (harness.kpi.kpi), loaded in every worker")
    log.add_log_level_option(p)
    a = p.parse_args(argv)
    log.configure(a.log_level)
    if a.workers is not None and a.workers < 1:
        print("thesis-report: error: --workers must be >= 1", file=sys.stderr)
        return 2
    if a.run_timeout is not None and not a.run_timeout > 0:
        print("thesis-report: error: --run-timeout must be > 0 s", file=sys.stderr)
        return 2
    try:
        runs = programme(a.only)
        from harness.kpi import load_kpi_modules
        load_kpi_modules(a.kpi_module)
    except ValueError as exc:
        print(f"thesis-report: error: {exc}", file=sys.stderr)
        return 2
    try:        # both folders checked before anything flies or is deleted
        labels = [r.label for r in runs]
        out_entries = check_report_folder(a.out, "--out")
        check_no_clash(a.out, "--out", out_entries, labels)
        if a.publish:
            pub_entries = check_report_folder(a.publish, "--publish")
            check_no_clash(a.publish, "--publish", pub_entries, labels, PUBLISH_FIGURES,
                           with_runs=False)
            _check_can_make(a.publish, "--publish")
    except ReportFolderError as exc:
        print(f"thesis-report: error: {exc}", file=sys.stderr)
        return 2
    try:        # a folder that cannot be made is said before anything flies
        (Path(a.out) / "runs").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        from harness.sim.logs import describe_os_error
        print(f"thesis-report: error: --out {a.out}: expected a folder that can be written "
              f"({describe_os_error(exc)})", file=sys.stderr)
        return 2
    if out_entries:
        n = clear_earlier_report(a.out, out_entries)
        print(f"replacing the earlier report in {a.out} ({n} files it wrote; nothing else "
              "touched)", flush=True)
    theirs = files_in(a.out)          # what is left is the user's: never claimed
    t0 = time.perf_counter()

    def progress(done, total, rec):
        print(f"[{done:>2}/{total}] {rec['label']:<30} {rec['status']:<10} "
              f"{rec['wall_time_s']:6.1f} s", flush=True)
    from harness import stops
    from harness.batch.executor import Stopped, stop_on_signals
    # Ctrl-C, SIGTERM or SIGHUP stop the runs; after the first, the others are ignored
    # until what is written is listed (the next report here replaces it) or, after the
    # runs, until the report is written
    with stop_on_signals() as restore_signals:
        try:
            records = run_programme(runs, a.out, a.workers, progress=progress,
                                    run_timeout_s=a.run_timeout, kpi_modules=a.kpi_module)
        except Stopped as exc:
            with stops.ignored():
                write_manifest(a.out, [{"label": r.label} for r in runs], with_runs=True,
                               not_ours=theirs)
            flown = sum(rec is not None for rec in exc.results)
            print(f"thesis-report: stopped by {exc.cause}: {flown} of {len(runs)} runs flown, "
                  f"no report written; their folders are in {Path(a.out) / 'runs'} (listed "
                  f"in {MANIFEST}: thesis-report replaces them when it writes there again)",
                  file=sys.stderr)
            if argv is None:
                stops.ignore_from_now()      # the command leaves now
            else:
                restore_signals()
            return 130
    try:
        with stops.ignored():
            md, htm = write_report(records, a.out, wall_time_s=time.perf_counter() - t0)
            write_manifest(a.out, records, with_runs=True, not_ours=theirs)
            if a.publish:
                try:
                    publish(a.out, a.publish)
                except ReportFolderError as exc:     # the folder changed while the runs flew
                    print(f"thesis-report: error: {exc}", file=sys.stderr)
                    return 2
                except OSError as exc:               # e.g. the disk filled meanwhile
                    from harness.sim.logs import describe_os_error
                    print(f"thesis-report: error: --publish {a.publish}: expected a folder "
                          f"that can be written ({describe_os_error(exc)}); the report is in "
                          f"{a.out}", file=sys.stderr)
                    return 2
    finally:
        restore_signals()
    if argv is None:
        stops.ignore_from_now()   # every file is written: a stop would only cut the summary
    print(f"report    {md}\n          {htm}")
    fails = sum(_count(r)["FAIL"] for r in compare(records).values())
    fails += _count(compare_orderings(records))["FAIL"]
    return 0 if fails == 0 else 1


if __name__ == "__main__":      # python -m harness.thesis.report: the command itself
    from harness.commands import _run
    sys.exit(_run("thesis-report", main, None))
