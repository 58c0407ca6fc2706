"""A plan executed in closed loop: the cascade of Fig. 3.10 tracking the planned joint path
on the nonlinear robot (the validator's model and hardware), and the end-effector
deviation that results -- the counterpart of the open-loop replays of :mod:`.ocp`.
The replay is a result of the protocol of :mod:`cdhr_design.results` (``status``,
``passed``, ``table()``, ``to_dict()``, ``to_json()``, ``plot()``).

An optimal plan (:mod:`.ocp`) also knows the cable forces that produce its motion on the
elastic model; :func:`plan_feedforward` turns them into the cascade's force feed-forward
(what the outer law eq. (3.16) does not already command on the planned path), so the feedback
only corrects what the plan did not foresee.

The cascade tracks joint angles; what the task needs is the end effector on its path.
The deviation measured here is therefore the whole chain's: joint tracking errors of the
soft outer loop (eq. (3.16)), cable elasticity between motor and joint, friction -- and, on a
long arm, whether the joints' force loops (each designed on its own joint) are stable
together: the replay also linearises the closed loop at poses along the path
(:func:`~cdhr_design.validation.stability.inner_gain_margin`) and reports the range of
inner-gain scales that is stable at all of them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..results import Result, Status
from ..validation.design import CascadeDesign
from ..validation.trajectory import PathTrajectory


@dataclass(frozen=True, eq=False)
class ClosedLoopReplay(Result):
    """A plan followed by the cascade.

    Attributes
    ----------
    t : (M,) times from the start of the path [s] (the hold before it is cut off)
    ee, ee_ref : (M, 3) end effector and its reference [m], world frame
    deviation : (M,) |ee - ee_ref| [m]
    rms_deviation, max_deviation : along the path [m]
    target_deviation : at the end of the path [m]
    final_deviation : after the rest period [m]
    report : the validator's report of the run (joint and force errors, limits)
    source : what was tracked (``"kinematic plan"`` or ``"OCP plan (...)"``)
    time_scale : the uniform slow-down applied to respect the motors' nominal speed [-]
    gain_margin : the linearised closed loop at poses along the path
        (:class:`~cdhr_design.validation.stability.GainMargin`), or None
    feedforward : whether the plan's cable forces were fed forward
        (:func:`plan_feedforward`)

    :attr:`status` is ``PASSED`` when the validator's report passes (every metric within
    its limit), else ``FAILED``.
    """

    t: np.ndarray
    ee: np.ndarray
    ee_ref: np.ndarray
    deviation: np.ndarray
    rms_deviation: float
    max_deviation: float
    target_deviation: float
    final_deviation: float
    report: object = field(repr=False)
    source: str = ""
    time_scale: float = 1.0
    gain_margin: object = field(default=None, repr=False)
    feedforward: bool = False

    @property
    def status(self) -> Status:
        """``PASSED`` when the validator's report of the run passes, else ``FAILED``."""
        return Status.PASSED if self.report.passed else Status.FAILED

    def table(self) -> str:
        """One line of deviations [mm] (and the linearised closed loop along the path)."""
        slow = f", {self.time_scale:.3g} x slower" if self.time_scale != 1.0 else ""
        line = (f"closed loop ({self.source}{slow}): RMS {1e3 * self.rms_deviation:.2f} mm, max "
                f"{1e3 * self.max_deviation:.2f} mm along the path, "
                f"{1e3 * self.target_deviation:.2f} mm at the target, "
                f"{1e3 * self.final_deviation:.2f} mm after the rest")
        if self.gain_margin is not None:
            line += f"\n  linearised along the path: {self.gain_margin.describe()}"
        return line

    def to_dict(self) -> dict:
        """Summary as JSON-ready data (SI units)."""
        margin = None
        if self.gain_margin is not None:
            lo, hi = self.gain_margin.interval
            margin = {"stable_as_designed": self.gain_margin.stable_as_designed,
                      "stable_inner_gain_scales": [lo, hi],
                      "poses": len(self.gain_margin.poses)}
        report = self.report
        validation = report.to_dict() if hasattr(report, "to_dict") else report.to_json()
        return {"source": self.source, "status": self.status.value,
                "time_scale": self.time_scale,
                "force_feedforward": self.feedforward,
                "linearised": margin,
                "rms_deviation_m": self.rms_deviation,
                "max_deviation_m": self.max_deviation,
                "target_deviation_m": self.target_deviation,
                "final_deviation_m": self.final_deviation,
                "validation": validation}

    def plot(self, path=None, **kw):
        """The end-effector deviation against time [mm, s]
        (:func:`cdhr_design.plotting.ocp.plot_closed_loop`)."""
        from ..plotting.ocp import plot_closed_loop

        return plot_closed_loop(self, path=path, **kw)


def joint_path(plan) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, object, float, str]:
    """(t [s], q [rad], qd [rad/s] or None, TrackingReference, time scale, label) of a
    :class:`~.ocp.OcpResult` (its planned joint angles) or a
    :class:`~.ocp.TrackingReference` (the kinematic plan).

    Raises
    ------
    TypeError
        If ``plan`` is neither.
    """
    from .ocp import OcpResult, TrackingReference

    if isinstance(plan, OcpResult):
        names = list(plan.state_names)
        n = plan.reference.n_joints
        idx = [names.index(f"chain.q[{i}]") for i in range(n)]
        scale = plan.reference.duration / plan.final_time
        return (plan.t - plan.t[0], plan.x[:, idx], None, plan.reference, scale,
                f"OCP plan, {plan.method}")
    if isinstance(plan, TrackingReference):
        return plan.t - plan.t[0], plan.q, plan.qd, plan, 1.0, "kinematic plan"
    raise TypeError(f"closed_loop_replay: expected an OcpResult or a TrackingReference, got "
                    f"{type(plan).__name__}")


def plan_feedforward(plan, design: CascadeDesign) -> np.ndarray:
    """The cable force feed-forward [N] that makes the cascade command the planned cable
    forces on the planned path, at the plan's grid points ((N+1, n)).

    The plan (an OCP on the elastic model) gives the force difference dF_plan of every
    cable pair along its path, which holds the links on it:
    M(q) qdd + c(q, qd) + g(q) = J_l^T dF_plan + tau_pulley (eq. (2.40)).  The outer law
    of eq. (3.16) already commands dF_law(q, qd, q_d) -- the gravity term and the damping -- so the
    feed-forward is what is left with no tracking error:

        dF_ff = dF_plan - dF_law(q_plan, qd_plan, q_d = q_plan)

    (mostly J_l^-T M qdd and the damping K_D J_l^T qd the law subtracts).  A path at rest
    has dF_ff = 0 up to the plan model's equilibrium error.

    Parameters
    ----------
    plan : :class:`~.ocp.OcpResult` on an elastic cable model (``cables.dF`` output)
    design : the cascade that follows it (its outer law, gains and pulley tables)

    Returns
    -------
    (N+1, n) array [N]

    Raises
    ------
    InputError
        If the plan's model has no cable forces (a rigid-cable plan) or another joint count.
    """
    import casadi as ca

    from ..validation.cascade import CascadeController
    from ..validation.hardware import HardwareModel

    model = plan.model
    n = design.robot.n_joints
    if model is None or "cables.dF" not in model.output_names:
        raise InputError("plan_feedforward: the plan's model has no cable forces (plan on "
                         "an elastic cable model)")
    if plan.reference.n_joints != n:
        raise InputError(f"plan_feedforward: the plan has {plan.reference.n_joints} joints, "
                         f"the design's robot {n}")
    options = (model.robot_model.options if model.robot_model else None)
    if design.pulley_tables() and not getattr(options, "pulleys", None):
        raise InputError("plan_feedforward: the design has gravity-compensating pulleys and "
                         "the plan's model none (its cable forces would carry the pulleys' "
                         "torque): plan on the robot with its pulleys")
    out = model.output_function(["chain.q", "chain.qdot", "cables.dF"])
    ctrl = CascadeController(design, HardwareModel(current_limit=False))
    q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
    law = ca.Function("law", [q, qd], [ctrl.force_reference_expr(q, qd, q)])
    k = plan.t.size
    y = np.asarray(out.map(k)(plan.x.T, plan.u.T))            # (3n, K): q, qd, dF
    commanded = np.asarray(law.map(k)(y[:n], y[n:2 * n]))
    return (y[2 * n:] - commanded).T


def closed_loop_replay(plan, design: CascadeDesign, *, hardware=None, requirements=None,
                       hold: float = 1.0, rest: float = 3.0, compile_c: bool = False,
                       slow_down: bool = True, stability_poses: int = 11,
                       feedforward: bool = True) -> ClosedLoopReplay:
    """Run ``design`` tracking the joint path of ``plan`` on the validator's model.

    Parameters
    ----------
    plan : :class:`~.ocp.OcpResult` or :class:`~.ocp.TrackingReference`
    design : the cascade for the plan's robot
        (:func:`~cdhr_design.validation.design.synthesised_design`)
    hardware, requirements : as :func:`~cdhr_design.validation.validator.validate`
    hold, rest : time at the start pose before the path and at its end after it [s]
    compile_c : JIT-compile the run (pays off for long paths and many joints)
    slow_down : if the path needs a motor beyond its nominal speed (an OCP bounds the
        voltage, not the speed), follow it uniformly slower by the factor needed
        (:attr:`ClosedLoopReplay.time_scale`); False: refuse it
    stability_poses : poses along the path (evenly in time) at which the closed loop is
        linearised (:func:`~cdhr_design.validation.stability.inner_gain_margin`);
        0: none
    feedforward : an OCP plan's cable forces as the cascade's force feed-forward
        (:func:`plan_feedforward`); not for a kinematic plan (it has none) nor for a path
        slowed down (the planned forces belong to the planned timing)

    Returns
    -------
    ClosedLoopReplay

    Raises
    ------
    InputError
        If the plan is for another robot (joint count) or the path is too fast for the
        actuators (:class:`~cdhr_design.validation.validator.ValidationError`).
    """
    from ..validation.validator import validate
    from .ocp import TrackingReference

    t, q, qd, ref, scale, label = joint_path(plan)
    if q.shape[1] != design.robot.n_joints:
        raise InputError(f"closed_loop_replay: the plan has {q.shape[1]} joints, the design's "
                         f"robot {design.robot.name} {design.robot.n_joints}")
    ff = None
    if feedforward and not isinstance(plan, TrackingReference):
        ff = plan_feedforward(plan, design)
    path = PathTrajectory(t, q, qd, hold=hold, rest=rest, settle_window=min(1.0, rest / 2),
                          dF_ff=ff)
    factor = 1.0
    if slow_down:
        ratio = path.speed_ratio(design.robot)
        if ratio > 1.0:
            factor = 1.01 * ratio
            path = path.time_scaled(factor)
            scale /= factor
    fed = path.dF_ff is not None
    if fed:
        label += ", planned cable forces fed forward"
    report = validate(design, path, requirements, hardware=hardware, compile_c=compile_c)
    margin = None
    if stability_poses > 0:
        from ..validation.stability import inner_gain_margin

        at = np.linspace(0.0, path.move_time, int(stability_poses)) + hold
        margin = inner_gain_margin(design, path.samples(at)[:, :design.robot.n_joints],
                                   times=at - hold)
    if report.ee.shape[0] == 0:
        nan = float("nan")
        return ClosedLoopReplay(np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0),
                                nan, nan, nan, nan, report, label, factor, margin, fed)
    base = np.asarray(ref.base, float)
    ee = report.ee @ base[:3, :3].T + base[:3, 3]
    tau = report.t - hold
    keep = tau >= 0
    tau, ee = tau[keep], ee[keep]
    ee_ref = ref.ee_at(np.clip(tau, 0.0, path.move_time) * scale)[0]
    dev = np.linalg.norm(ee - ee_ref, axis=1)
    on_path = tau <= path.move_time
    k_end = int(np.argmin(np.abs(tau - path.move_time)))
    return ClosedLoopReplay(
        t=tau, ee=ee, ee_ref=ee_ref, deviation=dev,
        rms_deviation=float(np.sqrt(np.mean(dev[on_path] ** 2))),
        max_deviation=float(dev[on_path].max()), target_deviation=float(dev[k_end]),
        final_deviation=float(dev[-1]), report=report, source=label, time_scale=factor,
        gain_margin=margin, feedforward=fed)
