"""Study: a joint of the prototype with and without its gravity-compensating pulley pair
(chapter 4 motivation: "relieve actuators from overcoming the pull of gravity and
increase their dynamic response").

Joint 5 of the two-link rig (joint 5 of the prototype) gets the refined pulley pair
designed for its gravity torque (joint 6 at 0, range -0.2 .. 0.8 rad).  The cascade moves
both joints as in Table 3.2, once without and once with the pair in the model (the outer
loop's gravity term then subtracts the pair's torque).  Reported: peak and RMS motor
current of J5, and the cable force difference J5's cables carry.

Then the question of a faster actuator: with a smaller gearbox reduction N_g the joint
speed limit omega_n N_t / r grows as 1 / N_g, and so does every torque the motor sees
through the screw (gravity N_t dF, screw friction d F tan / (2 N_g)); the viscous term
c_m omega shrinks.  From the motor torque balance along the move, k_m i = N_t dF
- tau_friction(2.22) + c_m omega (+ J omega_dot), evaluated with the simulated cable
forces at the nominal ratio (quasi-static: the forces do not depend on N_g to first
order), the least N_g whose peak current stays within the rated current i_n is found
with and without the pair.  This extrapolation is stated as such: it does not redesign
and re-simulate the inner loops at the new ratio.

Run: python studies/ch4_pulley_in_loop.py [OUT_DIR]
"""

from __future__ import annotations

import sys

import numpy as np

from cdhr_design.models.friction import screw_nut_torque
from cdhr_design.pulley import design_for_robot
from cdhr_design.validation.design import synthesised_design
from cdhr_design.validation.trajectory import JointTrajectory
from cdhr_design.validation.validator import validate

RANGE = (-0.2, 0.8)


def motor_current(robot, i: int, report, gear_ratio: float) -> np.ndarray:
    """Quasi-static motor current [A] of joint index ``i`` along a validation run if the
    gearbox ratio were ``gear_ratio`` (cable forces as simulated, motor speed from the
    reference, whose sampled acceleration is free of the encoder noise)."""
    m, s = robot.motor, robot.screw
    nt = float(np.ravel(s.pitch)[i]) / (2 * np.pi * gear_ratio)
    r = float(robot.cable_jacobian_matrix(report.q[0])[i, i])
    qd = np.gradient(report.q_ref[:, i], report.t)      # the reference: smooth
    omega = r * qd / nt
    omega_dot = np.gradient(omega, report.t)
    dF = report.dF[:, i]
    tp = float(np.ravel(robot.cables.preload)[i])
    f1, f2 = tp + dF / 2, tp - dF / 2
    geo = {k: float(np.ravel(getattr(s, k))[i])
           for k in ("mean_diameter", "friction_angle", "lead_angle")}
    fric = np.array([float(screw_nut_torque(w, a, b, gear_ratio=gear_ratio, smoothing=1.0,
                                            **geo))
                     for w, a, b in zip(omega, f1, f2, strict=True)])
    k_m = float(np.ravel(m.torque_constant)[i])
    c_m = float(np.ravel(m.damping)[i])
    j_m = float(np.ravel(robot.motor_inertia)[i])
    torque = nt * dF - fric + c_m * omega + j_m * omega_dot
    return torque / k_m


def run(out_dir=None) -> dict:
    """Validate with and without the pair; print currents and the ratio scan."""
    design = synthesised_design("two_link_rig")
    robot = design.robot
    pulley = design_for_robot(robot, 1, [0.0, 0.0], theta_range=RANGE)
    ver = pulley["refined"].verification
    tab = (np.asarray(ver.theta, float), np.asarray(ver.net, float))
    traj = JointTrajectory.table_3_2()
    runs = {"without pulleys": validate(design, traj),
            "with the J5 pair": validate(design.with_(pulleys={5: tab}), traj)}
    print("Joint 5 of the prototype (two-link rig), Table 3.2 move, cascade on the "
          "nonlinear model")
    print(f"pulley pair: refined design, max torque error "
          f"{pulley['refined'].max_abs_error:.3g} N m over {RANGE} rad")
    print(f"{'':18s} {'peak I [A]':>10s} {'rms I [A]':>10s} {'mean dF [N]':>12s} "
          f"{'e_q acc [rad]':>14s}")
    out = {}
    for label, rep in runs.items():
        cur = rep.current[:, 0]
        out[label] = {"peak_A": float(np.abs(cur).max()),
                      "rms_A": float(np.sqrt(np.mean(cur**2))),
                      "mean_dF_N": float(rep.dF[:, 0].mean()),
                      "e_q_acc_rad": rep.value("e_q J5 (acceleration)")}
        o = out[label]
        print(f"{label:18s} {o['peak_A']:10.3g} {o['rms_A']:10.3g} {o['mean_dF_N']:12.4g} "
              f"{o['e_q_acc_rad']:14.3g}")
    n_g = float(np.ravel(robot.motor.gear_ratio)[0])
    i_n = float(np.ravel(robot.motor.nominal_current)[0])
    ratios = np.geomspace(n_g, 1.0, 60)
    print(f"\nQuasi-static current budget vs gearbox ratio (nominal N_g = {n_g:g}, "
          f"rated current i_n = {i_n:g} A):")
    least = {}
    for label, rep in runs.items():
        peaks = np.array([np.abs(motor_current(robot, 0, rep, g)).max() for g in ratios])
        ok = ratios[peaks <= i_n]
        least[label] = float(ok.min()) if ok.size else float("nan")
        out[label]["least_gear_ratio"] = least[label]
        rms0 = float(np.sqrt(np.mean(motor_current(robot, 0, rep, n_g) ** 2)))
        print(f"  {label:18s} at N_g {n_g:g}: peak {peaks[0]:.3g} A, rms {rms0:.3g} A "
              f"(simulated {out[label]['peak_A']:.3g} / {out[label]['rms_A']:.3g} A); "
              f"least N_g within i_n: {least[label]:.3g}")
        out[label]["budget_rms_A"] = rms0
    gain = least["without pulleys"] / least["with the J5 pair"]
    print(f"  the pair allows a {gain:.2f} times lower reduction, i.e. a {gain:.2f} times "
          "faster joint for the same rated current (extrapolated, see docstring)")
    out["speed_gain"] = gain
    if out_dir is not None:
        from pathlib import Path

        for label, rep in runs.items():
            path = Path(out_dir) / f"ch4_pulley_{label.replace(' ', '_')}.png"
            rep.plot(path)
            print(f"wrote {path}")
    return out


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "studies/out/ch4")
