"""``smc-design``: the thesis's design computations from the command line.

Subcommands: ``lateral`` (Table 6.2, (6.31); circles (6.33) with ``--circle-radius``),
``longitudinal`` (Table 7.1, (7.17)), ``gains`` ((6.17), (6.20), (6.27), (6.29), (7.11)),
``tables`` (Tables 4.1, 4.2) and ``all``. ``--json`` prints machine-readable results;
``--plot DIR`` also writes the design figures as PNG.
"""
from __future__ import annotations

import argparse
import json
import logging
import math
import sys
import tempfile
from pathlib import Path

from . import gains, lateral, longitudinal, tables

#: Ground speed at which (6.17) gives the thesis's k bounds (section 6.3.2 does not state
#: it; 32 m/s reproduces 0.238 and 0.06, see docs/guidance/README.md).
V_REACH_M_S = 32.0
#: Speed of the boundedness checks (6.20), (6.29): the design speed of (6.31).
V_BOUND_M_S = 35.0
#: χ̇p of the smallest loiter circle (R = 400 m), section 6.3.2 and 7.5.1.
CHIPDOT_400_RAD_S = 0.0875


def _lateral(a) -> dict:
    rows = []
    for y0 in a.y0:
        if a.circle_radius is not None:
            m = lateral.circle_path_length_map(y0, a.circle_radius, v_m_s=a.v, g_m_s2=a.g,
                                               budget=a.budget if a.budget else 0.1)
            s = lateral.summarise(m)
            d = s.as_dict()
            d["length_chosen_0.7_0.002_m"] = round(m.at(0.7, 0.002), 1)
        else:
            m = lateral.lateral_path_length_map(y0, v_m_s=a.v, g_m_s2=a.g,
                                                budget=a.budget if a.budget else 0.5)
            s = lateral.summarise(m)
            d = s.as_dict()
            t = lateral.TABLE_6_2.get(abs(float(y0)))
            if t is not None:
                d["thesis"] = dict(best=list(t["best"]), length_range_m=list(t["length_range_m"]),
                                   near_optimum=dict(c1=list(t["near"][0]), c2=list(t["near"][1])))
                d["length_at_thesis_pair_m"] = round(m.at(*t["best"]), 1)
        rows.append(d)
    return dict(kind="circle" if a.circle_radius is not None else "straight", rows=rows)


def _longitudinal(a) -> dict:
    if a.z0 is None:
        rows = longitudinal.table_7_1(n_max=a.n_max, reading=a.reading, v_m_s=a.v, g_m_s2=a.g)
    else:
        rows = []
        for z0 in a.z0:
            m = longitudinal.vertical_path_length_map(z0, a.gamma_p, n_max=a.n_max,
                                                      reading=a.reading, v_m_s=a.v, g_m_s2=a.g)
            c3, c4, length = m.best()
            rows.append(dict(z0_m=z0, gammap_deg=a.gamma_p, best=[c3, c4],
                             best_length_m=round(length, 1)))
    return dict(n_max=a.n_max, reading=a.reading,
                readings_note=("flight-path bound read as gamma_min <= gamma_p + gamma_e <= "
                               "gamma_max; load factor bound n_max (text: 2 g; printed: 1.6)"),
                rows=rows)


def _gains(a) -> dict:
    r = {}
    k_s = gains.k_min_reachability(a.c1, a.c2, a.v_reach, a.g)
    b = gains.boundedness_check(a.c1, a.c2, a.k, a.v_bound, phi_max_rad=math.radians(a.phi_max_deg),
                                g_m_s2=a.g)
    r["straight"] = dict(c1=a.c1, c2=a.c2, v_reach_m_s=a.v_reach, k_min_6_17=round(k_s, 4),
                         thesis_k_min=0.238, k=a.k, v_bound_m_s=a.v_bound,
                         bounded_6_20=b.holds, lhs_max=round(float(b.lhs.max()), 6),
                         rhs=round(b.rhs, 6), ye_at_max_m=b.ye_at_max_m, thesis_ye_at_max_m=55.0,
                         k_max_6_27_c1_eq_1=round(gains.k_max_c1_one(a.c2, a.v_bound,
                                                  phi_max_rad=math.radians(a.phi_max_deg),
                                                  g_m_s2=a.g), 4))
    k_lo = gains.k_min_reachability(a.c1c, a.c2c, a.v_reach, a.g, a.chipdot)
    k_hi = gains.k_max_conservative(a.c1c, a.c2c, a.v_bound, a.chipdot,
                                    math.radians(a.phi_max_deg), a.g)
    r["circle"] = dict(c1=a.c1c, c2=a.c2c, chipdot_rad_s=a.chipdot, k_min_6_17=round(k_lo, 4),
                       k_max_6_29=round(k_hi, 4), thesis_window=[0.06, 0.212])
    r["mimo_7_11"] = dict(k_delta1_min=round(gains.k_delta_min(a.c1c, a.c2c, a.v_min, a.v_max,
                                                              a.v_err, a.chipdot), 4),
                          k_delta2_min=round(gains.k_delta_min(a.c3, a.c4, a.v_min, a.v_max,
                                                              a.v_err, 0.0), 4),
                          thesis=[0.0286, 1.1749])
    return r


def _tables(a) -> dict:
    return dict(table_4_1_km={str(k): round(v, 3) for k, v in tables.table_4_1().items()},
                table_4_2_deg=[[round(v, 4) for v in row] for row in tables.table_4_2()],
                thesis_4_2_deg=[list(r) for r in tables.TABLE_4_2])


def _print_text(name, res):
    print(f"== {name}")
    if name == "lateral":
        for d in res["rows"]:
            t = d.get("thesis")
            line = (f"y0 {d['y0_m']:>7.0f} m: best ({d['best'][0]:.2f}, {d['best'][1]:.4f}) "
                    f"length {d['best_length_m']:.0f} m, range {d['length_range_m'][0]:.0f}-"
                    f"{d['length_range_m'][1]:.0f} m, near c1 {d['near_optimum']['c1']} "
                    f"c2 {d['near_optimum']['c2']}")
            print(line)
            if t:
                print(f"   thesis: best {tuple(t['best'])}, range {t['length_range_m'][0]:.0f}-"
                      f"{t['length_range_m'][1]:.0f} m (our length at the thesis pair "
                      f"{d['length_at_thesis_pair_m']:.0f} m)")
            if "length_chosen_0.7_0.002_m" in d:
                print(f"   length with the flown (0.7, 0.002): {d['length_chosen_0.7_0.002_m']} m")
    elif name == "longitudinal":
        print(f"n_max {res['n_max']}, reading {res['reading']}: {res['readings_note']}")
        for d in res["rows"]:
            t = d.get("thesis")
            s = (f"z0 {d['z0_m']:>5.0f} m γp {d['gammap_deg']:>4.0f}°: best ({d['best'][0]:.2f}, "
                 f"{d['best'][1]:.2f}) {d['best_length_m']:.0f} m")
            if t:
                s += (f" | thesis ({t['best'][0]:.2f}, {t['best'][1]:.2f}) {t['best_length_m']:.0f} m"
                      f" | with (0.17, 0.69): ours {d['length_chosen_m']:.0f} m"
                      f"{'' if d['chosen_admissible'] else ' (violates n_max)'}, thesis "
                      f"{t['length_chosen_m']:.0f} m")
            print(s)
    else:
        print(json.dumps(res, indent=1))


#: Least |y0| and |z0| the path-length maps integrate from, m (their ``y_end_m``, ``z_end_m``).
MIN_OFFSET_M = 1.0
#: Largest |y0| and |z0|, m: the maps integrate on a metre grid (1e300 m asked numpy for an
#: array it cannot make), and 100 km is past any offset a guidance law is designed for.
MAX_OFFSET_M = 1.0e5

#: Options that must be finite and > 0 (attribute, option).
_POSITIVE = (("v", "--v"), ("g", "--g"), ("circle_radius", "--circle-radius"),
             ("budget", "--budget"), ("n_max", "--n-max"), ("c1", "--c1"), ("c2", "--c2"),
             ("k", "--k"), ("c1c", "--c1c"), ("c2c", "--c2c"), ("c3", "--c3"), ("c4", "--c4"),
             ("v_reach", "--v-reach"), ("v_bound", "--v-bound"), ("v_min", "--v-min"),
             ("v_max", "--v-max"), ("phi_max_deg", "--phi-max-deg"))
#: Options that must be finite and >= 0.
_NON_NEGATIVE = (("chipdot", "--chipdot"), ("v_err", "--v-err"))


def _bad_option(a) -> str | None:
    """The first option of ``a`` with a value the design computations cannot use, as one
    line naming it; None when every value is usable."""
    for attr, opt in (("y0", "--y0"), ("z0", "--z0")):
        for v in getattr(a, attr, None) or ():
            if not (math.isfinite(v) and MIN_OFFSET_M < abs(v) <= MAX_OFFSET_M):
                return (f"{opt} {v:g}: expected a finite initial offset with "
                        f"{MIN_OFFSET_M:g} m < |{opt[2:]}| <= {MAX_OFFSET_M:g} m")
    for attr, opt in _POSITIVE:
        v = getattr(a, attr, None)
        if v is not None and not (math.isfinite(v) and v > 0):
            return f"{opt} {v:g}: expected a finite value > 0"
    for attr, opt in _NON_NEGATIVE:
        v = getattr(a, attr, None)
        if v is not None and not (math.isfinite(v) and v >= 0):
            return f"{opt} {v:g}: expected a finite value >= 0"
    for attr, opt, eq in (("c1", "--c1", "(5.1)"), ("c1c", "--c1c", "(5.1)"),
                          ("c3", "--c3", "(5.2)")):
        v = getattr(a, attr, None)
        if v is not None and v > 1.0:
            # |chi_e| <= pi/2 (and |gamma_e| likewise) needs c <= 1: the laws refuse more
            return f"{opt} {v:g}: expected at most 1 (the surface {eq} keeps |error angle| " \
                   "<= 90 deg only for c <= 1; the laws refuse more)"
    v = getattr(a, "phi_max_deg", None)
    if v is not None and v >= 90:
        return f"--phi-max-deg {v:g}: expected a bank limit below 90 deg"
    v = getattr(a, "gamma_p", None)
    if v is not None and not (math.isfinite(v) and abs(v) < 90):
        return f"--gamma-p {v:g}: expected a finite path angle within (-90, 90) deg"
    if getattr(a, "v_min", None) is not None and a.v_min > a.v_max:
        return f"--v-min {a.v_min:g}: expected at most --v-max {a.v_max:g}"
    if getattr(a, "v_err", None) is not None and getattr(a, "v_min", None) is not None \
            and a.v_err >= a.v_min:
        # (7.11)'s Ṽ is an error on the airspeed: one as large as the slowest airspeed
        # (a negative airspeed inside the band) is no speed error the bound was made for
        return f"--v-err {a.v_err:g}: expected an airspeed error below --v-min {a.v_min:g}"
    return None


def _plot_dir_error(folder: str) -> str | None:
    """Why figures cannot be written to ``folder`` (created if needed), or None."""
    if Path(folder).exists() and not Path(folder).is_dir():
        return f"--plot {folder}: expected a folder for the figures, got a file"
    try:
        Path(folder).mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        return f"--plot {folder}: cannot write figures there: {exc.strerror or exc}"
    return None


#: Levels of ``--log-level`` (the standard ``logging`` names).
LOG_LEVELS = ("debug", "info", "warning", "error", "critical")


def _common_options(parser: argparse.ArgumentParser, defaults: bool) -> None:
    """Options accepted before and after the subcommand.

    The subcommand's copies default to SUPPRESS, so that ``smc-design --json lateral`` is not
    reset by the subparser's own default and ``smc-design lateral --json`` works too.
    """
    d = (lambda v: v) if defaults else (lambda v: argparse.SUPPRESS)
    parser.add_argument("--json", action="store_true", default=d(False), help="print JSON")
    parser.add_argument("--plot", metavar="DIR", default=d(None),
                        help="also write the design figures (PNG) to DIR")
    parser.add_argument("--log-level", choices=LOG_LEVELS, default=d("warning"),
                        help="diagnostics on stderr from this level up (default warning)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="smc-design", description=__doc__.splitlines()[0])
    _common_options(ap, defaults=True)
    common = argparse.ArgumentParser(add_help=False)
    _common_options(common, defaults=False)
    sub = ap.add_subparsers(dest="cmd", required=True)

    p = sub.add_parser("lateral", parents=[common],
                       help="path-length criterion (6.31) / (6.33), Table 6.2")
    p.add_argument("--y0", type=float, nargs="+", default=[200.0, 500.0, 1000.0, 2500.0])
    p.add_argument("--circle-radius", type=float, default=None, help="circle case (6.33), m")
    p.add_argument("--v", type=float, default=35.0)
    p.add_argument("--g", type=float, default=9.8)
    p.add_argument("--budget", type=float, default=None, help="roll budget (0.5 straight, 0.1 circle)")

    p = sub.add_parser("longitudinal", parents=[common],
                       help="path-length criterion (7.17), Table 7.1")
    p.add_argument("--z0", type=float, nargs="+", default=None)
    p.add_argument("--gamma-p", type=float, default=0.0, help="deg")
    p.add_argument("--n-max", type=float, default=2.0)
    p.add_argument("--reading", choices=longitudinal.READINGS, default="corrected")
    p.add_argument("--v", type=float, default=35.0)
    p.add_argument("--g", type=float, default=9.8)

    p = sub.add_parser("gains", parents=[common],
                       help="gain bounds (6.17), (6.20), (6.27), (6.29), (7.11)")
    p.add_argument("--c1", type=float, default=0.9)
    p.add_argument("--c2", type=float, default=0.012)
    p.add_argument("--k", type=float, default=0.24)
    p.add_argument("--c1c", type=float, default=0.7, help="circle c1")
    p.add_argument("--c2c", type=float, default=0.002, help="circle c2")
    p.add_argument("--c3", type=float, default=0.17)
    p.add_argument("--c4", type=float, default=0.69)
    p.add_argument("--chipdot", type=float, default=CHIPDOT_400_RAD_S)
    p.add_argument("--v-reach", type=float, default=V_REACH_M_S)
    p.add_argument("--v-bound", type=float, default=V_BOUND_M_S)
    p.add_argument("--v-min", type=float, default=30.0)
    p.add_argument("--v-max", type=float, default=40.0)
    p.add_argument("--v-err", type=float, default=5.0)
    p.add_argument("--phi-max-deg", type=float, default=35.0)
    p.add_argument("--g", type=float, default=9.8)

    sub.add_parser("tables", parents=[common], help="Tables 4.1 and 4.2")
    sub.add_parser("all", parents=[common], help="everything above with thesis defaults")
    a = ap.parse_args(argv)
    logging.basicConfig(level=a.log_level.upper(), format="%(levelname)s %(name)s: %(message)s")
    bad = _bad_option(a) or (_plot_dir_error(a.plot) if a.plot else None)
    if bad:
        print(f"smc-design: error: {bad}", file=sys.stderr)
        return 2
    try:
        out = _compute(ap, a)
    except ValueError as exc:       # a combination the design maps cannot use
        print(f"smc-design: error: {a.cmd}: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"smc-design: error: --plot {exc.filename or a.plot}: cannot write figures: "
              f"{exc.strerror or exc}", file=sys.stderr)
        return 2
    if a.json:
        json.dump(out, sys.stdout, indent=1)
        print()
    else:
        for k, v in out.items():
            if k == "lateral_circle":
                _print_text("lateral", v)
            elif k == "figures":
                print("== figures\n" + "\n".join(v))
            else:
                _print_text(k, v)
    return 0


def _compute(ap: argparse.ArgumentParser, a) -> dict:
    """The results of the subcommand ``a.cmd`` (and the figures, with ``--plot``)."""
    out = {}
    if a.cmd in ("lateral", "all"):
        la = a if a.cmd == "lateral" else ap.parse_args(["lateral"])
        out["lateral"] = _lateral(la)
        if a.cmd == "all":
            out["lateral_circle"] = _lateral(ap.parse_args(
                ["lateral", "--circle-radius", "400", "--y0", "-700", "-550", "-200", "200"]))
    if a.cmd in ("longitudinal", "all"):
        out["longitudinal"] = _longitudinal(a if a.cmd == "longitudinal" else ap.parse_args(["longitudinal"]))
    if a.cmd in ("gains", "all"):
        out["gains"] = _gains(a if a.cmd == "gains" else ap.parse_args(["gains"]))
    if a.cmd in ("tables", "all"):
        out["tables"] = _tables(a)
    if a.plot:
        from . import figures
        out["figures"] = [str(p) for p in figures.all_figures(a.plot)]
    return out


if __name__ == "__main__":
    raise SystemExit(main())
