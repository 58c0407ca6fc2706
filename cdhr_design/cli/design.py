"""``cdhr synth`` (inner H-infinity loops, the whole-arm design, a plant from npz) and
``cdhr pulley``."""

from __future__ import annotations

import sys

from .closed_loop import parse_trajectory
from .values import figure_path


def cmd_synth_arm(args) -> int:
    """``cdhr synth arm``: the decentralised inner loops designed on the coupled arm."""
    import time
    from pathlib import Path

    from ..params import ParameterError, load_robot
    from ..synthesis import export
    from ..synthesis.requirements import load_requirements
    from ..validation.arm import arm_design, design_poses, read_poses

    robot = load_robot(args.robot)
    if args.scenario is not None and args.poses is not None:
        raise ParameterError("synth arm: give --scenario NAME|FILE or --poses FILE, not both")
    from ..validation.arm import damping_range_of

    if args.damping_range is None:
        lo, hi = damping_range_of(robot)
        source = robot.cable_material.damping_source or "the parameter set"
    else:
        lo, hi = args.damping_range
        source = "--damping-range"
    if not (0 <= lo <= hi):
        raise ParameterError(f"--damping-range {lo:g} {hi:g}: expected 0 <= LOW <= HIGH [s]")
    if args.out and Path(args.out).is_dir():
        raise ParameterError(f"--out {args.out}: is a directory; expected a JSON file")
    req = load_requirements(args.requirements)
    if args.scenario is not None:
        from ..trajectory import load_scenario, plan_kinematic

        scenario = load_scenario(args.scenario)
        if scenario.n_joints != robot.n_joints:
            raise ParameterError(f"--scenario {args.scenario}: {scenario.n_joints} "
                                 f"joints, {robot.name} has {robot.n_joints}")
        plan = plan_kinematic(scenario, robot)
        poses = design_poses(plan.poses(args.path_poses), scenario.q_min, scenario.q_max,
                             args.grid)
        where = (f"{args.path_poses} poses along the {scenario.name} path and {args.grid} "
                 "across its joint limits")
        limits = (scenario.q_min, scenario.q_max)
    elif args.poses is not None:
        poses = read_poses(args.poses, robot.n_joints)
        where = f"{len(poses)} poses from {args.poses}"
        limits = None
    else:
        import numpy as np

        traj = parse_trajectory(args.trajectory, robot.n_joints)
        along = traj.samples(traj.hold + np.linspace(0.0, traj.move_time,
                                                     args.path_poses))[:, :robot.n_joints]
        lo_q, hi_q = traj.q_range
        poses = design_poses(along, lo_q - 0.5, hi_q + 0.5, args.grid)
        limits = (lo_q - 0.5, hi_q + 0.5)
        where = (f"{args.path_poses} poses along the move {args.trajectory or 'of Table 3.2'}"
                 f" and {args.grid} within 0.5 rad of its range")
    kp, kd = args.outer_gains if args.outer_gains else (None, None)
    t0 = time.perf_counter()
    print(f"arm design of {robot.name}: {where}, cable damping tau_d {lo:.3g}-{hi:.3g} s "
          f"({source})", flush=True)
    res = arm_design(robot, poses, damping_range=(lo, hi), requirements=req,
                     max_iter=args.max_iter, kp=kp, kd=kd, q_limits=limits,
                     progress=lambda msg: print(f"[{time.perf_counter() - t0:5.0f} s] {msg}",
                                                flush=True))
    print(res.table())
    if args.out:
        export.write_json(args.out, res.to_dict())
        print(f"wrote {args.out}")
    if args.plot:
        path = Path(args.plot) / "arm_design.png"
        path.parent.mkdir(parents=True, exist_ok=True)
        res.plot(path)
        print(f"wrote {path}")
    if not res.passed:
        print("requirements not met: " + "; ".join(res.failing), file=sys.stderr)
        return 3
    return 0


def cmd_synth(args) -> int:

    from ..params import ParameterError
    from ..synthesis import export

    if args.what == "arm":
        return cmd_synth_arm(args)
    if args.what == "hinf":
        from ..synthesis.hinf import hinf_syn, read_plant_npz

        if not args.plant:
            raise ParameterError("synth hinf: give the generalised plant PLANT.npz")
        ignored = [f for f, v in (("--joint", args.joint), ("--rate", args.rate),
                                  ("--weights", args.weights), ("--requirements",
                                                                args.requirements))
                   if v is not None]
        if ignored:
            raise ParameterError(f"synth hinf: {', '.join(ignored)} belong to 'synth inner'; "
                                 "a plant file carries its own weights")
        plant = read_plant_npz(args.plant, nmeas=args.nmeas, ncon=args.ncon)
        res = hinf_syn(plant, nmeas=args.nmeas, ncon=args.ncon, method=args.path)
        print(f"gamma achieved {res.gamma_achieved:.6g} by the {res.method} path (LMI "
              f"{res.gamma_lmi:.6g}, Riccati {res.gamma_riccati:.6g}; {res.solver_status}), "
              f"closed loop {'stable' if res.stable else 'UNSTABLE'}, {res.time_s:.2f} s")
        if args.out:
            export.write_json(args.out, res.to_dict())
            print(f"wrote {args.out}")
        return 0
    from ..synthesis.inner import design_inner_loop
    from ..synthesis.requirements import load_requirements

    if args.plant:
        raise ParameterError(f"synth {args.what}: {args.plant}: a plant file is for "
                             "'synth hinf'")
    args.joint = 5 if args.joint is None else args.joint
    args.rate = 200.0 if args.rate is None else args.rate
    args.weights = args.weights or "derived"
    req = load_requirements(args.requirements)
    design = design_inner_loop(args.robot, args.joint, requirements=req,
                               weights_kind=args.weights)
    disc = export.discretise(design.reduced, args.rate, method=args.method)
    print(f"joint {args.joint}: gamma achieved {design.synthesis.gamma_achieved:.4g}, "
          f"controller {design.full.nstates} states, reduced to {design.reduced.nstates}")
    print("full controller on the real plant:")
    print(design.verification_full.table())
    print("reduced controller on the real plant:")
    print(design.verification_reduced.table())
    doc = {"robot": args.robot, "joint": args.joint,
           "weights": args.weights, "gamma_achieved": design.synthesis.gamma_achieved,
           "gamma_lmi": design.synthesis.gamma_lmi,
           "full": export.state_space_json(design.full),
           "reduced": export.state_space_json(design.reduced),
           "discrete": {**export.state_space_json(disc), "method": args.method},
           "torque_command_unit": "per mille of the rated torque k_m i_n",
           "verification": design.verification_reduced.to_dict(),
           "verification_full": design.verification_full.to_dict()}
    if args.out:
        export.write_json(args.out, doc)
        print(f"wrote {args.out}")
    if args.c_header:
        export.write_c_header(args.c_header, disc, name=f"inner_j{args.joint}")
        print(f"wrote {args.c_header}")
    if args.plot:
        from ..plotting.synthesis import plot_inner_loop

        for path in plot_inner_loop(design, args.plot):
            print(f"wrote {path}")
    if design.robust is not None:
        print(design.robust.table())
    if not design.passed:
        unmet = [f"{c.name} ({c.achieved:.4g} {c.unit} > {c.required:.4g} {c.unit})"
                 for v in (design.verification_full, design.verification_reduced)
                 for c in v.checks if not c.passed]
        if design.robust is not None:
            unmet += [f"{c.name} over the parameter box ({c.achieved:.4g} {c.unit})"
                      for c in design.robust.worst if not c.passed]
        stab = [] if design.verification_reduced.stable else ["the reduced loop is unstable"]
        gam = design.synthesis.gamma_achieved
        why = (f"; gamma = {gam:.3g} > 1: the weights derived from these requirements "
               "cannot all be met" if gam > 1.5 else "")
        print("requirements not met: " + ", ".join(dict.fromkeys(stab + unmet)) + why,
              file=sys.stderr)
        for c in design.weights.conflicts:
            print(f"  conflicting requirements: {c}", file=sys.stderr)
    return 0 if design.passed else 3


def cmd_pulley(args) -> int:
    from pathlib import Path

    from .. import pulley as pl
    from ..params import ParameterError, load_robot
    from ..pulley.export import export_files

    if args.robot_joint is not None:
        robot = load_robot(args.robot)
        try:
            pose = [float(v) for v in args.pose.split(",")] if args.pose else \
                [-1.5707963267948966] + [0.0] * (robot.n_joints - 1)
        except ValueError:
            raise ParameterError(f"--pose {args.pose!r}: expected comma-separated angles "
                                 "in rad") from None
        if len(pose) != robot.n_joints:
            raise ParameterError(f"--pose: {len(pose)} angles for {robot.n_joints} joints")
        report = pl.design_for_robot(robot, args.robot_joint, pose)
        print(f"{robot.name} joint {args.robot_joint}: other joints at pose "
              f"{', '.join(f'{v:.4g}' for v in pose)} rad")
    else:
        source = args.example or args.spec
        if args.example and args.spec:
            raise ParameterError(f"pulley design: give SPEC.toml ({args.spec}) or --example "
                                 f"{args.example}, not both")
        if source is None:
            raise ParameterError("pulley design: give SPEC.toml or --example pendulum|generic")
        report = pl.design_pulleys(pl.load_spec(source))
    for name in pl.METHODS:
        r = report[name]
        err = "infeasible" if not r.feasible else f"max |error| {r.max_abs_error:.4g} N m"
        fails = "; ".join(f"pulley {f.pulley} {f.kind} at design angle "
                          f"{f.design_angle_rad:.3f} rad"
                          for f in r.failures)
        print(f"  {name:9s} {err}" + (f" ({fails})" if fails else ""))
    chosen = report[args.method]
    if (args.stl or args.dxf) and not chosen.feasible:
        raise pl.PulleySpecError(f"pulley design: the {args.method} design is infeasible; "
                                 "nothing written")
    n = len(chosen.pulleys)
    files = {}
    for flag, fmt in ((args.stl, "stl"), (args.dxf, "dxf")):
        if flag:
            base = Path(flag)
            for k in range(1, n + 1):
                path = base if n == 1 else base.with_name(f"{base.stem}_{k}{base.suffix}")
                files[path] = (fmt, k)
    for info in export_files(chosen, files):        # all files or none
        print(f"wrote {info.path}")
    if args.plot:
        from ..plotting.pulley import plot_torque

        path = figure_path(args.plot, "pulley_torque.png")
        plot_torque(report, path)
        print(f"wrote {path}")
    if args.json:
        report.to_json(args.json)
        print(f"wrote {args.json}")
    return 0
