"""``yak54-validate`` / ``airframe-validate``: run the four validation checks of an airframe,
print the tables, write ``report.md`` and its figures (the dossier).

Where: ``--out``; by default ``docs/validation`` for the YAK-54 and ``<DIR>/validation`` for
``--aircraft DIR`` (another airframe's dossier never lands on the YAK-54's).

Nothing of the user's is overwritten. The dossier is :data:`DOSSIER_FILES` and a manifest
(:data:`MANIFEST`, each file's sha256). A folder that is empty or new is written; one that
holds an earlier dossier has its dossier files replaced and nothing else touched; a dossier
file changed since it was written (a ``report.md`` edited by hand), a non-empty folder that
holds no dossier, or a file of the user's with a dossier file's name, are refused: one line,
exit 2, nothing written. A dossier older than manifests is recognised by its ``report.md``'s
title line.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

from harness import log, resources

#: The files a dossier consists of: what this command writes, and all it ever replaces.
DOSSIER_FILES = ("report.md", "modes.png", "servo_step.png", "servo_bode.png")
#: The dossier's manifest: what it wrote, with each file's sha256.
MANIFEST = ".airframe-validate-manifest.json"
#: The title line of a dossier's report.md (build_report's).
_TITLE = re.compile(r"^# .+ JSBSim model: validation report$")


class DossierFolderError(ValueError):
    """A folder the dossier must not be written into."""


def _earlier_dossier(out: Path) -> dict[str, str | None] | None:
    """The files an earlier dossier in ``out`` wrote (name -> sha256, None when it predates
    manifests), or None if the folder holds no dossier."""
    m = out / MANIFEST
    if m.exists():
        try:
            files = json.loads(m.read_text())["files"]
            if not (isinstance(files, dict) and set(files) <= set(DOSSIER_FILES)):
                raise ValueError("its files are not a dossier's")
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise DossierFolderError(f"--out {out}: {MANIFEST} cannot be read ({exc}); nothing "
                                     "was written -- move it away, or give another folder") \
                from None
        return files
    try:
        first = (out / "report.md").read_text(errors="replace").splitlines()[:1]
    except OSError:
        return None
    if first and _TITLE.match(first[0]):
        return {f: None for f in DOSSIER_FILES if (out / f).is_file()}
    return None


def check_out_folder(out: Path) -> None:
    """Raise :class:`DossierFolderError` if writing the dossier into ``out`` would overwrite
    something that is not an earlier dossier's (see the module docstring)."""
    from harness.sim.logs import file_sha256
    if out.exists() and not out.is_dir():
        raise DossierFolderError(f"--out {out}: is a file, not a folder")
    if not out.is_dir() or not any(out.iterdir()):
        return
    files = _earlier_dossier(out)
    if files is None:
        raise DossierFolderError(
            f"--out {out}: the folder is not empty and holds no earlier validation dossier "
            f"(no {MANIFEST}, no report.md of one); nothing was written -- give an empty or "
            "new folder")
    changed = [f for f, digest in files.items()
               if digest is not None and (out / f).is_file() and file_sha256(out / f) != digest]
    theirs = [f for f in DOSSIER_FILES if f not in files and (out / f).exists()]
    if changed:
        raise DossierFolderError(
            f"--out {out}: {', '.join(changed)} changed since the earlier dossier wrote "
            f"{'it' if len(changed) == 1 else 'them'} (sha256 differs from its {MANIFEST}); "
            "nothing was written -- move the file(s) away to keep them, then run again")
    if theirs:
        raise DossierFolderError(
            f"--out {out}: {', '.join(theirs)} {'is' if len(theirs) == 1 else 'are'} not the "
            "earlier dossier's but named as a file it writes; nothing was written -- move "
            "the file(s) away, or give another folder")


def write_manifest(out: Path) -> None:
    """List the dossier files now in ``out`` with their sha256 (:data:`MANIFEST`)."""
    from harness.sim.logs import file_sha256, git_commit
    files = {f: file_sha256(out / f) for f in DOSSIER_FILES if (out / f).is_file()}
    (out / MANIFEST).write_text(json.dumps({
        "written_by": "airframe-validate", "commit": git_commit(),
        "note": "airframe-validate replaces only these files, and only while their sha256 is "
                "the one below, when it writes here again", "files": files}, indent=1) + "\n")


#: The command's two names (``yak54-validate`` is the older); messages use the one typed.
PROGS = ("airframe-validate", "yak54-validate")


def _prog() -> str:
    name = Path(sys.argv[0]).name if sys.argv and sys.argv[0] else ""
    return name if name in PROGS else PROGS[0]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog=_prog(), description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=None,
                        help="folder for report.md and the figures (default docs/validation "
                        "for the YAK-54, DIR/validation for --aircraft DIR)")
    parser.add_argument("--aircraft", type=Path, default=None, metavar="DIR",
                        help="aircraft folder holding <folder name>.xml (default: the YAK-54)")
    parser.add_argument("--no-figures", action="store_true",
                        help="print the tables only; write nothing")
    log.add_log_level_option(parser)
    args = parser.parse_args(argv)
    log.configure(args.log_level)
    if args.out is None:
        args.out = (resources.docs_dir() / "validation" if args.aircraft is None
                    else args.aircraft / "validation")
    from harness.jsbsim.validation.report import build_report
    fig_dir = None if args.no_figures else args.out
    from harness.sim.logs import describe_os_error
    if args.aircraft is not None:
        from harness.jsbsim.airframe import aircraft_model_file, new_fdm
        try:
            aircraft_model_file(args.aircraft)
            new_fdm(0.005, args.aircraft)      # a model JSBSim cannot load: said before the checks
        except ValueError as exc:
            return _error(f"--aircraft {args.aircraft}: {exc}")
    made = False
    if fig_dir is not None:
        try:
            check_out_folder(fig_dir)
        except DossierFolderError as exc:
            return _error(str(exc))
        # the folder is made before the checks run, so that one which cannot be is said at once
        made = not fig_dir.exists()
        try:
            fig_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            return _error(f"--out {fig_dir}: expected a folder that can be written "
                          f"({describe_os_error(exc)})")
    from harness.jsbsim.airframe import AircraftLoadError, TrimError
    try:
        text = build_report(fig_dir, args.aircraft)
    except (TrimError, AircraftLoadError) as exc:
        # a model that loads but cannot be trimmed (or checked): one line, as run-scenario
        # says it; the folder made for it is removed if nothing was written into it
        if made and not any(fig_dir.iterdir()):
            fig_dir.rmdir()
        where = f"--aircraft {args.aircraft}" if args.aircraft is not None else "the YAK-54"
        return _error(f"{where}: {' '.join(str(exc).split())}")
    print(text)
    if not args.no_figures:
        try:
            (args.out / "report.md").write_text(text)
            write_manifest(args.out)
        except OSError as exc:
            return _error(describe_os_error(exc))
        print(f"wrote {args.out / 'report.md'} and figures")
    return 0


def _error(message: str) -> int:
    """One line on stderr, exit status 2 (bad input)."""
    print(f"{_prog()}: error: {message}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main())
