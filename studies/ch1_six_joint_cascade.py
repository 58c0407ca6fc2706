"""Study: the six-joint prototype under the cascade, and the end-effector deviation the
cable elasticity causes (cf. Fig. 1.3).

Every joint gets its own synthesised inner force loop (derived weights; all six meet
Table 3.1 on their real plants) and the B.13 outer gains (3.16 as printed).  From the
hanging pose the joints move together by 0.1 rad (0.01 rad/s, 0.005 rad/s^2) on the
nonlinear model with the hardware effects.  As on the two-link rig (studies/ch3_cascade.py)
the joint errors are the force loops' few-newton errors over the soft outer stiffness of
3.16 as printed, plus the screw-nut stiction once the joints stop; through the 3 m chain
they add up at the end effector: the deviation |FK(q) - FK(q_ref)| is reported along the
move and at the end (measured: 155 mm while moving, 81 mm at the end).

Run: python studies/ch1_six_joint_cascade.py [OUT_DIR]
"""

from __future__ import annotations

import sys

import numpy as np

from cdhr_design.models.robots import chain_of
from cdhr_design.validation.design import synthesised_design
from cdhr_design.validation.trajectory import JointTrajectory
from cdhr_design.validation.validator import validate


def run(out_dir=None) -> dict:
    """Validate the six-joint cascade; print joint errors and the end-effector deviation."""
    design = synthesised_design("planar6_ansaldo")
    q0 = np.array([-np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])
    traj = JointTrajectory(q0, q0 + 0.1, 0.01, 0.005, hold=0.5, rest=4.0, settle_window=1.0)
    rep = validate(design, traj)
    chain = chain_of(design.robot)
    ee = np.array([chain.frame_poses(q)[-1][:3, 3] for q in rep.q[::10]])
    ee_ref = np.array([chain.frame_poses(q)[-1][:3, 3] for q in rep.q_ref[::10]])
    dev = np.linalg.norm(ee - ee_ref, axis=1)
    moving = (rep.phases["acceleration"] | rep.phases["constant velocity"])[::10]
    print("Six-joint prototype, cascade on the nonlinear model (hanging pose + 0.1 rad)")
    print(f"{'joint':6s} {'e_q acc [rad]':>14s} {'e_q const [rad]':>16s} "
          f"{'e_dF const [N]':>15s} {'final [rad]':>12s}")
    for nm in rep.joint_names:
        print(f"{nm:6s} {rep.value(f'e_q {nm} (acceleration)'):14.3g} "
              f"{rep.value(f'e_q {nm} (constant velocity)'):16.3g} "
              f"{rep.value(f'e_dF {nm} (constant velocity)'):15.3g} "
              f"{rep.value(f'e_q {nm} (final)'):12.3g}")
    out = {"ee_max_moving_m": float(dev[moving].max()), "ee_final_m": float(dev[-1]),
           "report": rep}
    print(f"end-effector deviation: max {1e3 * out['ee_max_moving_m']:.1f} mm while moving, "
          f"{1e3 * out['ee_final_m']:.1f} mm at the end (3 m reach)")
    print(rep.table().splitlines()[-1])
    if out_dir is not None:
        from pathlib import Path

        path = Path(out_dir) / "ch1_six_joint_cascade.png"
        rep.plot(path)
        print(f"wrote {path}")
    return out


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "studies/out/ch1")
