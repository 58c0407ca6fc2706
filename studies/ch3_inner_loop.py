"""Study: the inner force loop of joints 5 and 6 (Table B.3) on the real plant G_p G_a
linearised from the models.

1. The paper's own controllers B.11/B.12 on our plant, each Table B.3 figure beside the
   published one (checks plant and verification against the published figures).
2. The synthesised controllers (H-infinity, derived weights, reduced), beside them.
3. The H-infinity levels on B.5-B.10 as printed: the paper's controller, ours (and the
   path that produced it: the SDP alone stalls above the optimum on these weights, by an
   amount that depends on Clarabel's version, so the certified Riccati path is taken),
   the LMI alone, and python-control's Riccati hinfsyn on the integrator-regularised plant
   as the independent reference (with whether its loop is stable: on J5 it is not).

Run: python studies/ch3_inner_loop.py [OUT_DIR]  (figures: step responses with B.11/B.12
as the reference line, and the frequency-domain performance)
"""

from __future__ import annotations

import control

from cdhr_design.synthesis.inner import verify
from cdhr_design.synthesis.plant import joint_plants
from cdhr_design.synthesis.requirements import Requirements

S = control.tf("s")
#: eqs. B.11, B.12
PAPER_CONTROLLERS = {
    5: 880.85 * (S + 1.6) * (S + 0.682) / ((S + 0.144) * (S**2 + 52.55 * S + 1376)),
    6: 873.24 * (S + 1.61) * (S + 0.658) / ((S + 0.144) * (S**2 + 48.73 * S + 1180)),
}
#: Table B.3 (joint 5, joint 6)
PUBLISHED = {"e_dFc (ramp)": (3.7, 3.7), "dFc_dp": (5.93e-3, 5.95e-3),
             "dFc_ds": (4.49e-5, 3.75e-5), "t_r": (0.129, 0.134), "t_s,2%": (1.440, 1.461),
             "overshoot": (13.0, 13.7)}
#: relative tolerance per figure and why
TOLERANCE = {"t_r": (0.02, "3 digits; ours interpolates the 10 % and 90 % crossings "
                           "(J6 0.1322 s, 0.1335 s on the bare 1.5 ms sample grid)"),
             "t_s,2%": (0.01, "3-4 digits"),
             "overshoot": (0.01, "3 digits"),
             "dFc_ds": (0.03, "|T(j628)|: sensitive to the current-loop poles (0.1 %) "
                              "and the paper's reading of the 628 rad/s line"),
             "dFc_dp": (0.10, "|S(j0.25)| d_p0: our creep pole and K_pdc differ by 0.6 % "
                              "(Table B.1a flags), S at 0.25 rad/s amplifies that"),
             "e_dFc (ramp)": (0.10, "the real plant has no integrator (creep pole 4.9e-5 "
                                    "rad/s): the 'steady-state' ramp error depends on the "
                                    "horizon; ours is taken after 30 s")}


def run() -> dict[int, dict[str, float]]:
    """Print Table B.3 published vs ours (paper's controllers on our plant); return ours."""
    out = {}
    req = Requirements()
    print("Table B.3: inner loop with the paper's controllers B.11/B.12 on the real plant")
    print(f"{'':14s} {'required':>9s} | {'J5 paper':>9s} {'J5 ours':>9s} | "
          f"{'J6 paper':>9s} {'J6 ours':>9s} | tol")
    for joint, k in PAPER_CONTROLLERS.items():
        v = verify(k, joint_plants("planar6_ansaldo", joint).loop, req)
        out[joint] = {c.name: c.achieved for c in v.checks}
        out[joint]["_passed"] = v.passed
        req_of = {c.name: c.required for c in v.checks}
    for name, (p5, p6) in PUBLISHED.items():
        tol = TOLERANCE[name][0]
        print(f"{name:14s} {req_of[name]:9.4g} | {p5:9.4g} {out[5][name]:9.4g} | "
              f"{p6:9.4g} {out[6][name]:9.4g} | {100 * tol:.0f} %")
    for name, (_tol, why) in TOLERANCE.items():
        print(f"  {name}: {why}")
    return out


def hinf_levels(joint: int, paper_design, delta: float = 1e-3) -> dict[str, float]:
    """||T_zw||_inf on the generalised plant with B.5-B.10 as printed: the paper's
    controller, our design on the same weights (and the LMI level alone), and Riccati
    hinfsyn (python-control / SLICOT SB10AD) on the plant regularised by a disturbance
    delta at the plant input (``linfnorm``; ``"hinfsyn loop stable"`` says whether that
    controller stabilises: SB10AD's own gamma iteration does not check it strictly)."""
    import numpy as np

    from cdhr_design.synthesis.inner import mixed_sensitivity_plant

    gen, _ = mixed_sensitivity_plant(paper_design.nominal, paper_design.weights, None,
                                     paper=True)
    a, b, c, d = (np.asarray(m, float) for m in (gen.A, gen.B, gen.C, gen.D))
    reg = control.ss(a, np.hstack([b[:, :1], delta * b[:, 1:], b[:, 1:]]), c,
                     np.hstack([d[:, :1], delta * d[:, 1:], d[:, 1:]]))
    k_ric, *_ = control.hinfsyn(reg, 1, 1)
    cl_ric = gen.lft(k_ric)
    syn = paper_design.synthesis
    return {"paper B.11/B.12": control.linfnorm(gen.lft(control.ss(PAPER_CONTROLLERS[joint])))[0],
            f"ours ({syn.method})": syn.gamma_achieved,
            "LMI level": syn.gamma_lmi,
            "Riccati (regularised)": control.linfnorm(cl_ric)[0],
            "hinfsyn loop stable": float(np.all(np.linalg.eigvals(cl_ric.A).real < 0))}


def run_synthesis(out_dir=None) -> dict:
    """Synthesise joints 5 and 6 (derived and printed weights), print them beside the
    paper's controllers; write the figures to ``out_dir`` if given."""
    from cdhr_design.synthesis.inner import design_inner_loop

    res = {}
    print("\nSynthesised (LMI H-infinity, derived weights, reduced controller) on the real plant")
    for joint in (5, 6):
        d = design_inner_loop("planar6_ansaldo", joint)
        pd = design_inner_loop("planar6_ansaldo", joint, weights_kind="paper", robust=False)
        paper_v = verify(PAPER_CONTROLLERS[joint], d.plants.loop, Requirements())
        print(f"joint {joint}: gamma {d.synthesis.gamma_achieved:.4g}, "
              f"{d.full.nstates} -> {d.reduced.nstates} states")
        print(f"  {'':14s} {'required':>9s} {'paper K':>9s} {'full':>9s} {'reduced':>9s} "
              f"{'box worst':>9s}")
        for i, c in enumerate(d.verification_reduced.checks):
            print(f"  {c.name:14s} {c.required:9.4g} {paper_v.checks[i].achieved:9.4g} "
                  f"{d.verification_full.checks[i].achieved:9.4g} {c.achieved:9.4g} "
                  f"{d.robust.worst[i].achieved:9.4g}")
        print(f"  all requirements met: full {d.verification_full.passed}, reduced "
              f"{d.verification_reduced.passed}, box ({d.robust.samples} plants) "
              f"{d.robust.passed}")
        levels = hinf_levels(joint, pd)
        print("  H-infinity level on B.5-B.10 as printed: " + ", ".join(
            f"{k} {v:.4g}" for k, v in levels.items()))
        print(f"  ours with the printed weights ({pd.synthesis.method} path, "
              f"{pd.synthesis.solver_status}): requirements met "
              f"{pd.verification_reduced.passed} "
              f"(t_s {pd.verification_reduced.checks[4].achieved:.3g} s, overshoot "
              f"{pd.verification_reduced.checks[5].achieved:.3g} %)")
        res[joint] = {"design": d, "paper_weights": pd, "levels": levels}
        if out_dir is not None:
            from cdhr_design.plotting.synthesis import plot_inner_loop

            for path in plot_inner_loop(d, out_dir, reference=PAPER_CONTROLLERS[joint],
                                        reference_label=f"paper B.{10 + joint - 4}"):
                print(f"  wrote {path}")
    lv = {j: res[j]["levels"] for j in res}
    import clarabel

    ours = {j: res[j]["paper_weights"].synthesis for j in res}
    print(f"Printed weights: ours {ours[5].gamma_achieved:.4g} / {ours[6].gamma_achieved:.4g} "
          f"({ours[5].method} / {ours[6].method} path) against the paper's controllers "
          f"{lv[5]['paper B.11/B.12']:.4g} / {lv[6]['paper B.11/B.12']:.4g}. The SDP alone "
          f"stops at {ours[5].gamma_lmi:.3g} / {ours[6].gamma_lmi:.3g} (this run: Clarabel "
          f"{clarabel.__version__}; 1.20 / 1.20 with 0.11.1, 1.40 / 1.18 with 0.9.0): B.7's "
          "near-integrator (2.5e-5 rad/s) and B.8's high-frequency gain 1000 make it "
          "ill-conditioned beyond double precision (bound-limited), so the verified Riccati "
          "level is taken; the result no longer depends on the SDP solver's version.")
    return res


if __name__ == "__main__":
    import sys

    run()
    run_synthesis(sys.argv[1] if len(sys.argv) > 1 else "studies/out/ch3")
