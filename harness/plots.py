"""The thesis's figure set for one run (matplotlib, Agg backend, PNG files).

* ``ground_track.png``: desired path (waypoints, loiter circle) and the flown track (truth),
  north up (Figs. 6.19, 6.21, 6.25);
* ``errors.png``: ye and χe against time (Figs. 6.13, 6.16);
* ``phase_portrait.png``: χe against ye with the sliding surface s1 = 0 the law declares
  (e.g. χe = −c1 atan(c2 ye), Figs. 6.14, 6.17), when it declares one;
* ``roll.png``: φ_ref, φ and δa against time (Figs. 6.15, 6.18);
* ``vertical.png``: ze, γe, θ_ref / θ against time, when the run has vertical guidance
  (Figs. 7.10-7.12).
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from guidance.units import RAD2DEG
from harness.sim import logs

#: A run's telemetry as the figures read it: column name -> numpy array (no pandas, so that
#: drawing needs neither its import nor a DataFrame; a DataFrame works too).
Columns = dict

#: The telemetry columns the figures draw (:func:`load_columns` reads only these: a 3600 s
#: run's whole file is ~110 MB of floats, these ~20 MB).
FIGURE_COLUMNS = ("t_s", "north_m", "east_m", "ye_m", "chie_rad", "guidance_engaged",
                  "phi_ref_rad", "phi_rad", "aileron_rad", "s2", "ze_m", "gammae_rad",
                  "theta_ref_rad", "theta_rad", "true_ye_m")


#: Figure margins, inches: room for the tick labels and axis label on the left, the x label
#: below and the title above. Fixed margins instead of ``tight_layout``, which renders every
#: text once more to measure it (0.4 s of the four figures of a run, as much as the flight).
MARGIN_LEFT_IN, MARGIN_RIGHT_IN, MARGIN_BOTTOM_IN, MARGIN_TOP_IN = 0.85, 0.2, 0.6, 0.4
#: Vertical gap between stacked axes, inches (their shared x axis has no tick labels).
GAP_IN = 0.25
#: Titles sit at the top of their axes. Given explicitly, matplotlib does not work out at each
#: draw whether tick labels above the axes push the title up (none here: 25 ms a title).
TITLE_Y = 1.0


def _save(fig, path: Path) -> Path:
    """Lay out, write at the report's resolution and release the figure."""
    w_in, h_in = fig.get_size_inches()
    n_rows = len(fig.axes) or 1
    ax_h_in = (h_in - MARGIN_BOTTOM_IN - MARGIN_TOP_IN - GAP_IN * (n_rows - 1)) / n_rows
    fig.subplots_adjust(left=MARGIN_LEFT_IN / w_in, right=1.0 - MARGIN_RIGHT_IN / w_in,
                        bottom=MARGIN_BOTTOM_IN / h_in, top=1.0 - MARGIN_TOP_IN / h_in,
                        hspace=GAP_IN / ax_h_in)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _surface(meta: dict):
    """The law's declared sliding surface recorded in run.json (``law.sliding_surface``)."""
    from guidance.laws import SlidingSurface
    return SlidingSurface.from_dict((meta.get("law") or {}).get("sliding_surface"))


def _engaged(df) -> Columns:
    if "guidance_engaged" not in df:
        return df
    mask = np.asarray(df["guidance_engaged"], dtype=bool)
    return {k: np.asarray(v)[mask] for k, v in df.items()}


def load_columns(run_dir: str | Path) -> tuple[Columns, dict]:
    """A run directory's :data:`FIGURE_COLUMNS` as :data:`Columns` and its run.json, read as
    :func:`harness.api.load_run` reads them (checksum checked; a run that never closed its
    files is read from its journal up to its last whole batch), without pandas."""
    import json

    import pyarrow.parquet as pq

    p = Path(run_dir)
    meta = json.loads((p / logs.RUN_FILE).read_text()) if (p / logs.RUN_FILE).is_file() else {}
    tel = p / logs.TELEMETRY_FILE
    if tel.is_file():
        want = meta.get("telemetry_sha256")
        if want and logs.file_sha256(tel) != want:
            raise logs.TelemetryChecksumError(f"{tel}: sha256 does not match run.json's "
                                         "telemetry_sha256: the file was changed or damaged")
        pf = pq.ParquetFile(tel)      # not read_table: it imports pyarrow.dataset (0.25 s)
        table = pf.read(columns=[c for c in FIGURE_COLUMNS if c in pf.schema_arrow.names])
    elif (p / logs.PARTIAL_TELEMETRY_FILE).is_file():
        table = logs.read_partial_telemetry(p / logs.PARTIAL_TELEMETRY_FILE)
    else:
        raise ValueError(f"{p}: not a run directory (no {logs.TELEMETRY_FILE})")
    return {n: _numpy(table.column(n)) for n in table.column_names
            if n in FIGURE_COLUMNS}, meta


def _numpy(column) -> np.ndarray:
    """A telemetry column (float64, int64 or bool, no nulls: what the writer writes) as a
    numpy array, read from its Arrow buffers. Arrow's own ``to_numpy`` imports pandas (and
    pyarrow.compute) first, 0.35 s of a one-minute run's drawing; a column with nulls, or of
    another type, still goes through it."""
    import pyarrow as pa

    kinds = {pa.float64(): np.float64, pa.int64(): np.int64}
    parts = []
    for chunk in column.chunks:
        n, off = len(chunk), chunk.offset
        if chunk.null_count or (chunk.type not in kinds and chunk.type != pa.bool_()):
            return column.to_numpy()
        buf = chunk.buffers()[1]
        if chunk.type == pa.bool_():
            bits = np.unpackbits(np.frombuffer(buf, dtype=np.uint8), bitorder="little")
            parts.append(bits[off:off + n].astype(bool))
        else:
            parts.append(np.frombuffer(buf, dtype=kinds[chunk.type], count=n, offset=off * 8))
    if not parts:
        return column.to_numpy()
    return np.concatenate(parts) if len(parts) > 1 else parts[0].copy()


def plot_ground_track(df, meta: dict, path: Path) -> Path:
    """Desired path and flown track, east (x) against north (y), m."""
    fig, ax = plt.subplots(figsize=(7, 6))
    mission = meta.get("scenario", {}).get("mission", {})
    wps = mission.get("waypoints", [])
    if wps:
        ax.plot([w["east_m"] for w in wps], [w["north_m"] for w in wps], "k--o",
                lw=1, ms=4, label="desired path")
    lo = mission.get("loiter")
    if lo:
        a = np.linspace(0, 2 * np.pi, 361)
        ax.plot(lo["center_east_m"] + lo["radius_m"] * np.sin(a),
                lo["center_north_m"] + lo["radius_m"] * np.cos(a), "k--", lw=1,
                label="loiter circle")
    ax.plot(df["east_m"], df["north_m"], "b-", lw=1.5, label="flown (truth)")
    ax.plot(df["east_m"][0], df["north_m"][0], "bs", label="start")
    ax.set_xlabel("east, m")
    ax.set_ylabel("north, m")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    ax.set_title(f"{meta.get('scenario_name', '')}: ground track", y=TITLE_Y)
    return _save(fig, path)


def plot_errors(df, meta: dict, path: Path) -> Path:
    """ye and χe (as guidance saw them) against time, and the true ye where the log has it."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.plot(df["t_s"], df["ye_m"], "b-", label="as guidance saw it")
    if "true_ye_m" in df:
        a1.plot(df["t_s"], df["true_ye_m"], "k--", lw=0.8, label="true")
        a1.legend(loc="best")
    a1.axhline(0, color="k", lw=0.5)
    a1.set_ylabel("y_e, m")
    a1.grid(True, alpha=0.3)
    a2.plot(df["t_s"], df["chie_rad"] * RAD2DEG, "r-")
    a2.axhline(0, color="k", lw=0.5)
    a2.set_ylabel("χ_e, deg")
    a2.set_xlabel("t, s")
    a2.grid(True, alpha=0.3)
    a1.set_title(f"{meta.get('scenario_name', '')}: cross-track and course errors", y=TITLE_Y)
    return _save(fig, path)


def plot_phase_portrait(df, meta: dict, path: Path) -> Path | None:
    """χe against ye with the sliding surface χe = −c1 atan(c2 ye) of (5.1)/(6.1)."""
    surface = _surface(meta)
    if surface is None:
        return None
    e = _engaged(df)
    fig, ax = plt.subplots(figsize=(7, 5))
    ye = np.asarray(e["ye_m"])
    span = np.nanmax(np.abs(ye)) if np.isfinite(ye).any() else 100.0
    y = np.linspace(-1.1 * span, 1.1 * span, 400)
    ax.plot(y, surface.chie_rad(y) * RAD2DEG, "k--", label=f"s1 = 0: {surface.equation}")
    ax.plot(ye, e["chie_rad"] * RAD2DEG, "b-", label="flown")
    if len(ye):
        ax.plot(ye[0], e["chie_rad"][0] * RAD2DEG, "bs", label="engage")
    ax.set_xlabel("y_e, m")
    ax.set_ylabel("χ_e, deg")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    ax.set_title(f"{meta.get('scenario_name', '')}: phase portrait", y=TITLE_Y)
    return _save(fig, path)


def plot_roll(df, meta: dict, path: Path) -> Path:
    """φ_ref, φ (truth) and aileron deflection against time."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.plot(df["t_s"], df["phi_ref_rad"] * RAD2DEG, "r-", label="φ_ref")
    a1.plot(df["t_s"], df["phi_rad"] * RAD2DEG, "b-", label="φ")
    a1.set_ylabel("roll, deg")
    a1.grid(True, alpha=0.3)
    a1.legend(loc="best")
    a2.plot(df["t_s"], df["aileron_rad"] * RAD2DEG, "g-", label="δa (surface)")
    a2.set_ylabel("δa, deg")
    a2.set_xlabel("t, s")
    a2.grid(True, alpha=0.3)
    a1.set_title(f"{meta.get('scenario_name', '')}: roll reference, roll and aileron", y=TITLE_Y)
    return _save(fig, path)


def plot_vertical(df, meta: dict, path: Path) -> Path:
    """ze, γe and θ_ref / θ against time."""
    fig, axs = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    axs[0].plot(df["t_s"], df["ze_m"], "b-")
    axs[0].set_ylabel("z_e, m")
    axs[1].plot(df["t_s"], df["gammae_rad"] * RAD2DEG, "r-")
    axs[1].set_ylabel("γ_e, deg")
    axs[2].plot(df["t_s"], df["theta_ref_rad"] * RAD2DEG, "r-", label="θ_ref")
    axs[2].plot(df["t_s"], df["theta_rad"] * RAD2DEG, "b-", label="θ")
    axs[2].set_ylabel("pitch, deg")
    axs[2].set_xlabel("t, s")
    axs[2].legend(loc="best")
    for a in axs:
        a.grid(True, alpha=0.3)
    axs[0].set_title(f"{meta.get('scenario_name', '')}: vertical errors and pitch", y=TITLE_Y)
    return _save(fig, path)


def has_vertical(df, meta: dict) -> bool:
    """Whether the run had vertical guidance (a law with the longitudinal axis)."""
    return "s2" in df and bool(np.isfinite(np.asarray(df["s2"], dtype=float)).any())


def plot_run(run_dir: str | Path) -> list[Path]:
    """Write the figure set of a run directory; returns the files written."""
    df, meta = load_columns(run_dir)
    d = Path(run_dir)
    track, errors, portrait, roll, vertical = logs.RUN_FIGURES
    out = [plot_ground_track(df, meta, d / track),
           plot_errors(df, meta, d / errors),
           plot_phase_portrait(df, meta, d / portrait),
           plot_roll(df, meta, d / roll)]
    if has_vertical(df, meta):
        out.append(plot_vertical(df, meta, d / vertical))
    return [p for p in out if p is not None]


def _serve(inp=None, out=None) -> int:
    """The drawing child of :mod:`harness.figure_process` (``python -m harness.plots --serve``
    reads ``inp``/``out`` = standard input/output).

    Imports what drawing needs and draws a figure like the run's (fonts, glyphs, the PNG
    writer) while the parent flies, then reads one run directory from ``inp``, draws its
    figures and writes their paths to ``out``, a line each. An empty input (the parent gave
    up) draws nothing.
    """
    import io
    import signal

    inp = sys.stdin if inp is None else inp
    out = sys.stdout if out is None else out
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C is the flight's; it sends the run
    import pyarrow.parquet  # noqa: F401  (what load_columns reads with, imported now)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    x = np.linspace(0.0, 1.0, 50)
    a1.plot(x, x, "b-", label="φ_ref, χ_e, δa, γ_e, θ_ref")
    a1.grid(True, alpha=0.3)
    a1.legend(loc="best")
    a1.set_title("s1 = 0: χ_e = −0.7 atan(0.002 y_e)", y=TITLE_Y)
    a2.plot(x, -x, "r-")
    a2.set_xlabel("t, s")
    a2.set_ylabel("χ_e, deg")
    _save(fig, io.BytesIO())
    line = inp.readline().strip()
    if not line:
        return 0
    for p in plot_run(line):
        print(p, file=out)
    out.flush()
    return 0


if __name__ == "__main__":
    if sys.argv[1:] != ["--serve"]:
        print("usage: python -m harness.plots --serve   (a child of run-scenario)",
              file=sys.stderr)
        sys.exit(2)
    sys.exit(_serve())
