"""Study: designing the six-joint arm's inner loops -- the methods compared on the same
poses (issue 14; future work 6.2).

The poses: 11 along the manhole_inspection path and 8 across its joint limits, each at the
two ends of the cable-damping range (tau_d 5e-4 and 1e-2 s).  The methods:

1. per joint (chapter 3): each inner loop synthesised on its joint with the link held,
   B.13 outer gains as printed -- unstable together (the issue's finding);
2. the same loops with one common gain scale inside the band stable at every model (the
   report's former diagnosis) -- stable, but Table 3.1 no longer met;
3. per-joint H-infinity with the coupling as a small-gain uncertainty (W3 >= the
   interaction bound rho(|E|), :func:`~cdhr_design.validation.coupled.interaction_bound`)
   -- not built: the bound is printed beside the loop bandwidth Table 3.1 needs, and it
   exceeds 1 well below it;
4. the arm design (``cdhr synth arm``): the loops tuned on all the models at once -- kept.

Run: python studies/ch3_arm_design.py [OUT_DIR]
"""

from __future__ import annotations

import sys

import control
import numpy as np

from cdhr_design.params import load_robot
from cdhr_design.synthesis.inner import design_inner_loop, verify
from cdhr_design.synthesis.outer import PDGravity
from cdhr_design.synthesis.requirements import Requirements
from cdhr_design.trajectory import load_scenario, plan_kinematic
from cdhr_design.validation.arm import (
    arm_design,
    coupled_verification,
    damping_range_of,
    design_poses,
)
from cdhr_design.validation.coupled import coupled_models, interaction_bound
from cdhr_design.validation.design import B13

#: the cable damping interval of the robot's parameter set [s]
DAMPING_RANGE = damping_range_of(load_robot("planar6_ansaldo"))


def run(out_dir=None) -> dict:
    """The four methods on the same models; prints one row each and the bound."""
    sc = load_scenario("manhole_inspection")
    plan = plan_kinematic(sc, "planar6_ansaldo")
    poses = design_poses(plan.poses(11), sc.q_min, sc.q_max, 8)
    res = arm_design("planar6_ansaldo", poses, q_limits=(sc.q_min, sc.q_max))
    req = Requirements()
    per_joint = res.per_joint.with_(outer=PDGravity.diagonal(*B13, 6))
    models_b13 = coupled_models(per_joint, res.poses, cable_damping_times=DAMPING_RANGE)
    v1 = coupled_verification(per_joint, models_b13)
    lo, hi = v1.margin.interval
    k = 0.8 * hi if hi > lo else float("nan")
    scaled = per_joint.with_(inner=tuple(c.scaled(k) for c in per_joint.inner))
    v2 = coupled_verification(scaled, models_b13)
    designs = [design_inner_loop(per_joint.robot, j, robust=False, method="riccati")
               for j in range(1, 7)]
    t31_scaled = [verify(control.ss(d.reduced) * k, d.plants.loop, req) for d in designs]
    unmet = sorted({c.name for v in t31_scaled for c in v.checks if not c.passed})
    rows = [("1 per joint, B.13", "met", v1),
            (f"2 per joint x {k:.2f}, B.13", "NOT met: " + ", ".join(unmet) if unmet
             else "met", v2),
            ("4 arm design", "met" if all(v.passed for v in res.synthesis.verification)
             else "NOT met", res.coupled)]
    print(f"six-joint arm, {len(res.poses)} design poses x tau_d "
          f"{DAMPING_RANGE[0]:g}, {DAMPING_RANGE[1]:g} s")
    print(f"{'method':28s} {'Table 3.1':32s} {'least damping':>13s} {'stable scales':>16s}")
    for name, t31, v in rows:
        a, b = v.margin.interval
        print(f"{name:28s} {t31:32s} {v.damping.min():+13.4f} {a:7.3g}-{b:<8.3g}")
    w = np.array([0.25, 1.0, 1.8 / req.rise_time_s, 6.7, 9.5, 19.0, 55.0, 110.0])
    models = coupled_models(res.per_joint, res.poses[:11],
                            cable_damping_times=(DAMPING_RANGE[0],))
    bound = interaction_bound(models, [d.plants.loop for d in designs], w)
    print("3 small-gain interaction bound rho(|E|) along the path (a per-joint design "
          "needs |T_i| < 1/rho):")
    for wk, b in zip(w, bound, strict=True):
        print(f"  {wk:7.3g} rad/s  rho {b:8.3g}  -> |T| < {1 / b:.3g}")
    print(f"Table 3.1 needs the force loops to pass up to about 1.8 / t_r = "
          f"{1.8 / req.rise_time_s:.2g} rad/s (|T| ~ 1 there); the bound exceeds 1 already "
          "at 1-4 rad/s and 40 near 7-10 rad/s (the link modes with the motors free), so no "
          "weight W3 >= rho leaves a feasible per-joint problem: method 3 is infeasible by a "
          "factor of about 40.  The bound ignores that the closed force loops move those "
          "modes; method 4 works on the closed loop's eigenvalues instead.")
    if out_dir is not None:
        from pathlib import Path

        path = Path(out_dir) / "ch3_arm_design.png"
        res.plot(path)
        print(f"wrote {path}")
    return {"arm": res, "per_joint": v1, "scaled": (k, v2, unmet), "bound": (w, bound)}


def box_robustness(res, path_poses, n: int = 200, replays: int = 200, seed: int = 0,
                   workers: int | None = None) -> dict:
    """The arm design ``res`` over the Table A.2 box: ``n`` sampled cable-parameter sets,
    the coupled closed loop at the path poses at the low end of the damping range (the
    critical one), stable share and least damping; and the manhole plan followed in
    closed loop on ``replays`` of them (the validator's metrics, pass rate)."""
    from functools import partial

    from cdhr_design.trajectory.closed_loop import joint_path
    from cdhr_design.trajectory.ocp import drive_time_scale, tracking_reference
    from cdhr_design.validation.montecarlo import robustness, sample_robots
    from cdhr_design.validation.trajectory import PathTrajectory
    from cdhr_design.validation.validator import validation_sample

    robot = res.design.robot
    plants = sample_robots(robot, n, seed)
    models = coupled_models(res.design, path_poses, plants=plants,
                            cable_damping_times=(DAMPING_RANGE[0],))
    check = coupled_verification(res.design, models, gain_margin=False)
    print(f"Table A.2 box, {n} plants x {len(path_poses)} path poses at tau_d "
          f"{DAMPING_RANGE[0]:g} s: stable {100 * check.stable_fraction:.1f} %, least "
          f"damping {check.damping.min():+.4f} (required {check.damping_required:g}: "
          f"{100 * np.mean(check.damping >= check.damping_required):.1f} % of the models)")
    out = {"stable_fraction": check.stable_fraction, "least_damping": check.damping.min()}
    if replays:
        sc = load_scenario("manhole_inspection")
        plan = plan_kinematic(sc, robot)
        ref = tracking_reference(sc, plan)
        t, q, qd, _, _, _ = joint_path(ref.time_scaled(drive_time_scale(ref)))
        path = PathTrajectory(t, q, qd, hold=1.0, rest=3.0, settle_window=1.0)
        fn = partial(validation_sample, design=res.design, trajectory=path, compile_c=True)
        rob = robustness(robot, fn, replays, seed, workers=workers, progress=True)
        print(rob.table())
        out["replays"] = rob
    return out


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "studies/out/ch3")
