"""``yak54-validate``: run the four validation checks of the YAK-54 model, print the tables,
write ``docs/validation/report.md`` and its figures."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from harness import log, resources


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="yak54-validate", description=__doc__)
    parser.add_argument("--out", type=Path, default=resources.docs_dir() / "validation",
                        help="folder for report.md and the figures (default docs/validation)")
    parser.add_argument("--aircraft", type=Path, default=None, metavar="DIR",
                        help="aircraft folder holding <folder name>.xml (default: the YAK-54)")
    parser.add_argument("--no-figures", action="store_true",
                        help="print the tables only; write nothing")
    log.add_log_level_option(parser)
    args = parser.parse_args(argv)
    log.configure(args.log_level)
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
    if fig_dir is not None:
        # the folder is made before the checks run, so that one which cannot be is said at once
        try:
            fig_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            return _error(f"--out {fig_dir}: expected a folder that can be written "
                          f"({describe_os_error(exc)})")
    text = build_report(fig_dir, args.aircraft)
    print(text)
    if not args.no_figures:
        try:
            (args.out / "report.md").write_text(text)
        except OSError as exc:
            return _error(describe_os_error(exc))
        print(f"wrote {args.out / 'report.md'} and figures")
    return 0


def _error(message: str) -> int:
    """One line on stderr, exit status 2 (bad input)."""
    print(f"yak54-validate: error: {message}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main())
