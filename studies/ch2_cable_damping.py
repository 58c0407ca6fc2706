"""Study: how the cable's structural damping decides the arm's stability, under each
damping model, and which tensile-rig experiment pins it best (issue 15; sections 2.5 and
6.2).

1. **Stability across the damping.**  The per-joint design (chapter 3, B.13 outer gains)
   and the whole-arm design (``cdhr synth arm``, when its file is given) on the coupled
   arm at the 11 poses of the manhole path, for Kelvin-Voigt times tau_d from 0 to
   1e-2 s: the least damping ratio of the sampled closed loop and the stable range of a
   common inner-gain scale (:mod:`cdhr_design.validation.coupled`) -- the issue's table,
   extended.  A rate-independent (Bouc-Wen) element has no damping at vanishing
   amplitude; its equivalent viscous time at the first cable-link mode,
   tau_eq = eta_h(a) / omega, is given at vibration strain amplitudes a, with the
   verdict of each design at that tau_eq.
2. **Which experiment pins the damping.**  Simulated logs with the bench truth
   (:data:`~cdhr_design.identification.damping_bench.TRUTH`), identified with
   :func:`~cdhr_design.identification.cable_damping.identify_cable_damping`: the 95 %
   half-width of tau_d, k_h and beta relative to their values, for cyclic tests at small
   and at large amplitude, at low and at high frequency, all nine, and ring-down tests.

Run: python studies/ch2_cable_damping.py [OUT_DIR] [--arm arm.json]
"""

from __future__ import annotations

import sys

import numpy as np

from cdhr_design.identification import damping_bench as db
from cdhr_design.identification.cable_damping import identify_cable_damping, loss_factor
from cdhr_design.identification.errors import FitSolverError
from cdhr_design.identification.logs import Log
from cdhr_design.params import load, load_robot
from cdhr_design.trajectory import load_scenario, plan_kinematic
from cdhr_design.validation.arm import coupled_verification
from cdhr_design.validation.coupled import coupled_models
from cdhr_design.validation.design import CascadeDesign, design_from_files, synthesised_design

#: Kelvin-Voigt times of the stability table [s]
TAUS = (0.0, 2.5e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2)
#: vibration strain amplitudes for the Bouc-Wen element's equivalent time [-]
AMPLITUDES = (1e-6, 1e-5, 1e-4)


def per_joint_design(robot) -> CascadeDesign:
    """The chapter 3 cascade: each inner loop synthesised on its held joint, B.13 outer
    gains (as the report's six-joint design)."""
    return synthesised_design(robot)


def stability_table(designs: dict, poses, taus=TAUS) -> dict:
    """Least damping and the stable inner-gain scales of each design at each tau_d."""
    out = {}
    for name, design in designs.items():
        rows = []
        for tau in taus:
            models = coupled_models(design, poses, cable_damping_times=(tau,))
            v = coupled_verification(design, models)
            lo, hi = v.margin.interval
            rows.append({"tau_d_s": tau, "least_damping": float(v.damping.min()),
                         "stable_scales": [lo, hi],
                         "stable_as_designed": bool(lo < 1.0 < hi)})
        out[name] = rows
    return out


def hysteresis_equivalents(material, mode_hz: float, kh_rel=0.02, beta=5e3) -> list[dict]:
    """tau_eq = eta_h(a) / omega of a Bouc-Wen element (k_h = kh_rel K_1, beta) at the
    cable-link mode ``mode_hz`` [Hz], at each strain amplitude of :data:`AMPLITUDES`."""
    params = {"K1": material.K1, "k_h": kh_rel * material.K1, "beta": beta}
    omega = 2 * np.pi * mode_hz
    out = []
    for a in AMPLITUDES:
        eta = loss_factor(params, a, mode_hz)["eta_hysteretic"]
        out.append({"amplitude": a, "eta": eta, "tau_eq_s": eta / omega})
    return out


def experiment_table(seed: int = 5) -> list[dict]:
    """Relative 95 % half-widths of tau_d, k_h, beta from each kind of experiment."""
    mat = load("zylon_pbo")
    cases = {
        "cyclic 1e-4 at 2 and 10 Hz": dict(amplitudes=(1e-4,), frequencies=(2.0, 10.0)),
        "cyclic 1e-3 at 2 and 10 Hz": dict(amplitudes=(1e-3,), frequencies=(2.0, 10.0)),
        "cyclic 1e-4 and 1e-3 at 2 Hz": dict(amplitudes=(1e-4, 1e-3), frequencies=(2.0,)),
        "cyclic 1e-4 and 1e-3 at 10 Hz": dict(amplitudes=(1e-4, 1e-3), frequencies=(10.0,)),
        "cyclic, all nine (3 x 3)": {},
    }
    rows = []
    for label, kw in cases.items():
        benches = db.cyclic_bench(seed=seed, **kw)
        rows.append(_widths(label, benches, mat))
    rows.append(_widths("ring-down, 50 and 100 kg", db.ringdown_bench(seed=seed), mat))
    return rows


def _widths(label, benches, mat) -> dict:
    logs = [Log(path=f"{label} {i + 1}", columns=b.columns) for i, b in enumerate(benches)]
    row = {"experiment": label, "logs": len(logs)}
    try:
        fit = identify_cable_damping(logs, [1.27], mat)
    except (ValueError, FitSolverError) as exc:
        row["error"] = str(exc)
        return row
    for k in ("tau_d", "k_h", "beta"):
        lo, hi = fit.interval(k)
        row[k] = 0.5 * (hi - lo) / abs(fit.value(k))
        row[f"{k}_covers_truth"] = bool(lo <= benches[0].truth[k] <= hi)
    return row


def run(out_dir=None, arm_file: str | None = None, experiments: bool = True) -> dict:
    """Both parts; prints the tables, writes the figure to ``out_dir``."""
    robot = load_robot("planar6_ansaldo")
    sc = load_scenario("manhole_inspection")
    poses = plan_kinematic(sc, robot).poses(11)
    designs = {"per joint (chapter 3, B.13)": per_joint_design(robot)}
    if arm_file:
        designs["arm design"] = design_from_files([arm_file], robot)
    table = stability_table(designs, poses)
    print("1. coupled closed loop at the 11 manhole poses against the Kelvin-Voigt time")
    print(f"   {'design':28s} {'tau_d [s]':>9s} {'least zeta':>10s} {'stable scales':>16s}")
    for name, rows in table.items():
        for r in rows:
            lo, hi = r["stable_scales"]
            band = f"{lo:.3g}-{hi:.3g}" if hi > lo else "none"
            print(f"   {name:28s} {r['tau_d_s']:9.3g} {r['least_damping']:10.4f} "
                  f"{band:>16s}{'' if r['stable_as_designed'] else '  UNSTABLE as designed'}")
    from cdhr_design.report.compute import default_rest_guess
    from cdhr_design.validation.damping import cable_mode_damping

    modes = cable_mode_damping(robot, default_rest_guess(robot))
    first = float(modes.models[0].frequencies_hz[0])
    equiv = hysteresis_equivalents(robot.cable_material, first)
    print(f"   Bouc-Wen element (k_h = 0.02 K_1, beta = 5e3, the bench truth) at the first "
          f"cable-link mode ({first:.3g} Hz):")
    for e in equiv:
        print(f"     strain amplitude {e['amplitude']:.0e}: eta {e['eta']:.3g}, equivalent "
              f"tau_d {e['tau_eq_s']:.3g} s")
    result = {"stability": table, "hysteresis_equivalent": equiv,
              "first_cable_mode_hz": first}
    if experiments:
        rows = experiment_table()
        print("2. which experiment pins the damping: relative 95 % half-widths")
        print(f"   {'experiment':32s} {'tau_d':>8s} {'k_h':>8s} {'beta':>8s}")
        for r in rows:
            if "error" in r:
                print(f"   {r['experiment']:32s} not identifiable: {r['error'][:60]}")
                continue
            print(f"   {r['experiment']:32s} {r['tau_d']:8.2%} {r['k_h']:8.2%} "
                  f"{r['beta']:8.2%}")
        result["experiments"] = rows
    if out_dir is not None:
        from pathlib import Path

        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 4))
        for name, rows in table.items():
            t = [max(r["tau_d_s"], 1e-5) for r in rows]
            ax.semilogx(t, [r["least_damping"] for r in rows], "o-", label=name)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.axhline(0.01, color="g", ls="--", lw=0.8, label="arm target 0.01")
        ax.set_xlabel("Kelvin-Voigt time tau_d [s] (0 plotted at 1e-5)")
        ax.set_ylabel("least damping ratio [-]")
        ax.set_title("coupled closed loop at the manhole poses", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        fig.savefig(Path(out_dir) / "ch2_cable_damping.png", dpi=110)
        plt.close(fig)
    return result


if __name__ == "__main__":
    args = sys.argv[1:]
    arm = None
    if "--arm" in args:
        k = args.index("--arm")
        arm = args[k + 1]
        del args[k:k + 2]
    run(args[0] if args else None, arm)
