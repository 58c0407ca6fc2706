"""``cdhr validate``, ``robustness`` and ``plan``: the commands that run the cascade on
the nonlinear model, and the design and trajectory options they share."""

from __future__ import annotations

import sys

from .values import figure_path


def parse_trajectory(spec: str | None, n: int):
    """``Q0:Q1:VMAX:AMAX`` (rad, rad, rad/s, rad/s^2, the same move for every joint) or the
    Table 3.2 move by default."""
    import numpy as np

    from ..params import ParameterError
    from ..validation.trajectory import JointTrajectory

    if spec is None:
        return JointTrajectory.table_3_2(n)
    try:
        q0, q1, vmax, amax = (float(v) for v in spec.split(":"))
    except ValueError:
        raise ParameterError(f"--trajectory {spec!r}: expected Q0:Q1:VMAX:AMAX in rad, rad, "
                             "rad/s, rad/s^2") from None
    return JointTrajectory(np.full(n, q0), np.full(n, q1), vmax, amax)


def run_setup(args, default_trajectory: str | None = None):
    """Robot, checked trajectory, design and hardware of ``cdhr validate``/``robustness``
    (the trajectory is checked before the design is synthesised)."""
    from ..params import ParameterError, load_robot
    from ..validation.hardware import HardwareModel

    robot = load_robot(args.robot)
    traj = parse_trajectory(args.trajectory or default_trajectory, robot.n_joints)
    traj.check(robot)
    for flag, on in (("--sliding-friction", args.sliding_friction),
                     ("--bushing-feedforward", args.bushing_feedforward)):
        if on and robot.bushing_friction is None:
            raise ParameterError(f"{flag}: robot {robot.name} has no [bushing_friction] "
                                 "section (eq. (5.13), Table 5.3)")
    design = design_from_args(args)
    if args.bushing_feedforward:   # the direction's width from this move's sliding speeds
        from ..validation.cascade import sliding_band

        design = design.with_(bushing_band=sliding_band(robot, traj))
    hw = HardwareModel.ideal() if args.ideal_hardware else HardwareModel(seed=args.seed)
    return robot, traj, design, hw


def design_from_args(args):
    """The cascade design of ``cdhr validate``/``robustness``: controller files or a
    fresh synthesis, the outer gains and the switches."""
    from ..params import load_robot
    from ..synthesis.outer import PDGravity
    from ..validation.design import design_from_files, synthesised_design

    robot = load_robot(args.robot)
    switches = dict(gravity_compensation=not args.no_gravity_compensation,
                    friction_feedforward=not args.no_friction_feedforward,
                    bushing_feedforward=args.bushing_feedforward)
    if not args.controllers:
        kp, kd = args.outer_gains or (225.0, 21.21)
        design = synthesised_design(robot, kp=kp, kd=kd, outer_reading=args.outer_reading,
                                    **switches)
    else:
        outer = (PDGravity.diagonal(*args.outer_gains, robot.n_joints)
                 if args.outer_gains else None)     # None: the design file's own
        design = design_from_files(args.controllers, robot, outer=outer,
                                   outer_reading=args.outer_reading, rate=args.rate,
                                   **switches)
    if args.inner_gain != 1.0:
        design = design.with_(inner=tuple(c.scaled(args.inner_gain) for c in design.inner))
    return design


def write_outputs(args, result, figure: str, extra: dict | None = None) -> None:
    """``--json`` (the result's to_dict, updated with ``extra``) and ``--plot DIR`` (its
    figure) of validate and robustness."""

    from ..synthesis.export import write_json

    if args.json:
        write_json(args.json, {**result.to_dict(), **(extra or {})})
        print(f"wrote {args.json}")
    if args.plot:
        path = figure_path(args.plot, figure)
        result.plot(path)
        print(f"wrote {path}")


def cmd_validate(args) -> int:
    from ..params import ParameterError
    from ..validation.validator import validate

    _robot, traj, design, hw = run_setup(args)
    margin = None
    if args.poses and not args.modes:
        raise ParameterError("validate --poses: give --modes as well (the linearised "
                             "closed loop at those poses)")
    if args.modes:
        import numpy as np

        from ..validation.arm import read_poses
        from ..validation.stability import closed_loop_modes, inner_gain_margin

        n = design.robot.n_joints
        at = traj.hold + np.linspace(0.0, traj.move_time, args.modes)
        poses = traj.samples(at)[:, :n]
        where = f"{args.modes} poses along the trajectory"
        if args.poses:
            extra = read_poses(args.poses, n)
            poses = np.vstack([poses, extra])
            where += f" and {len(extra)} from {args.poses}"
        print(f"linearised closed loop at {where} (frictionless sliding drive, sensors "
              "without rounding or noise, no limits) ...", flush=True)
        margin = inner_gain_margin(design, poses)
        print(closed_loop_modes(design, poses[0]).table())
        print(margin.describe())
        print(f"least damping ratio over the poses: {np.min(margin.damping):+.4f}")
    report = validate(design, traj, hardware=hw, bushing=args.sliding_friction)
    print(report.table())
    for note in report.notes:
        print(f"  {note}")
    extra = None if margin is None else {"linearised": margin.to_dict()}
    write_outputs(args, report, "validation.png", extra)
    if not report.passed:
        print("validation failed: " + ", ".join(m.name for m in report.failing),
              file=sys.stderr)
    return 0 if report.passed else 3


def cmd_robustness(args) -> int:
    import shutil
    from functools import partial

    from ..params import ParameterError
    from ..validation.montecarlo import robustness
    from ..validation.validator import validation_sample

    robot, traj, design, hw = run_setup(args, "0:0.1:0.02:0.01")
    # compiling the run costs ~4 s once per worker and saves 0.2-0.5 s per sample
    compile_c = {"yes": True, "no": False}.get(args.compile, args.samples >= 40)
    if compile_c and shutil.which("gcc") is None:
        if args.compile == "yes":
            raise ParameterError("--compile yes: no C compiler (gcc) on PATH")
        compile_c = False
    fn = partial(validation_sample, design=design, trajectory=traj, hardware=hw,
                 compile_c=compile_c, bushing=args.sliding_friction)
    try:
        res = robustness(robot, fn, args.samples, args.seed, executor=args.executor,
                         workers=args.workers, scheduler=args.scheduler, progress=True)
    except OSError as exc:                      # a Dask scheduler that cannot be reached
        raise ParameterError(f"robustness: {exc}") from None
    print(res.table())
    write_outputs(args, res, "robustness.png")
    return 0


def cmd_plan(args) -> int:
    import json as _json
    from pathlib import Path

    import numpy as np

    from ..fileio import atomic_write_text
    from ..params import ParameterError, load_robot
    from ..trajectory import load_scenario, plan_kinematic

    if (args.scenario is None) == (args.example is None):
        raise ParameterError("plan: give a SCENARIO.toml or --example NAME (not both)")
    scenario = load_scenario(args.scenario or args.example)
    plan = plan_kinematic(scenario, args.robot, dt=args.dt)
    print(plan.table())
    from ..trajectory.clearance import link_clearance

    clearance = link_clearance(scenario, plan.points)
    print(clearance.table())
    result = None
    if args.optimise:
        from ..trajectory import OcpError, plan_optimal

        try:
            result = plan_optimal(scenario, plan=plan, method=args.method,
                                  intervals=args.intervals, progress=True)
        except OcpError as exc:
            print(f"cdhr: error: plan --optimise: {exc}", file=sys.stderr)
            return 1
        print(f"optimal control ({result.method}, N = {args.intervals}): status "
              f"{result.solver_status}, {result.iterations} iterations, {result.time_s:.2f} s, "
              f"predicted end-effector deviation RMS "
              f"{1e3 * float(np.sqrt(np.mean(np.asarray(result.deviation) ** 2))):.2f} mm")
        replay = result.resimulate()
        print(f"open loop on the full model ({replay.model}): RMS "
              f"{1e3 * replay.rms_deviation:.2f} mm, max {1e3 * replay.max_deviation:.2f} mm "
              f"along the path, {1e3 * replay.target_deviation:.2f} mm at the target")
        # the OCP constrains spheres and planes only: judge its replay against every
        # obstacle (boxes and openings too) by the same dense check as the kinematic plan
        from ..models.robots import chain_of
        from ..trajectory import link_kinematics

        kin = link_kinematics(chain_of(plan.robot), scenario.base)
        stride = max(1, len(replay.q) // 2000)
        replay_points = np.array([kin.points(qk) for qk in replay.q[::stride]])
        print("open-loop replay: " + link_clearance(scenario, replay_points).table())
    closed = None
    if args.closed_loop:
        import shutil

        from ..trajectory.closed_loop import closed_loop_replay
        from ..trajectory.ocp import drive_time_scale, tracking_reference
        from ..validation.design import synthesised_design

        robot = load_robot(args.robot or scenario.robot)
        if args.controllers:
            from ..validation.design import design_from_files

            design = design_from_files(args.controllers, robot)
            print(f"closed loop: the cascade of {', '.join(args.controllers)}", flush=True)
        else:
            print(f"closed loop: synthesising the cascade of {robot.name} "
                  f"({robot.n_joints} inner loops, per joint) ...", flush=True)
            design = synthesised_design(robot)
        source = result
        if source is None:
            ref = tracking_reference(scenario, plan)
            source = ref.time_scaled(drive_time_scale(ref))
        closed = closed_loop_replay(source, design, compile_c=shutil.which("gcc") is not None,
                                    feedforward=not args.no_force_feedforward)
        print(closed.table())
        margin = closed.gain_margin
        if not args.controllers and margin is not None and not margin.stable_as_designed:
            print(f"cdhr: hint: the per-joint inner loops are unstable together on this arm; "
                  f"design them on the coupled arm along this path (cdhr synth arm --robot "
                  f"{robot.name} --scenario {args.scenario or args.example} --out arm.json) "
                  "and replay with --controllers arm.json", file=sys.stderr)
    if args.out:
        (result.to_csv(args.out) if result is not None else plan.to_csv(args.out))
        print(f"wrote {args.out}")
    if args.json:
        doc = {"kinematic": {**plan.to_dict(), "independent_clearance": clearance.to_dict()}}
        if result is not None:
            doc["optimal"] = result.to_dict()
        if closed is not None:
            doc["closed_loop"] = closed.to_dict()
        atomic_write_text(args.json, _json.dumps(doc, indent=2, default=float))
        print(f"wrote {args.json}")
    if args.plot:
        from ..plotting.arm3d import plot_plan_3d

        out = Path(args.plot)
        out.mkdir(parents=True, exist_ok=True)
        for kind in ("scenario", "joints", "errors", "strip"):
            path = out / f"plan_{kind}.png"
            plan.plot(kind, path)
            print(f"wrote {path}")
        plot_plan_3d(plan, out / "plan_3d.png")
        print(f"wrote {out / 'plan_3d.png'}")
    if args.mesh:
        from ..export import export_arm

        solids = () if args.mesh.lower().endswith(".stl") else (
            tuple(scenario.obstacles) + tuple(getattr(scenario, "solids", ())))
        info = export_arm(args.mesh, plan.robot, plan.poses(8), base=scenario.base,
                          obstacles=solids)
        print(f"wrote {args.mesh} ({info.units})")
    # exit 3 when a requirement is not met: the kinematic plan, its clearances, the
    # closed-loop replay (the open-loop replay's clearances are printed, not judged: the
    # closed loop is what would run)
    missed = [c for c in (*plan.checks(), *clearance.checks()) if not c.passed]
    if closed is not None:
        missed += list(closed.report.failing)
    if missed:
        print("plan: not met: " + "; ".join(
            f"{c.name} {c.achieved:.4g} {c.unit} (required {c.sense} {c.required:.4g})"
            for c in missed), file=sys.stderr)
    met = plan.passed and clearance.passed and (closed is None or closed.passed)
    return 0 if met else 3
