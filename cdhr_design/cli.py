"""The ``cdhr`` command: thin argument parsing over the library.

Each command imports the library modules it needs when it runs, so that ``cdhr --help``,
``cdhr params ...`` and every ``cdhr COMMAND --help`` answer without loading CasADi,
cvxpy, scipy or matplotlib (``tests/cli/test_cli_imports.py`` checks it).
"""

from __future__ import annotations

import argparse
import sys

from .errors import exit_code


def _cmd_cache(args) -> int:
    from . import compile_cache

    if args.action == "clear":
        info = compile_cache.clear_cache()
        print(f"removed {info.entries} compiled function{'' if info.entries == 1 else 's'} "
              f"({info.size_bytes / 1e6:.1f} MB) from {info.path}")
    else:
        print(compile_cache.cache_info())
    return 0


def _cmd_params(args) -> int:
    from . import params
    from .params import ParameterError

    if args.action == "list":
        for name in params.builtin_names():
            obj = params.load(name)
            print(f"{name:20s} {getattr(obj, 'description', '') or obj.name}")
        return 0
    if args.target is None:
        raise ParameterError("params show/dump: give a built-in name or a file path")
    obj = params.load(args.target)
    if args.action == "dump":
        sys.stdout.write(params.dumps(obj))
        return 0
    print(_format(obj))
    return 0


def _format(obj) -> str:
    from dataclasses import fields

    from .params import CableMaterial
    from .params.table import format_array, parameter_rows
    from .params.units import label

    if isinstance(obj, CableMaterial):
        lines = [f"{obj.name} ({obj.source})"]
        for f in fields(obj):
            v = getattr(obj, f.name)
            if v is not None and f.metadata.get("quantity"):
                unit = f"[{label(f.metadata['quantity'])}]"
                lines.append(f"  {f.name:18s} {v:<12.6g} {unit:10s} {f.metadata['doc']}")
        return "\n".join(lines)
    lines = [f"{obj.name}: {obj.description}", f"source: {obj.source}",
             f"joints: {obj.n_joints}   DH rows: {obj.n_rows} ({obj.kinematics.convention})",
             f"actuator friction: {obj.actuator_friction}   cable: {obj.cable_material.name}",
             f"transmission ratio N_t = p/(2 pi N_g) [m/rad]: "
             f"{format_array(obj.transmission_ratio, 4)}"]
    section = None
    for row in parameter_rows(obj):
        if row.section != section:
            section = row.section
            lines.append(f"[{section}]")
        unit = f"  [{row.unit}]" if row.unit else ""
        lines.append(f"  {row.name:18s} {row.value}{unit}  {row.description}")
    return "\n".join(lines)


def _cmd_report(args) -> int:
    import numpy as np

    from .params import load_robot
    from .report import build_report, write_report
    from .report.html import check_target

    robot = load_robot(args.robot)
    check_target(args.out)                     # before minutes of work, not after
    print(f"cdhr report: {robot.name} ({robot.n_joints} joints) -> {args.out}/index.html",
          flush=True)
    data = build_report(robot, fast=args.fast, progress=lambda name, sec: print(
        f"  {name.replace('_', ' ')}: {sec:.1f} s", flush=True))
    index = write_report(data, args.out)
    osc = data.modes.oscillatory_modes
    print(f"  rest pose q = {np.array2string(data.rest_pose, precision=4)} rad")
    print("  elastic modes [Hz]: " + ", ".join(f"{m.frequency_hz:.3g}" for m in osc))
    worst = max(v.check.max_relative_error for v in data.variants)
    print(f"  power balance: {len(data.variants)} variants, worst relative error {worst:.1e};"
          f" along the run {data.step.audit.relative_error:.1e}")
    print(f"  wrote {index}")
    return 0


def _cmd_simulate_bench(args) -> int:
    import json
    from pathlib import Path

    from .fileio import atomic_write_text
    from .identification import bench
    from .identification.logs import write_log

    out = Path(args.out)
    k = args.noise
    if args.kind == "harmonic":
        logs = [bench.harmonic_bench(args.robot, seed=args.seed, speed_noise=0.2 * k,
                                     torque_noise=3e-3 * k)]
    elif args.kind == "bushing":
        logs = [bench.bushing_bench(args.robot, seed=args.seed, force_noise=2.0 * k)]
    elif args.kind.startswith("cable-"):
        from .identification import damping_bench

        noise = dict(seed=args.seed, force_noise=1.0 * k, elongation_noise=1e-6 * k)
        logs = {"cable-cyclic": lambda: damping_bench.cyclic_bench(**noise),
                "cable-ringdown": lambda: damping_bench.ringdown_bench(**noise),
                "cable-lur": lambda: [damping_bench.lur_bench(**noise)]}[args.kind]()
    else:
        logs = bench.cable_bench(seed=args.seed, force_noise=1.0 * k,
                                 elongation_noise=1e-6 * k)
    paths = [out] if len(logs) == 1 else [out.with_name(f"{out.stem}_{i + 1}{out.suffix}")
                                          for i in range(len(logs))]
    for log, path in zip(logs, paths, strict=True):
        write_log(path, log.columns)
        truth = path.with_suffix(".truth.json")
        atomic_write_text(truth, json.dumps({"kind": log.kind, "rate_Hz": log.rate,
                                             "truth": log.truth}, indent=2))
        extra = f" (sample length {log.truth['length']:g} m)" if "length" in log.truth else ""
        print(f"wrote {path}: {len(log.columns['time_s'])} rows at {log.rate:g} Hz{extra}; "
              f"true parameters in {truth}")
    return 0


def _cmd_identify(args) -> int:
    import json

    from . import params
    from .fileio import atomic_write_text
    from .identification import bushing, cable, harmonic
    from .identification.logs import parse_mapping, read_log
    from .params import ParameterError

    mapping = parse_mapping(args.column)
    columns = {"harmonic": harmonic.COLUMNS, "bushing": bushing.COLUMNS}.get(args.kind,
                                                                        cable.COLUMNS)
    logs = [read_log(p, columns, mapping=mapping) for p in args.logs]
    if args.kind in ("cable-damping", "cable-flory"):
        from .identification import cable_damping

        if not args.length:
            raise ParameterError(f"identify {args.kind}: give the sample length(s) with "
                                 "--length L [L ...] (m)")
        material = params.load(args.material)
        if not isinstance(material, params.CableMaterial):
            material = material.cable_material
        if args.kind == "cable-damping":
            result = cable_damping.identify_cable_damping(logs, args.length, material,
                                                          model=args.model)
        else:
            result = cable_damping.identify_flory(logs, args.length, material)
    elif args.kind == "harmonic":
        robot = params.load_robot(args.robot)
        result = harmonic.identify_harmonic(logs, damping=float(robot.motor.damping[0]))
    elif args.kind == "bushing":
        result = bushing.identify_bushing(logs)
    else:
        if not args.length:
            raise ParameterError("identify cable: give the sample length(s) with "
                                 "--length L [L ...] (m)")
        result = cable.identify_cable(logs, args.length)
    print(result.table())
    # everything computed: now write what was asked
    if args.out:
        base = args.robot if not args.kind.startswith("cable") else \
            (args.material if args.kind != "cable" else "zylon_pbo")
        params.dump(result.to_params(base), args.out)
        print(f"wrote {args.out}")
    if args.json:
        atomic_write_text(args.json, json.dumps(result.to_json(), indent=2))
        print(f"wrote {args.json}")
    if args.plot:
        result.plot(args.plot)
        print(f"wrote {args.plot}")
    return 0


def _cmd_synth_arm(args) -> int:
    """``cdhr synth arm``: the decentralised inner loops designed on the coupled arm."""
    import time
    from pathlib import Path

    from .params import ParameterError, load_robot
    from .synthesis import export
    from .synthesis.requirements import load_requirements
    from .validation.arm import arm_design, design_poses, read_poses

    robot = load_robot(args.robot)
    if args.scenario is not None and args.poses is not None:
        raise ParameterError("synth arm: give --scenario NAME|FILE or --poses FILE, not both")
    from .validation.arm import damping_range_of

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
        from .trajectory import load_scenario, plan_kinematic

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

        traj = _parse_trajectory(args.trajectory, robot.n_joints)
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


def _cmd_synth(args) -> int:
    import numpy as np

    from .params import ParameterError
    from .synthesis import export

    if args.what == "arm":
        return _cmd_synth_arm(args)
    if args.what == "hinf":
        from .synthesis.hinf import generalized_plant, hinf_syn

        if not args.plant:
            raise ParameterError("synth hinf: give the generalised plant PLANT.npz")
        try:
            data = np.load(args.plant)
        except (OSError, ValueError) as exc:
            raise ParameterError(f"{args.plant}: cannot read as .npz: {exc}") from None
        keys = set(data.files)

        def get(*names, required=True):
            for n in names:
                if n in keys:
                    return data[n]
            if required:
                raise ParameterError(f"{args.plant}: key {' or '.join(names)} missing "
                                     f"(has {', '.join(sorted(keys))})")
            return None

        plant = generalized_plant(get("A"), get("B1"), get("B2", "B"), get("C1"),
                                  get("C2", "C"), get("D11"), get("D12"), get("D21"),
                                  get("D22", required=False))
        res = hinf_syn(plant, nmeas=args.nmeas, ncon=args.ncon, method=args.path)
        print(f"gamma achieved {res.gamma_achieved:.6g} by the {res.method} path (LMI "
              f"{res.gamma_lmi:.6g}, Riccati {res.gamma_riccati:.6g}; {res.status}), "
              f"closed loop {'stable' if res.stable else 'UNSTABLE'}, {res.time_s:.2f} s")
        if args.out:
            export.write_json(args.out, res.to_json())
            print(f"wrote {args.out}")
        return 0
    from .synthesis.inner import design_inner_loop
    from .synthesis.requirements import load_requirements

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
           "verification": design.verification_reduced.to_json(),
           "verification_full": design.verification_full.to_json()}
    if args.out:
        export.write_json(args.out, doc)
        print(f"wrote {args.out}")
    if args.c_header:
        export.write_c_header(args.c_header, disc, name=f"inner_j{args.joint}")
        print(f"wrote {args.c_header}")
    if args.plot:
        from .plotting.synthesis import plot_inner_loop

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


def _cmd_pulley(args) -> int:
    from pathlib import Path

    from . import pulley as pl
    from .params import ParameterError, load_robot
    from .pulley.export import export_files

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
        from .plotting.pulley import plot_torque

        plot_torque(report, args.plot)
        print(f"wrote {args.plot}")
    if args.json:
        report.to_json(args.json)
        print(f"wrote {args.json}")
    return 0


def _parse_trajectory(spec: str | None, n: int):
    """``Q0:Q1:VMAX:AMAX`` (rad, rad, rad/s, rad/s^2, the same move for every joint) or the
    Table 3.2 move by default."""
    import numpy as np

    from .params import ParameterError
    from .validation.trajectory import JointTrajectory

    if spec is None:
        return JointTrajectory.table_3_2(n)
    try:
        q0, q1, vmax, amax = (float(v) for v in spec.split(":"))
    except ValueError:
        raise ParameterError(f"--trajectory {spec!r}: expected Q0:Q1:VMAX:AMAX in rad, rad, "
                             "rad/s, rad/s^2") from None
    return JointTrajectory(np.full(n, q0), np.full(n, q1), vmax, amax)


def _run_setup(args, default_trajectory: str | None = None):
    """Robot, checked trajectory, design and hardware of ``cdhr validate``/``robustness``
    (the trajectory is checked before the design is synthesised)."""
    from .params import load_robot
    from .validation.hardware import HardwareModel

    robot = load_robot(args.robot)
    traj = _parse_trajectory(args.trajectory or default_trajectory, robot.n_joints)
    traj.check(robot)
    design = _design_from_args(args)
    hw = HardwareModel.ideal() if args.ideal_hardware else HardwareModel(seed=args.seed)
    return robot, traj, design, hw


def _design_from_args(args):
    """The cascade design of ``cdhr validate``/``robustness``: controller files or a
    fresh synthesis, the outer gains and the switches."""
    from .params import load_robot
    from .synthesis.outer import PDGravity
    from .validation.design import design_from_files, synthesised_design

    robot = load_robot(args.robot)
    switches = dict(gravity_compensation=not args.no_gravity_compensation,
                    friction_feedforward=not args.no_friction_feedforward)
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


def _write_outputs(args, result, figure: str, extra: dict | None = None) -> None:
    """``--json`` (the result's to_json, updated with ``extra``) and ``--plot DIR`` (its
    figure) of validate and robustness."""
    from pathlib import Path

    from .synthesis.export import write_json

    if args.json:
        write_json(args.json, {**result.to_json(), **(extra or {})})
        print(f"wrote {args.json}")
    if args.plot:
        path = Path(args.plot) / figure
        result.plot(path)
        print(f"wrote {path}")


def _cmd_validate(args) -> int:
    from .params import ParameterError
    from .validation.validate import validate

    _robot, traj, design, hw = _run_setup(args)
    margin = None
    if args.poses and not args.modes:
        raise ParameterError("validate --poses: give --modes as well (the linearised "
                             "closed loop at those poses)")
    if args.modes:
        import numpy as np

        from .validation.arm import read_poses
        from .validation.stability import closed_loop_modes, inner_gain_margin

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
    report = validate(design, traj, hardware=hw)
    print(report.table())
    for note in report.notes:
        print(f"  {note}")
    extra = None if margin is None else {"linearised": margin.to_dict()}
    _write_outputs(args, report, "validation.png", extra)
    if not report.passed:
        print("validation failed: " + ", ".join(m.name for m in report.failing),
              file=sys.stderr)
    return 0 if report.passed else 3


def _cmd_robustness(args) -> int:
    import shutil
    from functools import partial

    from .params import ParameterError
    from .validation.robustness import robustness
    from .validation.validate import validation_sample

    robot, traj, design, hw = _run_setup(args, "0:0.1:0.02:0.01")
    # compiling the run costs ~4 s once per worker and saves 0.2-0.5 s per sample
    compile_c = {"yes": True, "no": False}.get(args.compile, args.samples >= 40)
    if compile_c and shutil.which("gcc") is None:
        if args.compile == "yes":
            raise ParameterError("--compile yes: no C compiler (gcc) on PATH")
        compile_c = False
    fn = partial(validation_sample, design=design, trajectory=traj, hardware=hw,
                 compile_c=compile_c)
    try:
        res = robustness(robot, fn, args.samples, args.seed, executor=args.executor,
                         workers=args.workers, scheduler=args.scheduler, progress=True)
    except OSError as exc:                      # a Dask scheduler that cannot be reached
        raise ParameterError(f"robustness: {exc}") from None
    print(res.table())
    _write_outputs(args, res, "robustness.png")
    return 0


def _cmd_plan(args) -> int:
    import json as _json
    from pathlib import Path

    import numpy as np

    from .fileio import atomic_write_text
    from .params import ParameterError, load_robot
    from .trajectory import load_scenario, plan_kinematic

    if (args.scenario is None) == (args.example is None):
        raise ParameterError("plan: give a SCENARIO.toml or --example NAME (not both)")
    scenario = load_scenario(args.scenario or args.example)
    plan = plan_kinematic(scenario, args.robot, dt=args.dt)
    print(plan.table())
    result = None
    if args.optimise:
        from .trajectory import OcpError, plan_optimal

        try:
            result = plan_optimal(scenario, plan=plan, method=args.method,
                                  intervals=args.intervals, progress=True)
        except OcpError as exc:
            print(f"cdhr: error: plan --optimise: {exc}", file=sys.stderr)
            return 1
        print(f"optimal control ({result.method}, N = {args.intervals}): status "
              f"{result.status}, {result.iterations} iterations, {result.time_s:.2f} s, "
              f"predicted end-effector deviation RMS "
              f"{1e3 * float(np.sqrt(np.mean(np.asarray(result.deviation) ** 2))):.2f} mm")
        replay = result.resimulate()
        print(f"open loop on the full model ({replay.model}): RMS "
              f"{1e3 * replay.rms_deviation:.2f} mm, max {1e3 * replay.max_deviation:.2f} mm "
              f"along the path, {1e3 * replay.target_deviation:.2f} mm at the target")
    closed = None
    if args.closed_loop:
        import shutil

        from .trajectory.closed_loop import closed_loop_replay
        from .trajectory.ocp import drive_time_scale, tracking_reference
        from .validation.design import synthesised_design

        robot = load_robot(args.robot or scenario.robot)
        if args.controllers:
            from .validation.design import design_from_files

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
    if args.out:
        (result.to_csv(args.out) if result is not None else plan.to_csv(args.out))
        print(f"wrote {args.out}")
    if args.json:
        doc = {"kinematic": plan.to_json()}
        if result is not None:
            doc["optimal"] = result.to_dict()
        if closed is not None:
            doc["closed_loop"] = closed.to_dict()
        atomic_write_text(args.json, _json.dumps(doc, indent=2, default=float))
        print(f"wrote {args.json}")
    if args.plot:
        out = Path(args.plot)
        out.mkdir(parents=True, exist_ok=True)
        for kind in ("scenario", "joints", "errors", "strip"):
            path = out / f"plan_{kind}.png"
            plan.plot(kind, path)
            print(f"wrote {path}")
    return 0 if plan.passed else 3


def _add_design_args(p) -> None:
    p.add_argument("--robot", default="two_link_rig")
    p.add_argument("--controllers", nargs="*", help="inner-loop JSON files from 'cdhr synth "
                   "inner --out' (or directories of them); default: synthesise them")
    p.add_argument("--outer-gains", nargs=2, type=float, metavar=("KP", "KD"),
                   help="outer PD gains (default: those of a 'cdhr synth arm' file, else "
                   "B.13: 225 21.21)")
    p.add_argument("--outer-reading", choices=["cable", "joint"], default="cable",
                   help="units of the outer gains: 3.16 as printed (cable, N/rad and N s/m)"
                   " or joint space (N m/rad, N m s/rad)")
    p.add_argument("--rate", type=float, default=200.0, help="controller rate [Hz]")
    p.add_argument("--no-gravity-compensation", action="store_true")
    p.add_argument("--no-friction-feedforward", action="store_true")
    p.add_argument("--inner-gain", type=float, default=1.0,
                   help="multiply every inner controller's gain (robustness checks)")
    p.add_argument("--trajectory", help="Q0:Q1:VMAX:AMAX for every joint (default: the "
                   "Table 3.2 move 0:0.5236:0.02:0.01; robustness: 0:0.1:0.02:0.01)")
    p.add_argument("--ideal-hardware", action="store_true",
                   help="no actuator limits, exact sensors")
    p.add_argument("--seed", type=int, default=0, help="sensor-noise seed")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``cdhr``."""
    p = argparse.ArgumentParser(prog="cdhr", description="Design toolkit for cable-driven "
                                "hyper-redundant robots.")
    sub = p.add_subparsers(dest="command", required=True)
    pp = sub.add_parser("params", help="list, show or dump parameter sets")
    pp.add_argument("action", choices=["list", "show", "dump"])
    pp.add_argument("target", nargs="?", help="built-in name or TOML file")
    pp.set_defaults(func=_cmd_params)
    pr = sub.add_parser("report", help="the main report on a robot")
    pr.add_argument("--robot", default="planar6_ansaldo", help="built-in name or TOML file")
    pr.add_argument("--out", default="report", help="output directory (default ./report)")
    pr.add_argument("--fast", action="store_true", help="shorter run (for tests)")
    pr.set_defaults(func=_cmd_report)
    ps = sub.add_parser("simulate-bench", help="simulated test-bench log with known truth")
    ps.add_argument("kind", choices=["cable", "harmonic", "bushing", "cable-cyclic",
                                     "cable-ringdown", "cable-lur"],
                    help="cable: tensile relaxation tests (A.1); cable-cyclic: sinusoidal "
                    "strain at several amplitudes and frequencies; cable-ringdown: a mass "
                    "released on a sample; cable-lur: loading-unloading-reloading to rising "
                    "maxima (Flory's plastic strain)")
    ps.add_argument("--out", required=True, help="CSV file (several tests: <stem>_k.csv)")
    ps.add_argument("--noise", type=float, default=1.0, help="noise scale (1 = default)")
    ps.add_argument("--seed", type=int, default=0)
    ps.add_argument("--robot", default="gear_joint_bench", help="bench parameter set")
    ps.set_defaults(func=_cmd_simulate_bench)
    pi = sub.add_parser("identify", help="identify parameters from CSV logs")
    pi.add_argument("kind", choices=["cable", "harmonic", "bushing", "cable-damping",
                                     "cable-flory"],
                    help="cable-damping: the structural damping (tau_d, Bouc-Wen) from "
                    "cyclic or ring-down logs; cable-flory: Flory's K_p from "
                    "loading-unloading-reloading logs")
    pi.add_argument("--model", default="kelvin_voigt+bouc_wen",
                    choices=["kelvin_voigt+bouc_wen", "kelvin_voigt", "bouc_wen"],
                    help="identify cable-damping: the damping elements fitted")
    pi.add_argument("--material", default="zylon_pbo",
                    help="identify cable-damping/cable-flory: the cable material (or a robot "
                    "whose material) the creep parameters come from and the result goes into")
    pi.add_argument("logs", nargs="+", help="CSV logs")
    pi.add_argument("--out", help="write the identified parameter set (TOML)")
    pi.add_argument("--plot", help="write the fit figure (PNG)")
    pi.add_argument("--json", help="write the fit as JSON")
    pi.add_argument("--column", action="append", metavar="NAME=HEADER",
                    help="map a column name to the log's header (repeatable)")
    pi.add_argument("--length", type=float, nargs="+", help="cable sample length(s) [m]")
    pi.add_argument("--robot", default="gear_joint_bench",
                    help="parameter set the identified values go into (and the motor "
                         "damping for the harmonic fit)")
    pi.set_defaults(func=_cmd_identify)
    py = sub.add_parser("synth", help="controller synthesis: one joint's inner H-infinity "
                        "loop (inner), the whole arm's (arm), a generalised plant (hinf)")
    py.add_argument("what", choices=["inner", "arm", "hinf"])
    py.add_argument("plant", nargs="?", help="synth hinf: generalised plant .npz")
    py.add_argument("--robot", default="planar6_ansaldo")
    py.add_argument("--joint", type=int, default=5)
    py.add_argument("--requirements", help="TOML with a [requirements] table (Table 3.1)")
    py.add_argument("--weights", choices=["derived", "paper"], default="derived")
    py.add_argument("--rate", type=float, default=200.0, help="controller rate [Hz]")
    py.add_argument("--method", choices=["tustin", "zoh"], default="tustin")
    py.add_argument("--out", help="controller JSON")
    py.add_argument("--c-header", help="C header with the discrete controller")
    py.add_argument("--plot", help="directory for the figures")
    py.add_argument("--path", choices=["auto", "lmi", "riccati"], default="auto",
                    help="synth hinf: LMI, certified Riccati, or both and the better "
                         "verified (default)")
    py.add_argument("--scenario", help="synth arm: design poses along this scenario's path "
                    "(built-in name or TOML) and across its joint limits")
    py.add_argument("--poses", help="synth arm: CSV of design poses, header q1,...,qn [rad]")
    py.add_argument("--path-poses", type=int, default=11,
                    help="synth arm --scenario: poses along the path (default 11)")
    py.add_argument("--grid", type=int, default=8,
                    help="synth arm --scenario: poses across the joint limits (default 8)")
    py.add_argument("--damping-range", nargs=2, type=float, default=None,
                    metavar=("LOW", "HIGH"), help="synth arm: cable structural damping "
                    "tau_d range [s] the design must hold over (default: the interval of "
                    "the robot's parameter set, [material] damping_time_min_s.._max_s)")
    py.add_argument("--max-iter", type=int, default=40, help="synth arm: optimiser "
                    "iterations (default 40)")
    py.add_argument("--trajectory", help="synth arm without --scenario/--poses: design poses "
                    "along this move Q0:Q1:VMAX:AMAX (default the Table 3.2 move)")
    py.add_argument("--outer-gains", nargs=2, type=float, metavar=("KP", "KD"),
                    help="synth arm: outer gains of 3.16 as printed [N/rad, N s/m] (default: "
                    "K_P = 2 x 10 N / 2e-3 rad, K_D = sqrt(2 K_P))")
    py.add_argument("--nmeas", type=int, default=1)
    py.add_argument("--ncon", type=int, default=1)
    py.set_defaults(func=_cmd_synth)
    pp2 = sub.add_parser("pulley", help="gravity-compensating non-circular pulleys")
    pp2.add_argument("action", choices=["design"])
    pp2.add_argument("spec", nargs="?", help="pulley spec TOML")
    pp2.add_argument("--example", choices=["pendulum", "generic"])
    pp2.add_argument("--robot", default="planar6_ansaldo")
    pp2.add_argument("--joint", dest="robot_joint", type=int,
                     help="design for the gravity torque of this joint of --robot")
    pp2.add_argument("--pose", help="comma-separated angles of all joints [rad] "
                     "(default: hanging, q1 = -pi/2)")
    pp2.add_argument("--method", choices=["analytic", "convex", "refined"],
                     default="refined", help="design to export")
    pp2.add_argument("--stl", help="STL file (mm); _1, _2 appended for a pair")
    pp2.add_argument("--dxf", help="DXF file; _1, _2 appended for a pair")
    pp2.add_argument("--plot", help="torque figure (PNG)")
    pp2.add_argument("--json", help="all designs as JSON (summary, verification, profiles "
                     "at 101 points)")
    pp2.set_defaults(func=_cmd_pulley)
    pv = sub.add_parser("validate", help="closed-loop validation of a cascade design on the "
                        "nonlinear model (exit 0 only if every requirement passes)")
    _add_design_args(pv)
    pv.add_argument("--modes", type=int, nargs="?", const=11, default=0, metavar="POSES",
                    help="also linearise the closed loop at POSES poses along the trajectory "
                    "(default 11): its least stable modes and the stable range of the inner "
                    "gains")
    pv.add_argument("--poses", help="with --modes: also linearise at the poses of this CSV "
                    "(header q1,...,qn, radians, one pose per row)")
    pv.add_argument("--json", help="metrics and verdict as JSON")
    pv.add_argument("--plot", help="directory for the figure")
    pv.set_defaults(func=_cmd_validate)
    pb = sub.add_parser("robustness", help="Monte-Carlo validation over the parameter "
                        "uncertainty (Table A.2 bounds), local process pool or Dask")
    _add_design_args(pb)
    pb.add_argument("--samples", type=int, default=20, help="number of sampled plants")
    pb.add_argument("--executor", choices=["local", "dask", "serial"], default="local")
    pb.add_argument("--scheduler", help="Dask scheduler address (tcp://host:8786)")
    pb.add_argument("--workers", type=int, help="local worker processes (default: cores)")
    pb.add_argument("--compile", choices=["auto", "yes", "no"], default="auto",
                    help="JIT-compile the closed-loop run once per worker (auto: from 40 "
                    "samples, if gcc is there)")
    pb.add_argument("--json", help="summary as JSON")
    pb.add_argument("--plot", help="directory for the histograms")
    pb.set_defaults(func=_cmd_robustness)
    pn = sub.add_parser("plan", help="inspection trajectory: task-priority IK through a "
                        "scenario, optionally an optimal-control refinement")
    pn.add_argument("scenario", nargs="?", help="scenario TOML")
    pn.add_argument("--example", help="built-in scenario (manhole_inspection)")
    pn.add_argument("--robot", help="parameter set (default: the scenario's)")
    pn.add_argument("--dt", type=float, default=0.01, help="IK step [s]")
    pn.add_argument("--optimise", action="store_true",
                    help="optimal control on the elastic model, warm-started from the IK")
    pn.add_argument("--method", choices=["collocation", "multiple-shooting"],
                    default="collocation", help="OCP transcription")
    pn.add_argument("--intervals", type=int, default=100, help="OCP intervals N")
    pn.add_argument("--closed-loop", action="store_true",
                    help="follow the plan (the optimal one with --optimise) with the "
                    "robot's synthesised cascade on the validator's model")
    pn.add_argument("--controllers", nargs="+", help="--closed-loop: the cascade of these "
                    "controller files ('cdhr synth arm --out' or per-joint 'synth inner' "
                    "files); default: the per-joint synthesis")
    pn.add_argument("--no-force-feedforward", action="store_true",
                    help="--closed-loop with --optimise: do not feed the planned cable forces "
                    "forward (default: the cascade adds what its outer law does not already "
                    "command on the planned path)")
    pn.add_argument("--out", help="joint trajectory CSV")
    pn.add_argument("--json", help="plan summary JSON")
    pn.add_argument("--plot", help="directory for the figures")
    pn.set_defaults(func=_cmd_plan)
    pc = sub.add_parser("cache", help="the compile cache of CasADi functions "
                                      "(~/.cache/cdhr_design, or $CDHR_CACHE_DIR)")
    pc.add_argument("action", choices=["info", "clear"])
    pc.set_defaults(func=_cmd_cache)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``cdhr`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except Exception as exc:                    # the family once; anything else is a bug
        code = exit_code(exc)
        if code is None:
            raise
        print(f"cdhr: error: {exc}", file=sys.stderr)
        return code


if __name__ == "__main__":
    sys.exit(main())
