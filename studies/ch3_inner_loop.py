"""Study: the inner force loop of joints 5 and 6 (Table B.3) with the paper's own
controllers B.11/B.12 on the real plant G_p G_a linearised from the models.

Each Table B.3 figure is printed beside the published one. The synthesised controller
(LMI H-infinity on the generalised plant of Fig. 3.4) is added by the synthesis tools;
this study checks the plant and the verification against the published figures first.

Run: python studies/ch3_inner_loop.py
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
TOLERANCE = {"t_r": (0.01, "3 digits"), "t_s,2%": (0.01, "3-4 digits"),
             "overshoot": (0.01, "3 digits"),
             "dFc_ds": (0.03, "|T(j628)|: sensitive to the current-loop poles (0.1 %) "
                              "and the paper's reading of the 628 rad/s line"),
             "dFc_dp": (0.10, "|S(j0.25)| d_p0: our creep pole and K_pdc differ by 0.6 % "
                              "(Table B.1a flags), S at 0.25 rad/s amplifies that"),
             "e_dFc (ramp)": (0.10, "the real plant has no integrator (creep pole 4.9e-5 "
                                    "rad/s): the 'steady-state' ramp error depends on the "
                                    "horizon; ours is taken after 30 s")}


def run() -> dict[int, dict[str, float]]:
    """Print Table B.3 published vs ours; return ours."""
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


if __name__ == "__main__":
    run()
