"""Study: the spatial five-joint concept of chapter 5 (Fig. 5.1; gear joints eq. (5.5),
coupled routing eqs. (5.7), (5.8), harmonic-drive friction eq. (5.1)) through the chapter 3
and 4 tools (issue 19: "inner loops per joint ... the validator on a spatial move; modes
and the linearised closed loop" and "pulleys for the spatial robot's joints").

1. Rest pose under gravity and the elastic modes there.
2. Inner force loops per joint (derived weights; Table 3.1 on each joint's real plant).
3. The per-joint cascade (B.13 outer gains, eq. (3.16)) on a move of every joint together
   from the rest pose, through the validator, and its sampled closed loop linearised at
   the rest pose; the same for the whole-arm design; the arm design once more on the plant
   with the eq. (5.1) drive friction switched off (diagnosis).
4. Sliding-cable friction (section 6.2): the arm design on the plant with the ASSUMED
   bushing friction of eq. (5.13), without and with its feed-forward, and against the
   frictionless plant; the full settings add a robustness sweep of the plant's friction
   (Table 5.3's intervals, and the whole law scaled by 0.7 and 1.3).
5. The gravity torque of each joint over the joint limits: the share its own angle
   explains, the best fixed pulley's residual (the configuration-dependent case of 6.2),
   and for the joints their own angle dominates a chapter 4 pulley pair and what it
   leaves over the configurations.

No published values: the spatial robot of 5.1 was not built; the parameters are the
ASSUMED ones of ``spatial5_concept`` (its notes), the joint limits -+60 deg are ASSUMED.

Run: python studies/ch5_spatial_robot.py [--out DIR] [--full]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from cdhr_design.analysis.spatial import spatial_study

#: Table 3.1 lines printed per joint, with their units
LINES = (("e_dFc (ramp)", "N"), ("dFc_dp", "N"), ("dFc_ds", "N"), ("t_r", "s"),
         ("t_s,2%", "s"), ("overshoot", "%"))
PHASES = ("acceleration", "constant velocity", "final")


def _crossover(tf, lo: float = 1e-3, hi: float = 1e5) -> float:
    """Frequency [rad/s] where |W(jw)| first falls through 1 (NaN if it does not)."""
    w = np.logspace(np.log10(lo), np.log10(hi), 2000)
    mag = np.abs(np.array([complex(tf(1j * x)) for x in w]))
    k = np.flatnonzero((mag[:-1] >= 1.0) & (mag[1:] < 1.0))
    return float(w[k[0]]) if k.size else float("nan")


def _inner(study) -> None:
    print("Inner force loops (derived weights, reduced controller on the real plant, "
          "Table 3.1):")
    head = "  ".join(f"{nm} [{u}]".rjust(15) for nm, u in LINES)
    print(f"  {'joint':5s} {'gamma':>6s} {'W1 = 1 at':>11s} {head}  verdict")
    req = {c.name: c for c in study.inner[0].verification_reduced.checks}
    print(f"  {'req.':5s} {'':>6s} {'':>11s} " + "  ".join(
        f"{req[nm].sense}{req[nm].required:13.4g}" for nm, _ in LINES))
    for d in study.inner:
        ch = {c.name: c for c in d.verification_reduced.checks}
        wc = _crossover(d.weights.W1)
        print(f"  J{d.joint:<4d} {d.synthesis.gamma_achieved:6.3f} {wc:7.3g} rad/s "
              + "  ".join(f"{ch[nm].achieved:15.4g}" for nm, _ in LINES)
              + f"  {'meets' if d.passed else 'NOT MET'}")


def _runs(study) -> None:
    traj = study.trajectory
    print(f"Cascade on the spatial move: every joint +{traj.q1[0] - traj.q0[0]:.3f} rad "
          f"from the rest pose ({traj.vmax:g} rad/s, {traj.amax:g} rad/s^2, "
          f"{traj.duration:.1f} s in all)")
    for r in study.runs:
        rep = r.report
        print(f"  {r.label} (plant {r.plant}): validator "
              f"{'PASSED' if rep.passed else 'FAILED'}, {len(rep.failing)} of "
              f"{len(rep.metrics)} metrics over their limits")
        print(f"    {'joint':5s} " + " ".join(f"{'e_q ' + p[:5] + ' [mrad]':>17s}"
                                              for p in PHASES)
              + " " + " ".join(f"{'e_dF ' + p[:5] + ' [N]':>15s}" for p in PHASES[:2])
              + f" {'vibration [mrad]':>17s}")
        lim = [1e3 * rep.metric(f"e_q {rep.joint_names[0]} ({p})").required for p in PHASES]
        flim = [rep.metric(f"e_dF {rep.joint_names[0]} ({p})").required for p in PHASES[:2]]
        vlim = 1e3 * rep.metric(f"residual vibration {rep.joint_names[0]}").required
        print(f"    {'limit':5s} " + " ".join(f"{v:17.3g}" for v in lim) + " "
              + " ".join(f"{v:15.3g}" for v in flim) + f" {vlim:17.3g}")
        for nm in rep.joint_names:
            eq = [rep.metric(f"e_q {nm} ({p})") for p in PHASES]
            ef = [rep.metric(f"e_dF {nm} ({p})") for p in PHASES[:2]]
            vib = rep.metric(f"residual vibration {nm}")
            print(f"    {nm:5s} " + " ".join(
                f"{1e3 * c.achieved:15.3g} {'ok' if c.passed else '!!'}" for c in eq) + " "
                + " ".join(f"{c.achieved:13.3g} {'ok' if c.passed else '!!'}" for c in ef)
                + f" {1e3 * vib.achieved:15.3g} {'ok' if vib.passed else '!!'}")
        if r.modes is not None:
            m = r.modes
            print(f"    closed loop at the rest pose: spectral radius {m.spectral_radius:.6f},"
                  f" growth rate {m.growth_rate:+.3g} 1/s -> "
                  f"{'stable' if m.stable else 'UNSTABLE'}")
            osc = [md for md in m.modes if md.frequency_hz > 0] or list(m.modes)
            print(f"    least stable mode: {m.modes[0].describe()}")
            if osc[0] is not m.modes[0]:
                print(f"    least stable oscillatory mode: {osc[0].describe()}")
    if study.arm is not None:
        a = study.arm
        print(f"  arm design: {'PASSED' if a.passed else 'NOT MET'}; coupled least damping "
              f"{float(np.min(a.coupled.damping)):+.4f} (per-joint start "
              f"{float(np.min(a.coupled_per_joint.damping)):+.4f}, required "
              f"{a.damping_required:g}) at {len(a.poses)} design poses x "
              f"{len(a.coupled.labels) // len(a.poses)} tau_d; {a.time_s:.0f} s")
        for phrase in a.failing[:4]:
            print(f"    not met: {phrase}")


def run(out_dir=None, fast: bool = True) -> dict:
    """Run the analysis, print the tables, write the figures and the JSON to ``out_dir``.

    Returns
    -------
    dict
        ``study`` (the :class:`~cdhr_design.analysis.spatial.SpatialStudy`), ``runtime_s``
        and ``summary`` (its ``to_dict()``).
    """
    start = time.perf_counter()
    study = spatial_study("spatial5_concept", fast=fast)
    rest = study.rest
    print(f"spatial5_concept ({'fast' if fast else 'full'} settings; no published values: "
          "the robot of 5.1 was not built, its parameters are ASSUMED)")
    print(f"Rest pose q = [{', '.join(f'{v:+.4f}' for v in rest.q)}] rad, max |f(x, 0)| = "
          f"{rest.residual:.1e} (state units / s)")
    print("Elastic modes at rest (oscillatory):")
    for m in rest.modes.oscillatory_modes:
        print(f"  {m.frequency_hz:9.3f} Hz  damping {m.damping:8.4f}  "
              f"({', '.join(m.dominant_states)})")
    _inner(study)
    _runs(study)
    if study.bushing is not None:
        print(study.bushing.table())
    if study.gravity is not None:
        print(study.gravity.table())
        several = [i for i in range(study.gravity.n) if i not in study.gravity.dominant]
        print(f"  configuration-dependent (own angle explains < "
              f"{100 * study.gravity.threshold:.0f} % of the variance): "
              f"{', '.join(f'J{i + 1}' for i in several) or 'none'}")
        for p in study.pulleys:
            print("  " + p.table())
    summary = study.to_dict()
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        study.to_json(out / "ch5_spatial_robot.json")
        study.plot(out / "ch5_spatial_runs.png")
        if study.bushing is not None:
            study.bushing.plot(out / "ch5_spatial_bushing_feedforward.png")
        if study.gravity is not None:
            study.gravity.plot(out / "ch5_spatial_gravity.png")
        for p in study.pulleys:
            p.plot(out / f"ch5_spatial_pulley_J{p.joint}.png")
        print(f"wrote {out}/ch5_spatial_*")
    runtime = time.perf_counter() - start
    print(f"run time {runtime:.0f} s")
    return {"study": study, "runtime_s": runtime, "summary": summary}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="studies/out/ch5_spatial")
    ap.add_argument("--full", action="store_true", help="the full settings (minutes)")
    args = ap.parse_args()
    run(args.out, fast=not args.full)
