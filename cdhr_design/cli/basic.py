"""``cdhr params``, ``cache``, ``report``, ``simulate-bench`` and ``identify``."""

from __future__ import annotations

import sys


def cmd_cache(args) -> int:
    from .. import compile_cache, result_cache

    if args.action == "clear":
        info = compile_cache.clear_cache()
        print(f"removed {info.entries} compiled function{'' if info.entries == 1 else 's'} "
              f"({info.size_bytes / 1e6:.1f} MB) from {info.path}")
        res = result_cache.clear_results()
        print(f"removed {res.entries} cached result{'' if res.entries == 1 else 's'} "
              f"({res.size_bytes / 1e6:.1f} MB) from {res.path}")
    else:
        print(compile_cache.cache_info())
        print(result_cache.result_cache_info())
    return 0


def cmd_params(args) -> int:
    from .. import params
    from ..params import ParameterError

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
    print(format_parameters(obj))
    return 0


def format_parameters(obj) -> str:
    from dataclasses import fields

    from ..params import CableMaterial
    from ..params.table import format_array, parameter_rows
    from ..params.units import label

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


def cmd_report(args) -> int:
    import numpy as np

    from ..params import load_robot
    from ..report import build_report, write_report
    from ..report.html import check_target

    robot = load_robot(args.robot)
    check_target(args.out)                     # before minutes of work, not after
    print(f"cdhr report: {robot.name} ({robot.n_joints} joints) -> {args.out}/index.html",
          flush=True)
    data = build_report(robot, fast=args.fast, cache=False if args.no_cache else None,
                        progress=lambda name, sec, hit: print(
                            f"  {name.replace('_', ' ')}: {sec:.1f} s"
                            f"{' (from the result cache)' if hit else ''}", flush=True))
    index = write_report(data, args.out)
    osc = data.modes.oscillatory_modes
    print(f"  rest pose q = {np.array2string(data.rest_pose, precision=4)} rad")
    print("  elastic modes [Hz]: " + ", ".join(f"{m.frequency_hz:.3g}" for m in osc))
    worst = max(v.check.max_relative_error for v in data.variants)
    print(f"  power balance: {len(data.variants)} variants, worst relative error {worst:.1e};"
          f" along the run {data.step.audit.relative_error:.1e}")
    print(f"  wrote {index}")
    return 0


def cmd_simulate_bench(args) -> int:
    import json
    from pathlib import Path

    from ..fileio import atomic_write_text
    from ..identification import bench
    from ..identification.logs import write_log

    out = Path(args.out)
    k = args.noise
    if args.kind == "harmonic":
        logs = [bench.harmonic_bench(args.robot, seed=args.seed, speed_noise=0.2 * k,
                                     torque_noise=3e-3 * k)]
    elif args.kind == "bushing":
        logs = [bench.bushing_bench(args.robot, seed=args.seed, force_noise=2.0 * k)]
    elif args.kind.startswith("cable-"):
        from ..identification import damping_bench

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


def cmd_identify(args) -> int:
    from .. import params
    from ..identification import bushing, cable, harmonic
    from ..identification.logs import parse_mapping, read_log
    from ..params import ParameterError

    mapping = parse_mapping(args.column)
    columns = {"harmonic": harmonic.COLUMNS, "bushing": bushing.COLUMNS}.get(args.kind,
                                                                        cable.COLUMNS)
    logs = [read_log(p, columns, mapping=mapping) for p in args.logs]
    if args.kind in ("cable-damping", "cable-flory"):
        from ..identification import cable_damping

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
        result.to_json(args.json)
        print(f"wrote {args.json}")
    if args.plot:
        from .values import figure_path

        path = figure_path(args.plot, f"fit_{args.kind.replace('-', '_')}.png")
        result.plot(path)
        print(f"wrote {path}")
    return 0
