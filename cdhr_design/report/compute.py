"""The main job's computations: parameters, rest pose, modes, open-loop run, power balance.

Everything here returns data; :mod:`cdhr_design.report.html` writes the files and
:mod:`cdhr_design.plotting.report_figures` draws the figures.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, fields

import control
import numpy as np

from ..models import robots
from ..models.system import System
from ..params import Robot, load_robot
from ..params.schema import numeric_fields
from ..params.units import label
from ..simulation import simulate
from ..simulation.energy import EnergyAudit, PowerBalanceCheck, energy_audit, power_balance_check
from ..simulation.modes import ModalAnalysis, modal_analysis
from ..simulation.simulate import SimulationResult

SECTIONS = ("kinematics", "links", "motor", "driver", "screw", "cables", "routing",
            "harmonic_friction", "bushing_friction", "force_sensors")


@dataclass(frozen=True, eq=False)
class ParameterRow:
    """One line of the parameter table."""

    section: str
    name: str
    value: str
    unit: str
    description: str


@dataclass(frozen=True, eq=False)
class VariantCheck:
    """Power balance of one assembly variant."""

    variant: str
    states: int
    check: PowerBalanceCheck


@dataclass(frozen=True, eq=False)
class StepRun:
    """The open-loop voltage-step simulation."""

    joint: int
    voltage: float
    t_on: float
    t_off: float
    result: SimulationResult
    audit: EnergyAudit
    friction_law: str


@dataclass(frozen=True, eq=False)
class IdentificationRun:
    """One identification on simulated bench logs, with the truth used to simulate."""

    fit: object
    truth: dict[str, float]
    logs: int
    rows: int


@dataclass(frozen=True, eq=False)
class ReportData:
    """Everything the report shows."""

    robot: Robot
    parameters: tuple[ParameterRow, ...]
    rest_pose: np.ndarray
    rest_forces: dict[str, np.ndarray]
    modes: ModalAnalysis
    step: StepRun
    variants: tuple[VariantCheck, ...]
    timings: dict[str, float]
    identification: tuple[IdentificationRun, ...] = ()
    pulleys: tuple[tuple[str, object], ...] = ()
    inner_loops: tuple[object, ...] = ()
    validation: dict | None = None
    trajectory: dict | None = None


def parameter_rows(robot: Robot) -> tuple[ParameterRow, ...]:
    """The parameter set as table rows (values in SI with their units)."""
    rows = []
    for section in SECTIONS:
        obj = getattr(robot, section)
        if obj is None:
            continue
        for f in fields(obj):
            value = getattr(obj, f.name)
            if value is None:
                continue
            if f in numeric_fields(type(obj)):
                arr = np.asarray(value, dtype=float)
                doc = f.metadata["doc"]
                if f.metadata["shape"] == "row_inertia":
                    arr = np.array([np.diag(m) for m in arr])
                    doc = "principal entries Ixx, Iyy, Izz of the inertia about the COM"
                text = np.array2string(arr, precision=5, separator=", ",
                                       max_line_width=90, suppress_small=False)
                unit = label(f.metadata["quantity"])
                rows.append(ParameterRow(section, f.name, text, unit, doc))
            else:
                rows.append(ParameterRow(section, f.name, str(value), "", f.metadata["doc"]))
    mat = robot.cable_material
    for f in numeric_fields(type(mat)):
        value = getattr(mat, f.name)
        if value is not None:
            rows.append(ParameterRow("cable_material", f.name, f"{value:.5g}",
                                     label(f.metadata["quantity"]),
                                     f.metadata["doc"]))
    return tuple(rows)


def default_rest_guess(robot: Robot) -> np.ndarray:
    """Hanging pose guess: a vertical-plane chain (first twist pi/2) with the first joint
    pointing down, every other joint straight."""
    q = np.zeros(robot.n_joints)
    if abs(abs(robot.kinematics.alpha[0]) - np.pi / 2) < 1e-9:
        q[0] = -np.pi / 2
    return q


def rest_state(system: System, q_guess) -> np.ndarray:
    """The preloaded rest pose under gravity: chain and cable states in equilibrium with
    the actuators at rest (zero current and speed).

    The cable creep (c_2) leaves no equilibrium in which the cables carry a steady load,
    so the rest pose is where gravity needs no joint torque; the stable one is found by
    minimising the potential energy from ``q_guess`` (BFGS with the gravity torque as
    gradient), then the full state is refined by Newton's method on f(x) = 0.
    """
    from scipy.optimize import minimize

    chain = system.meta["chain"]
    res = minimize(lambda q: float(chain.potential_fn(q)), np.asarray(q_guess, float),
                   jac=chain.gravity_torque, method="BFGS", options={"gtol": 1e-10})
    q = np.arctan2(np.sin(res.x), np.cos(res.x))
    x0 = robots.state_at(system, q=q)
    free = [n for n in system.state_names if n.startswith(("chain.", "cables."))]
    return system.equilibrium(x0, None, free=free)


def build_report(robot: Robot | str = "planar6_ansaldo", *, fast: bool = False,
                 step_joint: int | None = None, voltage: float = 12.0,
                 progress=None) -> ReportData:
    """Compute the report of a robot (default the prototype of Table A.4).

    Parameters
    ----------
    robot : Robot or str
    fast : bool
        Shorter simulation and fewer power samples (tests).
    step_joint : int, optional
        Actuator receiving the voltage step (default the last one).
    voltage : float
        Step amplitude [V].
    progress : callable, optional
        ``progress(section, seconds)`` as each section is done.
    """
    robot = load_robot(robot) if isinstance(robot, str) else robot
    timings = {}

    def done(name: str, since: float) -> None:
        timings[name] = time.perf_counter() - since
        if progress is not None:
            progress(name, timings[name])
    t0 = time.perf_counter()
    full = robots.build(robot)                       # exact friction law, 2.40
    done("build", t0)
    t0 = time.perf_counter()
    x_rest = rest_state(full, default_rest_guess(robot))
    n = robot.n_joints
    q_rest = x_rest[full.component_states["chain"]][:n]
    forces = {k: full.output(f"cables.{k}", x_rest) for k in ("dF", "F1", "F2")}
    modes = modal_analysis(full, x_rest)
    done("rest_pose_and_modes", t0)
    # open-loop voltage step (Karnopp stick-slip for the screw-nut: the exact sign law
    # chatters at rest and the stiff integrator gives up)
    t0 = time.perf_counter()
    law = "karnopp" if robot.actuator_friction == "screw_nut" else "exact"
    sim_sys = robots.build(robot, friction_law=law)
    j = n - 1 if step_joint is None else int(step_joint)
    t_on, t_off, t_end = (0.1, 0.6, 1.0) if fast else (0.1, 1.5, 3.0)

    def inputs(t):
        u = np.zeros(sim_sys.nu)
        if t_on <= t < t_off:
            u[j] = voltage
        return u

    xs0 = rest_state(sim_sys, q_rest)
    res = simulate(sim_sys, t_end, x0=xs0, inputs=inputs, rate=1000.0, rtol=1e-8,
                   atol=1e-12, outputs=["chain.q", "cables.dF", "actuator.current",
                                        "actuator.speed", "actuator.voltage", "chain.ee"])
    audit = energy_audit(res)
    step = StepRun(joint=j, voltage=voltage, t_on=t_on, t_off=t_off, result=res,
                   audit=audit, friction_law=law)
    done("step_simulation", t0)
    t0 = time.perf_counter()
    variants = tuple(_variant_checks(robot, samples=8 if fast else 64))
    done("power_balance", t0)
    t0 = time.perf_counter()
    ident = identification_runs(fast=fast)
    done("identification", t0)
    t0 = time.perf_counter()
    pulleys = pulley_designs(robot)
    done("pulleys", t0)
    t0 = time.perf_counter()
    inner = inner_loop_designs(robot)
    done("inner_loops", t0)
    t0 = time.perf_counter()
    val = validation_runs(robot, inner, samples=24 if fast else 200) if inner else None
    done("validation", t0)
    t0 = time.perf_counter()
    traj = trajectory_runs(robot, design=(val or {}).get("six_joint_design"), inner=inner) \
        if robot.name == "planar6_ansaldo" else None
    done("trajectory", t0)
    return ReportData(robot=robot, parameters=parameter_rows(robot), rest_pose=q_rest,
                      rest_forces=forces, modes=modes, step=step, variants=variants,
                      timings=timings, identification=ident, pulleys=pulleys,
                      inner_loops=inner, validation=val, trajectory=traj)


def trajectory_runs(robot: Robot, design=None, inner=()) -> dict:
    """The built-in inspection scenario (section 1.2.2): the kinematic plan and the
    Fig. 1.3 comparison of a rigid-model plan and the elastic-aware optimal one, both run
    open loop on the elastic robot (N = 40 intervals to stay within the report's time),
    and, given the robot's cascade ``design``, the optimal plan's joint path followed in
    closed loop (compiled when gcc is there), with the closed loop linearised along the
    path; if that finds the design unstable there, the replay again with the inner gains
    scaled into the range stable along the path (0.8 x its upper end), and Table 3.1
    checked for the scaled loops of the joints designed in ``inner`` (InnerLoopDesigns)."""
    import shutil

    from ..trajectory import elasticity_comparison, load_scenario, plan_kinematic
    from ..trajectory.closed_loop import closed_loop_replay

    sc = load_scenario("manhole_inspection")
    plan = plan_kinematic(sc, robot, dt=0.02)
    comparison = elasticity_comparison(sc, plan=plan, intervals=40)
    closed = scaled = None
    if design is not None:
        cc = shutil.which("gcc") is not None
        closed = closed_loop_replay(comparison.ocp, design, compile_c=cc)
        margin = closed.gain_margin
        lo, hi = margin.interval if margin is not None else (np.nan, np.nan)
        if margin is not None and not margin.stable_as_designed and lo < hi < 1.0:
            # the same cascade with its inner gains inside the range stable along the path
            k = round(0.8 * hi, 2) if 0.8 * hi > lo else 0.5 * (lo + hi)
            scaled = closed_loop_replay(
                comparison.ocp, design.with_(inner=tuple(c.scaled(k) for c in design.inner)),
                compile_c=cc, stability_poses=0)
            from ..synthesis.inner import Requirements, verify

            table31 = {}
            for d in inner:
                ver = verify(control.ss(d.reduced) * k, d.plants.loop, Requirements())
                table31[d.joint] = [c.name for c in ver.checks if not c.passed] \
                    if ver.stable else ["stability"]
            scaled = (k, scaled, table31)
    return {"plan": plan, "comparison": comparison, "closed_loop": closed,
            "closed_loop_scaled": scaled}


def validation_runs(robot: Robot, inner, samples: int = 200) -> dict:
    """The default design on the two-link rig (joints 5 and 6 of the prototype): the
    Table 3.2 move on the nonlinear model, the same with a gravity-compensating pulley
    pair on J5, and the closed-loop validation of the Table 3.2 move on ``samples`` plants
    of the Table A.2 box (local process pool; the runs JIT-compiled once per worker when
    gcc is there).  The inner loops alone over the box are verified in section 7
    (``verify_robust``: the 17 vertex and centre plants)."""
    import shutil
    from functools import partial

    from ..pulley import design_for_robot
    from ..validation.design import synthesised_design
    from ..validation.robustness import robustness
    from ..validation.trajectory import JointTrajectory
    from ..validation.validate import validate, validation_sample

    rig = load_robot("two_link_rig")
    done = {d.joint: d for d in inner}
    design = synthesised_design(rig, designs=done)
    traj = JointTrajectory.table_3_2()
    nominal = validate(design, traj)
    pair = design_for_robot(rig, 1, [0.0, 0.0], theta_range=(-0.2, 0.8))
    ver = pair["refined"].verification
    with_pulley = validate(design.with_(pulleys={5: (ver.theta, ver.net)}), traj)
    closed = robustness(rig, partial(validation_sample, design=design, trajectory=traj,
                                     compile_c=shutil.which("gcc") is not None),
                        samples, seed=0, executor="local")
    six = design6 = None
    if robot.n_joints == 6:
        design6 = synthesised_design(robot, designs=done)
        q0 = np.array([-np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])
        six = validate(design6, JointTrajectory(q0, q0 + 0.1, 0.01, 0.005, hold=0.5,
                                                rest=4.0, settle_window=1.0))
    return {"design": design, "nominal": nominal, "with_pulley": with_pulley,
            "pulley_error_Nm": pair["refined"].max_abs_error,
            "closed_loop_robustness": closed, "six_joint_design": design6,
            "six_joint": six}


def inner_loop_designs(robot: Robot) -> tuple[object, ...]:
    """Inner force-loop designs (derived weights) for joints 5 and 6 when the robot has
    them and the screw-nut actuators of chapter 3 (the default prototype)."""
    if robot.n_joints < 6 or robot.actuator_friction != "screw_nut":
        return ()
    from ..synthesis.inner import design_inner_loop

    return tuple(design_inner_loop(robot, j) for j in (5, 6))


def pulley_designs(robot: Robot) -> tuple[tuple[str, object], ...]:
    """The two examples of section 4.4 and a gravity-compensating pair for joint 2 of the
    robot (other joints at the rest guess), when the robot has two joints or more."""
    from ..pulley import design_for_robot, design_pulleys, load_spec

    out = [("inverted pendulum (4.4.1)", design_pulleys(load_spec("pendulum"))),
           ("generic torque (4.4.2)", design_pulleys(load_spec("generic")))]
    if robot.n_joints >= 2 and abs(abs(robot.kinematics.alpha[0]) - np.pi / 2) < 1e-9:
        pose = default_rest_guess(robot)
        out.append((f"{robot.name} joint 2, gravity torque", design_for_robot(robot, 2, pose)))
    return tuple(out)


def identification_runs(fast: bool = False) -> tuple[IdentificationRun, ...]:
    """The three identifications of the bench on simulated logs (known truth)."""
    from ..identification import bench
    from ..identification.bushing import identify_bushing
    from ..identification.cable import identify_cable
    from ..identification.harmonic import identify_harmonic
    from ..identification.logs import Log

    bench_robot = load_robot("gear_joint_bench")
    h = bench.harmonic_bench(bench_robot, seed=1, dwell=1.0 if fast else 1.5)
    fit_h = identify_harmonic([Log("simulated harmonic.csv", h.columns)],
                              damping=float(bench_robot.motor.damping[0]))
    b = bench.bushing_bench(bench_robot, seed=1)
    fit_b = identify_bushing([Log("simulated bushing.csv", b.columns)])
    lengths = (1.27, 1.65) if fast else (1.27, 1.27, 1.27, 1.65, 1.65, 1.65)
    cables = bench.cable_bench(seed=1, lengths=lengths, hold=60.0 if fast else 120.0)
    fit_c = identify_cable([Log(f"simulated cable_{i + 1}.csv", c.columns)
                            for i, c in enumerate(cables)], list(lengths))
    truth_c = {k: cables[0].truth[k] for k in ("K1", "c2", "K3", "c3")}
    return (IdentificationRun(fit_c, truth_c, len(cables), len(cables[0].columns["time_s"])),
            IdentificationRun(fit_h, h.truth, 1, len(h.columns["time_s"])),
            IdentificationRun(fit_b, b.truth, 1, len(b.columns["time_s"])))


def random_states(system: System, count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Random but physically scaled states and inputs of a robot System.

    Joint angles within +-1 rad, joint rates within +-0.5 rad/s, motor currents within
    +-5 A and speeds within +-300 rad/s, cable strains giving forces of a few hundred N,
    inputs within +-24 V (or the corresponding commands).
    """
    rng = np.random.default_rng(seed)
    robot = system.meta["robot"]
    n = robot.n_joints
    chain = system.meta["chain"]
    sl = system.component_states["chain"]
    xs = np.zeros((count, system.nx))
    for k in range(count):
        q = rng.uniform(-1, 1, n)
        x = np.zeros(system.nx)
        x[sl.start:sl.start + n] = q
        x[sl.start + n:sl.stop] = chain.mass_matrix(q) @ rng.uniform(-0.5, 0.5, n)
        for i, name in enumerate(system.state_names):
            if name.startswith("actuator.p_e"):
                x[i] = robot.motor.inductance[0] * rng.uniform(-5, 5)
            elif name.startswith("actuator.p_m"):
                x[i] = robot.motor_inertia[0] * rng.uniform(-300, 300)
            elif name.startswith("actuator.z_i"):
                x[i] = rng.uniform(-1e-3, 1e-3)
            elif name.startswith("cables."):
                x[i] = rng.uniform(-1, 1) * 300.0 / robot.cable_material.K1
        xs[k] = x
    us = rng.uniform(-24, 24, (count, system.nu))
    return xs, us


def _variant_checks(robot: Robot, samples: int):
    for cable in robots.CABLE_MODELS:
        for actuator in robots.ACTUATOR_MODELS:
            for friction in (True, False):
                try:
                    sys_ = robots.build(robot, cable=cable, actuator=actuator,
                                        friction=friction)
                except ValueError:
                    continue
                xs, us = random_states(sys_, samples, seed=len(cable) + len(actuator))
                name = f"{cable} / {actuator} / friction {'on' if friction else 'off'}"
                yield VariantCheck(name, sys_.nx, power_balance_check(sys_, xs, us))
