"""Builds the validation report: the four checks as tables (text) and figures (PNG).

Used by ``yak54-validate`` (:mod:`harness.jsbsim.validation.cli`); writes
``docs/validation/report.md`` and its figures next to it.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from harness.jsbsim.validation import appendix_a as ref
from harness.jsbsim.validation.coefficients import COEFFICIENTS, coefficient_check
from harness.jsbsim.validation.modes import (ALPHADOT_NOTE, MODE_NAMES, THESIS_MAP_EXPECTED,
                                      derivative_modes, jsbsim_modes, thesis_modes)
from harness.jsbsim.validation.servo import (XML_DELAY_S, effective_delay_s, estimate_delay_s,
                                      frequency_response, reference_frequency_response,
                                      step_experiment, step_metrics, sweep_experiment,
                                      dead_zone_edges, tf_step_figures,
                                      dead_zone_describing_gain)
from harness.jsbsim.validation.trim import THESIS_MAP_TRIM_DEG, hand_trim, trim_table
from guidance.units import RAD2DEG

DTS = (0.0025, 0.005, 0.01)


def _eig(m) -> str:
    lam = m.eigenvalue
    if abs(lam.imag) < 1e-12:
        return f"{lam.real:+.4f}"
    return f"{lam.real:+.4f} ± {lam.imag:.4f}i"


def coefficient_section(aircraft_dir=None) -> list[str]:
    rows = coefficient_check(aircraft_dir=aircraft_dir)
    worst = {c: max(abs(j[c] - a[c]) for _s, _f, j, a in rows) for c in COEFFICIENTS}
    rel = {c: max(abs(j[c] - a[c]) / max(abs(a[c]), 1e-12) for _s, _f, j, a in rows)
           for c in COEFFICIENTS}
    out = ["## 1. Coefficients", "",
           f"{len(rows)} states (alpha -4..8 deg, beta ±6 deg, p, q, r, surfaces up to ±15 deg, "
           "Cy0 and uncertainty factors varied). JSBSim's aerodynamic forces and moments, "
           "turned back into coefficients, against the Appendix A equations:", "",
           "| coefficient | largest abs(JSBSim − Appendix A) | largest relative |", "|---|---|---|"]
    out += [f"| {c} | {worst[c]:.1e} | {rel[c]:.1e} |" for c in COEFFICIENTS]
    out += ["", "The residue is JSBSim's rounded metre-to-foot factor (1.5e-9 relative).", ""]
    return out


def trim_section(aircraft_dir=None) -> list[str]:
    out = ["## 2. Trim (JSBSim full trim, still air, 500 m MSL, heading north)", "",
           "| V m/s | α deg JSBSim | α deg hand | δe deg JSBSim | δe deg hand | δe cmd deg | "
           "throttle | thrust N (hand) | max abs(u̇, v̇, ẇ) m/s² | max abs(ṗ, q̇, ṙ) rad/s² |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for j, h in trim_table(aircraft_dir=aircraft_dir):
        lin = max(abs(j.udot_m_s2), abs(j.vdot_m_s2), abs(j.wdot_m_s2))
        ang = max(abs(j.pdot_rad_s2), abs(j.qdot_rad_s2), abs(j.rdot_rad_s2))
        out.append(f"| {j.tas_m_s:.0f} | {j.alpha_rad * RAD2DEG:+.4f} | {h.alpha_rad * RAD2DEG:+.4f} | "
                   f"{j.elevator_pos_rad * RAD2DEG:+.4f} | {h.elevator_rad * RAD2DEG:+.4f} | "
                   f"{j.elevator_rad * RAD2DEG:+.4f} | {j.throttle_norm:.4f} | {h.thrust_n:.2f} | "
                   f"{lin:.1e} | {ang:.1e} |")
    out += ["", "Against docs/thesis-readings.md's reading of Tables 1-2 (no thrust pitching terms; the "
            "thesis prints no trim table):", "",
            "| V m/s | α deg map | α deg ours (no CmT) | δe deg map | δe deg ours (no CmT) | "
            "δe deg ours (with CmT, CmTα) |", "|---|---|---|---|---|---|"]
    for v, (a_map, de_map) in THESIS_MAP_TRIM_DEG.items():
        h0, h1 = hand_trim(v, thrust_moments=False), hand_trim(v)
        out.append(f"| {v:.0f} | {a_map:+.1f} | {h0.alpha_rad * RAD2DEG:+.3f} | {de_map:+.1f} | "
                   f"{h0.elevator_rad * RAD2DEG:+.3f} | {h1.elevator_rad * RAD2DEG:+.3f} |")
    out += ["", "δe cmd is what `fcs/elevator-cmd-rad` holds after hand-over: the surface "
            "position plus the servo's 0.1 deg dead zone in the direction of deflection.", ""]
    return out


def mode_section(aircraft_dir=None) -> tuple[list[str], dict]:
    js, coupling = jsbsim_modes(aircraft_dir=aircraft_dir)
    dm = derivative_modes()
    dz = derivative_modes(z_alphadot_implicit=False)
    dt = derivative_modes(thesis_thrust=True)
    th, thc = thesis_modes(), thesis_modes(y_beta_sign_corrected=True)
    cols = [("JSBSim FGLinearization", js), ("independent model", dm),
            ("independent, no implicit Zα̇", dz), ("independent, thesis thrust/speed terms", dt),
            ("thesis App. B printed", th), ("thesis App. B, Yβ sign corrected", thc)]
    out = ["## 3. Modes at 35 m/s, 500 m", "",
           "Eigenvalues 1/s (ωn rad/s and ζ in brackets for pairs). Longitudinal from the "
           "(Vt, α, θ, q) block of JSBSim's A, lateral from (β, φ, p, r); the largest entry "
           f"coupling the blocks is {coupling:.1e} /s.", "",
           "| mode | " + " | ".join(c for c, _ in cols) + " | docs/thesis-readings.md expects |",
           "|---|" + "---|" * (len(cols) + 1)]
    for n in MODE_NAMES:
        cells = []
        for _c, m in cols:
            mm = m[n]
            extra = f" (ωn {mm.wn_rad_s:.3f}, ζ {mm.zeta:.3f})" if abs(mm.eigenvalue.imag) > 0 else ""
            cells.append(_eig(mm) + extra)
        out.append(f"| {n} | " + " | ".join(cells) + f" | {THESIS_MAP_EXPECTED[n]} |")
    out += ["", "* Short period: " + ALPHADOT_NOTE,
            "* Table 9 (short period −11.5 ± 2.08i, phugoid −0.118 ± 0.187i) is within 2 % "
            "(short-period ωn) and 5 % (phugoid ωn) of ours; the thesis linearised with its "
            "thrust derivative X_Tu = qS(CTxu + 2CTx)/(mU) and CDu, CLu, Cmu as speed "
            "derivatives (column 'thesis thrust/speed terms'), we with the model's thrust law.",
            "* Lateral: Appendix B's Table 10 prints Y_β = +354.8 where CY_β = −0.2707 gives a "
            "negative value; the printed A matrix and the φ/δa denominator inherit it, so its "
            "Dutch roll (−0.79 ± 5.73i) is far less damped than the tables give. Flipping that "
            "one sign moves it to the 'corrected' column; the remaining difference to ours is "
            "the other dimensional entries of Table 10 (computed in feet by the thesis), not "
            "the non-dimensional tables, which are the source of truth here.", ""]
    return out, {"jsbsim": js, "thesis": th}


def servo_section(fig_dir: Path | None, aircraft_dir=None) -> list[str]:
    rise_tf, over_tf = tf_step_figures()
    out = ["## 4. Servo (HS-5645MG chain)", "",
           f"729/(s²+48s+729): ωn = 27 rad/s, ζ = {ref.SERVO_ZETA:.3f}; its unit step has a "
           f"10-90 % rise time of {rise_tf * 1000:.1f} ms and {over_tf:.2f} % overshoot.", "",
           "| dt s | delay fitted ms | delay of chain ms (int(0.0301/dt)−1 frames) | thesis ms | "
           "2 deg step: rise ms | overshoot % | max abs(JSBSim − model) deg | 48 deg step: peak "
           "deg/s | dead zone edges deg |", "|---|---|---|---|---|---|---|---|---|"]
    for dt in DTS:
        t, shaft, _pos, ref_eff, _r23, t_cmd = step_experiment(math.radians(2.0), dt, aircraft_dir=aircraft_dir)
        sm = step_metrics(t, shaft, t_cmd)
        tb, shaft_b, _pb, _rb, _rb23, tcb = step_experiment(math.radians(48.0), dt,
                                                      aircraft_dir=aircraft_dir)
        peak = step_metrics(tb, shaft_b, tcb).peak_rate_rad_s * RAD2DEG
        ts, _c, sh, lag = sweep_experiment(dt, aircraft_dir=aircraft_dir)
        up, lo = dead_zone_edges(lag, sh, ts)
        out.append(f"| {dt} | {estimate_delay_s(dt, aircraft_dir=aircraft_dir) * 1000:.2f} | "
                   f"{effective_delay_s(dt) * 1000:.1f} | {ref.SERVO_DELAY_S * 1000:.0f} | "
                   f"{sm.rise_time_s * 1000:.1f} | {sm.overshoot_pct:.2f} | "
                   f"{np.max(np.abs(shaft - ref_eff)) * RAD2DEG:.4f} | {peak:.1f} | "
                   f"{lo * RAD2DEG:+.4f} / {up * RAD2DEG:+.4f} |")
    out += ["", "Saturation: servo shaft ±50.000 deg, surface stop ±25.000 deg (tests). "
            f"The XML gives the delay as {XML_DELAY_S} s; JSBSim buffers int(delay/dt) frames "
            "and delays one frame less, so the delay is 25 ms at the default 200 Hz, 27.5 ms at "
            "400 Hz and 20 ms at 100 Hz (no single value rounds to the nearest frame at all "
            "three rates).", ""]
    if fig_dir is not None:
        out += ["![servo steps](servo_step.png)", "", "![servo Bode](servo_bode.png)", ""]
    return out


def save_figures(fig_dir: Path, modes: dict, aircraft_dir=None) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig_dir.mkdir(parents=True, exist_ok=True)
    # step responses
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, amp in zip(axes, (2.0, 48.0)):
        t, shaft, pos, ref_eff, ref23, t_cmd = step_experiment(math.radians(amp), 0.005,
                                                              aircraft_dir=aircraft_dir)
        ax.plot((t - t_cmd) * 1000, np.where(t >= t_cmd, amp, 0.0), "k:", label="command")
        ax.plot((t - t_cmd) * 1000, shaft * RAD2DEG, "C0.", ms=3, label="JSBSim servo shaft (200 Hz)")
        if amp > 25:
            ax.plot((t - t_cmd) * 1000, pos * RAD2DEG, "C2.", ms=3, label="JSBSim surface (±25° stop)")
        ax.plot((t - t_cmd) * 1000, ref_eff * RAD2DEG, "C1-", label="Appendix A model, 25 ms delay")
        ax.plot((t - t_cmd) * 1000, ref23 * RAD2DEG, "C3--", lw=1, label="Appendix A model, 23 ms")
        ax.set_xlim(-20, 300)
        ax.set_xlabel("time after command, ms")
        ax.set_ylabel("deflection, deg")
        ax.set_title(f"{amp:g}° step" + (" (rate limit 500°/s)" if amp > 25 else ""))
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(fig_dir / "servo_step.png", dpi=110)
    plt.close(fig)
    # Bode
    w = np.logspace(0, 2, 13)
    wf = np.logspace(-0.2, 2.2, 300)
    g, ph = frequency_response(w, 0.005, aircraft_dir=aircraft_dir)
    gr0, pr0 = reference_frequency_response(wf, 0.0)
    gr23, pr23 = reference_frequency_response(wf, ref.SERVO_DELAY_S)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    a1.semilogx(wf, 20 * np.log10(gr0), "k-", label="729/(s²+48s+729)")
    n_dz = np.array([dead_zone_describing_gain(math.radians(5.0) * x) for x in gr0])
    a1.semilogx(wf, 20 * np.log10(gr0 * n_dz), "C3--",
                label="… × dead-zone describing gain (5° input)")
    a1.semilogx(w, 20 * np.log10(g), "C0o", label="JSBSim chain, 5° sines, 200 Hz")
    a1.set_ylabel("gain, dB")
    a1.grid(True, which="both", alpha=0.3)
    a1.legend(fontsize=8)
    a2.semilogx(wf, pr0 * RAD2DEG, "k-", label="729/(s²+48s+729)")
    a2.semilogx(wf, pr23 * RAD2DEG, "C3--", label="… × e^(−0.023 s)")
    a2.semilogx(w, ph * RAD2DEG, "C0o", label="JSBSim chain (25 ms delay)")
    a2.set_ylabel("phase, deg")
    a2.set_xlabel("ω, rad/s")
    a2.grid(True, which="both", alpha=0.3)
    a2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(fig_dir / "servo_bode.png", dpi=110)
    plt.close(fig)
    # mode map
    fig, ax = plt.subplots(figsize=(7, 5))
    for key, style, label in (("jsbsim", "C0o", "JSBSim FGLinearization"),
                              ("thesis", "C3x", "thesis App. B (printed)")):
        for n, m in modes[key].items():
            lam = m.eigenvalue
            ax.plot([lam.real, lam.real], [lam.imag, -lam.imag], style, ms=8,
                    label=label if n == "short period" else None)
            if key == "jsbsim":
                ax.annotate(n, (lam.real, lam.imag), textcoords="offset points", xytext=(5, 5),
                            fontsize=8)
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xscale("symlog", linthresh=0.1)
    ax.set_xlabel("Re λ, 1/s")
    ax.set_ylabel("Im λ, rad/s")
    ax.set_title("YAK-54 modes at 35 m/s, 500 m")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(fig_dir / "modes.png", dpi=110)
    plt.close(fig)


def build_report(fig_dir: Path | None, aircraft_dir: Path | None = None) -> str:
    """Run the four checks on an aircraft folder (None: the YAK-54); return the report as
    Markdown (figures saved in ``fig_dir``). The reference columns stay the YAK-54's Appendix
    A values: another airframe is reported against them."""
    if aircraft_dir is None:
        lines = ["# YAK-54 JSBSim model: validation report", "",
                 "Generated by `yak54-validate` (harness/validation). The same checks are "
                 "asserted by `tests/aircraft`. Model: `aircraft/yak54` (see its README).", ""]
    else:
        from harness.jsbsim.airframe import airframe_constants
        c = airframe_constants(aircraft_dir)
        lines = [f"# {Path(aircraft_dir).name} JSBSim model: validation report", "",
                 f"Generated by `airframe-validate --aircraft {aircraft_dir}`. Model mass "
                 f"{c.mass_kg:g} kg, S {c.s_ref_m2:g} m², CLα {c.cl_alpha_per_rad:g} /rad, "
                 f"CL0 {c.cl0:g}. Reference columns: the YAK-54's Appendix A.", ""]
    lines += coefficient_section(aircraft_dir)
    lines += trim_section(aircraft_dir)
    mode_lines, modes = mode_section(aircraft_dir)
    lines += mode_lines
    if fig_dir is not None:
        lines += ["![modes](modes.png)", ""]
    lines += servo_section(fig_dir, aircraft_dir)
    if fig_dir is not None:
        save_figures(fig_dir, modes, aircraft_dir)
    return "\n".join(lines) + "\n"
