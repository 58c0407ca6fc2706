"""The main job's computations: parameters, rest pose, modes, open-loop run, power balance.

Everything here returns data; :mod:`cdhr_design.report.html` writes the files and
:mod:`cdhr_design.plotting.report_figures` draws the figures.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..compile_cache import have_compiler
from ..cores import available_cores
from ..models import robots
from ..models.system import System
from ..params import Robot, load_robot
from ..params.table import ParameterRow, parameter_rows
from ..result_cache import cached
from ..result_cache import enabled as result_cache_enabled
from ..simulation import simulate
from ..simulation.energy import EnergyAudit, PowerBalanceCheck, energy_audit, power_balance_check
from ..simulation.modes import ModalAnalysis, modal_analysis
from ..simulation.simulate import SimulationResult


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
    cable_damping: tuple[object, ...] = ()
    inner_loops: tuple[object, ...] = ()
    validation: dict | None = None
    trajectory: dict | None = None
    fast: bool = False
    gripper: object | None = None
    spatial: object | None = None
    cached: tuple[str, ...] = ()
    #: section -> its result-cache key, when the cache was used (figures are kept by it)
    keys: dict = field(default_factory=dict)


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

    chain = system.robot_model.chain
    res = minimize(lambda q: float(chain.potential_fn(q)), np.asarray(q_guess, float),
                   jac=chain.gravity_torque, method="BFGS", options={"gtol": 1e-10})
    q = np.arctan2(np.sin(res.x), np.cos(res.x))
    x0 = robots.state_at(system, q=q)
    free = [n for n in system.state_names if n.startswith(("chain.", "cables."))]
    return system.equilibrium(x0, None, free=free)


def _independent_sections(robot: Robot, fast: bool) -> dict[str, tuple]:
    """The sections that depend on nothing else of the report: name -> (function,
    arguments).  Their results are plain data (picklable), so they can run in another
    process while the control design runs in this one."""
    return {"power_balance": (_variant_tuple, (robot, 8 if fast else 64)),
            "identification": (identification_runs, (fast,)),
            "cable_damping": (cable_damping_runs, ()),
            "gripper": (gripper_run, (robot, fast)),
            **({"spatial": (spatial_run, (fast,))} if spatial_report(robot) else {})}


def _side_sections(robot: Robot, fast: bool) -> dict[str, tuple]:
    """Of :func:`_independent_sections`, those the second process runs: all of them, but
    beside the full spatial section (the report's longest) only the spatial section, the
    others in the main process after its own sections (:func:`build_report`).  Measured
    2026-12-18 (2 cores, session 15): the main process's own sections 75 s, power balance
    0.6, identification 5.3, gripper 1.4 and cable damping 0.6 s there; spatial 83 s
    here."""
    every = _independent_sections(robot, fast)
    if fast or "spatial" not in every:
        return every
    return {"spatial": every["spatial"]}


def spatial_report(robot: Robot) -> bool:
    """Whether the report of ``robot`` has the spatial-robot section: the default robot's
    (the toolkit's main job) and a spatial robot's own (coupled routing, eq. (5.7))."""
    return robot.name == "planar6_ansaldo" or robot.routing.kind == "coupled"


def spatial_run(fast: bool):
    """Section 11, the spatial robot of chapter 5
    (:func:`~cdhr_design.report.spatial.spatial_section`)."""
    from .spatial import spatial_section

    return spatial_section(fast=fast)


def cable_damping_runs() -> tuple:
    """The cable-link modes of every built-in robot at its rest pose under each cable
    damping model of its parameter set
    (:func:`~cdhr_design.validation.damping.cable_mode_damping`)."""
    from ..params import Robot, builtin_names, load
    from ..validation.damping import cable_mode_damping

    out = []
    for name in builtin_names():
        robot = load(name)
        if not isinstance(robot, Robot):        # a cable material set
            continue
        full = robots.build(robot)
        x = rest_state(full, default_rest_guess(robot))
        q = x[full.component_states["chain"]][:robot.n_joints]
        out.append(cable_mode_damping(robot, q))
    return tuple(out)


def _variant_tuple(robot: Robot, samples: int) -> tuple[VariantCheck, ...]:
    return tuple(_variant_checks(robot, samples))


def _timed(name: str, key_parts: tuple, fn, args, use_cache: bool):
    """``fn(*args)`` through the result cache: (result, seconds, key, from the cache)."""
    t0 = time.perf_counter()
    out, key, hit = cached(f"report.{name}", key_parts, fn, *args, use=use_cache)
    return out, time.perf_counter() - t0, key, hit


def build_report(robot: Robot | str = "planar6_ansaldo", *, fast: bool = False,
                 step_joint: int | None = None, voltage: float = 12.0,
                 progress=None, workers: int | None = None,
                 cache: bool | None = None) -> ReportData:
    """Compute the report of a robot (default the prototype of Table A.4).

    The sections that depend on nothing else (power balance, identification, cable
    damping, gripper, the spatial robot) run in a second process when two cores or more
    are available, while this one computes the models, the inner loops, the validation,
    the trajectories and the pulleys (and, beside the full spatial section, the other
    independent sections: :func:`_side_sections`).

    Parameters
    ----------
    robot : Robot or str
    fast : bool
        The quick form: shorter simulations, fewer samples, smaller grids and OCPs, the
        inner loops verified on the nominal plant only (each section says so).
    step_joint : int, optional
        Actuator receiving the voltage step (default the last one).
    voltage : float
        Step amplitude [V].
    progress : callable, optional
        ``progress(section, seconds, cached)`` as each section is done (``cached``: its
        result came from the result cache).
    workers : int, optional
        Processes for the independent sections: 0 computes them in this process;
        default one when two cores or more are available.
    cache : bool, optional
        Keep and reuse section results between runs (:mod:`cdhr_design.result_cache`:
        keyed by the parameter set, the options, the upstream results and the package's
        source); default on unless ``CDHR_RESULT_CACHE=0``.
    """
    robot = load_robot(robot) if isinstance(robot, str) else robot
    use = result_cache_enabled() if cache is None else cache
    timings: dict[str, float] = {}
    hits: list[str] = []
    keys: dict[str, str] = {}
    side = _side_sections(robot, fast)
    # what each side section's result depends on besides the source: its arguments
    side_keys = {name: args for name, (_fn, args) in side.items()}
    results: dict[str, object] = {}
    if workers is None:
        workers = 1 if available_cores() >= 2 else 0
    second = None
    if workers > 0:
        from ..cores import start_method
        from .side import SideProcess

        # forked where the platform forks and this process runs no other thread (the
        # command's case; a threaded host, e.g. a test runner's, spawns): the worker
        # starts with this process's imports (numpy, CasADi, the package) instead of
        # loading them again (2.5 s of the quick report)
        method = start_method()
        if method == "fork":
            # both processes need python-control (with scipy.signal and pyplot): imported
            # once, here, before the fork, not once in each (1 s); cvxpy only this one
            # (the pulleys), since the H-infinity SDPs go to Clarabel directly
            import control  # noqa: F401
        second = SideProcess(side, side_keys, use, _timed, method)

    def done(name: str, seconds: float, hit: bool) -> None:
        timings[name] = seconds
        if hit:
            hits.append(name)
        if progress is not None:
            progress(name, seconds, hit)

    def collect(wait: bool) -> None:
        """Take the side sections that are finished (all of them with ``wait``)."""
        if second is None:
            if wait:
                for name in list(side):
                    fn, args = side.pop(name)
                    results[name], sec, keys[name], hit = _timed(name, side_keys[name], fn,
                                                                 args, use)
                    done(name, sec, hit)
            return
        for name, out, sec, key, hit in second.finished(wait):
            results[name], keys[name] = out, key
            side.pop(name)
            done(name, sec, hit)

    def section(name: str, key_parts: tuple | None, fn, *args):
        """Run a main-process section (through the cache when ``key_parts`` is given)."""
        t0 = time.perf_counter()
        if key_parts is None:
            out, hit = fn(*args), False
        else:
            out, keys[name], hit = cached(f"report.{name}", key_parts, fn, *args, use=use)
        done(name, time.perf_counter() - t0, hit)
        collect(wait=False)
        return out

    try:
        full = section("build", None, robots.build, robot)     # exact friction law, 2.40
        x_rest, q_rest, forces, modes = section("rest_pose_and_modes", (robot,),
                                                _rest_and_modes, full, robot)
        step = section("step_simulation", (robot, step_joint, voltage, fast,
                                           keys["rest_pose_and_modes"]),
                       _step_run, robot, q_rest, step_joint, voltage, fast)
        inner = section("inner_loops", (robot, fast), inner_loop_designs, robot, fast)
        samples = 4 if fast else 200
        val = section("validation", (robot, samples, fast, keys["inner_loops"]),
                      validation_runs, robot, inner, samples, fast) if inner else None
        if not inner:
            done("validation", 0.0, False)
        traj = section("trajectory", (robot, fast, keys["inner_loops"],
                                      keys.get("validation")),
                       trajectory_runs, robot, (val or {}).get("six_joint_design"), inner,
                       fast) if robot.name == "planar6_ansaldo" else None
        # here, last: without them the side sections took longer than these (measured,
        # --fast: 13 s here, 20 s there), with them the two processes are even
        pulleys = section("pulleys", (robot, fast), pulley_designs, robot, fast)
        for name, (fn, args) in _independent_sections(robot, fast).items():
            if name not in side_keys:          # beside the full spatial section: here
                results[name] = section(name, args, fn, *args)
        collect(wait=True)
    finally:
        if second is not None:
            second.close()
    return ReportData(robot=robot, parameters=parameter_rows(robot), rest_pose=q_rest,
                      rest_forces=forces, modes=modes, step=step,
                      variants=results["power_balance"], timings=timings,
                      identification=results["identification"], pulleys=pulleys,
                      cable_damping=results["cable_damping"],
                      inner_loops=inner, validation=val, trajectory=traj, fast=fast,
                      gripper=results["gripper"], spatial=results.get("spatial"),
                      cached=tuple(hits), keys=dict(keys) if use else {})


def _rest_and_modes(full: System, robot: Robot):
    x_rest = rest_state(full, default_rest_guess(robot))
    n = robot.n_joints
    q_rest = x_rest[full.component_states["chain"]][:n]
    forces = {k: full.output(f"cables.{k}", x_rest) for k in ("dF", "F1", "F2")}
    return x_rest, q_rest, forces, modal_analysis(full, x_rest)


def _step_run(robot: Robot, q_rest, step_joint, voltage: float, fast: bool) -> StepRun:
    """The open-loop voltage step (Karnopp stick-slip for the screw-nut: the exact sign
    law chatters at rest and the stiff integrator gives up)."""
    law = "karnopp" if robot.actuator_friction == "screw_nut" else "exact"
    sim_sys = robots.build(robot, friction_law=law)
    j = robot.n_joints - 1 if step_joint is None else int(step_joint)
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
    return StepRun(joint=j, voltage=voltage, t_on=t_on, t_off=t_off, result=res,
                   audit=energy_audit(res), friction_law=law)


def gripper_run(robot: Robot, fast: bool = False):
    """The hydraulic gripper of section 6.2 on the robot's last link grasping during a
    move (:func:`~cdhr_design.analysis.grasp.grasp_during_move`, 3 s); ``fast``: on the
    two-link rig, 1.5 s (about a second of simulation)."""
    from ..analysis.grasp import grasp_during_move

    if fast:
        return grasp_during_move("two_link_rig", t_final=1.5, move=(0.5, 1.2))
    return grasp_during_move(robot, t_final=3.0, move=(0.6, 2.0))


def trajectory_runs(robot: Robot, design=None, inner=(), fast: bool = False) -> dict:
    """The built-in inspection scenario (section 1.2.2): the kinematic plan and the
    Fig. 1.3 comparison of a rigid-model plan and the elastic-aware optimal one, both run
    open loop on the elastic robot (N = 40 intervals to stay within the report's time),
    and the optimal plan's joint path followed in closed loop (compiled when gcc is there)
    by two cascades side by side: the per-joint ``design`` (chapter 3, B.13) and the arm
    design (:func:`~cdhr_design.validation.arm.arm_design` on 11 poses of the path and 8
    across its joint limits, over the cable-damping range), each with the closed loop
    linearised along the path.  ``inner`` is unused (kept for the caller's signature).
    ``fast``: the first 5 s of the plan, N = 10 intervals (exact Hessian), no arm design
    and no closed-loop replay (the six-joint replays are the report's longest computations)."""

    from ..analysis.elasticity import elasticity_comparison
    from ..trajectory import load_scenario, plan_kinematic
    from ..trajectory.closed_loop import closed_loop_replay

    sc = load_scenario("manhole_inspection")
    plan = plan_kinematic(sc, robot, dt=0.02)
    # the 5 s window at N = 10: the Gauss-Newton Hessian does not converge within its
    # iterations there (measured: 60, then 39 exact from the start), so the exact one
    comparison = elasticity_comparison(sc, plan=plan, intervals=10 if fast else 40,
                                       window=(0.0, 5.0) if fast else None,
                                       **({"hessian": "exact"} if fast else {}))
    closed = arm = arm_closed = None
    if design is not None and not fast:
        from ..validation.arm import arm_design, design_poses

        cc = have_compiler()
        closed = closed_loop_replay(comparison.ocp, design, compile_c=cc)
        arm = arm_design(robot, design_poses(plan.poses(11), sc.q_min, sc.q_max, 8),
                         q_limits=(sc.q_min, sc.q_max))
        arm_closed = closed_loop_replay(comparison.ocp, arm.design, compile_c=cc)
    return {"plan": plan, "comparison": comparison, "closed_loop": closed,
            "arm": arm, "closed_loop_arm": arm_closed}


def validation_runs(robot: Robot, inner, samples: int = 200, fast: bool = False) -> dict:
    """The default design on the two-link rig (joints 5 and 6 of the prototype): the
    Table 3.2 move on the nonlinear model, the same with the rig's arm design (inner loops
    tuned on the coupled rig, outer stiffness from the requirements; not in the quick
    form), the same with a gravity-compensating pulley
    pair on J5, and the closed-loop validation of the Table 3.2 move on ``samples`` plants
    of the Table A.2 box (local process pool; the runs JIT-compiled once per worker when
    gcc is there).  The inner loops alone over the box are verified in section 7
    (``verify_robust``: the 17 vertex and centre plants).  ``fast``: a 0.05 rad move
    instead of Table 3.2's, the sweep in this process and not compiled.

    The nominal run is compiled too (when the sweep is): its model is the sweep's, with
    the cable material symbolic, so the pool's workers load the library it leaves in the
    compile cache instead of each compiling it."""
    from functools import partial

    from ..pulley import design_for_robot
    from ..validation.design import synthesised_design
    from ..validation.montecarlo import robustness
    from ..validation.trajectory import JointTrajectory
    from ..validation.validator import validate, validation_sample

    rig = load_robot("two_link_rig")
    done = {d.joint: d for d in inner}
    path = "riccati" if fast else "auto"
    design = synthesised_design(rig, designs=done, synthesis=path)
    traj = JointTrajectory.table_3_2()
    if fast:
        traj = JointTrajectory(np.zeros(2), np.full(2, 0.05), 0.02, 0.01, hold=0.5, rest=1.5,
                               settle_window=0.5)
    cc = have_compiler() and not fast
    nominal = validate(design, traj, compile_c=cc)
    arm = arm_run = None
    if not fast:
        from ..validation.arm import arm_design, design_poses

        along = traj.samples(traj.hold + np.linspace(0.0, traj.move_time, 6))[:, :2]
        lo_q, hi_q = traj.q_range
        arm = arm_design(rig, design_poses(along, lo_q - 0.5, hi_q + 0.5, 4),
                         q_limits=(lo_q - 0.5, hi_q + 0.5))
        arm_run = validate(arm.design, traj, compile_c=cc)
    pair = design_for_robot(rig, 1, [0.0, 0.0], theta_range=(-0.2, 0.8))
    ver = pair["refined"].verification
    with_pulley = validate(design.with_(pulleys={5: (ver.theta, ver.net)}), traj)
    closed = robustness(rig, partial(validation_sample, design=design, trajectory=traj,
                                     compile_c=cc),
                        samples, seed=0, executor="serial" if fast else "local")
    six = design6 = None
    if robot.n_joints == 6:
        design6 = synthesised_design(robot, designs=done, synthesis=path)
        q0 = np.array([-np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])
        move = JointTrajectory(q0, q0 + 0.1, 0.01, 0.005, hold=0.5, rest=4.0,
                               settle_window=1.0)
        if fast:
            move = JointTrajectory(q0, q0 + 0.02, 0.01, 0.005, hold=0.5, rest=1.0,
                                   settle_window=0.5)
        six = validate(design6, move)
    return {"design": design, "nominal": nominal, "arm": arm, "arm_nominal": arm_run,
            "with_pulley": with_pulley,
            "pulley_error_Nm": pair["refined"].max_abs_error,
            "closed_loop_robustness": closed, "six_joint_design": design6,
            "six_joint": six}


def inner_loop_designs(robot: Robot, fast: bool = False) -> tuple[object, ...]:
    """Inner force-loop designs (derived weights) for joints 5 and 6 when the robot has
    them and the screw-nut actuators of chapter 3 (the default prototype); ``fast``:
    the certified Riccati path only (not also the LMI of ``hinf_syn``) and verified on
    the nominal plant only (not over the Table A.2 box)."""
    if robot.n_joints < 6 or robot.actuator_friction != "screw_nut":
        return ()
    from ..synthesis.inner import design_inner_loop

    return tuple(design_inner_loop(robot, j, robust=not fast,
                                   method="riccati" if fast else "auto") for j in (5, 6))


def pulley_designs(robot: Robot, fast: bool = False) -> tuple[tuple[str, object], ...]:
    """The two examples of section 4.4 and a gravity-compensating pair for joint 2 of the
    robot (other joints at the rest guess), when the robot has two joints or more;
    ``fast``: 101 grid angles instead of 251 and 501 profile points instead of 2001."""
    from dataclasses import replace

    from ..pulley import design_for_robot, design_pulleys, load_spec

    def spec(name):
        s = load_spec(name)
        return replace(s, n_grid=101, n_profile=501) if fast else s

    out = [("inverted pendulum (4.4.1)", design_pulleys(spec("pendulum"))),
           ("generic torque (4.4.2)", design_pulleys(spec("generic")))]
    if robot.n_joints >= 2 and abs(abs(robot.kinematics.alpha[0]) - np.pi / 2) < 1e-9:
        pose = default_rest_guess(robot)
        out.append((f"{robot.name} joint 2, gravity torque",
                    design_for_robot(robot, 2, pose, n_grid=101 if fast else 251)))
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
    from ..identification import damping_bench
    from ..identification.cable_damping import identify_cable_damping, identify_flory

    mat = bench_robot.cable_material
    shape = dict(amplitudes=(1e-4, 1e-3), frequencies=(2.0, 10.0), cycles=3) if fast else {}
    cyclic = damping_bench.cyclic_bench(seed=1, **shape)
    fit_d = identify_cable_damping([Log(f"simulated cable_cyclic_{i + 1}.csv", c.columns)
                                    for i, c in enumerate(cyclic)], [1.27], mat)
    lur = damping_bench.lur_bench(seed=1)
    fit_f = identify_flory([Log("simulated cable_lur.csv", lur.columns)], [1.27], mat)
    keys_d = ("K1", "tau_d", "k_h", "beta")
    return (IdentificationRun(fit_c, truth_c, len(cables), len(cables[0].columns["time_s"])),
            IdentificationRun(fit_h, h.truth, 1, len(h.columns["time_s"])),
            IdentificationRun(fit_b, b.truth, 1, len(b.columns["time_s"])),
            IdentificationRun(fit_d, {k: cyclic[0].truth[k] for k in keys_d}, len(cyclic),
                              len(cyclic[0].columns["time_s"])),
            IdentificationRun(fit_f, {k: lur.truth[k] for k in ("K1", "Kp", "tau_d")}, 1,
                              len(lur.columns["time_s"])))


def random_states(system: System, count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Random but physically scaled states and inputs of a robot System.

    Joint angles within +-1 rad, joint rates within +-0.5 rad/s, motor currents within
    +-5 A and speeds within +-300 rad/s, cable strains giving forces of a few hundred N,
    inputs within +-24 V (or the corresponding commands).
    """
    rng = np.random.default_rng(seed)
    robot = system.robot_model.robot
    n = robot.n_joints
    chain = system.robot_model.chain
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
