"""The argument parser of ``cdhr``: every command, flag, unit and default."""

from __future__ import annotations

import argparse

from . import basic, closed_loop, design
from .values import (
    OneLineParser,
    nonnegative_float,
    nonnegative_int,
    outputs,
    positive_float,
    positive_int,
)


def add_design_args(p) -> None:
    p.add_argument("--robot", default="two_link_rig",
                   help="robot parameter set, built-in name or TOML file")
    p.add_argument("--controllers", nargs="*", help="inner-loop JSON files from 'cdhr synth "
                   "inner --out' (or directories of them); default: synthesise them")
    p.add_argument("--outer-gains", nargs=2, type=positive_float, metavar=("KP", "KD"),
                   help="outer PD gains (default: those of a 'cdhr synth arm' file, else "
                   "eq. (B.13): 225 21.21)")
    p.add_argument("--outer-reading", choices=["cable", "joint"], default="cable",
                   help="units of the outer gains: eq. (3.16) as printed (cable, N/rad and N s/m)"
                   " or joint space (N m/rad, N m s/rad)")
    p.add_argument("--rate", type=positive_float, default=200.0,
                   help="controller rate [Hz] (default 200)")
    p.add_argument("--no-gravity-compensation", action="store_true",
                   help="leave g(q) out of the outer law eq. (3.16)")
    p.add_argument("--no-friction-feedforward", action="store_true",
                   help="leave the screw-nut friction eq. (2.22) out of the feed-forward")
    p.add_argument("--sliding-friction", action="store_true",
                   help="simulate the plant with the sliding-cable friction eq. (5.13) of "
                   "its [bushing_friction] (passive reading)")
    p.add_argument("--bushing-feedforward", action="store_true",
                   help="add eq. (5.13) of each cable at the reference motion to the force "
                   "reference (section 6.2; needs [bushing_friction])")
    p.add_argument("--inner-gain", type=positive_float, default=1.0,
                   help="multiply every inner controller's gain (robustness checks)")
    p.add_argument("--trajectory", help="Q0:Q1:VMAX:AMAX for every joint (default: the "
                   "Table 3.2 move 0:0.5236:0.02:0.01; robustness: 0:0.1:0.02:0.01)")
    p.add_argument("--ideal-hardware", action="store_true",
                   help="no actuator limits, exact sensors")
    p.add_argument("--seed", type=nonnegative_int, default=0,
                   help="sensor-noise seed (default 0)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``cdhr``."""
    p = OneLineParser(prog="cdhr", description="Design toolkit for cable-driven "
                                "hyper-redundant robots.")
    sub = p.add_subparsers(dest="command", required=True)
    pp = sub.add_parser("params", help="list, show or dump parameter sets")
    pp.add_argument("action", choices=["list", "show", "dump"])
    pp.add_argument("target", nargs="?", help="built-in name or TOML file")
    pp.set_defaults(func=basic.cmd_params)
    pr = sub.add_parser("report", help="the main report on a robot")
    pr.add_argument("--robot", default="planar6_ansaldo", help="built-in name or TOML file")
    pr.add_argument("--out", default="report", help="output directory (default ./report)")
    pr.add_argument("--fast", action="store_true", help="shorter run (for tests)")
    pr.add_argument("--no-cache", action="store_true",
                    help="recompute every section (do not read or write the result cache)")
    pr.set_defaults(func=basic.cmd_report, outputs=outputs(("out", "dir", ())), staged=False)
    ps = sub.add_parser("simulate-bench", help="simulated test-bench log with known truth")
    ps.add_argument("kind", choices=["cable", "harmonic", "bushing", "cable-cyclic",
                                     "cable-ringdown", "cable-lur"],
                    help="cable: tensile relaxation tests (A.1); cable-cyclic: sinusoidal "
                    "strain at several amplitudes and frequencies; cable-ringdown: a mass "
                    "released on a sample; cable-lur: loading-unloading-reloading to rising "
                    "maxima (Flory's plastic strain)")
    ps.add_argument("--out", required=True, help="CSV file (several tests: <stem>_k.csv)")
    ps.add_argument("--noise", type=nonnegative_float, default=1.0,
                    help="noise scale (1 = the bench's noise, the default)")
    ps.add_argument("--seed", type=nonnegative_int, default=0,
                    help="noise seed (default 0)")
    ps.add_argument("--robot", default="gear_joint_bench", help="bench parameter set")
    ps.set_defaults(func=basic.cmd_simulate_bench, outputs=outputs(("out", "file", ())))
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
    pi.add_argument("--plot", help="the fit figure: a folder to write it into, or "
                   "the figure file (.png, .pdf, .svg)")
    pi.add_argument("--json", help="write the fit as JSON")
    pi.add_argument("--column", action="append", metavar="NAME=HEADER",
                    help="map a column name to the log's header (repeatable)")
    pi.add_argument("--length", type=positive_float, nargs="+", help="cable sample length(s) [m]")
    pi.add_argument("--robot", default="gear_joint_bench",
                    help="parameter set the identified values go into (and the motor "
                         "damping for the harmonic fit)")
    pi.set_defaults(func=basic.cmd_identify, outputs=outputs(
        ("out", "file", ()), ("plot", "figure", ()), ("json", "file", ())))
    py = sub.add_parser("synth", help="controller synthesis: one joint's inner H-infinity "
                        "loop (inner), the whole arm's (arm), a generalised plant (hinf)")
    py.add_argument("what", choices=["inner", "arm", "hinf"])
    py.add_argument("plant", nargs="?", help="synth hinf: generalised plant .npz")
    py.add_argument("--robot", default="planar6_ansaldo",
                    help="robot parameter set, built-in name or TOML file")
    py.add_argument("--joint", type=positive_int, default=None,
                    help="joint number, 1..n (default 5)")
    py.add_argument("--requirements", help="TOML with a [requirements] table (Table 3.1)")
    py.add_argument("--weights", choices=["derived", "paper"], default=None,
                    help="synth inner: weights derived from the requirements, or the printed "
                    "B.5-B.10 (default derived)")
    py.add_argument("--rate", type=positive_float, default=None,
                    help="controller rate [Hz] (default 200)")
    py.add_argument("--method", choices=["tustin", "zoh"], default="tustin",
                    help="discretisation of the exported controller")
    py.add_argument("--out", help="controller JSON")
    py.add_argument("--c-header", help="C header with the discrete controller")
    py.add_argument("--plot", help="folder for the figures")
    py.add_argument("--path", choices=["auto", "lmi", "riccati"], default="auto",
                    help="synth hinf: LMI, certified Riccati, or both and the better "
                         "verified (default)")
    py.add_argument("--scenario", help="synth arm: design poses along this scenario's path "
                    "(built-in name or TOML) and across its joint limits")
    py.add_argument("--poses", help="synth arm: CSV of design poses, header q1,...,qn [rad]")
    py.add_argument("--path-poses", type=positive_int, default=11,
                    help="synth arm --scenario: poses along the path (default 11)")
    py.add_argument("--grid", type=positive_int, default=8,
                    help="synth arm --scenario: poses across the joint limits (default 8)")
    py.add_argument("--damping-range", nargs=2, type=nonnegative_float, default=None,
                    metavar=("LOW", "HIGH"), help="synth arm: cable structural damping "
                    "tau_d range [s] the design must hold over (default: the interval of "
                    "the robot's parameter set, [material] damping_time_min_s.._max_s)")
    py.add_argument("--max-iter", type=positive_int, default=40, help="synth arm: optimiser "
                    "iterations (default 40)")
    py.add_argument("--trajectory", help="synth arm without --scenario/--poses: design poses "
                    "along this move Q0:Q1:VMAX:AMAX (default the Table 3.2 move)")
    py.add_argument("--outer-gains", nargs=2, type=positive_float, metavar=("KP", "KD"),
                    help="synth arm: outer gains of eq. (3.16) as printed [N/rad, N s/m] (default: "
                    "K_P = 2 x 10 N / 2e-3 rad, K_D = sqrt(2 K_P))")
    py.add_argument("--nmeas", type=positive_int, default=1,
                    help="synth hinf: measured outputs (the last rows of C; default 1)")
    py.add_argument("--ncon", type=positive_int, default=1,
                    help="synth hinf: control inputs (the last columns of B; default 1)")
    py.set_defaults(func=design.cmd_synth, outputs=outputs(
        ("out", "file", ()), ("c_header", "file", ()), ("plot", "figures", ())))
    pp2 = sub.add_parser("pulley", help="gravity-compensating non-circular pulleys")
    pp2.add_argument("action", choices=["design"])
    pp2.add_argument("spec", nargs="?", help="pulley spec TOML")
    pp2.add_argument("--example", choices=["pendulum", "generic"],
                     help="a built-in spec: Table 4.1 (pendulum) or 4.3 (generic)")
    pp2.add_argument("--robot", default="planar6_ansaldo",
                     help="with --joint: robot parameter set, built-in name or TOML file")
    pp2.add_argument("--joint", dest="robot_joint", type=positive_int,
                     help="design for the gravity torque of this joint of --robot")
    pp2.add_argument("--pose", help="comma-separated angles of all joints [rad] "
                     "(default: hanging, q1 = -pi/2)")
    pp2.add_argument("--method", choices=["analytic", "convex", "refined"],
                     default="refined", help="design to export")
    pp2.add_argument("--stl", help="STL file (mm); _1, _2 appended for a pair")
    pp2.add_argument("--dxf", help="DXF file; _1, _2 appended for a pair")
    pp2.add_argument("--plot", help="the torque figure: a folder to write it into, or "
                    "the figure file (.png, .pdf, .svg)")
    pp2.add_argument("--json", help="all designs as JSON (summary, verification, profiles "
                     "at 101 points)")
    pp2.set_defaults(func=design.cmd_pulley, outputs=outputs(
        ("stl", "file", (".stl",)), ("dxf", "file", (".dxf",)), ("plot", "figure", ()),
        ("json", "file", ())))
    pv = sub.add_parser("validate", help="closed-loop validation of a cascade design on the "
                        "nonlinear model (exit 0 only if every requirement passes)")
    add_design_args(pv)
    pv.add_argument("--modes", type=positive_int, nargs="?", const=11, default=0, metavar="POSES",
                    help="also linearise the closed loop at POSES poses along the trajectory "
                    "(default 11): its least stable modes and the stable range of the inner "
                    "gains")
    pv.add_argument("--poses", help="with --modes: also linearise at the poses of this CSV "
                    "(header q1,...,qn, radians, one pose per row)")
    pv.add_argument("--json", help="metrics and verdict as JSON")
    pv.add_argument("--plot", help="the tracking figure: a folder to write it into, or "
                   "the figure file (.png, .pdf, .svg)")
    pv.set_defaults(func=closed_loop.cmd_validate, outputs=outputs(
        ("json", "file", ()), ("plot", "figure", ())))
    pb = sub.add_parser("robustness", help="Monte-Carlo validation over the parameter "
                        "uncertainty (Table A.2 bounds), local process pool or Dask")
    add_design_args(pb)
    pb.add_argument("--samples", type=positive_int, default=20, help="number of sampled plants")
    pb.add_argument("--executor", choices=["local", "dask", "serial"], default="local",
                    help="where the samples run: a local process pool, a Dask cluster, "
                    "or in this process")
    pb.add_argument("--scheduler", help="Dask scheduler address (tcp://host:8786)")
    pb.add_argument("--workers", type=positive_int, help="local worker processes (default: cores)")
    pb.add_argument("--compile", choices=["auto", "yes", "no"], default="auto",
                    help="JIT-compile the closed-loop run once per worker (auto: from 40 "
                    "samples, if gcc is there)")
    pb.add_argument("--json", help="summary as JSON")
    pb.add_argument("--plot", help="the histograms: a folder to write it into, or "
                   "the figure file (.png, .pdf, .svg)")
    pb.set_defaults(func=closed_loop.cmd_robustness, outputs=outputs(
        ("json", "file", ()), ("plot", "figure", ())))
    pn = sub.add_parser("plan", help="inspection trajectory: task-priority IK through a "
                        "scenario, optionally an optimal-control refinement")
    pn.add_argument("scenario", nargs="?", help="scenario TOML")
    pn.add_argument("--example",
                    help="built-in scenario (manhole_inspection, manhole_inspection_3d)")
    pn.add_argument("--robot", help="parameter set (default: the scenario's)")
    pn.add_argument("--dt", type=positive_float, default=0.01, help="IK step [s] (default 0.01)")
    pn.add_argument("--optimise", action="store_true",
                    help="optimal control on the elastic model, warm-started from the IK")
    pn.add_argument("--method", choices=["collocation", "multiple-shooting"],
                    default="collocation", help="OCP transcription")
    pn.add_argument("--intervals", type=positive_int, default=100,
                    help="OCP intervals N (default 100)")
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
    pn.add_argument("--plot", help="folder for the figures (with a 3-D view of the arm "
                    "along the plan, plan_3d.png)")
    pn.add_argument("--mesh", help="the arm at 8 poses along the plan for a CAD viewer: .stl "
                    "(mm, one watertight solid), .glb (m, with the obstacles) or .html "
                    "(a self-contained 3-D view)")
    pn.set_defaults(func=closed_loop.cmd_plan, outputs=outputs(
        ("out", "file", ()), ("json", "file", ()), ("plot", "figures", ()),
        ("mesh", "file", (".stl", ".glb", ".html"))))
    pc = sub.add_parser("cache", help="the compile cache of CasADi functions and the "
                                      "report's result cache (~/.cache/cdhr_design, or "
                                      "$CDHR_CACHE_DIR)")
    pc.add_argument("action", choices=["info", "clear"])
    pc.set_defaults(func=basic.cmd_cache)
    return p
