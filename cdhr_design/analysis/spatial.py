"""The spatial five-joint robot of chapter 5 (Fig. 5.1, gear joints eq. (5.5), coupled
routing eqs. (5.7), (5.8), harmonic-drive friction eq. (5.1)) through the chapter 3 and 4
tools: rest pose and elastic modes, the inner force loops per joint, the cascade on a
spatial move through the validator with the closed loop linearised, and the gravity
torque a fixed pulley can and cannot compensate (:mod:`.spatial_gravity`).

The steps:

1. **Rest pose.**  The pose where gravity needs no joint torque (minimum of the chain's
   potential from the hanging guess), the full elastic model's state refined by Newton's
   method on f(x) = 0 with the actuators at rest, and the modes of the linearised model
   there (:func:`~cdhr_design.simulation.modes.modal_analysis`).
2. **Inner loops.**  :func:`~cdhr_design.synthesis.inner.design_inner_loop` per joint
   (derived weights, eq. (3.5)), verified against Table 3.1 on each joint's real plant.
3. **Cascade.**  The per-joint cascade (:func:`~cdhr_design.validation.design.
   synthesised_design`: these inner loops, the B.13 outer gains of eq. (3.16)) on a move
   of every joint together from the rest pose (the routing of eq. (5.7) couples every
   joint's cables to the joints below it) through
   :func:`~cdhr_design.validation.validator.validate`, and its sampled closed loop
   linearised at the rest pose (:func:`~cdhr_design.validation.stability.
   closed_loop_modes`).  Then the whole-arm design (:func:`~cdhr_design.validation.arm.
   arm_design`: inner loops tuned on the coupled arm, outer stiffness from the
   validator's requirements) the same way.  With ``diagnose_friction`` the arm design is
   also validated on the plant with the harmonic-drive friction of eq. (5.1) scaled to
   1e-6 and the cascade's friction feed-forward (eq. (5.1) at the reference speed) off:
   the share of the tracking error the drive friction still causes with the feed-forward.
4. **Sliding-cable friction.**  When the set has ``[bushing_friction]`` (ASSUMED for
   ``spatial5_concept``), the arm design (or the per-joint one) on the plant with the
   friction of eq. (5.13), without and with its feed-forward
   (:func:`~.spatial_feedforward.bushing_feedforward_study`; the full settings add two
   plants drawn in Table 5.3's intervals and the friction scaled by 0.7 and 1.3).
5. **Gravity.**  :func:`~.spatial_gravity.gravity_dependence` over the joint limits and,
   for each joint whose own angle explains at least half its gravity torque's variance,
   a pulley pair (:func:`~.spatial_gravity.pulley_compensation`) designed at a
   representative pose: the sampled configuration whose sweep of g_J over q_J is closest
   to the best one-joint fit.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..errors import InputError
from ..models import robots
from ..params import Robot, load_robot
from ..results import Check, Result, Status, check_rows
from ..simulation.modes import ModalAnalysis, modal_analysis
from .spatial_gravity import (
    GravityDependence,
    PulleyCompensation,
    gravity_dependence,
    pulley_compensation,
)

__all__ = ["EQUILIBRIUM_TOL", "CascadeRun", "RestPose", "SpatialStudy", "cascade_run",
           "representative_pose", "rest_pose", "spatial_move", "spatial_study"]

#: max |f(x_rest, 0)| the rest pose must reach (state units per second) [-]
EQUILIBRIUM_TOL = 1e-8
#: harmonic-drive friction scale of the diagnostic plant (eq. (5.1) switched off) [-]
FRICTION_OFF = 1e-6


@dataclass(frozen=True, eq=False)
class RestPose:
    """The gravity equilibrium of the full elastic model.

    Attributes
    ----------
    q : (n,) joint angles [rad]
    x : the full model's state (its ``state_names`` order, SI units)
    residual : max |f(x, 0)| [state units / s]
    modes : the modes of the model linearised at ``x``
    state_names : names of ``x``'s entries
    """

    q: np.ndarray
    x: np.ndarray
    residual: float
    modes: ModalAnalysis
    state_names: tuple[str, ...]


def rest_pose(robot: Robot | str = "spatial5_concept", q_guess=None) -> RestPose:
    """The rest pose under gravity and the elastic modes there (module docstring, 1).

    Parameters
    ----------
    robot : parameter set or built-in name
    q_guess : (n,) start of the search [rad]; default the hanging guess (first joint
        -pi/2 when the first twist is pi/2, the others 0)

    Returns
    -------
    RestPose

    Raises
    ------
    EquilibriumError
        When Newton's method does not reach f(x) = 0 (from
        :meth:`~cdhr_design.models.system.System.equilibrium`).
    """
    from scipy.optimize import minimize

    robot = load_robot(robot) if isinstance(robot, str) else robot
    n = robot.n_joints
    if q_guess is None:
        q_guess = np.zeros(n)
        if abs(abs(robot.kinematics.alpha[0]) - np.pi / 2) < 1e-9:
            q_guess[0] = -np.pi / 2
    system = robots.build(robot)
    chain = system.robot_model.chain
    res = minimize(lambda q: float(chain.potential_fn(q)), np.asarray(q_guess, float),
                   jac=chain.gravity_torque, method="BFGS", options={"gtol": 1e-10})
    q = np.arctan2(np.sin(res.x), np.cos(res.x))
    x0 = robots.state_at(system, q=q)
    free = [s for s in system.state_names if s.startswith(("chain.", "cables."))]
    x = system.equilibrium(x0, None, free=free)
    q = x[system.component_states["chain"]][:n]
    residual = float(np.max(np.abs(system.rhs(x))))
    return RestPose(q=np.asarray(q, float), x=x, residual=residual,
                    modes=modal_analysis(system, x),
                    state_names=tuple(system.state_names))


def spatial_move(q0, step: float = 0.02, vmax: float = 0.01, amax: float = 0.01, *,
                 hold: float = 0.5, rest: float = 1.5, settle_window: float = 0.5):
    """Every joint from ``q0`` [rad] by ``step`` [rad] together (peak speed ``vmax``
    [rad/s], acceleration ``amax`` [rad/s^2]; ``hold``, ``rest``, ``settle_window`` [s] as
    :class:`~cdhr_design.validation.trajectory.JointTrajectory`)."""
    from ..validation.trajectory import JointTrajectory

    q0 = np.asarray(q0, float)
    return JointTrajectory(q0, q0 + step, vmax, amax, hold=hold, rest=rest,
                           settle_window=settle_window)


@dataclass(frozen=True, eq=False)
class CascadeRun:
    """One cascade design on the spatial move and linearised at the rest pose.

    Attributes
    ----------
    label : which design (and plant)
    design : the :class:`~cdhr_design.validation.design.CascadeDesign`
    report : the validator's :class:`~cdhr_design.validation.validator.ValidationReport`
    modes : the sampled closed loop at the rest pose
        (:class:`~cdhr_design.validation.stability.ClosedLoopModes`), or None (not
        linearised: a diagnostic run on a modified plant)
    plant : name of the simulated plant (a note when it is not the design's robot)
    """

    label: str
    design: Any
    report: Any
    modes: Any = None
    plant: str = ""

    def checks(self) -> tuple[Check, ...]:
        """Closed loop stable (spectral radius < 1) and the validator's metrics met
        (number of failing metrics 0)."""
        out = []
        if self.modes is not None:
            out.append(Check(f"{self.label}: spectral radius", 1.0,
                             self.modes.spectral_radius, "-", "<="))
        out.append(Check(f"{self.label}: failing metrics", 0.0,
                         float(len(self.report.failing)), "-"))
        return tuple(out)


def cascade_run(label: str, design, trajectory, q_rest, *, linearise: bool = True,
                plant: Robot | None = None, substeps: int = 3) -> CascadeRun:
    """Validate ``design`` on ``trajectory`` (on ``plant``, default the design's robot)
    and, with ``linearise``, linearise its closed loop at ``q_rest`` [rad] with
    ``substeps`` RODAS3 steps per sample."""
    from ..validation.stability import closed_loop_modes
    from ..validation.validator import validate

    rep = validate(design, trajectory, plant=plant)
    modes = closed_loop_modes(design, q_rest, substeps=substeps) if linearise else None
    return CascadeRun(label=label, design=design, report=rep, modes=modes,
                      plant=(plant or design.robot).name)


@dataclass(frozen=True, eq=False)
class SpatialStudy(Result):
    """The spatial robot through the chapter 3 and 4 tools (module docstring).

    Attributes
    ----------
    robot : the parameter set
    rest : rest pose and elastic modes
    inner : per joint the :class:`~cdhr_design.synthesis.inner.InnerLoopDesign`
    trajectory : the spatial move validated
    runs : the cascade runs (per-joint design, arm design, diagnostics)
    arm : the :class:`~cdhr_design.validation.arm.ArmDesignResult` (None: not run)
    gravity : the gravity-torque dependence
    pulleys : the pulley pairs on the joints their own angle dominates
    fast : the quick settings were used
    bushing : the sliding-cable feed-forward study
        (:class:`~.spatial_feedforward.BushingFeedforwardStudy`), None when not run
    """

    robot: Robot
    rest: RestPose
    inner: tuple
    trajectory: Any
    runs: tuple[CascadeRun, ...]
    arm: Any
    gravity: GravityDependence | None
    pulleys: tuple[PulleyCompensation, ...]
    fast: bool = True
    bushing: Any = None

    @property
    def checks(self) -> tuple[Check, ...]:
        """Rest residual, Table 3.1 per joint (1 = met), and per design run (not the
        diagnostic ones) the closed loop's spectral radius and the validator's failing
        metrics."""
        out = [Check("rest pose |f(x, 0)|", EQUILIBRIUM_TOL, self.rest.residual, "1/s")]
        out += [Check(f"J{d.joint} Table 3.1 met", 1.0, float(d.passed), "-", ">=")
                for d in self.inner]
        for r in self.runs:
            if r.modes is not None:
                out += list(r.checks())
        return tuple(out)

    @property
    def status(self) -> Status:
        """``PASSED`` when every check is met, else ``FAILED``."""
        return Status.PASSED if all(c.passed for c in self.checks) else Status.FAILED

    def run(self, label: str) -> CascadeRun:
        """A cascade run by label (``KeyError`` if none)."""
        for r in self.runs:
            if r.label == label:
                return r
        raise KeyError(label)

    def table(self) -> str:
        """Rest pose, oscillatory modes, Table 3.1 per joint, per run the validator's
        verdict and the least stable closed-loop mode, the gravity table and the pulleys."""
        rows = [f"{self.robot.name}: rest pose q = [{', '.join(f'{v:.4f}' for v in self.rest.q)}]"
                f" rad, |f(x, 0)| = {self.rest.residual:.2e}",
                self.rest.modes.table(only_oscillatory=True), "",
                "inner loops (derived weights, reduced controller on the real plant):"]
        for d in self.inner:
            bad = [c.name for c in d.verification_reduced.checks if not c.passed]
            rows.append(f"  J{d.joint}: gamma {d.synthesis.gamma_achieved:.4g}, "
                        f"{'meets Table 3.1' if d.passed else 'NOT MET: ' + ', '.join(bad)}")
        for r in self.runs:
            rows.append(f"\n{r.label} (plant {r.plant}):")
            rows.append(f"  validator: {'PASSED' if r.report.passed else 'FAILED'} "
                        f"({len(r.report.failing)} of {len(r.report.metrics)} metrics over "
                        "their limits)")
            if r.modes is not None:
                rows.append("  " + r.modes.table().replace("\n", "\n  "))
        if self.bushing is not None:
            rows += ["", self.bushing.table()]
        if self.gravity is not None:
            rows += ["", self.gravity.table()]
        rows += [p.table() for p in self.pulleys]
        rows += ["", *check_rows(self.checks, 44)]
        return "\n".join(rows)

    def to_dict(self) -> dict[str, Any]:
        """Rest pose [rad] and residual, oscillatory modes [Hz, -], per joint the inner
        loop's verdict, per run the validator's and the closed loop's, the gravity
        dependence and the pulleys (their ``to_dict``), the checks."""
        return {"robot": self.robot.name, "status": self.status.value, "fast": self.fast,
                "rest_q_rad": self.rest.q.tolist(), "rest_residual": self.rest.residual,
                "modes": [{"frequency_Hz": m.frequency_hz, "damping": m.damping,
                           "states": list(m.dominant_states)}
                          for m in self.rest.modes.oscillatory_modes],
                "inner": [{"joint": d.joint, "passed": d.passed,
                           "gamma": d.synthesis.gamma_achieved,
                           "checks": {c.name: c.to_dict()
                                      for c in d.verification_reduced.checks}}
                          for d in self.inner],
                "runs": [{"label": r.label, "plant": r.plant, "validator": r.report.to_dict(),
                          "closed_loop": None if r.modes is None else r.modes.to_dict()}
                         for r in self.runs],
                "arm": None if self.arm is None else {"passed": self.arm.passed,
                                                      "failing": list(self.arm.failing)},
                "bushing_feedforward": None if self.bushing is None else
                self.bushing.to_dict(),
                "gravity": None if self.gravity is None else self.gravity.to_dict(),
                "pulleys": [p.to_dict() for p in self.pulleys],
                "checks": {c.name: c.to_dict() for c in self.checks}}

    def plot(self, path=None, **kw):
        """Joint tracking errors of the runs (:func:`~cdhr_design.plotting.spatial.
        plot_spatial_runs`)."""
        from ..plotting.spatial import plot_spatial_runs

        return plot_spatial_runs(self, path, **kw)


def representative_pose(robot: Robot, dependence: GravityDependence, joint: int,
                        candidates: int = 64, points: int = 41) -> np.ndarray:
    """Of the first ``candidates`` sampled configurations, the one whose sweep of g_J over
    q_J (the other joints held, ``points`` angles over the limits) is closest in RMS to
    the best one-joint fit (:meth:`~.spatial_gravity.GravityDependence.fit`) [rad]."""
    from ..pulley import gravity_torque_samples

    i = int(joint) - 1
    th = np.linspace(dependence.q_min[i], dependence.q_max[i], points)
    target = dependence.fit(i, th)
    best, err = None, np.inf
    for pose in dependence.q[:candidates]:
        e = float(np.sqrt(np.mean((gravity_torque_samples(robot, joint, pose, th)
                                   - target) ** 2)))
        if e < err:
            best, err = pose.copy(), e
    return best


def spatial_study(robot: Robot | str = "spatial5_concept", *, fast: bool = True,
                  arm: bool = True, diagnose_friction: bool = True, bushing: bool = True,
                  gravity_samples: int | None = None, q_limits=None, seed: int = 0,
                  progress=None) -> SpatialStudy:
    """The spatial robot through the tools (module docstring).

    Parameters
    ----------
    robot : parameter set or built-in name (a spatial one: ``spatial5_concept``)
    fast : quick settings: the certified Riccati H-infinity path, a 0.01 rad move (1.5 s),
        one RODAS3 step per sample in the linearisation, the arm design on 2 poses (the
        move's ends) with 4 iterations and no check poses, 600 gravity samples, the
        pulley's convex design only; otherwise: ``hinf_syn``'s "auto" path verified over
        the Table A.2 box, a 0.05 rad move, 3 substeps, the arm design on 5 poses and 2
        grid poses with 8 check poses, 4000 samples and the refined pulley
    arm : run the whole-arm design (:func:`~cdhr_design.validation.arm.arm_design`,
        starting from the inner loops of step 2 and the outer gains of its rule)
    diagnose_friction : validate the arm design also on the plant without harmonic-drive
        friction (eq. (5.1) scaled by 1e-6)
    bushing : run the sliding-cable feed-forward study (step 4) when the set has
        ``[bushing_friction]``
    gravity_samples : number of configurations sampled (default by ``fast``); 0: skip the
        gravity and pulley part
    q_limits : (q_min, q_max) [rad] for the gravity sample and the arm design's grid;
        default -+ :data:`~.spatial_gravity.LIMIT_RAD` (ASSUMED)
    seed : random seed of the gravity sample
    progress : optional ``progress(message)`` callable

    Returns
    -------
    SpatialStudy

    Raises
    ------
    InputError
        A robot with fewer than two joints.
    """
    from ..synthesis.inner import design_inner_loop
    from ..validation.design import synthesised_design

    say = progress or (lambda msg: None)
    robot = load_robot(robot) if isinstance(robot, str) else robot
    n = robot.n_joints
    if n < 2:
        raise InputError(f"spatial_study: {robot.name} has {n} joint; expected a chain")
    say("rest pose and modes ...")
    rest = rest_pose(robot)
    say("inner loops per joint ...")
    from ..validation.design import joint_numbers

    inner = tuple(design_inner_loop(robot, j, robust=not fast,
                                    method="riccati" if fast else "auto")
                  for j in joint_numbers(robot))
    traj = (spatial_move(rest.q, 0.01, 0.01, 0.02, hold=0.3, rest=1.0, settle_window=0.5)
            if fast else spatial_move(rest.q, 0.05, 0.01, 0.005, hold=0.5, rest=3.0,
                                      settle_window=1.0))
    sub = 1 if fast else 3
    say("per-joint cascade on the move ...")
    per_joint = synthesised_design(robot, designs={d.joint: d for d in inner})
    runs = [cascade_run("per-joint cascade (B.13)", per_joint, traj, rest.q, substeps=sub)]
    arm_res = None
    if arm:
        from ..validation.arm import arm_design, design_poses

        lo, hi = traj.q_range
        along = traj.samples(traj.hold + np.linspace(0.0, traj.move_time, 2 if fast else 5))
        poses = design_poses(along[:, :n], lo - 0.3, hi + 0.3, 0 if fast else 2)
        say("whole-arm design ...")
        arm_res = arm_design(robot, poses, max_iter=4 if fast else 40,
                             q_limits=None if fast else (lo - 0.3, hi + 0.3), n_check=8,
                             refine_rounds=1, progress=say,
                             designs={d.joint: d for d in inner})
        runs.append(cascade_run("arm design", arm_res.design, traj, rest.q, substeps=sub))
        if diagnose_friction:
            hf = robot.harmonic_friction
            if hf is not None:
                plant = replace(robot, name=f"{robot.name} without eq. (5.1) friction",
                                harmonic_friction=replace(hf, alpha=hf.alpha * FRICTION_OFF))
                runs.append(cascade_run("arm design, no drive friction",
                                        arm_res.design.with_(friction_feedforward=False),
                                        traj, rest.q, linearise=False, plant=plant))
    ff_study = None
    if bushing and robot.bushing_friction is not None:
        from .spatial_feedforward import bushing_feedforward_study

        ff_study = bushing_feedforward_study(
            arm_res.design if arm_res is not None else per_joint, traj,
            samples=0 if fast else 2, scales=() if fast else (0.7, 1.3), progress=say)
    samples = (600 if fast else 4000) if gravity_samples is None else int(gravity_samples)
    gravity, pulleys = None, []
    if samples > 0:
        say("gravity torque over the workspace ...")
        lo, hi = (None, None) if q_limits is None else q_limits
        gravity = gravity_dependence(robot, q_min=lo, q_max=hi, samples=samples, seed=seed)
        for i in gravity.dominant:
            say(f"pulley for J{i + 1} ...")
            pose = representative_pose(robot, gravity, i + 1, candidates=32 if fast else 128)
            pulleys.append(pulley_compensation(
                robot, gravity, i + 1, pose, n_grid=61 if fast else 151,
                methods=("convex",) if fast else ("convex", "refined")))
    return SpatialStudy(robot=robot, rest=rest, inner=inner, trajectory=traj,
                        runs=tuple(runs), arm=arm_res, gravity=gravity,
                        pulleys=tuple(pulleys), fast=fast, bushing=ff_study)
