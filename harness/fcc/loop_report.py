"""The tables and figures of ``docs/inner_loops.md``: ``python -m harness.fcc.loop_report``.

Margins from :mod:`harness.fcc.loop_analysis`, closed-loop steps on JSBSim from
:mod:`harness.fcc.loop_flights`, for the thesis's Appendix B loops and the retuned ones.
"""
from __future__ import annotations

import math

import numpy as np

from guidance.units import DEG2RAD, RAD2DEG
from harness import resources
from harness.fcc.loop_analysis import (INPUT_NAMES, STATE_NAMES, LinearModel, all_margins,
                                       attitude_loop, linearise, step_metrics)
from harness.fcc.loop_flights import nonlinear_step


def _dutch_roll(model: LinearModel, yaw_gain: float) -> tuple[float, float]:
    """Dutch-roll ωn (rad/s) and ζ with δr = yaw_gain · r (no washout; positive opposes r)."""
    K = np.zeros((len(INPUT_NAMES), len(STATE_NAMES)))
    K[INPUT_NAMES.index("rudder_rad"), STATE_NAMES.index("r_rad_s")] = yaw_gain
    A = model.A + model.B @ K
    keep = [i for i, n in enumerate(STATE_NAMES) if n not in ("psi_rad", "h_m")]
    ev = np.linalg.eigvals(A[np.ix_(keep, keep)])
    lat = [e for e in ev if e.imag > 1e-6 and abs(e) > 2.0 and abs(e) < 10.0]
    e = lat[0]
    return abs(e), -e.real / abs(e)


def _fitted_doublet(run) -> tuple[float, float]:
    """ωn, ζ of one damped sinusoid fitted to a flown doublet's β, over the window that
    :func:`harness.fcc.loop_analysis.linear_doublet_damping` fits on the linear model."""
    from harness.fcc.loop_analysis import (DOUBLET_FIT_FROM_S, DOUBLET_FIT_SAMPLES,
                                           damping_from_free_response)
    keep = run.t_s >= DOUBLET_FIT_FROM_S
    return damping_from_free_response(run.t_s[keep][:DOUBLET_FIT_SAMPLES],
                                      run.beta_rad[keep][:DOUBLET_FIT_SAMPLES])


def yaw_channel_tables(params) -> list[str]:
    """The two yaw-channel tables of docs/inner_loops.md (item 5), as Markdown lines:
    linearised Dutch roll and rudder-loop margins, flown doublets and the steady 30° bank on
    JSBSim at 30, 35 and 40 m/s (what ``tests/harness/test_yaw_channel.py`` asserts)."""
    from dataclasses import replace

    from guidance.units import G0_M_S2
    from harness.fcc.autopilot import YawLoopParams
    from harness.fcc.loop_analysis import (DOUBLET, dutch_roll, linear_doublet_damping,
                                           loop_margins, turn_feedforward, yaw_loop)
    from harness.fcc.loop_flights import fly_lateral

    nyq = 0.999 * math.pi / 0.02
    y = params.yaw
    damper = replace(params, yaw=YawLoopParams(
        mode="damper", yaw_damper_gain_rad_per_rad_s=y.yaw_damper_gain_rad_per_rad_s))
    off = replace(params, yaw=YawLoopParams(mode="off"))
    first = ["| TAS m/s | K_ff rad/(rad/s) | k_r | ζ DR open (lin.) | ωn / ζ DR closed (lin.) "
             "| ζ flown doublet 5° / 2° | rudder loop GM dB (rad/s) / PM deg (rad/s) "
             "| damper path GM dB | 30° bank max \\|a_y\\| g | tan φ/(Vg χ̇/g) − 1 |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    second = ["| TAS m/s | linearised, fitted ωn / ζ | flown 10° ωn / ζ | flown − lin. "
              "| flown 5° ζ (− lin.) | no servo dead zone: flown 2° / 5° / 10° ζ (5° − lin.) "
              "| modal ζ (`dutch_roll`) |", "|---|---|---|---|---|---|---|"]
    import tempfile
    from pathlib import Path

    from harness.fcc.loop_flights import without_servo_dead_zone
    scratch = tempfile.TemporaryDirectory()
    free_dir = without_servo_dead_zone(Path(scratch.name))
    for tas in (30.0, 35.0, 40.0):
        model = linearise(tas)
        k_r, _, _ = y.gains(tas)
        _, z_open = dutch_roll(model, off)
        wn, zeta = dutch_roll(model, params)
        mg = loop_margins(yaw_loop(model, params, 0.02), omega_max=nyq)
        md = loop_margins(yaw_loop(model, damper, 0.02), omega_max=nyq)
        _, z5 = _fitted_doublet(fly_lateral(params, 5.0, doublet=(1.0, 0.15, 5.0 * DEG2RAD),
                                            tas_m_s=tas))
        _, z2 = _fitted_doublet(fly_lateral(params, 5.0, doublet=(1.0, 0.15, 2.0 * DEG2RAD),
                                            tas_m_s=tas))
        wn10, z10 = _fitted_doublet(fly_lateral(params, 5.0, doublet=DOUBLET, tas_m_s=tas))
        wn_lin, z_lin = linear_doublet_damping(model, params)
        free = [_fitted_doublet(fly_lateral(params, 5.0, doublet=(1.0, 0.15, a * DEG2RAD),
                                            tas_m_s=tas, aircraft_dir=free_dir))[1]
                for a in (2.0, 5.0, 10.0)]
        bank = fly_lateral(params, 45.0, phi_ref_rad=30.0 * DEG2RAD, tas_m_s=tas)
        k = bank.t_s > 30.0
        chidot = np.gradient(bank.chi_rad, bank.t_s)
        ay_g = np.abs(bank.ay_m_s2[k]).max() / G0_M_S2
        rel = (np.tan(bank.phi_rad[k]).mean()
               / (bank.vg_m_s[k] * chidot[k] / G0_M_S2).mean() - 1.0)
        first.append(f"| {tas:.0f} | {turn_feedforward(model):.3f} | {k_r:.2f} | {z_open:.3f} "
                     f"| {wn:.2f} / {zeta:.3f} | {z5:.3f} / {z2:.3f} "
                     f"| {mg.gain_margin_db:.1f} ({mg.phase_crossover_rad_s:.2f}) / "
                     f"{mg.phase_margin_deg:.1f} ({mg.gain_crossover_rad_s:.3f}) "
                     f"| {md.gain_margin_db:.1f} ({md.phase_crossover_rad_s:.2f}) "
                     f"| {ay_g:.4f} | {rel:+.4f} |")
        second.append(f"| {tas:.0f} | {wn_lin:.2f} / {z_lin:.3f} | {wn10:.2f} / {z10:.3f} "
                      f"| {z10 - z_lin:+.3f} | {z5:.3f} ({z5 - z_lin:+.3f}) "
                      f"| {free[0]:.3f} / {free[1]:.3f} / {free[2]:.3f} ({free[1] - z_lin:+.3f}) "
                      f"| {zeta:.3f} |")
    scratch.cleanup()
    return first + [""] + second


def main(argv=None) -> int:
    """Print the margins/step table of docs/inner_loops.md and write its figures."""
    import argparse
    from pathlib import Path

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dataclasses import replace

    from harness.fcc.autopilot import InnerLoopParams, thesis_pitch_loop, thesis_roll_loop

    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("--figures", type=Path, default=resources.docs_dir() / "inner_loops")
    args = ap.parse_args(argv)
    args.figures.mkdir(parents=True, exist_ok=True)

    new = InnerLoopParams()
    old = replace(new, roll=thesis_roll_loop(), pitch=thesis_pitch_loop())
    steps = {"roll": (20 * DEG2RAD, 8.0), "pitch": (3 * DEG2RAD, 8.0),
             "altitude": (20.0, 40.0), "airspeed": (3.0, 40.0)}
    print("| TAS m/s | loop | gains | GM dB (at rad/s) | PM deg (at rad/s) | rise 10-90 % s "
          "| overshoot % | final/step |")
    print("|---|---|---|---|---|---|---|---|")
    runs = {}
    for tas in (30.0, 35.0, 40.0):
        model = linearise(tas)
        for label, params in (("thesis", old), ("ours", new)):
            margins = all_margins(model, params)
            for loop, m in margins.items():
                if label == "thesis" and loop not in ("roll", "pitch"):
                    continue      # altitude and airspeed loops are the same in both
                gains = {"roll": label, "pitch": label, "altitude": "thesis",
                         "airspeed": "ours"}[loop]
                if tas == 35.0:
                    st, dur = steps[loop]
                    run = nonlinear_step(params, loop, st, duration_s=dur, tas_m_s=tas)
                    runs[(loop, label)] = run
                    sm = step_metrics(run.t_s, run.y, run.y0)
                    tail = (f"{sm.rise_time_s:.2f} | {sm.overshoot_pct:.1f} | "
                            f"{(sm.final_value - run.y0) / st:.3f}")
                else:
                    tail = "– | – | –"
                print(f"| {tas:.0f} | {loop} | {gains} | {m.gain_margin_db:.1f} "
                      f"({m.phase_crossover_rad_s:.2f}) | {m.phase_margin_deg:.1f} "
                      f"({m.gain_crossover_rad_s:.2f}) | {tail} |")
        if tas == 35.0:
            m35 = model
    print()
    print("Dutch roll at 35 m/s, yaw damper δr = k·r:")
    for k in (0.0, 0.05, 0.1, 0.2):
        wn, zeta = _dutch_roll(m35, k)
        print(f"  k = {k:.2f} rad/(rad/s): ωn = {wn:.2f} rad/s, ζ = {zeta:.3f}")
    print()
    print("Yaw channel (default YawLoopParams), linearised and flown on JSBSim:")
    print("\n".join(yaw_channel_tables(new)))

    # Figures: nonlinear steps, old vs new roll; pitch, altitude, airspeed.
    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    scale = {"roll": RAD2DEG, "pitch": RAD2DEG, "altitude": 1.0, "airspeed": 1.0}
    unit = {"roll": "φ − φ0, deg", "pitch": "θ − θ0, deg", "altitude": "h − h0, m",
            "airspeed": "V − V0, m/s"}
    for ax, loop in zip(axes.ravel(), ("roll", "pitch", "altitude", "airspeed")):
        for (lp, label), run in runs.items():
            if lp == loop:
                ax.plot(run.t_s, (run.y - run.y0) * scale[loop], label=f"{label} gains")
        ax.axhline(steps[loop][0] * scale[loop], color="k", lw=0.5, ls="--", label="reference")
        ax.set_xlabel("t, s")
        ax.set_ylabel(unit[loop])
        ax.set_title(f"{loop} step, nonlinear JSBSim, 35 m/s", fontsize=10)
        ax.legend()
        ax.grid(True)
    fig.tight_layout()
    fig.savefig(args.figures / "steps_35ms.png", dpi=110)

    w = np.logspace(-1, math.log10(0.999 * math.pi / 0.02), 800)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for label, params in (("thesis", old), ("ours", new)):
        L, _, _ = attitude_loop(m35, params.roll, "phi_rad", "aileron_rad", 0.02)
        Lw = L(w)
        a1.semilogx(w, 20 * np.log10(np.abs(Lw)), label=f"{label} roll gains")
        a2.semilogx(w, np.degrees(np.unwrap(np.angle(Lw))), label=f"{label} roll gains")
    a1.axhline(0, color="k", lw=0.5)
    a2.axhline(-180, color="k", lw=0.5)
    a1.set_ylabel("|L|, dB")
    a2.set_ylabel("∠L, deg")
    a2.set_xlabel("ω, rad/s")
    a1.set_title("Roll loop broken at the aileron command, 35 m/s, 50 Hz, servo + delays")
    a1.legend()
    a1.grid(True, which="both")
    a2.grid(True, which="both")
    fig.tight_layout()
    fig.savefig(args.figures / "roll_loop_bode_35ms.png", dpi=110)
    print(f"figures written to {args.figures}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
