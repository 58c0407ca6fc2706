"""Validate a cascade design on the nonlinear robot model: pass/fail with the evidence.

The model is 2.40 with the four-element cables, the screw-nut friction eq. (2.22) (Karnopp
form, as the simulator integrates it), the motors under their drivers' PI current loops
(torque mode, with the supply-voltage limit) and the cascade of Fig. 3.10 sampled at
200 Hz (:mod:`.cascade`), with the hardware effects of :mod:`.hardware`.

Model beyond the spec: each cable has a Kelvin-Voigt dashpot with the damping time tau_d
of the parameter set (``[material] damping_time_s``, with its interval; the built-in
Zylon set assumes 5e-4 s: damping ratio 0.85 % at the first cable-link mode, 34 rad/s,
4 % at the second, 164 rad/s).  The published parameters leave these modes almost
undamped (zeta ~ 1e-5, Table A.2 being identified from slow relaxation tests), and then
any force loop designed on the held-joint plant of eq. (3.7) -- the paper's B.11/B.12 and ours
alike -- drives them slowly unstable (linearised growth rate 0.15 1/s, measured); pass
``cable_damping_time=0`` to see it.

A run is a hold at the start pose, the reference move, and a rest period; the metrics
are split by phase (acceleration, constant velocity, deceleration, rest) as in
Table 3.2, and checked against :class:`ValidationRequirements`.

Integration (``engine``): by default the whole run is one CasADi evaluation -- the
controller's step Function composed with a fixed-step RODAS3 step of the plant
(:mod:`cdhr_design.simulation.sampled`), 3 steps per 5 ms period, metrics within 1 % of
CVODES (tested); ``engine="cvodes"`` restarts CVODES at every sample (the reference,
about 10x slower).  Plants that differ only in the cable material share one model with
K1, c2, K3, c3 symbolic (:func:`plant_model`), so a sweep builds and compiles it once.
"""

from __future__ import annotations

import hashlib
import pickle
from dataclasses import dataclass, field

import numpy as np

from ..models import robots
from ..models.friction import BUSHING_SMOOTHING_M_S
from ..params import Robot
from ..params.schema import fingerprint
from ..results import Check, Result, Status
from ..simulation import simulate
from .cascade import CascadeController
from .design import CascadeDesign, ValidationError, joint_numbers
from .hardware import HardwareModel
from .trajectory import JointTrajectory, PathTrajectory


def damping_time_of(plant: Robot, value: float | None = None) -> float:
    """The structural cable damping tau_d [s] a run uses: ``value`` if given, else the
    nominal of the plant's parameter set (``[material] damping_time_s``; 0 when the set has
    none: the published four-element model)."""
    if value is not None:
        value = float(value)
        if not (np.isfinite(value) and value >= 0):
            raise ValidationError(f"cable damping time tau_d: expected a finite number >= 0 s, "
                                  f"got {value!r}")
        return value
    tau = plant.cable_material.damping_time
    return 0.0 if tau is None else float(tau)


@dataclass(frozen=True)
class ValidationRequirements:
    """Limits a design must meet on the nonlinear model (SI units).

    Defaults: the experimental column of Table 3.2 rounded up (position errors 5e-3 rad
    while accelerating, 2e-3 rad at constant velocity; force errors 30 N and 10 N), the
    actuator limits of Table A.4 (no time in current or voltage saturation beyond 1 %),
    1e-3 rad final error and 5e-4 rad residual vibration (peak-to-peak of the joint angle
    in the last ``rest`` seconds).
    """

    position_error_acceleration_rad: float = 5e-3
    position_error_constant_rad: float = 2e-3
    position_error_final_rad: float = 1e-3
    force_error_acceleration_N: float = 30.0
    force_error_constant_N: float = 10.0
    saturation_fraction: float = 0.01
    residual_vibration_rad: float = 5e-4

    def __post_init__(self):
        for k, v in self.__dict__.items():
            if not (np.isfinite(v) and v > 0):
                raise ValidationError(f"requirement {k}: expected a positive number, got {v!r}")


def _metric(name: str, value: float, limit: float, unit: str) -> Check:
    """One checked figure of a run: ``value`` must not exceed ``limit`` (both in
    ``unit``)."""
    return Check(name, required=float(limit), achieved=float(value), unit=unit)


@dataclass(frozen=True, eq=False)
class ValidationReport(Result):
    """Result of :func:`validate`: the checked metrics, the histories and the settings.

    ``metrics`` are :class:`~cdhr_design.results.Check` records (``achieved`` the run's
    figure, ``required`` its limit; every one reads achieved <= required).  Histories at
    the sample instants: ``t`` [s], joint angles ``q`` and reference ``q_ref`` [rad], cable
    forces ``dF`` and references ``dF_ref`` [N], motor ``current`` [A] and ``voltage`` [V],
    end effector ``ee`` in the robot's base frame [m]."""

    metrics: tuple[Check, ...]
    t: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    dF: np.ndarray
    dF_ref: np.ndarray
    current: np.ndarray
    voltage: np.ndarray
    phases: dict
    joint_names: tuple[str, ...]
    hardware: str
    notes: tuple[str, ...] = field(default_factory=tuple)
    wall_time_s: float = 0.0
    ee: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def status(self) -> Status:
        """``PASSED`` when every metric is within its limit, else ``FAILED``."""
        return Status.PASSED if all(m.passed for m in self.metrics) else Status.FAILED

    @property
    def failing(self) -> tuple[Check, ...]:
        """The metrics over their limits."""
        return tuple(m for m in self.metrics if not m.passed)

    def metric(self, name: str) -> Check:
        """A metric by name (``KeyError`` if the run has none of that name)."""
        for m in self.metrics:
            if m.name == name:
                return m
        raise KeyError(name)

    def value(self, name: str) -> float:
        """A metric's achieved value by name (its unit: ``metric(name).unit``)."""
        return self.metric(name).achieved

    def table(self) -> str:
        """One line per metric with its limit and pass/fail."""
        rows = [f"{'metric':34s} {'value':>11s} {'limit':>11s} {'unit':>5s}  pass"]
        rows += [f"{m.name:34s} {m.achieved:11.4g} {m.required:11.4g} {m.unit:>5s}  "
                 f"{'yes' if m.passed else 'NO'}" for m in self.metrics]
        rows.append(f"hardware: {self.hardware}")
        rows.append("PASSED" if self.passed else
                    "FAILED: " + ", ".join(m.name for m in self.failing))
        return "\n".join(rows)

    def to_dict(self) -> dict:
        """Metrics and verdict (no histories): ``metrics`` maps each name to ``value``
        (achieved), ``limit`` (required), ``unit`` and ``pass`` (the CLI's JSON keys)."""
        return {"passed": self.passed, "status": self.status.value,
                "hardware": self.hardware, "notes": list(self.notes),
                "metrics": {m.name: {"value": m.achieved, "limit": m.required,
                                     "unit": m.unit, "pass": m.passed}
                            for m in self.metrics},
                "failing": [m.name for m in self.failing], "wall_time_s": self.wall_time_s}

    def plot(self, path=None, **kw):
        """Tracking and force errors per joint with the phases shaded (cf. Fig. 3.11)."""
        from ..plotting.validation import plot_validation

        return plot_validation(self, path, **kw)


def _check_pulley_ranges(design: CascadeDesign, trajectory: JointTrajectory) -> None:
    """Refuse a trajectory that leaves a pulley pair's design range."""
    numbers = joint_numbers(design.robot)
    lo_q, hi_q = trajectory.q_range
    for j, (theta, _torque) in design.pulleys.items():
        i = numbers.index(j)
        if lo_q[i] < theta[0] - 1e-9 or hi_q[i] > theta[-1] + 1e-9:
            raise ValidationError(
                f"pulley pair of J{j} covers [{theta[0]:.4g}, {theta[-1]:.4g}] rad, the "
                f"trajectory moves J{j} over [{lo_q[i]:.4g}, {hi_q[i]:.4g}] rad")


#: the frictionless torque-mode models of :func:`rest_state`, by parameter set and options
_HELD: dict[bytes, object] = {}


def _held_model(robot: Robot, opts):
    """The model :func:`rest_state` solves on (torque-mode drivers, friction off, the
    cable model, damping time and pulleys of ``opts``), built once per parameter set and
    options: a coupled linearisation asks for the rest state at every design pose."""
    key = fingerprint(robot) + repr((opts.cable, opts.cable_damping_time)).encode()
    return _memo_model(_HELD, key + _pulley_key(opts.pulleys), lambda: robots.build(
        robot, actuator="torque_mode", friction=False, cable=opts.cable,
        cable_damping_time=opts.cable_damping_time, pulleys=opts.pulleys))


def _pulley_key(pulleys: dict | None) -> bytes:
    """Exact byte key of a pulley map (joint index -> (theta [rad], torque [N m]))."""
    key = b""
    for j, (theta, torque) in sorted((pulleys or {}).items()):
        key += f"|pulley{j}".encode() + np.asarray(theta, float).tobytes() + \
            np.asarray(torque, float).tobytes()
    return key


def _memo_model(store: dict, key: bytes, build):
    """``store[key]``, built by ``build()`` when missing (at most 9 models kept)."""
    hit = store.get(key)
    if hit is None:
        if len(store) > 8:
            store.clear()
        hit = store[key] = build()
    return hit


def rest_state(system, robot: Robot, q0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Static state at joint angles ``q0`` [rad] under gravity, with the motor torques
    [N m] that hold it (cable strains, motor currents and the drivers' integrators solved;
    friction off for the solve: at rest it is not engaged)."""
    opts = system.robot_model.options
    free_sys = _held_model(robot, opts)
    chain = system.robot_model.chain
    n = robot.n_joints
    jl = robot.cable_jacobian_matrix(q0)
    load = chain.gravity_torque(q0)
    for i, (theta, torque) in (opts.pulleys or {}).items():
        load[i] -= float(np.interp(q0[i], theta, torque))
    dF = np.linalg.solve(jl.T, load)
    tau = robot.transmission_ratio * dF
    i = tau / robot.motor.torque_constant
    x = robots.state_at(free_sys, q0)
    names = list(free_sys.state_names)
    for k in range(n):
        x[names.index(f"actuator.p_e[{k}]")] = robot.motor.inductance[k] * i[k]
        x[names.index(f"actuator.z_i[{k}]")] = robot.motor.resistance[k] * i[k] / \
            robot.driver.ki[k]
    # a hysteretic strain z and a plastic strain e_p are at rest for any value (the
    # element locked): held at 0, the state after a rest with no new maximum
    free = [s for s in names if s.startswith(("cables.", "actuator.p_m", "chain.p["))
            and not s.startswith(("cables.z_c", "cables.ep_c"))]
    return free_sys.equilibrium(x, tau, free=free), tau


ENGINES = ("rodas3", "cvodes")
#: the most RODAS3 steps per period a run is refined to (see :func:`current_allowance`)
MAX_SUBSTEPS = 48


def current_allowance(plant: Robot) -> np.ndarray:
    """The largest motor current a run may show [A], per joint: the driver's limit i_max
    (Table A.4) times 1 + the overshoot of its PI current loop
    (:func:`~cdhr_design.models.actuator.current_loop_overshoot`, zero for Table A.4's
    gains), plus 1 % for the integration.  A fixed-step run whose current exceeds it is
    integrated again with four times the steps per period (up to ``MAX_SUBSTEPS``): a
    torque-mode driver holds its current limit, and a current beyond it is the fixed step
    stepping over the driver's voltage saturation (measured on the rig with 3 x the inner
    gains: 27 A with 3 steps per period, 5.2 A with 12 and with CVODES)."""
    from ..models.actuator import current_loop_overshoot

    m, d = plant.motor, plant.driver
    n = plant.n_joints
    os_ = current_loop_overshoot(m.resistance, m.inductance, d.kp, d.ki) * np.ones(n)
    return np.asarray(d.current_max, float) * np.ones(n) * (1.0 + os_) * 1.01

_MODELS: dict[bytes, object] = {}
_MATERIAL = ("cable_material.K1", "cable_material.c2", "cable_material.K3",
             "cable_material.c3", "cable_material.damping_time",
             "cable_material.damping_time_min", "cable_material.damping_time_max",
             "cable_material.damping_source")


def plant_model(plant: Robot, *, voltage_limit: bool, cable_damping_time: float,
                pulleys: dict | None, symbolic: bool = True, bushing: bool = False):
    """The validator's model of ``plant`` (torque-mode drivers, Karnopp screw-nut
    friction, four-element cables with the dashpot -- and the material's Bouc-Wen element
    or Flory part when it has them, :func:`~cdhr_design.models.robots.cable_model_of` --,
    pulleys, with ``bushing`` the sliding-cable friction of eq. (5.13) in its passive
    reading with the set's ``[bushing_friction]``, direction switch of tanh width
    :data:`BUSHING_SMOOTHING_M_S`) and the values of its symbolic parameters.

    With ``symbolic`` (and a finite four-element material) the cable material K1, c2,
    K3, c3 and the damping time tau_d are left symbolic and the model is shared by every
    plant that differs only in them -- the Table A.2 sweep builds (and, compiled,
    compiles) one model; returns (System, [K1, c2, K3, c3, tau_d]).  Otherwise (numeric
    System, None).
    """
    kw = dict(actuator="torque_mode", friction_law="karnopp", voltage_limit=voltage_limit,
              cable_damping_time=cable_damping_time, pulleys=pulleys,
              cable=robots.cable_model_of(plant))
    if bushing:
        if plant.bushing_friction is None:
            raise ValidationError(f"plant {plant.name}: the sliding-cable friction of eq. "
                                  "(5.13) needs a [bushing_friction] section")
        kw.update(bushing=True, bushing_law="passive", bushing_smoothing=BUSHING_SMOOTHING_M_S)
    mat = plant.cable_material
    values = np.array([mat.K1, mat.c2, mat.K3, mat.c3, cable_damping_time], dtype=float)
    if not (symbolic and np.all(np.isfinite(values))):
        return robots.build(plant, **kw), None
    key = fingerprint(plant, skip=_MATERIAL) + repr((voltage_limit, kw["cable"],
                                                     bushing)).encode()
    hit = _memo_model(_MODELS, key + _pulley_key(pulleys),
                      lambda: robots.build(plant, symbolic_cable=True, **kw))
    return hit, values

_CONTROLLERS: dict[tuple, CascadeController] = {}


def _controller(design: CascadeDesign, hw: HardwareModel) -> CascadeController:
    """The design's controller (its CasADi step function built once per design and
    hardware model and reused: a robustness sweep runs one design on many plants)."""
    # by content: a process pool or Dask worker receives a new copy of the design per task
    key = (hashlib.sha1(pickle.dumps(design, protocol=5)).hexdigest(), hw)
    hit = _CONTROLLERS.get(key)
    if hit is None:
        if len(_CONTROLLERS) > 16:
            _CONTROLLERS.clear()
        hit = _CONTROLLERS[key] = CascadeController(design, hw)
    return hit


def validate(design: CascadeDesign, trajectory: JointTrajectory | PathTrajectory,
             requirements: ValidationRequirements | None = None, *,
             hardware: HardwareModel | None = None,
             cable_damping_time: float | None = None, plant: Robot | None = None,
             engine: str = "rodas3", substeps: int = 3,
             rtol: float = 1e-7, atol: float = 1e-9, compile_c: bool = False,
             bushing: bool = False, progress=None) -> ValidationReport:
    """Simulate ``design`` following ``trajectory`` on the nonlinear model and check it.

    Parameters
    ----------
    design : the cascade (robot, inner and outer controllers, feed-forward, pulleys)
    trajectory : joint reference with its phases (:class:`~.trajectory.JointTrajectory`
        or a sampled path, :class:`~.trajectory.PathTrajectory`)
    requirements : limits (defaults of :class:`ValidationRequirements`)
    hardware : sensor and actuator effects (default: all on)
    cable_damping_time : structural cable damping tau_d [s] (module docstring; default the
        plant's parameter set, :func:`damping_time_of`)
    plant : the parameter set simulated (default ``design.robot``): a robustness sample
        perturbs the plant while the controller keeps the nominal parameters
    engine : ``"rodas3"`` (default): the whole run as one CasADi evaluation, fixed-step
        RODAS3 with ``substeps`` steps per control period
        (:func:`~cdhr_design.simulation.sampled.simulate_sampled`); ``"cvodes"``: CVODES
        restarted at every sample with ``rtol``/``atol`` (the reference, ~10x slower)
    substeps : RODAS3 steps per 5 ms control period (raised, and said in the notes, when
        the run's current exceeds :func:`current_allowance`)
    rtol, atol : CVODES tolerances
    compile_c : JIT-compile the run (rodas3: ~4 s once per process and plant structure,
        then ~10x faster runs -- for sweeps; cvodes: the integrator)
    bushing : simulate the sliding-cable friction of eq. (5.13) on the plant (its
        ``[bushing_friction]``, passive reading, :func:`plant_model`); the controller
        compensates it only with ``design.bushing_feedforward``
    progress : optional callable with the fraction simulated

    Raises
    ------
    ValidationError
        If the trajectory does not fit the robot (joint count, actuator speed) or the
        engine is unknown.  A run that diverges is returned as a failed report whose note
        gives the time and the solver's message.
    """
    from ..simulation.sampled import simulate_sampled
    from ..simulation.simulate import SimulationError

    if engine not in ENGINES:
        raise ValidationError(f"engine: expected one of {ENGINES}, got {engine!r}")
    req = requirements or ValidationRequirements()
    hw = hardware or HardwareModel()
    robot = design.robot
    n = robot.n_joints
    try:
        trajectory.check(robot)
    except ValueError as exc:
        raise ValidationError(str(exc)) from None
    _check_pulley_ranges(design, trajectory)
    plant = robot if plant is None else plant
    if plant.n_joints != n:
        raise ValidationError(f"plant {plant.name} has {plant.n_joints} joints, the design "
                              f"{n}")
    cable_damping_time = damping_time_of(plant, cable_damping_time)
    system, pvals = plant_model(plant, voltage_limit=hw.voltage_limit,
                                cable_damping_time=cable_damping_time,
                                pulleys=design.pulley_tables() or None,
                                symbolic=engine == "rodas3", bushing=bushing)
    x0, tau0 = rest_state(system, plant, trajectory.q_ref(0.0))
    ctrl = _controller(design, hw)
    ctrl.hold(tau0 / ctrl.scale)
    recorded = ["chain.q", "cables.dF", "actuator.current", "actuator.voltage", "chain.ee"]
    refined = ""
    try:
        if engine == "rodas3":
            steps = max(1, int(round(trajectory.duration * design.rate)))
            t_k = np.arange(steps) / design.rate
            noise = ctrl.noise(steps)
            i_lim = current_allowance(plant)
            while True:
                run = simulate_sampled(
                    system, ctrl.function, trajectory.duration, x0=x0,
                    z0=ctrl.initial_state, references=trajectory.samples(t_k),
                    exogenous=noise, measurements=ctrl.measurements,
                    rate=design.rate, substeps=substeps, outputs=recorded,
                    progress=progress, parameters=pvals, compile_c=compile_c)
                peak = np.max(np.abs(run.result.outputs["actuator.current"]), axis=0)
                over = peak > i_lim
                if not over.any() or substeps >= MAX_SUBSTEPS:
                    break
                # the driver's saturation fell inside a fixed step: the linearly implicit
                # step follows the clipped (open) loop to (V_max - e) / R across it
                refined = (f"re-integrated with {4 * substeps} RODAS3 steps per period: "
                           f"with {substeps} the current reached {peak.max():.3g} A against "
                           f"the driver's limit {float(np.max(i_lim)):.3g} A (the driver's "
                           "voltage saturation fell inside a step)")
                substeps *= 4
            res = run.result
            ctrl.record(t_k, run.logs)
        else:
            res = simulate(system, trajectory.duration, x0=x0, controller=ctrl,
                           reference=trajectory.reference, rate=design.rate, rtol=rtol,
                           atol=atol, progress=progress, compile_c=compile_c,
                           outputs=recorded)
    except SimulationError as exc:
        # a diverging loop makes the integrator give up: that is a failed validation
        hist = ctrl.history()
        t_fail = float(hist["t"][-1]) if hist["t"].size else 0.0
        empty = np.zeros((0, n))
        return ValidationReport(
            metrics=(_metric("closed loop bounded (run completed)", 1.0, 0.0, "-"),),
            t=np.zeros(0), q=empty, q_ref=empty, dF=empty, dF_ref=empty, current=empty,
            voltage=empty, phases={}, joint_names=tuple(f"J{j}" for j in joint_numbers(robot)),
            hardware=hw.describe(),
            notes=(f"the simulation stopped at t = {t_fail:.3g} s of {trajectory.duration:.3g}"
                   f" s: {exc}",))
    hist = ctrl.history()
    t = res.t[:-1]
    q = res.outputs["chain.q"][:-1]
    q_ref = trajectory.samples(t)[:, :n]
    dF = res.outputs["cables.dF"][:-1]
    cur = res.outputs["actuator.current"][:-1]
    volt = res.outputs["actuator.voltage"][:-1]
    ee = res.outputs["chain.ee"][:-1]
    phases = trajectory.phases(t)
    names = tuple(f"J{j}" for j in joint_numbers(robot))
    metrics = []
    e_q = np.abs(q_ref - q)
    e_f = np.abs(hist["dF_ref"] - dF)
    for phase, lim_q, lim_f in (("acceleration", req.position_error_acceleration_rad,
                                 req.force_error_acceleration_N),
                                ("constant velocity", req.position_error_constant_rad,
                                 req.force_error_constant_N)):
        m = phases[phase]
        for i, nm in enumerate(names):
            val_q = float(e_q[m, i].max()) if m.any() else 0.0
            val_f = float(e_f[m, i].max()) if m.any() else 0.0
            metrics.append(_metric(f"e_q {nm} ({phase})", val_q, lim_q, "rad"))
            metrics.append(_metric(f"e_dF {nm} ({phase})", val_f, lim_f, "N"))
    rest = phases["rest"]
    tail = rest & (t >= t[rest].max() - trajectory.settle_window) if rest.any() else rest
    i_max = np.asarray(plant.driver.current_max, float) * np.ones(n)
    v_max = np.asarray(plant.driver.voltage_max, float) * np.ones(n)
    for i, nm in enumerate(names):
        final = float(e_q[rest, i][-1]) if rest.any() else float("nan")
        metrics.append(_metric(f"e_q {nm} (final)", final, req.position_error_final_rad,
                              "rad"))
        vib = float(np.ptp(q[tail, i])) if tail.any() else float("nan")
        metrics.append(_metric(f"residual vibration {nm}", vib, req.residual_vibration_rad,
                              "rad"))
        sat = (np.abs(cur[:, i]) >= 0.999 * i_max[i]) | (np.abs(volt[:, i]) >= 0.999 * v_max[i])
        metrics.append(_metric(f"saturation time {nm}", float(sat.mean()),
                              req.saturation_fraction, "-"))
        metrics.append(_metric(f"peak current {nm}", float(np.abs(cur[:, i]).max()),
                              float(i_max[i]), "A"))
        metrics.append(_metric(f"peak voltage {nm}", float(np.abs(volt[:, i]).max()),
                              float(v_max[i]), "V"))
    kp_d, kd_d = np.diag(design.outer.K_P), np.diag(design.outer.K_D)
    notes = (f"outer loop: {design.outer_reading} reading of eq. (3.16), K_P diag "
             f"[{', '.join(f'{v:.4g}' for v in kp_d)}], K_D diag "
             f"[{', '.join(f'{v:.4g}' for v in kd_d)}]",
             f"cable damping tau_d = {cable_damping_time:.3g} s "
             f"({plant.cable_material.damping_note()})",
             f"feed-forward: friction {design.friction_feedforward}, velocity "
             f"{design.velocity_feedforward}, sliding cables eq. (5.13) "
             f"{design.bushing_feedforward}; gravity compensation "
             f"{design.gravity_compensation}; pulleys on {sorted(design.pulleys) or 'none'}",
             "plant: " + ("with the sliding-cable friction of eq. (5.13) (passive reading)"
                          if bushing else "no sliding-cable friction"),
             f"engine: {engine}" + (f" ({substeps} steps per period)" if engine == "rodas3"
                                    else f" (rtol {rtol:g})")) + ((refined,) if refined else ())
    for c in design.inner:
        rho = float(np.max(np.abs(np.linalg.eigvals(c.A)))) if c.A.size else 0.0
        if rho > 1.0 + 1e-9:
            notes += (f"inner controller of joint {c.joint} ({c.source or 'synthesised'}) is "
                      f"itself unstable: a pole at |z| = {rho:.6g} > 1",)
    notes += tuple(f"inner controller of joint {c.joint} ({c.source}) was designed for "
                   f"{c.designed_for}, validated on {design.robot.name}"
                   for c in design.inner if c.designed_for
                   and c.designed_for != design.robot.name)
    return ValidationReport(metrics=tuple(metrics), t=t, q=q, q_ref=q_ref, dF=dF,
                            dF_ref=hist["dF_ref"], current=cur, voltage=volt,
                            phases=phases, joint_names=names, hardware=hw.describe(),
                            notes=notes, wall_time_s=res.wall_time, ee=ee)


def validation_sample(plant: Robot, *, design: CascadeDesign, trajectory: JointTrajectory,
                      hardware: HardwareModel | None = None,
                      compile_c: bool = False, bushing: bool = False) -> ValidationReport:
    """:func:`validate` of ``design`` on a sampled ``plant`` (a top-level function, so that
    ``functools.partial`` of it can be sent to process pools and Dask workers)."""
    return validate(design, trajectory, hardware=hardware, plant=plant, compile_c=compile_c,
                    bushing=bushing)
