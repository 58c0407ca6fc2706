"""The ``cdhr`` command: thin argument parsing over the library."""

from __future__ import annotations

import argparse
import sys
from dataclasses import fields

import numpy as np

from . import params
from .models.system import EquilibriumError
from .params import ParameterError
from .simulation import SimulationError


def _cmd_params(args) -> int:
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
    from .report.compute import parameter_rows

    if isinstance(obj, params.CableMaterial):
        lines = [f"{obj.name} ({obj.source})"]
        for f in fields(obj):
            v = getattr(obj, f.name)
            if v is not None and f.metadata.get("quantity"):
                lines.append(f"  {f.name:18s} {v:<14.6g} {f.metadata['doc']}")
        return "\n".join(lines)
    lines = [f"{obj.name}: {obj.description}", f"source: {obj.source}",
             f"joints: {obj.n_joints}   DH rows: {obj.n_rows} ({obj.kinematics.convention})",
             f"actuator friction: {obj.actuator_friction}   cable: {obj.cable_material.name}",
             f"transmission ratio N_t = p/(2 pi N_g) [m/rad]: "
             f"{np.array2string(obj.transmission_ratio, precision=4)}"]
    section = None
    for row in parameter_rows(obj):
        if row.section != section:
            section = row.section
            lines.append(f"[{section}]")
        value = row.value.replace("\n", " ")
        lines.append(f"  {row.name:18s} {value}  [{row.unit}]  {row.description}")
    return "\n".join(lines)


def _cmd_report(args) -> int:
    from .report import build_report, write_report

    robot = params.load_robot(args.robot)
    print(f"cdhr report: {robot.name} ({robot.n_joints} joints) -> {args.out}/index.html",
          flush=True)
    data = build_report(robot, fast=args.fast)
    index = write_report(data, args.out)
    osc = data.modes.oscillatory_modes
    print(f"  rest pose q = {np.array2string(data.rest_pose, precision=4)} rad")
    print("  elastic modes [Hz]: " + ", ".join(f"{m.frequency_hz:.3g}" for m in osc))
    worst = max(v.check.max_relative_error for v in data.variants)
    print(f"  power balance: {len(data.variants)} variants, worst relative error {worst:.1e};"
          f" along the run {data.step.audit.relative_error:.1e}")
    print(f"  wrote {index}")
    return 0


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
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``cdhr`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ParameterError as exc:
        print(f"cdhr: error: {exc}", file=sys.stderr)
        return 2
    except (SimulationError, EquilibriumError) as exc:
        print(f"cdhr: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
