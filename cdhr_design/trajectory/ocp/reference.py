"""What the OCP tracks: :class:`TrackingReference`, a joint trajectory (the warm start) and
the end-effector path with the constraints of the task, for one :class:`Robot` object."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ...errors import InputError
from ...models import robots
from ...params import Robot, load_robot

__all__ = ["TrackingReference", "as_reference", "tracking_reference"]


@dataclass(frozen=True, eq=False)
class TrackingReference:
    """What the OCP tracks: a joint trajectory (the warm start) and the end-effector path,
    with the constraints of the task.

    Attributes
    ----------
    name : str
        Label (scenario name).
    robot : Robot
        The robot parameter set the reference is for, as an object: the OCP builds its
        model from it (an edited in-memory robot is planned on as edited). A name or a
        file given here is loaded once, when the reference is made.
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
    robot: Robot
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

    def __post_init__(self) -> None:
        if not isinstance(self.robot, Robot):
            object.__setattr__(self, "robot", load_robot(self.robot))
        q = np.asarray(self.q, float)
        if q.ndim != 2 or q.shape[1] != self.robot.n_joints:
            raise InputError(f"reference {self.name!r}: q must be (K, {self.robot.n_joints}) "
                             f"for robot {self.robot.name!r}, got shape {q.shape}")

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
            raise InputError(f"time scale factor must be positive, got {factor!r}")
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
                       reference: str = "path", robot: Robot | str | None = None
                       ) -> TrackingReference:
    """The reference of a scenario and its kinematic plan.

    Parameters
    ----------
    scenario : Scenario
        Task (duck-typed: ``name``, ``robot``, ``path(t)``, ``obstacles``, ``planes``,
        ``q_min``, ``q_max``, optional ``base``).
    plan : KinematicPlan, optional
        Joint trajectory (``t`` [s], ``q`` [rad]; the rates are taken as the central
        differences of ``q``); default ``plan_kinematic(scenario, robot)``.
    window : (float, float), optional
        Part of the plan to keep [s, scenario clock]; default all of it.
    reference : str
        End-effector reference: ``"path"`` (the scenario's spline, default) or ``"plan"``
        (the forward kinematics of the joint plan: what the kinematic planner intends,
        obstacle detours included).
    robot : Robot or str, optional
        The robot; default the plan's (``plan.robot``, the object it was planned for),
        else the scenario's.

    Returns
    -------
    TrackingReference
        Its ``robot`` is the Robot object of the plan (or ``robot``).
    """
    if robot is None:
        robot = getattr(plan, "robot", None) if plan is not None else None
    if robot is None:
        robot = scenario.robot
    robot = robot if isinstance(robot, Robot) else load_robot(robot)
    if plan is None:
        from ..ik import plan_kinematic

        plan = plan_kinematic(scenario, robot)
    t = np.asarray(plan.t, float).reshape(-1)
    q = np.asarray(plan.q, float)
    # the rates as derivatives of the samples (a planner's qd may be its Euler step)
    qd = np.gradient(q, t, axis=0)
    if window is not None:
        t0, t1 = float(window[0]), float(window[1])
        if not (t[0] <= t0 < t1 <= t[-1] + 1e-12):
            raise InputError(f"window [{t0}, {t1}] s is not inside the plan [{t[0]}, "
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
        chain = robots.chain_of(robot)
        ee = np.array([chain.frame_poses(qk)[-1][:3, 3] for qk in q]) @ base[:3, :3].T \
            + base[:3, 3]
        ev = np.gradient(ee, t, axis=0)
    else:
        raise InputError(f"reference must be 'path' or 'plan', got {reference!r}")
    return TrackingReference(
        name=str(getattr(scenario, "name", "scenario")), robot=robot,
        t=t - t[0], q=q, qd=qd, ee=np.asarray(ee, float), ee_velocity=np.asarray(ev, float),
        base=base, obstacles=tuple(getattr(scenario, "obstacles", ())),
        planes=tuple(getattr(scenario, "planes", ())),
        q_min=None if getattr(scenario, "q_min", None) is None else np.asarray(scenario.q_min),
        q_max=None if getattr(scenario, "q_max", None) is None else np.asarray(scenario.q_max),
        t_offset=float(t[0]))


def as_reference(obj, plan=None, window=None) -> TrackingReference:
    """``obj`` if it is a :class:`TrackingReference`, else :func:`tracking_reference` of the
    scenario ``obj`` with ``plan`` and ``window``."""
    if isinstance(obj, TrackingReference):
        return obj
    return tracking_reference(obj, plan, window=window)
