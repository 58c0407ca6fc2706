"""Study: the cascade of Fig. 3.10 on the two-link rig (joints 5 and 6), Table 3.2.

The move of section 3.3 (0 -> pi/6 rad, 0.02 rad/s, 0.01 rad/s^2) on the nonlinear model
2.40 (four-element cables, screw-nut friction 2.22, motors under their drivers' current
loops with the 48 V limit, 200 Hz sampling, sensor noise and quantisation), with the
inner controllers synthesised by the toolkit (derived weights) and the outer gains B.13.

Readings (the spec leaves them open):

- B.13's units: 3.16 as printed, u = dF [N], so K_P = 225 N/rad and K_D = 21.21 N s/m on
  J_l^T qdot.  The joint-space reading (225 N m/rad) would fit Table 3.2's constant-
  velocity error (K_D qdot / K_P = 1.9e-3 rad against 1.5e-3), but on this model it makes
  the cascade unstable: the linearised loop has poles at +2.7 +- 33j rad/s, the first
  cable-link mode, which the inner loop (bandwidth ~15 rad/s) cannot follow.  With the
  printed reading the outer loop is 18 times softer (r K_P = 12.4 N m/rad) and the
  position errors are correspondingly larger than published.
- Feed-forward: the screw-nut friction 2.22 at the reference motor speed with the
  measured tensions, and c_m omega for the nut following the joint.
- Cable damping: tau_d = 5e-4 s (validator docstring); without it the inner loops drive
  the cable-link modes slowly unstable.

Agreement within a factor of about two is what the published data supports; the entries
outside it are marked and explained at the end.

Second table: the toolkit's own design for the rig (``cdhr synth arm --robot
two_link_rig``: inner loops tuned on the coupled rig over the cable-damping range, outer
stiffness K_P = 2 x 10 N / 2e-3 rad from the requirements, K_D = sqrt(2 K_P)) against the
experiment column and the validator's requirements (the experiment rounded up).

Run: python studies/ch3_cascade.py [OUT_DIR]
"""

from __future__ import annotations

import sys

from cdhr_design.validation.design import synthesised_design
from cdhr_design.validation.trajectory import JointTrajectory
from cdhr_design.validation.validator import validate

#: Table 3.2, simulation column: (acceleration, constant velocity)
PUBLISHED = {"e_q J5": (2.7e-3, 1.5e-3), "e_q J6": (3.7e-3, 1.5e-3),
             "e_dF J5": (6.7, 0.8), "e_dF J6": (10.6, 0.5)}
#: Table 3.2, experiment column
EXPERIMENT = {"e_q J5": (4.9e-3, 1.4e-3), "e_q J6": (7.1e-3, 0.7e-3),
              "e_dF J5": (18.3, 6.8), "e_dF J6": (27.9, 10.0)}
UNITS = {"e_q": "rad", "e_dF": "N"}


def arm_designed(move: JointTrajectory):
    """The rig's arm design (poses along the move and within 0.5 rad of it) and its
    validation on the move."""
    import numpy as np

    from cdhr_design.validation.arm import arm_design, design_poses

    along = move.samples(move.hold + np.linspace(0.0, move.move_time, 6))[:, :2]
    lo, hi = move.q_range
    res = arm_design("two_link_rig", design_poses(along, lo - 0.5, hi + 0.5, 4),
                     q_limits=(lo - 0.5, hi + 0.5))
    return res, validate(res.design, move)


def run(out_dir=None, arm: bool = True) -> dict:
    """Validate the default design on the Table 3.2 move; print the table side by side
    (and, with ``arm``, the arm-designed cascade against the experiment column)."""
    design = synthesised_design("two_link_rig")
    report = validate(design, JointTrajectory.table_3_2())
    print("Table 3.2: maximum tracking errors, two-link rig (simulation column)")
    print(f"{'':10s} {'acceleration':>24s} {'constant velocity':>24s}")
    print(f"{'':10s} {'paper':>11s} {'ours':>11s}  {'paper':>11s} {'ours':>11s}  unit  "
          "ratio (ours/paper)")
    ours = {}
    outside = []
    for key, (p_acc, p_const) in PUBLISHED.items():
        o_acc = report.value(f"{key} (acceleration)")
        o_const = report.value(f"{key} (constant velocity)")
        ours[key] = (o_acc, o_const)
        ratios = (o_acc / p_acc, o_const / p_const)
        flags = ["" if 0.5 <= r <= 2.0 else " *" for r in ratios]
        for phase, r in zip(("acceleration", "constant velocity"), ratios, strict=True):
            if not 0.5 <= r <= 2.0:
                outside.append(f"{key} ({phase})")
        print(f"{key:10s} {p_acc:11.3g} {o_acc:11.3g}  {p_const:11.3g} {o_const:11.3g}  "
              f"{UNITS[key.split()[0]]:>4s}  {ratios[0]:.2f}{flags[0]} / "
              f"{ratios[1]:.2f}{flags[1]}")
    largest_in = {}
    for key in ("e_q J5", "e_q J6", "e_dF J5", "e_dF J6"):
        a, c = ours[key]
        largest_in[key] = "acceleration" if a >= c else "constant velocity"
    print("largest error in: " + ", ".join(f"{k}: {v}" for k, v in largest_in.items())
          + " (published: acceleration for all)")
    print(f"* outside a factor of two: {', '.join(outside) or 'none'}")
    print("Why: the printed reading of B.13 makes the outer loop 18 times softer than the "
          "joint-space one: at constant velocity the position error is the force error "
          "over K_P = 225 N/rad (checked), so the 3 N our force loops leave (the slow tail "
          "of the inner loop's low-frequency pole-zero pair, as in B.11, and the screw-nut "
          "stiction; the published 0.5-0.8 N) become 1e-2 rad.  Our force errors while "
          "accelerating are smaller than published (the friction feed-forward uses the "
          "model itself).  The joint-space reading, which would give the published "
          "position errors, is unstable on this model (first cable-link mode, module "
          "docstring).")
    print(report.table())
    out = {"report": report, "ours": ours, "outside": outside, "largest_in": largest_in}
    if arm:
        res, rep_arm = arm_designed(JointTrajectory.table_3_2())
        print("\nThe toolkit's arm design for the rig (K_P "
              f"{res.design.outer.K_P[0, 0]:.4g} N/rad, K_D {res.design.outer.K_D[0, 0]:.4g} "
              "N s/m, inner loops tuned on the coupled rig) against Table 3.2's experiment")
        print(f"{'':10s} {'acceleration':>24s} {'constant velocity':>24s}")
        print(f"{'':10s} {'experiment':>11s} {'ours':>11s}  {'experiment':>11s} {'ours':>11s}"
              "  unit")
        for key, (x_acc, x_const) in EXPERIMENT.items():
            o_acc = rep_arm.value(f"{key} (acceleration)")
            o_const = rep_arm.value(f"{key} (constant velocity)")
            print(f"{key:10s} {x_acc:11.3g} {o_acc:11.3g}  {x_const:11.3g} {o_const:11.3g}  "
                  f"{UNITS[key.split()[0]]:>4s}")
        print("validator (requirements: the experiment column rounded up): "
              + ("PASSED" if rep_arm.passed else
                 "FAILED: " + ", ".join(m.name for m in rep_arm.failing)))
        out.update(arm=res, arm_report=rep_arm)
    if out_dir is not None:
        from pathlib import Path

        path = Path(out_dir) / "ch3_cascade.png"
        report.plot(path)
        print(f"wrote {path}")
    return out


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "studies/out/ch3")
