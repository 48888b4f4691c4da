"""Design figures as PNG: sliding surfaces (Fig. 5.2), path-length maps (Figs. 6.4-6.8,
7.4-7.7), control boundedness (Fig. 6.10) and the reachability gain map (Fig. 6.2)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import gains, lateral, longitudinal


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _map(ax, m: lateral.PathLengthMap, xlabel, ylabel, title, mark=None):
    a, b = np.meshgrid(m.b, m.a)
    pc = ax.pcolormesh(a, b, m.length_m, shading="auto", cmap="viridis")
    ba, bb, bl = m.best()
    ax.plot(bb, ba, "r*", ms=12, label=f"best ({ba:.2f}, {bb:.4g}): {bl:.0f} m")
    if mark is not None:
        ax.plot(mark[1], mark[0], "wo", mfc="none", ms=10, label=f"thesis {mark}")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=7)
    return pc


def sliding_surfaces(path: Path) -> Path:
    """Fig. 5.2: χe = −c1 atan(c2 y) for several c1 (c2 fixed) and several c2 (c1 fixed)."""
    plt = _plt()
    y = np.linspace(-3000, 3000, 1201)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    for c1 in (0.4, 0.6, 0.8, 1.0):
        a1.plot(y, np.degrees(-c1 * np.arctan(0.005 * y)), label=f"c1={c1}")
    for c2 in (0.001, 0.003, 0.01, 0.03):
        a2.plot(y, np.degrees(-0.9 * np.arctan(c2 * y)), label=f"c2={c2}")
    a1.set_title("(a) c2 = 0.005 /m")
    a2.set_title("(b) c1 = 0.9")
    for a in (a1, a2):
        a.set_xlabel("y_e [m]")
        a.set_ylabel("χe on s1 = 0 [deg]")
        a.grid(True)
        a.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def lateral_maps(out: Path, y0s=(200.0, 500.0, 1000.0, 2500.0)) -> list[Path]:
    """Figs. 6.4-6.5: straight-path length maps, one PNG per y0."""
    plt = _plt()
    paths = []
    for y0 in y0s:
        m = lateral.lateral_path_length_map(y0)
        fig, ax = plt.subplots(figsize=(6, 4.5))
        ref = lateral.TABLE_6_2.get(float(y0), {}).get("best")
        pc = _map(ax, m, "c2 [1/m]", "c1", f"Straight path, y0 = {y0:.0f} m (6.31)", ref)
        fig.colorbar(pc, label="path length [m]")
        fig.tight_layout()
        p = out / f"fig6_4_lateral_y0_{y0:.0f}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def circle_maps(out: Path, y0s=(-700.0, -550.0, -200.0, 200.0), radius_m=400.0) -> list[Path]:
    """Figs. 6.7-6.8: circle length maps (6.33)."""
    plt = _plt()
    paths = []
    for y0 in y0s:
        m = lateral.circle_path_length_map(y0, radius_m)
        fig, ax = plt.subplots(figsize=(6, 4.5))
        pc = _map(ax, m, "c2 [1/m]", "c1", f"Circle R = {radius_m:.0f} m, y0 = {y0:.0f} m (6.33)",
                  (0.7, 0.002))
        fig.colorbar(pc, label="path length [m]")
        fig.tight_layout()
        p = out / f"fig6_7_circle_y0_{y0:.0f}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def vertical_maps(out: Path, n_max: float = 2.0) -> list[Path]:
    """Figs. 7.4-7.7: vertical length maps, one PNG per (z0, γp) row of Table 7.1."""
    plt = _plt()
    paths = []
    for z0, gp, best, _, _ in longitudinal.TABLE_7_1:
        m = longitudinal.vertical_path_length_map(z0, gp, n_max=n_max)
        fig, ax = plt.subplots(figsize=(6, 4.5))
        pc = _map(ax, m, "c4 [1/m]", "c3", f"z0 = {z0:.0f} m, γp = {gp:.0f}° (7.17)", best)
        fig.colorbar(pc, label="path length [m]")
        fig.tight_layout()
        p = out / f"fig7_4_vertical_z0_{z0:.0f}_gp_{gp:.0f}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def boundedness(path: Path, c1=0.9, c2=0.012, k=0.24, v_m_s=35.0) -> Path:
    """Fig. 6.10: both sides of (6.20) against y_e."""
    plt = _plt()
    b = gains.boundedness_check(c1, c2, k, v_m_s)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(b.ye_m, b.lhs, label="c1c2/(1+c2²y²)|sin(c1 atan(c2 y))|")
    ax.axhline(b.rhs, color="r", label=f"g/V² (tan35° − k) = {b.rhs:.5f}")
    ax.axvline(b.ye_at_max_m, color="k", ls=":", label=f"max at y = {b.ye_at_max_m:.1f} m")
    ax.set_xlabel("y_e [m]")
    ax.set_title(f"(6.20), c1={c1}, c2={c2}, k={k}, V={v_m_s} m/s")
    ax.legend(fontsize=7)
    ax.grid(True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def reachability_map(path: Path, c1=0.7, c2=0.002) -> Path:
    """Fig. 6.2: factor c1c2/(g(1+c2²y²))|sin χe| of (6.15) over the phase plane, with
    the sliding surface and the boundary layer |s1| = 0.1."""
    plt = _plt()
    y = np.linspace(-2000, 2000, 401)
    x = np.linspace(-math.pi / 2, math.pi / 2, 181)
    f = gains.reachability_gain_map(c1, c2, y, x)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    pc = ax.pcolormesh(y, np.degrees(x), f / f.max(), shading="auto", cmap="magma")
    surf = -c1 * np.arctan(c2 * y)
    ax.plot(y, np.degrees(surf), "w-", label="s1 = 0")
    ax.plot(y, np.degrees(surf + 0.1), "w--", lw=0.8, label="|s1| = 0.1")
    ax.plot(y, np.degrees(surf - 0.1), "w--", lw=0.8)
    ax.set_xlabel("y_e [m]")
    ax.set_ylabel("χe [deg]")
    ax.set_title(f"Reachability gain factor / max, c1={c1}, c2={c2}")
    fig.colorbar(pc)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def all_figures(out_dir) -> list[Path]:
    """Write every design figure into ``out_dir`` (created if needed); return the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [sliding_surfaces(out / "fig5_2_sliding_surfaces.png")]
    paths += lateral_maps(out)
    paths += circle_maps(out)
    paths += vertical_maps(out)
    paths.append(boundedness(out / "fig6_10_boundedness.png"))
    paths.append(reachability_map(out / "fig6_2_reachability.png"))
    return paths
