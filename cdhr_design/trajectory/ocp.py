"""Optimal control of the elastic robot: a voltage plan that makes the end effector follow
the path (section 1.2.2, Figs. 1.2, 1.3).

A kinematic plan made on the rigid model and executed on the elastic robot deviates: the
cables stretch as the gravity load along the path changes (Fig. 1.3). Here the plan is
computed on the assembled model 2.40 itself: a direct optimal-control problem (OCP) over
the actuator voltages, solved with CasADi ``Opti`` and IPOPT.

Problem (one interval of the grid ``0 = t_0 < ... < t_N = T`` per input sample; the
voltages held constant on each interval by default, or linear between grid points):

    minimise   w_p (1/T) int |ee - ee_ref|^2 dt / tol_p^2           path deviation
             + |ee(T) - ee_ref(T)|^2 / tol_p^2                       target
             + (|qd(T) - qd_ref(T)|^2 + |s(T)|^2) / tol_w^2           residual vibration
             + w_q (1/T) int |q - q_plan|^2 dt / tol_q^2              redundancy
             + w_u (1/T) int |V / V_max|^2 dt                        effort
             [+ w_T T / T_ref                                         free final time]
    subject to x' = f(x, V) (the System), x(0) = x_0,
               |V| <= V_max, |i| <= i_max, q_min <= q <= q_max, F_1, F_2 >= 0,
               distance(link segment, repulsive sphere) >= radius + safety (all links),
               distance(frame origin, plane) >= safety (all frames),
               [|ee(T) - ee_ref(T)| <= target_tolerance].

``s = J_l^{-1} (v_a - v_j)`` is the cable stretch rate in joint-rate units, so the
vibration term asks the joints to arrive at the reference rate with the cables no longer
stretching. The weights follow Bryson's rule: each term is divided by the square of its
acceptable value (``OcpWeights``). The objective is a sum of squared residuals, so
IPOPT gets the Gauss-Newton Hessian 2 J_r^T J_r by default (``hessian=``).

Transcriptions (``method``): ``"collocation"`` (direct collocation, Radau IIA or Legendre,
degree 3 by default, states at the collocation points are decision variables) and
``"multiple-shooting"`` (the node states only; per interval ``integrator="radau"`` solves
the same implicit collocation step by Newton's method inside a CasADi rootfinder, its
derivatives by the implicit-function theorem; ``"rk4"`` takes explicit RK4 sub-steps).

Multiple shooting evaluates the intervals once per point (:mod:`.shooting`: a kept-point
Callback, the path residuals lifted to variables so that the objective does not call the
intervals); both transcriptions evaluate the intervals on all cores (``threads``).
Measured on the six-joint manhole task (146 s, N = 100, 2 cores, 2026-12-17,
``benchmarks/bench_ocp.py``): collocation 9 iterations, 5.0 s solve + 2.5 s build;
multiple shooting 7 iterations, 4.7 s + 2.4 s (23-25 s on the same machine before the
kept point and the threads); the optima agree to 4e-9 in the objective. CasADi's own
``collocation`` integrator in its place took 69 s (Gauss-Newton) and 235 s (exact
Hessian).

The model of the OCP (:func:`ocp_model`): the four-element cables of 2.25, the DC motor
with its inductance neglected (``dc_motor_reduced``: the electrical time constant
L_m / R_m is 0.3 ms, below any grid the OCP can afford and far below the 5 ms sample of
the controller), and the screw-nut friction 2.22 with ``tanh`` in place of ``sign``
(the Karnopp law of the simulator is not differentiable). The friction is kept: it is the
largest torque the motor sees on this robot (for the prototype's preloads about eight
times the lead torque of the cable load), so a plan without it would be wrong by much more
than the elasticity it is meant to correct. Stiff as the motor and friction make the model
(eigenvalues to -4e3 1/s with the default friction band, -4e5 1/s with the simulator's;
undamped cable-link modes up to 211 rad/s), both transcriptions use L-stable implicit
integration by default. The plan is then judged on the full model
(:func:`execution_model`: full DC motor, four-element cables, Karnopp friction) by
:meth:`OcpResult.resimulate`.

:func:`elasticity_comparison` is Fig. 1.3 as a computation: the inputs a rigid-model
planner would send (inverse dynamics of the kinematic plan with inextensible cables) and
the OCP plan, both executed open loop on the full elastic model from the same state.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import casadi as ca
import numpy as np

from ..cores import available_cores
from ..errors import SolverError
from ..fileio import atomic_write_text
from ..models import robots
from ..models.routing import jacobian_for
from ..models.system import System
from .shooting import shooting_intervals

__all__ = [
    "HESSIANS",
    "HOLDS",
    "METHODS",
    "MS_INTEGRATORS",
    "SCHEMES",
    "ElasticityComparison",
    "OcpError",
    "OcpResult",
    "OcpWeights",
    "Resimulation",
    "TrackingReference",
    "drive_time_scale",
    "elasticity_comparison",
    "execution_model",
    "feedforward",
    "map_state",
    "ocp_model",
    "plan_optimal",
    "segment_distance",
    "tracking_reference",
]

#: transcriptions of the OCP
METHODS: tuple[str, ...] = ("collocation", "multiple-shooting")
#: collocation points (both transcriptions' implicit schemes)
SCHEMES: tuple[str, ...] = ("radau", "legendre")
#: integrators of the multiple-shooting transcription
MS_INTEGRATORS: tuple[str, ...] = ("radau", "rk4")
#: MUMPS fill-reducing ordering IPOPT uses (0: AMD; measured on the manhole task, N = 100:
#: collocation 6.7 s against 8.6 s with MUMPS's automatic choice)
MUMPS_ORDERING = 0


class OcpError(SolverError):
    """The OCP could not be solved: IPOPT's status and the constraints most violated at
    its last iterate (or at the fixed initial state), each named and in its own units.

    Attributes
    ----------
    status : str
        IPOPT's return status (``"Infeasible_Problem_Detected"`` ...) or
        ``"initial_state_infeasible"`` when the fixed initial state already violates a
        constraint (the solver is then not run).
    violations : list of str
        The most violated constraints, worst first.
    """

    def __init__(self, message: str, status: str = "", violations: Sequence[str] = ()):
        super().__init__(message, status=status,
                         requirement=violations[0] if violations else None)
        self.violations = list(violations)


# --------------------------------------------------------------------------- settings


@dataclass(frozen=True)
class OcpWeights:
    """Weights of the OCP objective by Bryson's rule (each term over its acceptable value).

    Attributes
    ----------
    path_tolerance : float
        End-effector deviation [m] that costs 1 as a root-mean-square over the horizon,
        and as the error at the target.
    rate_tolerance : float
        Residual joint-rate error and cable stretch rate at the end [rad/s] that cost 1.
    joint_tolerance : float
        RMS distance of the joints from the kinematic plan [rad] that costs 1. The
        robot is redundant (six joints for a planar path): without this term the
        optimum is not unique, and the plan's resolution of the redundancy (obstacle
        and limit avoidance) is what the joints should keep. 0.01 rad moves the end
        effector of the 3 m prototype by up to 30 mm, so the path term dominates.
    path : float
        Weight of the mean squared path deviation [-] (the target error has weight 1).
    joint : float
        Weight of the mean squared joint distance from the plan [-].
    effort : float
        Weight of the mean squared voltage over V_max [-]: small, it only regularises.
    time : float
        Weight of the final time over the reference duration [-] (``free_time`` only):
        1 means that finishing the whole reference duration earlier is worth an RMS path
        deviation of ``path_tolerance``.
    """

    path_tolerance: float = 1e-3
    rate_tolerance: float = 1e-3
    joint_tolerance: float = 1e-2
    path: float = 1.0
    joint: float = 1.0
    effort: float = 1e-3
    time: float = 1.0


# --------------------------------------------------------------------------- models


def ocp_model(robot, cable: str = "four_element", *, friction_band: float = 10.0) -> System:
    """The model the OCP plans on.

    Parameters
    ----------
    robot : Robot or str
        Parameter set or its name.
    cable : str
        ``"four_element"`` (default, 2.25), ``"spring"`` (K_1 only) or ``"rigid"``.
    friction_band : float
        Width of the ``tanh`` that replaces ``sign`` in the screw-nut friction 2.22
        [rad/s at the motor]. The default 10 rad/s is 1.2 % of the prototype's 48 V
        no-load speed (857 rad/s), 1e-3 rad/s at the joints: the friction is within 1 %
        of 2.22 above 26.5 rad/s. Measured on the manhole task (N = 100): 1 rad/s gives
        the same optimum (objective 0.4 % lower) in 53 instead of 19 exact-Hessian
        iterations, and the Gauss-Newton iteration does not converge with it.

    Returns
    -------
    System
        Elastic cables: reduced DC motor (input voltage [V], inductance neglected) and
        smooth friction. ``cable="rigid"``: the full DC motor (the only motor a rigid cable
        admits) without friction (2.22 with inextensible cables is an algebraic loop).

    Examples
    --------
    >>> ocp_model("two_link_rig").state_names[:2]
    ('actuator.p_m[0]', 'actuator.p_m[1]')
    """
    if cable == "rigid":
        return robots.build(robot, cable="rigid", actuator="dc_motor", friction=False)
    if cable not in ("four_element", "spring"):
        raise ValueError(f"OCP cable model must be 'four_element', 'spring' or 'rigid', got "
                         f"{cable!r}")
    return robots.build(robot, cable=cable, actuator="dc_motor_reduced", friction=True,
                        friction_law="tanh", friction_band=friction_band)


def execution_model(robot) -> System:
    """The full model a plan is judged on: 2.40 with four-element cables, the full DC motor
    and the actuator friction in the form the simulator integrates (Karnopp's stick-slip
    form of 2.22 for a screw-nut, band 1e-2 rad/s; the exact law otherwise).

    Parameters
    ----------
    robot : Robot or str
        Parameter set or its name.

    Returns
    -------
    System
    """
    robot = robots.load_robot(robot) if isinstance(robot, str) else robot
    law = "karnopp" if robot.actuator_friction == "screw_nut" else "exact"
    return robots.build(robot, friction_law=law)


def _limits(robot, voltage_max=None, current_max=None) -> tuple[np.ndarray, np.ndarray]:
    """Voltage [V] and current [A] limits per joint (driver data of the parameter set)."""
    n = robot.n_joints
    vmax = np.broadcast_to(np.asarray(robot.driver.voltage_max if voltage_max is None
                                      else voltage_max, float), (n,)).copy()
    imax = np.broadcast_to(np.asarray(robot.driver.current_max if current_max is None
                                      else current_max, float), (n,)).copy()
    return vmax, imax


# --------------------------------------------------------------------------- reference


@dataclass(frozen=True, eq=False)
class TrackingReference:
    """What the OCP tracks: a joint trajectory (the warm start) and the end-effector path,
    with the constraints of the task.

    Attributes
    ----------
    name : str
        Label (scenario name).
    robot : str
        Robot parameter set name.
    t : numpy.ndarray
        (K,) sample times from 0 [s].
    q, qd : numpy.ndarray
        (K, n) joint angles [rad] and rates [rad/s] of the kinematic plan.
    ee, ee_velocity : numpy.ndarray
        (K, 3) end-effector reference position [m] and velocity [m/s], world frame.
    base : numpy.ndarray
        4x4 pose of the robot base in the world (translation in m).
    obstacles : tuple
        Spheres with ``name``, ``centre`` (3,) [m], ``radius`` [m], ``safety`` [m],
        ``kind`` (``"repulsive"`` ones are constraints; attractive ones guide the
        kinematic planner and are not constrained here).
    planes : tuple
        Planes with ``name``, ``point`` (3,) [m], ``normal`` (unit, into the free side),
        ``safety`` [m].
    q_min, q_max : numpy.ndarray or None
        (n,) joint limits [rad].
    t_offset : float
        Time of the first sample on the scenario's clock [s] (a window of a longer plan).
    """

    name: str
    robot: str
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    ee: np.ndarray
    ee_velocity: np.ndarray
    base: np.ndarray = field(default_factory=lambda: np.eye(4))
    obstacles: tuple = ()
    planes: tuple = ()
    q_min: np.ndarray | None = None
    q_max: np.ndarray | None = None
    t_offset: float = 0.0

    @property
    def duration(self) -> float:
        """Length of the reference [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def n_joints(self) -> int:
        """Number of joints."""
        return int(self.q.shape[1])

    def time_scaled(self, factor: float) -> TrackingReference:
        """The same path traversed ``factor`` times slower (``factor > 1``) [-]."""
        if not factor > 0:
            raise ValueError(f"time scale factor must be positive, got {factor!r}")
        return replace(self, t=self.t * factor, qd=self.qd / factor,
                       ee_velocity=self.ee_velocity / factor,
                       t_offset=self.t_offset * factor)

    def joints_at(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint angles [rad], rates [rad/s] and accelerations [rad/s^2] at times ``t`` [s]
        (cubic Hermite through the samples and their rates; clipped to the horizon)."""
        from scipy.interpolate import CubicHermiteSpline

        tt = np.clip(np.asarray(t, float), self.t[0], self.t[-1])
        spline = CubicHermiteSpline(self.t, self.q, self.qd, axis=0)
        return spline(tt), spline(tt, 1), spline(tt, 2)

    def ee_at(self, t) -> tuple[np.ndarray, np.ndarray]:
        """End-effector reference position [m] and velocity [m/s] at times ``t`` [s]."""
        from scipy.interpolate import CubicHermiteSpline

        tt = np.clip(np.asarray(t, float), self.t[0], self.t[-1])
        spline = CubicHermiteSpline(self.t, self.ee, self.ee_velocity, axis=0)
        return spline(tt), spline(tt, 1)


def tracking_reference(scenario, plan=None, *, window: tuple[float, float] | None = None,
                       reference: str = "path") -> TrackingReference:
    """The reference of a scenario and its kinematic plan.

    Parameters
    ----------
    scenario : Scenario
        Task (duck-typed: ``name``, ``robot``, ``path(t)``, ``obstacles``, ``planes``,
        ``q_min``, ``q_max``, optional ``base``).
    plan : KinematicPlan, optional
        Joint trajectory (``t`` [s], ``q`` [rad]; the rates are taken as the central
        differences of ``q``); default ``plan_kinematic(scenario)``.
    window : (float, float), optional
        Part of the plan to keep [s, scenario clock]; default all of it.
    reference : str
        End-effector reference: ``"path"`` (the scenario's spline, default) or ``"plan"``
        (the forward kinematics of the joint plan: what the kinematic planner intends,
        obstacle detours included).

    Returns
    -------
    TrackingReference
    """
    if plan is None:
        from . import plan_kinematic

        plan = plan_kinematic(scenario)
    t = np.asarray(plan.t, float).reshape(-1)
    q = np.asarray(plan.q, float)
    # the rates as derivatives of the samples (a planner's qd may be its Euler step)
    qd = np.gradient(q, t, axis=0)
    if window is not None:
        t0, t1 = float(window[0]), float(window[1])
        if not (t[0] <= t0 < t1 <= t[-1] + 1e-12):
            raise ValueError(f"window [{t0}, {t1}] s is not inside the plan [{t[0]}, "
                             f"{t[-1]}] s")
        inner = (t > t0) & (t < t1)
        tw = np.concatenate([[t0], t[inner], [t1]])
        from scipy.interpolate import CubicHermiteSpline

        spline = CubicHermiteSpline(t, q, qd, axis=0)
        q, qd, t = spline(tw), spline(tw, 1), tw
    base = np.asarray(getattr(scenario, "base", np.eye(4)), float)
    if reference == "path":
        ee, ev = scenario.path(t)
    elif reference == "plan":
        robot = robots.load_robot(scenario.robot)
        chain = robots.chain_of(robot)
        ee = np.array([chain.frame_poses(qk)[-1][:3, 3] for qk in q]) @ base[:3, :3].T \
            + base[:3, 3]
        ev = np.gradient(ee, t, axis=0)
    else:
        raise ValueError(f"reference must be 'path' or 'plan', got {reference!r}")
    return TrackingReference(
        name=str(getattr(scenario, "name", "scenario")), robot=str(scenario.robot),
        t=t - t[0], q=q, qd=qd, ee=np.asarray(ee, float), ee_velocity=np.asarray(ev, float),
        base=base, obstacles=tuple(getattr(scenario, "obstacles", ())),
        planes=tuple(getattr(scenario, "planes", ())),
        q_min=None if getattr(scenario, "q_min", None) is None else np.asarray(scenario.q_min),
        q_max=None if getattr(scenario, "q_max", None) is None else np.asarray(scenario.q_max),
        t_offset=float(t[0]))


def _as_reference(obj, plan=None, window=None) -> TrackingReference:
    if isinstance(obj, TrackingReference):
        return obj
    return tracking_reference(obj, plan, window=window)


# --------------------------------------------------------------------------- feed-forward


def _batched(fun: ca.Function, k: int, *args) -> list[np.ndarray]:
    """Evaluate ``fun`` on k columns of each argument; outputs as (k, rows, cols)."""
    outs = fun.map(k)(*args)
    outs = outs if isinstance(outs, tuple) else (outs,)
    res = []
    for o, j in zip(outs, range(fun.n_out()), strict=True):
        rows, cols = fun.size1_out(j), fun.size2_out(j)
        res.append(np.asarray(o, float).reshape(rows, k, cols).transpose(1, 0, 2))
    return res


def _solve_for(system: System, expr: ca.SX, x: np.ndarray, u: np.ndarray, target,
               *, states: Sequence[int] = (), inputs: bool = False,
               iterations: int = 8) -> None:
    """Set ``x[:, states]`` (or ``u``) in place so that ``expr(x, u) == target`` at every
    sample (Newton's method; one step when ``expr`` is affine in the unknowns)."""
    k = x.shape[0]
    unknown = system.u if inputs else ca.vertcat(*[system.x[i] for i in states])
    fun = ca.Function("solve_for", [system.x, system.u], [expr, ca.jacobian(expr, unknown)])
    target = np.broadcast_to(np.asarray(target, float), (k, expr.numel()))
    for _ in range(iterations):
        r, jac = _batched(fun, k, x.T, u.T)
        res = r[:, :, 0] - target
        if np.max(np.abs(res), initial=0.0) <= 1e-12 * (1 + np.max(np.abs(target),
                                                                      initial=0.0)):
            return
        step = np.linalg.lstsq if jac.shape[1] != jac.shape[2] else None
        if step is None:
            delta = np.linalg.solve(jac, res[..., None])[..., 0]
        else:
            delta = np.stack([np.linalg.lstsq(jk, rk, rcond=None)[0]
                              for jk, rk in zip(jac, res, strict=True)])
        if inputs:
            u -= delta
        else:
            x[:, list(states)] -= delta


def _rows(system: System, prefix: str) -> list[int]:
    return [i for i, n in enumerate(system.state_names) if n.startswith(prefix)]


def _depends(expr: ca.SX, sym: ca.SX) -> bool:
    return bool(ca.depends_on(expr, sym))


def _cable_groups(system: System) -> tuple[list[int], list[int]]:
    """Cable states that carry the force on the chain, and the other cable states."""
    cab = _rows(system, "cables.")
    prow = ca.vertcat(*[system.xdot[i] for i in _rows(system, "chain.p[")])
    force = [i for i in cab if _depends(prow, system.x[i])]
    return force, [i for i in cab if i not in force]


def feedforward(system: System, t, q, qd, qdd=None, *, kinematics: str = "elastic"
                ) -> tuple[np.ndarray, np.ndarray]:
    """States and inputs of ``system`` that make its joints follow ``q(t)`` (inverse
    dynamics through the model's own equations).

    In order: the momenta from ``chain.qdot``; the cable force states that make the chain
    momentum rate match ``d(M q')/dt`` (rigid-body torques, gravity included, carried by
    the cables), the remaining cable states (four-element: the retarded strain) by
    integrating their own equations from their steady value; the motor momentum from
    the cable equations (``kinematics="elastic"``: the nut travels the joint motion plus
    the cable stretch) or from ``v_a = v_j`` (``"rigid"``: what a planner that takes the
    cables as inextensible commands; the cable states still carry the forces, so the
    friction law sees the right tensions); the current (full DC motor) from the motor
    equation; last the input from the equation it enters. Time derivatives of the
    sampled trajectories are central differences, so ``t`` should be a fine grid.

    Parameters
    ----------
    system : System
        A robot model (:func:`cdhr_design.models.robots.build`) with an elastic or rigid
        cable and a voltage-driven DC motor.
    t : array_like
        (K,) sample times [s], increasing.
    q, qd : array_like
        (K, n) joint angles [rad] and rates [rad/s].
    qdd : array_like, optional
        (K, n) joint accelerations [rad/s^2] (default: differences of ``qd``).
    kinematics : str
        ``"elastic"`` or ``"rigid"`` (see above; ``"rigid"`` on a rigid-cable model is the
        same as ``"elastic"``).

    Returns
    -------
    x : numpy.ndarray
        (K, nx) states.
    u : numpy.ndarray
        (K, nu) inputs [V] (not clipped to the driver's limit).
    """
    if kinematics not in ("elastic", "rigid"):
        raise ValueError(f"kinematics must be 'elastic' or 'rigid', got {kinematics!r}")
    t = np.asarray(t, float).reshape(-1)
    q = np.asarray(q, float)
    qd = np.asarray(qd, float)
    k = t.size
    n = system.meta["n_joints"]
    if q.shape != (k, n) or qd.shape != (k, n):
        raise ValueError(f"q and qd must be ({k}, {n}), got {q.shape} and {qd.shape}")
    x = np.zeros((k, system.nx))
    u = np.zeros((k, system.nu))
    iq, ip = _rows(system, "chain.q["), _rows(system, "chain.p[")
    x[:, iq] = q
    out = system.outputs
    # chain momenta: qdot(x) = qd
    _solve_for(system, out["chain.qdot"], x, u, qd, states=ip)
    pdot = np.gradient(x[:, ip], t, axis=0)
    act = _rows(system, "actuator.")
    ipm, ipe = _rows(system, "actuator.p_m["), _rows(system, "actuator.p_e[")
    rows = lambda idx: ca.vertcat(*[system.xdot[i] for i in idx])  # noqa: E731
    force, other = _cable_groups(system)
    if force:
        _solve_for(system, rows(ip), x, u, pdot, states=force)
        if other:
            _integrate_states(system, t, x, u, other)
        if kinematics == "elastic":
            dforce = np.gradient(x[:, force], t, axis=0)
            _solve_for(system, rows(force), x, u, dforce, states=ipm)
        else:
            _solve_for(system, out["actuator.velocity"] - out["chain.v_j"], x, u, 0.0,
                       states=ipm)
        if ipe:
            _solve_for(system, rows(ipm), x, u, np.gradient(x[:, ipm], t, axis=0),
                       states=ipe)
    else:   # rigid cable: the chain momentum rate fixes the current
        _solve_for(system, rows(ip), x, u, pdot, states=ipe)
    last = [i for i in act if _depends(system.xdot[i], system.u)]
    _solve_for(system, rows(last), x, u, np.gradient(x[:, last], t, axis=0), inputs=True)
    del qdd   # accelerations enter through the differences of the momenta
    return x, u


def _integrate_states(system: System, t, x, u, idx: list[int]) -> None:
    """Fill ``x[:, idx]`` by integrating their own equations, the other states given, from
    their steady value at t[0]. Equations linear in these states (the four-element
    retarded strain) are integrated exactly for the homogeneous part and with the
    trapezoidal rule for the forcing; others by implicit Euler."""
    sub = ca.vertcat(*[system.x[i] for i in idx])
    expr = ca.vertcat(*[system.xdot[i] for i in idx])
    first = x[:1].copy()
    _solve_for(system, expr, first, u[:1].copy(), 0.0, states=idx)
    x[0, idx] = first[0, idx]
    jac = ca.jacobian(expr, sub)
    k = t.size
    if not ca.depends_on(jac, ca.vertcat(system.x, system.u)):
        from scipy.linalg import expm

        a = np.asarray(ca.Function("a", [], [jac])()["o0"], float)
        xz = x.copy()
        xz[:, idx] = 0.0
        forcing = _batched(ca.Function("b", [system.x, system.u], [expr]), k, xz.T, u.T)
        b = forcing[0][:, :, 0]
        dts = np.diff(t)
        cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        z = x[0, idx].copy()
        eye = np.eye(len(idx))
        for j in range(1, k):
            key = round(float(dts[j - 1]), 15)
            if key not in cache:
                phi = expm(a * dts[j - 1])
                gam = np.linalg.solve(a, phi - eye) if np.linalg.matrix_rank(a) == len(idx) \
                    else dts[j - 1] * eye
                cache[key] = (phi, gam)
            phi, gam = cache[key]
            z = phi @ z + gam @ (0.5 * (b[j - 1] + b[j]))
            x[j, idx] = z
        return
    fun = ca.Function("sub", [system.x, system.u], [expr, jac])
    for j in range(1, k):
        dt = t[j] - t[j - 1]
        z = x[j - 1, idx].copy()
        for _ in range(4):
            x[j, idx] = z
            f, jk = (np.asarray(v, float) for v in fun(x[j], u[j]))
            res = z - x[j - 1, idx] - dt * f.ravel()
            z = z - np.linalg.solve(np.eye(len(idx)) - dt * jk, res)
        x[j, idx] = z


def map_state(x_from, system_from: System, system_to: System, u_from=None) -> np.ndarray:
    """A state of ``system_from`` expressed in ``system_to`` (another variant of the same
    robot): states of the same name are copied; a missing current state (full motor) is
    set to the current of ``system_from`` at (x, u); missing cable states carry the same
    cable forces, the rest of them (four-element retarded strain) at their steady value.

    Parameters
    ----------
    x_from : array_like
        (nx_from,) state.
    system_from, system_to : System
    u_from : array_like, optional
        Input of ``system_from`` [V] (for the current; default zero).

    Returns
    -------
    numpy.ndarray
        (nx_to,) state.
    """
    x_from = np.asarray(x_from, float).reshape(-1)
    u_from = np.zeros(system_from.nu) if u_from is None else np.asarray(u_from, float)
    x = np.zeros((1, system_to.nx))
    u = np.zeros((1, system_to.nu))
    missing = []
    for i, name in enumerate(system_to.state_names):
        if name in system_from.state_names:
            x[0, i] = x_from[system_from.state_index(name)]
        else:
            missing.append(i)
    if not missing:
        return x[0]
    force, other = _cable_groups(system_to) if "cables" in system_to.component_states \
        else ([], [])
    need_force = [i for i in force if i in missing]
    if need_force:
        df = system_from.output("cables.dF", x_from, u_from)
        _solve_for(system_to, system_to.outputs["cables.dF"], x, u, df, states=need_force)
    need_other = [i for i in other if i in missing]
    if need_other:
        expr = ca.vertcat(*[system_to.xdot[i] for i in need_other])
        _solve_for(system_to, expr, x, u, 0.0, states=need_other)
    ipe = [i for i in _rows(system_to, "actuator.p_e[") if i in missing]
    if ipe:
        cur = system_from.output("actuator.current", x_from, u_from)
        _solve_for(system_to, system_to.outputs["actuator.current"], x, u, cur, states=ipe)
    done = set(need_force) | set(need_other) | set(ipe)
    left = [system_to.state_names[i] for i in missing if i not in done]
    if left:
        raise ValueError(f"cannot map the state of {system_from.name!r} to states "
                         f"{', '.join(left)}")
    return x[0]


# --------------------------------------------------------------------------- geometry


def _frame_points(system: System, base: np.ndarray) -> tuple[list[ca.SX], list[str]]:
    """World positions of the base origin and of every frame origin, and their labels."""
    chain = system.meta["chain"]
    q = system.outputs["chain.q"]
    frames = chain.fk(q)
    frames = [frames] if isinstance(frames, ca.SX) else list(frames)
    rot, trans = ca.DM(base[:3, :3]), ca.DM(base[:3, 3])
    pts = [trans] + [rot @ f[:3, 3] + trans for f in frames]
    labels = ["base"] + [f"frame {i}" for i in range(chain.n_rows)]
    if chain.tool is not None:
        labels.append("end effector")
    return pts, labels


def _link_segments(system: System, base: np.ndarray) -> list[tuple[ca.SX, ca.SX, int]]:
    """Segments between consecutive frame origins that have a length, with the link
    (1-based DH row) carrying each; link 0 is the base."""
    pts, _ = _frame_points(system, base)
    fun = ca.Function("pts", [system.x], pts)
    x0 = system.zero_state()
    vals = [np.asarray(v, float).ravel() for v in fun(x0)]
    segs = []
    for j in range(1, len(pts)):
        if np.linalg.norm(vals[j] - vals[j - 1]) > 1e-9:
            segs.append((pts[j - 1], pts[j], j - 1))
    return segs


def _segment_distance_sq(a, b, c):
    """Squared distance [m^2] from point c to segment ab (C^1 in a, b)."""
    d = b - a
    s = ca.fmin(ca.fmax(ca.dot(c - a, d) / ca.dot(d, d), 0), 1)
    e = a + s * d - c
    return ca.dot(e, e)


def segment_distance(a, b, c) -> float:
    """Distance [m] from point ``c`` to the segment from ``a`` to ``b`` (numpy)."""
    a, b, c = (np.asarray(v, float) for v in (a, b, c))
    d = b - a
    s = np.clip(np.dot(c - a, d) / np.dot(d, d), 0.0, 1.0)
    return float(np.linalg.norm(a + s * d - c))


# --------------------------------------------------------------------------- constraints


@dataclass
class _Group:
    """A family of path constraints ``margin(x, u) >= 0`` in physical units."""

    kind: str                   # joint, voltage, current, slack, obstacle, plane, target
    labels: list[str]           # one per scalar
    unit: str
    scale: np.ndarray           # per scalar, for the NLP
    expr: ca.SX | None = None   # margin as a function of (x, u)
    squared: np.ndarray | None = None   # obstacle: margin is d^2 - R^2; R per scalar


def _path_groups(system: System, ref: TrackingReference, vmax, imax) -> list[_Group]:
    """The path constraints on (x, u) as margins (>= 0 is satisfied)."""
    out = system.outputs
    n = system.meta["n_joints"]
    groups = []
    qv = out["chain.q"]
    if ref.q_min is not None and ref.q_max is not None:
        groups.append(_Group(
            "joint", [f"lower joint limit on joint {i + 1}" for i in range(n)]
            + [f"upper joint limit on joint {i + 1}" for i in range(n)], "rad", np.ones(2 * n),
            ca.vertcat(qv - ca.DM(ref.q_min), ca.DM(ref.q_max) - qv)))
    cur = out["actuator.current"]
    groups.append(_Group(
        "current", [f"current limit on joint {i + 1}" for i in range(n)] * 2, "A",
        np.concatenate([imax, imax]), ca.vertcat(ca.DM(imax) - cur, ca.DM(imax) + cur)))
    if "cables" in system.component_states:
        groups.append(_Group(
            "slack", [f"cable 1 of joint {i + 1} slack" for i in range(n)]
            + [f"cable 2 of joint {i + 1} slack" for i in range(n)], "N",
            np.concatenate([np.asarray(system.meta["robot"].cables.preload, float)] * 2),
            ca.vertcat(out["cables.F1"], out["cables.F2"])))
    segs = _link_segments(system, ref.base)
    rep = [o for o in ref.obstacles if getattr(o, "kind", "repulsive") == "repulsive"]
    if rep:
        exprs, labels, radii = [], [], []
        for ob in rep:
            c = ca.DM(np.asarray(ob.centre, float))
            rad = float(ob.radius) + float(getattr(ob, "safety", 0.0))
            for a, b, link in segs:
                exprs.append(_segment_distance_sq(a, b, c) - rad**2)
                labels.append(f"obstacle {ob.name!r} on link {link}")
                radii.append(rad)
        radii = np.asarray(radii)
        groups.append(_Group("obstacle", labels, "m", radii**2, ca.vertcat(*exprs),
                             squared=radii))
    if ref.planes:
        pts, names = _frame_points(system, ref.base)
        exprs, labels = [], []
        for pl in ref.planes:
            nrm = np.asarray(pl.normal, float)
            nrm = nrm / np.linalg.norm(nrm)
            for p, name in zip(pts, names, strict=True):
                if not _depends(p, system.x):
                    continue
                exprs.append(ca.dot(ca.DM(nrm), p - ca.DM(np.asarray(pl.point, float)))
                             - float(getattr(pl, "safety", 0.0)))
                labels.append(f"plane {pl.name!r} at {name}")
        groups.append(_Group("plane", labels, "m", np.ones(len(labels)), ca.vertcat(*exprs)))
    return groups


def _margin_violation(group: _Group, value: np.ndarray) -> np.ndarray:
    """Violation in the group's units (positive = violated) from raw margin values."""
    value = np.asarray(value, float)
    if group.squared is not None:
        rad = group.squared.reshape((-1,) + (1,) * (value.ndim - 1))
        return rad - np.sqrt(np.maximum(value + rad**2, 0.0))
    return -value


# --------------------------------------------------------------------------- result


@dataclass(frozen=True, eq=False)
class Resimulation:
    """A plan executed open loop on a model (zero-order-hold voltages).

    Attributes
    ----------
    t : (M,) times [s]
    q : (M, n) joint angles [rad]
    ee, ee_ref : (M, 3) end-effector position and reference [m], world frame
    deviation : (M,) |ee - ee_ref| [m]
    rms_deviation, max_deviation : float
        Along the path [m].
    target_deviation : float
        At the end of the horizon [m].
    model : str
        Name and variant of the model simulated.
    simulation : SimulationResult
        The full run (all states and inputs).
    """

    t: np.ndarray
    q: np.ndarray
    ee: np.ndarray
    ee_ref: np.ndarray
    deviation: np.ndarray
    rms_deviation: float
    max_deviation: float
    target_deviation: float
    model: str
    simulation: Any = field(repr=False, default=None)


@dataclass(frozen=True, eq=False)
class OcpResult:
    """A solved OCP.

    Attributes
    ----------
    t : (N+1,) grid [s]
    x : (N+1, nx) states at the grid points
    u : (N+1, nu) voltages at the grid points [V]
    hold : str
        ``"linear"``: the voltage is linear between grid points; ``"zero"``: ``u[k]`` is
        held on [t_k, t_k+1) (the last row repeats the last interval's).
    ee, ee_ref : (N+1, 3) predicted end effector and reference [m], world frame
    deviation : (N+1,) |ee - ee_ref| [m]
    objective : float
        Optimal value (dimensionless, see :class:`OcpWeights`).
    status : str
        IPOPT's return status.
    iterations : int
        IPOPT iterations.
    time_s : float
        Wall time of the IPOPT solve [s].
    build_time_s : float
        Wall time to build the NLP (transcription, warm start) [s].
    method : str
        Transcription and its scheme, e.g. ``"collocation (radau, degree 3)"``.
    state_names, input_names : tuple of str
    model : System
        The model planned on.
    reference : TrackingReference
    history : dict
        IPOPT's per-iteration ``obj`` and ``inf_pr``, and its ``timings`` [s].
    final_time : float
        T [s] (equals the reference duration unless ``free_time``).
    max_constraint_violation : float
        Largest scaled constraint violation at the solution.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    hold: str
    ee: np.ndarray
    ee_ref: np.ndarray
    deviation: np.ndarray
    objective: float
    status: str
    iterations: int
    time_s: float
    method: str
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    build_time_s: float = 0.0
    final_time: float = 0.0
    max_constraint_violation: float = 0.0
    model: Any = field(repr=False, default=None)
    reference: Any = field(repr=False, default=None)
    history: dict = field(repr=False, default_factory=dict)

    @property
    def rms_deviation(self) -> float:
        """Root-mean-square predicted deviation over the grid [m]."""
        return float(np.sqrt(np.mean(self.deviation**2)))

    @property
    def target_deviation(self) -> float:
        """Predicted deviation at the end [m]."""
        return float(self.deviation[-1])

    def state(self, name: str) -> np.ndarray:
        """History of the state called ``name`` at the grid points."""
        return self.x[:, self.state_names.index(name)]

    @property
    def intervals(self) -> int:
        """Number of grid intervals N."""
        return len(self.t) - 1

    def inputs(self, t) -> np.ndarray:
        """The planned voltages at time ``t`` [s] ((nu,), [V])."""
        return _hold_function(self.t, self.u, self.hold)(float(t))

    def resimulate(self, system_full: System | None = None, *, rate: float = 200.0,
                   x0=None) -> Resimulation:
        """Execute the plan open loop with the simulator.

        Parameters
        ----------
        system_full : System, optional
            Model to run (default :func:`execution_model` of the robot). The initial state
            is the OCP's, mapped by :func:`map_state`.
        rate : float
            Sample rate of the inputs and the recording [Hz], rounded up to an integer
            multiple of the grid rate: the voltages are sent as the samples of the plan
            (held for a sample period, as the digital controller does).
        x0 : array_like, optional
            Initial state of ``system_full`` (default: the OCP's, mapped).

        Returns
        -------
        Resimulation
        """
        model = self.model
        system_full = execution_model(model.meta["robot"]) if system_full is None \
            else system_full
        h = self.final_time / self.intervals
        per = max(1, math.ceil(rate * h - 1e-9))
        if x0 is None:
            x0 = map_state(self.x[0], model, system_full, self.u[0])
        ref = self.reference
        scale = ref.duration / self.final_time

        def ee_ref(t):
            return ref.ee_at(np.asarray(t) * scale)[0]

        return _execute(system_full, self.final_time, per / h, x0, self.inputs, ee_ref,
                        ref.base)

    # -- export ---------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The result as JSON-ready data (SI units)."""
        return {
            "reference": getattr(self.reference, "name", ""),
            "robot": self.model.meta["robot"].name if self.model is not None else "",
            "method": self.method, "status": self.status, "iterations": self.iterations,
            "objective": self.objective, "time_s": self.time_s,
            "build_time_s": self.build_time_s, "final_time_s": self.final_time,
            "rms_deviation_m": self.rms_deviation,
            "target_deviation_m": self.target_deviation,
            "max_constraint_violation": self.max_constraint_violation,
            "t_s": self.t.tolist(), "state_names": list(self.state_names),
            "input_names": list(self.input_names), "hold": self.hold, "x": self.x.tolist(),
            "u_V": self.u.tolist(), "ee_m": self.ee.tolist(), "ee_ref_m": self.ee_ref.tolist(),
            "deviation_m": self.deviation.tolist(),
        }

    def to_json(self, path=None) -> str:
        """JSON text of :meth:`to_dict`; written atomically to ``path`` if given."""
        text = json.dumps(self.to_dict(), indent=1)
        if path is not None:
            atomic_write_text(path, text)
        return text

    def to_csv(self, path=None) -> str:
        """CSV of the grid: t, states, voltages (see :attr:`hold`), ee, ee_ref,
        deviation (SI). Written atomically to ``path`` if given."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["t_s", *self.state_names, *[f"{n}_V" for n in self.input_names],
                    "ee_x_m", "ee_y_m", "ee_z_m", "ee_ref_x_m", "ee_ref_y_m", "ee_ref_z_m",
                    "deviation_m"])
        u = self.u
        for k in range(len(self.t)):
            w.writerow([f"{v:.10g}" for v in (self.t[k], *self.x[k], *u[k], *self.ee[k],
                                              *self.ee_ref[k], self.deviation[k])])
        text = buf.getvalue()
        if path is not None:
            atomic_write_text(path, text)
        return text


def _execute(system: System, t_final: float, rate: float, x0, inputs, ee_ref, base
             ) -> Resimulation:
    """Simulate ``inputs(t)`` open loop and measure the end-effector deviation."""
    from ..simulation import simulate

    sim = simulate(system, t_final, x0=x0, inputs=inputs, rate=rate,
                   outputs=["chain.ee", "chain.q"], rtol=1e-8, atol=1e-10)
    ee = sim.output("chain.ee") @ np.asarray(base)[:3, :3].T + np.asarray(base)[:3, 3]
    ref = ee_ref(sim.t)
    dev = np.linalg.norm(ee - ref, axis=1)
    opts = system.meta.get("options")
    label = system.name
    if opts is not None:
        law = opts.friction_law if opts.friction else "off"
        label = f"{system.name} ({opts.cable} cables, {opts.actuator}, friction {law})"
    return Resimulation(t=sim.t, q=np.atleast_2d(sim.output("chain.q")), ee=ee, ee_ref=ref,
                        deviation=dev, rms_deviation=float(np.sqrt(np.mean(dev**2))),
                        max_deviation=float(dev.max()), target_deviation=float(dev[-1]),
                        model=label, simulation=sim)


# --------------------------------------------------------------------------- the OCP


def _state_scales(system: System, x0: np.ndarray, vmax, imax) -> np.ndarray:
    """Characteristic magnitude of every state, from the robot's physical limits: 1 rad for
    angles; the momentum of the no-load joint speed at V_max; the cable strain of a force
    difference 2 T_p (one cable slack); the motor momentum of the no-load speed; the flux
    linkage of i_max."""
    robot = system.meta["robot"]
    n = system.meta["n_joints"]
    out = system.outputs
    sx = np.ones(system.nx)
    x = np.asarray(x0, float)
    u = np.zeros(system.nu)
    m = robot.motor
    w0 = np.asarray(vmax, float) / np.asarray(m.torque_constant, float)     # no-load speed
    q0 = x[_rows(system, "chain.q[")]
    jl = np.asarray(jacobian_for(robot)(q0), float)
    qd_char = np.asarray(robot.transmission_ratio, float) * w0 / np.abs(np.diag(jl))
    mass = system.meta["chain"].mass_matrix(q0)
    for k, i in enumerate(_rows(system, "chain.p[")):
        sx[i] = abs(mass[k, k]) * qd_char[k]

    def gain(expr, idx):
        fun = ca.Function("g", [system.x, system.u], [ca.jacobian(expr, system.x[idx])])
        return abs(float(fun(x, u)))

    for k, i in enumerate(_rows(system, "actuator.p_m[")):
        sx[i] = w0[k] / gain(out["actuator.speed"][k], i)
    for k, i in enumerate(_rows(system, "actuator.p_e[")):
        sx[i] = imax[k] / gain(out["actuator.current"][k], i)
    if "cables" in system.component_states:
        force, other = _cable_groups(system)
        tp = np.asarray(robot.cables.preload, float)
        for i in force:
            k = int(system.state_names[i].split("[")[1].rstrip("]"))
            sx[i] = 2 * max(tp[k], 1.0) / gain(out["cables.dF"][k], i)
        if other:
            probe = np.zeros((1, system.nx))
            probe[0, force] = sx[force]
            expr = ca.vertcat(*[system.xdot[i] for i in other])
            _solve_for(system, expr, probe, np.zeros((1, system.nu)), 0.0, states=other)
            sx[other] = np.maximum(np.abs(probe[0, other]), 1e-6 * sx[force].min())
    del n
    return sx


def _hermite(tau: float, rd: ca.SX) -> ca.SX:
    """Cubic Hermite through (p0, m0, p1, m1), the four quarters of ``rd``, at the
    normalised time tau in [0, 1] (m0, m1: derivatives with respect to tau)."""
    m = rd.numel() // 4
    t2, t3 = tau * tau, tau * tau * tau
    return ((2 * t3 - 3 * t2 + 1) * rd[0:m] + (t3 - 2 * t2 + tau) * rd[m:2 * m]
            + (-2 * t3 + 3 * t2) * rd[2 * m:3 * m] + (t3 - t2) * rd[3 * m:4 * m])


class _Stage:
    """The SX functions of one model used by the transcriptions.

    ``residual(x, tau, rd)``: the path residuals at normalised time tau of an interval
    whose reference Hermite data is ``rd`` (end effector over ``path_tolerance``, joints
    over ``joint_tolerance``, each times the square root of its weight); the path cost is
    the mean over the horizon of their squared norm.
    """

    def __init__(self, system: System, ref: TrackingReference, weights: OcpWeights):
        self.system = system
        x = system.x
        n = system.meta["n_joints"]
        rot, trans = ca.DM(ref.base[:3, :3]), ca.DM(ref.base[:3, 3])
        self.ee_expr = rot @ system.outputs["chain.ee"] + trans
        self.ee = ca.Function("ee", [x], [self.ee_expr])
        self.n_ref = 4 * (3 + n)
        self.n_res = 3 + n
        rd = ca.SX.sym("rd", self.n_ref)
        tau = ca.SX.sym("tau")
        err = self.ee_expr - _hermite(tau, rd[:12])
        derr = system.outputs["chain.q"] - _hermite(tau, rd[12:])
        res = ca.vertcat(math.sqrt(weights.path) / weights.path_tolerance * err,
                         math.sqrt(weights.joint) / weights.joint_tolerance * derr)
        self.residual = ca.Function("r", [x, tau, rd], [res])
        out = system.outputs
        qdot = out["chain.qdot"]
        if "cables" in system.component_states:
            robot = system.meta["robot"]
            jl = jacobian_for(robot)(out["chain.q"])
            stretch = ca.solve(jl, out["actuator.velocity"] - out["chain.v_j"])
        else:
            stretch = ca.SX.zeros(0, 1)
        self.terminal = ca.Function("term", [x], [self.ee_expr, qdot, stretch])


def _collocation_interval(stage: _Stage, sx: np.ndarray, degree: int, scheme: str):
    """(x0, xc, u0, u1, h, rd) -> (scaled defects (nx, d), end state, path residuals (r, d)
    weighted by the square roots of the quadrature weights); the input is
    (1 - tau) u0 + tau u1 on the interval."""
    sys_ = stage.system
    nx, nu = sys_.nx, sys_.nu
    tau = ca.collocation_points(degree, scheme)
    cmat, dvec, bvec = (np.asarray(m, float) for m in ca.collocation_coeff(tau))
    bvec, dvec = bvec.ravel(), dvec.ravel()
    if np.any(bvec <= 0):
        raise ValueError(f"{scheme} collocation of degree {degree} has a non-positive "
                         "quadrature weight")
    x0 = ca.SX.sym("x0", nx)
    xc = ca.SX.sym("xc", nx, degree)
    u0, u1 = ca.SX.sym("u0", nu), ca.SX.sym("u1", nu)
    h = ca.SX.sym("h")
    rd = ca.SX.sym("rd", stage.n_ref)
    z = [x0] + [xc[:, j] for j in range(degree)]
    inv = ca.DM(1.0 / sx)
    defects, res = [], []
    for j in range(degree):
        slope = sum(z[r] * cmat[r, j] for r in range(degree + 1))
        uj = (1 - tau[j]) * u0 + tau[j] * u1
        defects.append(inv * (slope - h * sys_.f(xc[:, j], uj)))
        res.append(math.sqrt(bvec[j]) * stage.residual(xc[:, j], tau[j], rd))
    xend = sum(z[r] * dvec[r] for r in range(degree + 1))
    return ca.Function("interval", [x0, xc, u0, u1, h, rd],
                       [ca.horzcat(*defects), xend, ca.horzcat(*res)]), tau


def _progress_callback(progress, opti: ca.Opti):
    if progress is None or progress is False:
        return None
    report = (lambda i, f, inf: print(f"  ipopt iter {i:4d}  objective {f:.6e}  "
                                      f"infeasibility {inf:.3e}", flush=True)) \
        if progress is True else progress
    lbg = ubg = None

    def callback(i):
        nonlocal lbg, ubg
        if lbg is None:
            lbg = np.asarray(opti.debug.value(opti.lbg), float).ravel()
            ubg = np.asarray(opti.debug.value(opti.ubg), float).ravel()
        g = np.asarray(opti.debug.value(opti.g), float).ravel()
        inf = float(np.max(np.maximum(0.0, np.maximum(lbg - g, g - ubg)), initial=0.0))
        report(int(i), float(opti.debug.value(opti.f)), inf)

    return callback


HESSIANS: tuple[str, ...] = ("auto", "gauss-newton", "exact", "limited-memory")
#: iterations the "auto" Hessian gives Gauss-Newton before it switches to the exact one
GAUSS_NEWTON_ITERATIONS = 60
#: input parameterisations between the grid points
HOLDS: tuple[str, ...] = ("linear", "zero")


def plan_optimal(reference, *, plan=None, window: tuple[float, float] | None = None,
                 time_scale: float | str = "auto", voltage_fraction: float = 0.75,
                 system: System | None = None, cable: str = "four_element",
                 method: str = "collocation", intervals: int = 100, degree: int = 3,
                 scheme: str = "radau", integrator: str = "radau", substeps: int = 1,
                 hold: str = "zero", weights: OcpWeights | None = None,
                 free_time: bool = False,
                 time_bounds: tuple[float, float] = (0.5, 2.0), voltage_max=None,
                 current_max=None, target_tolerance: float | None = None,
                 hessian: str = "auto", max_iter: int = 300, tol: float = 1e-6,
                 x0=None, warm_start: str = "simulate",
                 initial_guess: OcpResult | None = None, threads: int | None = None,
                 progress: Callable[[int, float, float], None] | bool | None = None
                 ) -> OcpResult:
    """Optimal voltages for the end effector to follow the reference on the elastic robot.

    Parameters
    ----------
    reference : Scenario or TrackingReference
        The task; a scenario is turned into a reference by :func:`tracking_reference`
        with ``plan`` and ``window``.
    plan : KinematicPlan, optional
        Joint trajectory for the warm start (default ``plan_kinematic(scenario)``).
    window : (float, float), optional
        Part of the scenario's plan to optimise [s].
    time_scale : float or "auto"
        Uniform slow-down of the reference [-]. ``"auto"`` (default): the smallest one
        the drive can follow with ``voltage_fraction`` of V_max (:func:`drive_time_scale`;
        1 if the reference is slow enough). A kinematic plan may ask for joint speeds
        far beyond the drive's (about 0.035 rad/s at 48 V on the prototype).
    voltage_fraction : float
        See :func:`drive_time_scale` [-].
    system : System, optional
        Model to plan on (default :func:`ocp_model` of the reference's robot).
    cable : str
        Cable model of the default system: ``"four_element"``, ``"spring"``, ``"rigid"``.
    method : str
        ``"collocation"`` or ``"multiple-shooting"``.
    intervals : int
        Number N of intervals (voltage samples).
    degree : int
        Degree of the collocation polynomials (both transcriptions' implicit scheme).
    scheme : str
        ``"radau"`` (Radau IIA, L-stable: the default for this stiff model) or
        ``"legendre"``.
    integrator : str
        Multiple shooting only: ``"radau"`` (CasADi's implicit collocation integrator,
        ``substeps`` finite elements between its outputs at the Radau points) or
        ``"rk4"`` (``substeps`` explicit RK4 steps per interval: stable only while step x
        fastest eigenvalue stays in RK4's region, i.e. for short intervals).
    substeps : int
        Integration steps per interval (multiple shooting).
    hold : str
        The voltage between grid points: ``"zero"`` (default: held constant over each
        interval) or ``"linear"`` (continuous, piecewise linear, sent as the samples of
        the controller). Steps of the held voltage excite the cable-link modes, which a
        grid of seconds does not resolve: on the manhole task (N = 100, 1.47 s
        intervals) the zero-order-hold plan re-simulated on its own model is up to
        1.3 mm from its prediction, the linear one 0.2 mm; but IPOPT needs 206
        exact-Hessian iterations (113 s) for the linear one against 7 Gauss-Newton
        iterations (3.5 s), and on the full model (Karnopp friction, full motor) the
        linear plan is no better (3.4 against 2.3 mm RMS).
    weights : OcpWeights, optional
        Objective weights.
    free_time : bool
        Optimise the final time T too (bounds ``time_bounds`` x the reference duration;
        the reference path is traversed in proportion); its cost is ``weights.time``.
    time_bounds : (float, float)
        Bounds of T over the reference duration [-].
    voltage_max, current_max : float or array_like, optional
        Limits [V], [A] per joint (default: the driver's ``voltage_max`` and
        ``current_max`` of the parameter set, Table A.4).
    target_tolerance : float, optional
        If given, a hard constraint |ee(T) - ee_ref(T)| <= target_tolerance [m].
    hessian : str
        ``"gauss-newton"`` (2 J_r^T J_r of the objective's residuals, the constraint
        curvature left out: positive semi-definite, cheap), ``"exact"`` (Hessian of the
        Lagrangian), ``"limited-memory"`` (IPOPT's L-BFGS: measured not to converge on
        these problems) or ``"auto"`` (default): Gauss-Newton for up to
        :data:`GAUSS_NEWTON_ITERATIONS` iterations, then, if it has not converged, the
        exact Hessian from the same initial guess (the friction's curvature can make
        Gauss-Newton cycle: measured on a 4 s window of the manhole plan, where the exact
        Hessian needs 22 iterations).
    max_iter : int
        IPOPT iteration limit.
    tol : float
        IPOPT tolerance (the objective is O(1) at the tolerances of ``weights``).
    x0 : array_like, optional
        Initial state (default: the state of the inverse dynamics at t = 0: on the plan's
        first configuration, the cables loaded by gravity).
    warm_start : str
        Initial guess from the inverse dynamics of the joint plan (:func:`feedforward`):
        ``"simulate"`` (default) takes its voltages averaged over each interval and the
        states the model reaches with them (a dynamically consistent guess);
        ``"inverse-dynamics"`` takes the states of the inverse dynamics themselves.
    initial_guess : OcpResult, optional
        A previous solution on the same model to start from (states and voltages
        interpolated to this grid) instead of the inverse dynamics of the joint plan.
    threads : int, optional
        Threads evaluating the intervals (CasADi's thread map; default: the cores this
        process may use). The result does not depend on it.
    progress : callable or bool, optional
        ``progress(iteration, objective, infeasibility)`` at every IPOPT iteration;
        ``True`` prints a line per iteration.

    Returns
    -------
    OcpResult
        Its ``reference`` is the (slowed-down) reference planned for.

    Raises
    ------
    OcpError
        If IPOPT does not converge or the problem is infeasible: its return status and
        the constraints most violated at the last iterate, named (e.g. ``"obstacle 'pipe'
        on link 3 at t = 1.2 s violated by 0.12 m"``). Also raised before solving when
        the fixed initial state violates a constraint.

    Examples
    --------
    >>> from cdhr_design.trajectory import load_scenario
    >>> res = plan_optimal(load_scenario("manhole_inspection"))  # doctest: +SKIP
    >>> res.status, res.rms_deviation < 1e-3  # doctest: +SKIP
    ('Solve_Succeeded', True)
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if scheme not in SCHEMES:
        raise ValueError(f"scheme must be one of {SCHEMES}, got {scheme!r}")
    if integrator not in MS_INTEGRATORS:
        raise ValueError(f"integrator must be one of {MS_INTEGRATORS}, got {integrator!r}")
    if hold not in HOLDS:
        raise ValueError(f"hold must be one of {HOLDS}, got {hold!r}")
    if hessian not in HESSIANS:
        raise ValueError(f"hessian must be one of {HESSIANS}, got {hessian!r}")
    if warm_start not in ("simulate", "inverse-dynamics"):
        raise ValueError(f"warm_start must be 'simulate' or 'inverse-dynamics', got "
                         f"{warm_start!r}")
    threads = available_cores() if threads is None else int(threads)
    if threads < 1:
        raise ValueError(f"threads must be at least 1, got {threads}")
    if intervals < 1 or degree < 1 or substeps < 1:
        raise ValueError("intervals, degree and substeps must be positive")
    t_build = time.perf_counter()
    ref = _as_reference(reference, plan, window)
    system = ocp_model(ref.robot, cable) if system is None else system
    if time_scale == "auto":
        time_scale = 1.0 if "cables" not in system.component_states else \
            drive_time_scale(ref, system, voltage_fraction=voltage_fraction)
    if float(time_scale) != 1.0:
        ref = ref.time_scaled(float(time_scale))
    robot = system.meta["robot"]
    if ref.n_joints != robot.n_joints:
        raise ValueError(f"reference has {ref.n_joints} joints, robot {robot.name!r} "
                         f"{robot.n_joints}")
    w = weights or OcpWeights()
    vmax, imax = _limits(robot, voltage_max, current_max)
    nx, nu, N = system.nx, system.nu, int(intervals)
    t_ref = ref.duration
    h_ref = t_ref / N
    nodes = np.arange(N + 1) * h_ref

    # --- warm start -----------------------------------------------------------------
    if initial_guess is not None:
        if initial_guess.state_names != system.state_names:
            raise ValueError("initial_guess was solved on another model")
        g_t = initial_guess.t * (t_ref / initial_guess.final_time)
        dense = np.linspace(0.0, t_ref, 16 * max(N, len(initial_guess.u)) + 1)
        x_ff = np.array([np.interp(dense, g_t, initial_guess.x[:, i])
                         for i in range(nx)]).T
        u_ff = initial_guess.inputs(dense * initial_guess.final_time / t_ref)
    else:   # the model's inverse dynamics of the joint plan on a fine grid
        dense = _dense_grid(ref, N)
        qs, qds, _ = ref.joints_at(dense)
        x_ff, u_ff = feedforward(system, dense, qs, qds)
    x_init = x_ff[0] if x0 is None else np.asarray(x0, float).reshape(-1)
    ff_peak = np.max(np.abs(u_ff), axis=0) if initial_guess is None else None
    sx = _state_scales(system, x_init, vmax, imax)
    if hold == "zero":
        u_guess = _interval_means(dense, u_ff, nodes)
    else:
        u_guess = np.array([np.interp(nodes, dense, u_ff[:, i]) for i in range(nu)])
    u_guess = np.clip(u_guess, -0.99 * vmax[:, None], 0.99 * vmax[:, None])
    if initial_guess is None and warm_start == "simulate":
        # states consistent with the inputs: the model run open loop with them
        from ..simulation import simulate

        sampled = _hold_function(nodes, u_guess.T, hold)
        run = simulate(system, t_ref, x0=x_init, rate=16 / h_ref, outputs=[],
                       inputs=sampled, rtol=1e-6, atol=1e-9)
        dense, x_ff = run.t, run.x

    def interp(tt):
        return np.array([np.interp(tt, dense, x_ff[:, i]) for i in range(nx)])

    pe, ve = ref.ee_at(nodes)
    qn, qdn, _ = ref.joints_at(nodes)
    refdata = np.vstack([pe[:-1].T, (ve[:-1] * h_ref).T, pe[1:].T, (ve[1:] * h_ref).T,
                         qn[:-1].T, (qdn[:-1] * h_ref).T, qn[1:].T, (qdn[1:] * h_ref).T])

    stage = _Stage(system, ref, w)
    groups = _path_groups(system, ref, vmax, imax)
    _check_initial_state(system, groups, x_init)

    # --- the NLP ---------------------------------------------------------------------
    opti = ca.Opti()
    xs_var = opti.variable(nx, N + 1)
    nus = N if hold == "zero" else N + 1
    us_var = opti.variable(nu, nus)
    xm = ca.repmat(ca.DM(sx), 1, N + 1) * xs_var
    um = ca.repmat(ca.DM(vmax), 1, nus) * us_var
    u_start, u_end = (um, um) if hold == "zero" else (um[:, :-1], um[:, 1:])
    if free_time:
        ts_var = opti.variable()
        opti.subject_to(opti.bounded(time_bounds[0], ts_var, time_bounds[1]))
        opti.set_initial(ts_var, 1.0)
        t_final = t_ref * ts_var
        hrow = ca.repmat(t_final / N, 1, N)
    else:
        ts_var = None
        t_final = t_ref
        hrow = ca.DM.ones(1, N) * h_ref
    opti.subject_to(xs_var[:, 0] == x_init / sx)
    opti.subject_to(opti.bounded(-1, us_var, 1))
    defect_exprs = []   # (kind, MX, columns per interval) for the diagnosis
    if method == "collocation":
        fint, tau = _collocation_interval(stage, sx, degree, scheme)
        xc_var = opti.variable(nx, N * degree)
        xcm = ca.repmat(ca.DM(sx), 1, N * degree) * xc_var
        fmap = fint.map(N, "thread", threads) if threads > 1 else fint.map(N)
        defects, xend, path_res = fmap(xm[:, :-1], xcm, u_start, u_end, hrow, ca.DM(refdata))
        opti.subject_to(ca.vec(defects) == 0)
        defect_exprs.append(("collocation", defects, degree))
        guess_c = np.hstack([interp(nodes[k] + np.asarray(tau) * h_ref) for k in range(N)])
        opti.set_initial(xc_var, guess_c / sx[:, None])
        label = f"collocation ({scheme}, degree {degree})"
    else:
        kept = shooting_intervals(stage, sx, N, refdata, integrator, substeps, degree,
                                  scheme, threads)
        xend, res_intervals = kept(xm[:, :-1], u_start, u_end, hrow)
        # the path residuals as variables: the objective is then a sum of squares of
        # variables, its gradient and Hessian free of the intervals' Newton solves
        path_res = opti.variable(*res_intervals.shape)
        opti.subject_to(ca.vec(path_res - res_intervals) == 0)
        plural = "s" if substeps > 1 else ""
        label = (f"multiple-shooting ({integrator}, {substeps} step{plural}"
                 + (f", {scheme} degree {degree})" if integrator == "radau" else ")"))
    continuity = (xm[:, 1:] - xend) / ca.repmat(ca.DM(sx), 1, N)
    opti.subject_to(ca.vec(continuity) == 0)
    defect_exprs.append(("continuity", continuity, 1))

    # path constraints: state-only ones at the nodes 1..N (node 0 is fixed and checked
    # above), the others at both ends of every interval with that interval's input
    path_terms = []
    for g in groups:
        fun = ca.Function("margin", [system.x, system.u], [g.expr / ca.DM(g.scale)])
        at = [(xm[:, :-1], u_start, 0), (xm[:, 1:], u_end, 1)] \
            if _depends(g.expr, system.u) else [(xm[:, 1:], u_end, 1)]
        if hold == "linear" and len(at) == 2:   # the same (x, u) at both ends: once
            at = [(xm, um, 0)]
        for xa, ua, shift in at:
            val = fun.map(xa.shape[1])(xa, ua)
            opti.subject_to(ca.vec(val) >= 0)
            path_terms.append((g, val, shift))

    # objective as residuals: J = |r|^2 (+ w_T T / T_ref)
    ee_t, qd_t, stretch_t = stage.terminal(xm[:, N])
    err_t = ee_t - ca.DM(pe[-1])
    qd_end = qdn[-1]
    qd_target = ca.DM(qd_end) * (t_ref / t_final) if free_time else ca.DM(qd_end)
    if target_tolerance is not None:
        opti.subject_to(ca.dot(err_t, err_t) <= float(target_tolerance) ** 2)
    residuals = ca.vertcat(ca.vec(path_res) / math.sqrt(N),
                           err_t / w.path_tolerance,
                           (qd_t - qd_target) / w.rate_tolerance,
                           stretch_t / w.rate_tolerance,
                           *_effort_residuals(us_var, w.effort, N, nu, hold))
    objective = ca.sumsqr(residuals)
    if free_time:
        objective = objective + w.time * ts_var
    opti.minimize(objective)
    opti.set_initial(xs_var, interp(nodes) / sx[:, None])
    opti.set_initial(us_var, u_guess / vmax[:, None])
    if method != "collocation":
        opti.set_initial(path_res, opti.value(res_intervals, opti.initial()))
    cb = _progress_callback(progress, opti)
    if cb is not None:
        opti.callback(cb)
    build_time = time.perf_counter() - t_build
    t_solve = time.perf_counter()
    tries = [("gauss-newton", min(int(max_iter), GAUSS_NEWTON_ITERATIONS)),
             ("exact", int(max_iter))] if hessian == "auto" else [(hessian, int(max_iter))]
    used, total_iter = [], 0
    for kind, iters in tries:
        opts = {"expand": False, "print_time": False, "ipopt.print_level": 0,
                "ipopt.sb": "yes", "ipopt.max_iter": iters, "ipopt.tol": float(tol),
                "ipopt.linear_solver": "mumps", "ipopt.mu_strategy": "adaptive",
                "ipopt.mumps_pivot_order": MUMPS_ORDERING}
        if kind == "gauss-newton":
            opts["hess_lag"] = _gauss_newton_hessian(opti, residuals)
        else:
            opts["ipopt.hessian_approximation"] = kind
        opti.solver("ipopt", opts)
        try:
            sol = opti.solve()
            ok = True
        except RuntimeError:
            sol, ok = None, False
        stats = opti.stats()
        status = str(stats.get("return_status", "unknown"))
        ok = ok and status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
        used.append(kind)
        total_iter += int(stats.get("iter_count", 0))
        if ok:
            break
    solve_time = time.perf_counter() - t_solve
    label = f"{label}, {' then '.join(used)} Hessian"
    stats = dict(stats, iter_count=total_iter)
    value = sol.value if ok else opti.debug.value
    if not ok:
        raise _failure(status, stats, value, path_terms, defect_exprs, system,
                       h_ref if not free_time else None, err_t, target_tolerance, vmax,
                       us_var, ff_peak)
    xv = np.asarray(value(xm), float).T.reshape(N + 1, nx)
    uv = np.asarray(value(um), float).reshape(nu, nus).T
    if hold == "zero":
        uv = np.vstack([uv, uv[-1:]])
    tf = float(value(t_final)) if free_time else t_ref
    ee = np.asarray(stage.ee.map(N + 1)(xv.T), float).T
    dev = np.linalg.norm(ee - pe, axis=1)
    worst = 0.0
    for _g, val, _shift in path_terms:
        worst = max(worst, float(np.max(-np.asarray(value(val)), initial=0.0)))
    iters = stats.get("iterations", {})
    return OcpResult(
        t=np.arange(N + 1) * tf / N, x=xv, u=uv, hold=hold, ee=ee, ee_ref=pe, deviation=dev,
        objective=float(value(objective)), status=status,
        iterations=int(stats.get("iter_count", 0)), time_s=solve_time, method=label,
        state_names=system.state_names, input_names=system.input_names,
        build_time_s=build_time, final_time=tf, max_constraint_violation=worst,
        model=system, reference=ref,
        history={"obj": list(iters.get("obj", [])), "inf_pr": list(iters.get("inf_pr", [])),
                 "timings": {k: float(v) for k, v in stats.items() if k.startswith("t_wall")}})


def _effort_residuals(us, weight: float, n_int: int, nu: int, hold: str) -> list:
    """Residuals whose squared norm is weight x the mean of |V / V_max|^2 over time."""
    if hold == "zero":
        return [math.sqrt(weight / (n_int * nu)) * ca.vec(us)]
    mid = (us[:, :-1] + us[:, 1:]) / 2
    slope = us[:, 1:] - us[:, :-1]
    return [math.sqrt(weight / (n_int * nu)) * ca.vec(mid),
            math.sqrt(weight / (12 * n_int * nu)) * ca.vec(slope)]


def _hold_function(nodes: np.ndarray, u: np.ndarray, hold: str):
    """t [s] -> input: ``u`` (N+1 or N rows at ``nodes``) held or linearly interpolated."""
    u = np.asarray(u, float)

    def fun(t):
        if hold == "linear":
            return np.array([np.interp(t, nodes, u[:, i]) for i in range(u.shape[1])])
        k = int(np.clip(np.searchsorted(nodes, t + 1e-9 * nodes[-1], side="right") - 1,
                        0, len(nodes) - 2))
        return u[k]

    return fun


def _gauss_newton_hessian(opti: ca.Opti, residuals) -> ca.Function:
    """IPOPT's ``hess_lag`` for J = |r|^2: 2 J_r^T J_r, the constraint curvature left out."""
    lam_f = ca.MX.sym("lam_f")
    jr = ca.jacobian(residuals, opti.x)
    return ca.Function("hess_lag", [opti.x, opti.p, lam_f, opti.lam_g],
                       [ca.triu(2 * lam_f * ca.mtimes(jr.T, jr))],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])


def _interval_means(t: np.ndarray, u: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """(nu, N) time averages of the sampled inputs u(t) (trapezoidal) over each interval."""
    from scipy.integrate import cumulative_trapezoid

    cum = cumulative_trapezoid(u, t, axis=0, initial=0.0)
    at = np.array([np.interp(nodes, t, cum[:, i]) for i in range(u.shape[1])])
    return np.diff(at, axis=1) / np.diff(nodes)[None, :]


def _dense_grid(ref: TrackingReference, intervals: int) -> np.ndarray:
    """Fine uniform grid for the inverse dynamics: the reference's own sample spacing,
    at least 16 points per OCP interval."""
    spacing = min(float(np.min(np.diff(ref.t))), ref.duration / (16 * intervals))
    return np.linspace(0.0, ref.duration, math.ceil(ref.duration / spacing) + 1)


def _check_initial_state(system: System, groups: list[_Group], x0: np.ndarray) -> None:
    """Raise OcpError if the fixed initial state violates a state-only constraint."""
    bad = []
    for g in groups:
        if _depends(g.expr, system.u):
            continue
        val = np.asarray(ca.Function("m", [system.x], [g.expr])(x0), float).ravel()
        viol = _margin_violation(g, val)
        for j in np.flatnonzero(viol > 1e-9):
            bad.append((viol[j] / (g.scale[j] if g.squared is None else 1.0),
                        f"{g.labels[j]} violated by {viol[j]:.3g} {g.unit} at t = 0 "
                        "(the fixed initial state)"))
    if bad:
        bad.sort(key=lambda b: -b[0])
        names = [b[1] for b in bad[:5]]
        raise OcpError("OCP infeasible before solving: " + "; ".join(names),
                       status="initial_state_infeasible", violations=names)


def _failure(status, stats, value, path_terms, defect_exprs, system, h_ref, err_t,
             target_tolerance, vmax, us_var, ff_peak=None) -> OcpError:
    """OcpError naming the constraints most violated at IPOPT's last iterate, and the
    voltage limits that the inverse dynamics of the plan already exceeds."""
    found = []   # (scaled violation, text)
    if ff_peak is not None:
        for i in np.flatnonzero(ff_peak > vmax):
            found.append(((ff_peak[i] - vmax[i]) / vmax[i],
                          f"voltage limit on joint {i + 1}: the plan's inverse dynamics "
                          f"needs {ff_peak[i]:.3g} V, the limit is {vmax[i]:.3g} V"))
    for g, val, shift in path_terms:
        v = np.asarray(value(val), float)          # scaled margins, (k, N)
        raw = v * g.scale[:, None]
        phys = _margin_violation(g, raw if g.squared is None else raw)
        for j in range(v.shape[0]):
            k = int(np.argmax(phys[j]))
            if phys[j, k] > 1e-6 * (g.scale[j] if g.squared is None else 1.0):
                when = (f" at t = {(k + shift) * h_ref:.3g} s" if h_ref is not None
                        else f" at grid point {k + shift}")
                found.append((phys[j, k] / (g.scale[j] if g.squared is None else g.squared[j]),
                              f"{g.labels[j]}{when} violated by {phys[j, k]:.3g} {g.unit}"))
    if target_tolerance is not None:
        e = float(np.linalg.norm(np.asarray(value(err_t), float)))
        if e > target_tolerance * (1 + 1e-6):
            found.append(((e - target_tolerance) / target_tolerance,
                          f"target tolerance {target_tolerance:.3g} m missed by "
                          f"{e - target_tolerance:.3g} m"))
    for kind, expr, per in defect_exprs:
        d = np.abs(np.asarray(value(expr), float))
        if d.size == 0:
            continue
        idx = np.unravel_index(int(np.argmax(d)), d.shape)
        if d[idx] > 1e-6:
            state = system.state_names[idx[0]]
            interval = idx[1] // per
            found.append((float(d[idx]), f"dynamics ({kind}) of {state} on interval "
                          f"{interval} not met: defect {d[idx]:.3g} state scales"))
    us = np.abs(np.asarray(value(us_var), float)).reshape(len(vmax), -1)
    for i in range(len(vmax)):
        share = float(np.mean(us[i] > 1 - 1e-2))
        if share >= 0.25:
            found.append((0.0, f"voltage limit on joint {i + 1} ({vmax[i]:.3g} V) within 1 % "
                          f"of its bound on {100 * share:.0f} % of the intervals"))
    found.sort(key=lambda f: -f[0])
    names = [f[1] for f in found[:8]]
    it = int(stats.get("iter_count", 0))
    msg = (f"OCP not solved: IPOPT returned {status} after {it} iterations"
           + (": " + "; ".join(names) if names else ""))
    return OcpError(msg, status=status, violations=names)


# --------------------------------------------------------------------------- Fig. 1.3


@dataclass(frozen=True, eq=False)
class ElasticityComparison:
    """Fig. 1.3 as numbers: a rigid-model plan and the elastic-aware OCP plan, both run
    open loop on the full elastic model from the same state.

    Attributes
    ----------
    reference : TrackingReference
        The task (slowed down by ``time_scale``).
    time_scale : float
        Uniform slow-down of the kinematic plan [-] (the drive's speed, see
        :func:`elasticity_comparison`).
    rigid_inputs : numpy.ndarray
        (N+1, n) voltages of the rigid-model plan [V] at the OCP grid points (held or
        interpolated as the OCP's, see :attr:`OcpResult.hold`).
    rigid, elastic : Resimulation
        The two plans executed on the full model.
    ocp : OcpResult
        The elastic-aware plan.
    factor_path, factor_target : float
        Rigid over elastic-aware RMS deviation along the path and deviation at the
        target [-].
    """

    reference: TrackingReference
    time_scale: float
    rigid_inputs: np.ndarray
    rigid: Resimulation
    elastic: Resimulation
    ocp: OcpResult
    factor_path: float
    factor_target: float

    def table(self) -> str:
        """The comparison as a text table (deviations in mm)."""
        rows = [("plan", "RMS along path", "max along path", "at target")]
        for name, r in (("rigid model (inverse dynamics)", self.rigid),
                        ("elastic-aware (OCP)", self.elastic)):
            rows.append((name, f"{1e3 * r.rms_deviation:.2f}", f"{1e3 * r.max_deviation:.2f}",
                         f"{1e3 * r.target_deviation:.2f}"))
        rows.append(("factor rigid / elastic-aware", f"{self.factor_path:.1f}", "",
                     f"{self.factor_target:.1f}"))
        width = [max(len(r[i]) for r in rows) for i in range(4)]
        lines = ["  ".join(c.ljust(width[i]) if i == 0 else c.rjust(width[i])
                           for i, c in enumerate(r)) for r in rows]
        lines.insert(1, "-" * len(lines[0]))
        return "end-effector deviation on the full elastic model [mm]\n" + "\n".join(lines)

    def to_dict(self) -> dict:
        """Summary as JSON-ready data (SI units)."""
        return {"reference": self.reference.name, "time_scale": self.time_scale,
                "duration_s": self.reference.duration,
                "rigid": {"rms_deviation_m": self.rigid.rms_deviation,
                          "max_deviation_m": self.rigid.max_deviation,
                          "target_deviation_m": self.rigid.target_deviation},
                "elastic_aware": {"rms_deviation_m": self.elastic.rms_deviation,
                                  "max_deviation_m": self.elastic.max_deviation,
                                  "target_deviation_m": self.elastic.target_deviation},
                "factor_path": self.factor_path, "factor_target": self.factor_target,
                "ocp": {k: v for k, v in self.ocp.to_dict().items()
                        if not isinstance(v, list)}}

    def plot(self, **kw):
        """Fig. 1.3: desired and executed configurations and end-effector paths
        (see :func:`cdhr_design.plotting.ocp.plot_elasticity_comparison`)."""
        from ..plotting.ocp import plot_elasticity_comparison

        return plot_elasticity_comparison(self, **kw)


def drive_time_scale(reference: TrackingReference, system: System | None = None, *,
                     voltage_fraction: float = 0.75) -> float:
    """Smallest uniform slow-down of the reference that the drive can follow.

    The rigid-model inverse dynamics (:func:`feedforward` with ``kinematics="rigid"``)
    of the reference slowed down by the returned factor needs at most
    ``voltage_fraction`` of each joint's V_max; the rest is left to the corrections of
    the OCP. The voltage is affine in the speed (back EMF plus friction; the inertial
    terms are negligible at these speeds), so two evaluations give the factor.

    Parameters
    ----------
    reference : TrackingReference
    system : System, optional
        Model (default :func:`ocp_model` of the reference's robot).
    voltage_fraction : float
        Share of V_max the plan may use [-].

    Returns
    -------
    float
        The factor (1 if the reference is already slow enough) [-].
    """
    system = ocp_model(reference.robot) if system is None else system
    vmax, _ = _limits(system.meta["robot"])
    peaks = []
    for factor in (1.0, 2.0):
        ref = reference.time_scaled(factor)
        t = _dense_grid(ref, 100)
        q, qd, _ = ref.joints_at(t)
        _, u = feedforward(system, t, q, qd, kinematics="rigid")
        peaks.append(np.max(np.abs(u), axis=0))
    v1, v2 = peaks
    speed_part = 2.0 * (v1 - v2)                 # V = a + b / factor: b = 2 (V1 - V2)
    static = v1 - speed_part
    room = voltage_fraction * vmax - static
    if np.any(room <= 0):
        j = int(np.argmin(room))
        raise OcpError(f"joint {j + 1} needs {static[j]:.3g} V at rest-like speeds, more "
                       f"than {voltage_fraction:.0%} of its {vmax[j]:.3g} V limit",
                       status="drive_too_weak",
                       violations=[f"voltage limit on joint {j + 1}"])
    return float(max(1.0, np.max(speed_part / room)))


def elasticity_comparison(scenario_or_reference, *, plan=None, window=None,
                          time_scale: float | None = None, voltage_fraction: float = 0.75,
                          intervals: int = 100, method: str = "collocation",
                          cable: str = "four_element", system_full: System | None = None,
                          rate: float = 200.0, **ocp_options) -> ElasticityComparison:
    """A plan made on the rigid model and one made on the elastic model, both executed
    open loop on the full elastic model (section 1.2.2, Fig. 1.3).

    (a) Rigid plan: the inverse dynamics of the kinematic plan with inextensible cables
    (:func:`feedforward`, ``kinematics="rigid"``: the nut follows ``J_l q'``, the motor
    supplies the rigid-body torques and the friction 2.22 at the tensions they cause),
    on the OCP grid (sampled at its points, or averaged over each interval for a
    zero-order hold) and clipped to V_max. (b) The OCP plan
    (:func:`plan_optimal`) on the elastic model. Both start from the same state: at rest
    on the first configuration of the plan, the cables stretched by gravity, and are
    held on the same grid.

    Parameters
    ----------
    scenario_or_reference : Scenario or TrackingReference
    plan : KinematicPlan, optional
        Default ``plan_kinematic(scenario)``.
    window : (float, float), optional
        Part of the plan [s] (before slowing down).
    time_scale : float, optional
        Slow-down of the plan [-]; default :func:`drive_time_scale` (the kinematic plan
        of a scenario may ask for joint speeds beyond the drive's, about 0.035 rad/s at
        48 V on the prototype).
    voltage_fraction : float
        Passed to :func:`drive_time_scale` [-].
    intervals, method, cable : see :func:`plan_optimal`.
    system_full : System, optional
        The robot the plans run on (default :func:`execution_model`).
    rate : float
        Recording rate of the runs [Hz].
    **ocp_options
        Further arguments of :func:`plan_optimal`.

    Returns
    -------
    ElasticityComparison

    Raises
    ------
    OcpError
        If the OCP fails.

    Examples
    --------
    >>> from cdhr_design.trajectory import load_scenario
    >>> cmp = elasticity_comparison(load_scenario("manhole_inspection"))  # doctest: +SKIP
    >>> cmp.factor_path > 10  # doctest: +SKIP
    True
    """
    if ocp_options.get("free_time"):
        raise ValueError("the comparison holds both plans on the same grid: free_time is "
                         "not available here")
    ref = _as_reference(scenario_or_reference, plan, window)
    model = ocp_model(ref.robot, cable)
    if time_scale is None:
        time_scale = drive_time_scale(ref, model, voltage_fraction=voltage_fraction)
    ref = ref.time_scaled(time_scale)
    res = plan_optimal(ref, system=model, intervals=intervals, method=method, time_scale=1.0,
                       **ocp_options)
    system_full = execution_model(model.meta["robot"]) if system_full is None \
        else system_full
    elastic = res.resimulate(system_full, rate=rate)
    # the rigid planner's voltages on the same grid
    dense = _dense_grid(ref, intervals)
    q, qd, _ = ref.joints_at(dense)
    _, u_rigid = feedforward(model, dense, q, qd, kinematics="rigid")
    vmax, _ = _limits(model.meta["robot"])
    if res.hold == "zero":
        held = _interval_means(dense, u_rigid, res.t).T
        held = np.vstack([held, held[-1:]])
    else:
        held = np.array([np.interp(res.t, dense, u_rigid[:, i])
                         for i in range(u_rigid.shape[1])]).T
    held = np.clip(held, -vmax, vmax)
    x0 = map_state(res.x[0], model, system_full, res.u[0])
    h = res.final_time / intervals
    per = max(1, math.ceil(rate * h - 1e-9))
    rigid = _execute(system_full, res.final_time, per / h, x0,
                     _hold_function(res.t, held, res.hold), lambda t: ref.ee_at(t)[0],
                     ref.base)
    return ElasticityComparison(
        reference=ref, time_scale=float(time_scale), rigid_inputs=held, rigid=rigid,
        elastic=elastic, ocp=res,
        factor_path=rigid.rms_deviation / max(elastic.rms_deviation, 1e-15),
        factor_target=rigid.target_deviation / max(elastic.target_deviation, 1e-15))
