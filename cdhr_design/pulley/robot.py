"""Pulleys for the gravity torque of a robot joint (multibody model g(q))."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from .antagonistic import split_torque
from .design import METHODS, design_pulleys
from .result import PulleyDesignReport, RobotContext
from .spec import DesiredTorque, PulleySpec, PulleySpecError
from .spring import initial_elongation_for_radius, stiffness_for_radius

__all__ = ["design_for_robot", "gravity_torque_samples"]


def _size_spring(spec: PulleySpec, radius: float, catalogue: Sequence[float] | None
                 ) -> tuple[float, float]:
    """Stiffness and initial elongation for pulleys of about ``radius``.

    The spring of eq. (4.41) is sized for the largest torque at the largest elongation (the end
    of the range). A pulley whose torque is already large at the start of its range,
    where the spring force is only ``k u0``, needs in addition ``k u0 r >= tau(start)``;
    the larger stiffness is used (the catalogue spring nearest to it from above, with u0
    recomputed by 4.42 if that keeps it positive).
    """
    split = split_torque(spec)
    rng = spec.theta_f - spec.theta_i
    u0 = spec.initial_elongation
    th = spec.grid()
    tau_max = max(float(np.max(sub(th))) for sub in split.subs)
    tau_start = max(float(sub(spec.theta_i)) for sub in split.subs)
    k_need = max(stiffness_for_radius(tau_max, radius, u0, rng), tau_start / (u0 * radius))
    if not catalogue:
        return k_need, u0
    above = sorted(k for k in catalogue if k >= k_need)
    if not above:
        raise PulleySpecError(f"{spec.origin}: spring_catalogue: no spring of at least "
                              f"{k_need:.4g} N/m for a {1e3 * radius:g} mm pulley")
    k = above[0]
    u_alt = initial_elongation_for_radius(tau_max, radius, k, rng)
    if u_alt > 0 and k * u_alt * radius >= tau_start:
        u0 = u_alt
    return float(k), float(u0)


def gravity_torque_samples(robot: Any, joint: int, pose: Sequence[float],
                           theta: Sequence[float]) -> np.ndarray:
    """Gravity torque g_J(q) of joint J with the other joints fixed at ``pose``.

    Parameters
    ----------
    robot : str or Robot
        Parameter-set name or loaded robot.
    joint : int
        Joint number J (1-based).
    pose : sequence of float
        Joint angles of all joints, rad (entry J is replaced by each ``theta``).
    theta : sequence of float
        Angles of joint J, rad.

    Returns
    -------
    numpy.ndarray
        g_J, N m: the torque joint J must supply to hold the chain (the torque the
        pulleys must apply to compensate gravity).
    """
    from cdhr_design.models.robots import chain_of
    from cdhr_design.params import load_robot

    rob = load_robot(robot) if isinstance(robot, str) else robot
    chain = chain_of(rob)
    q = np.array(pose, dtype=float)
    if q.shape != (chain.n_q,):
        raise PulleySpecError(f"pose must have {chain.n_q} joint angles, got {q.size}")
    if not 1 <= joint <= chain.n_q:
        raise PulleySpecError(f"joint must be in 1..{chain.n_q}, got {joint}")
    out = []
    for a in np.asarray(theta, dtype=float):
        q[joint - 1] = a
        out.append(chain.gravity_torque(q)[joint - 1])
    return np.array(out)


def design_for_robot(robot: Any, joint: int, pose: Sequence[float], *,
                     theta_range: tuple[float, float] | None = None,
                     insertion_length: float = 0.25, stiffness: float | None = None,
                     initial_elongation: float = 0.015, desired_radius: float = 0.05,
                     spring_catalogue: Sequence[float] | None = None,
                     antagonistic: bool | None = None, order: int = 5, n_grid: int = 251,
                     n_samples: int = 361, methods: Sequence[str] = METHODS
                     ) -> PulleyDesignReport:
    """Design the pulleys that compensate the gravity torque of one robot joint.

    The torque is ``g_J(q)`` of the multibody model over the range of joint J, the other
    joints fixed at ``pose`` (stated in the result's :class:`RobotContext`). The pulley
    frame is the frame of the preceding link, so the design angle is the joint angle.

    Parameters
    ----------
    robot : str or Robot
        Parameter set (e.g. ``planar6_ansaldo``).
    joint : int
        Joint number J (1-based).
    pose : sequence of float
        Angles of all joints, rad (entry J only sets the default range).
    theta_range : (float, float), optional
        Range of joint J, rad (default ``pose[J] -+ pi/3``).
    insertion_length : float
        L, m.
    stiffness : float, optional
        Spring stiffness, N/m; default: sized for ``desired_radius`` by 4.41 and by the
        start-of-range force ``k u0 r >= tau`` (the larger), or the next catalogue spring
        above that with u0 from 4.42.
    initial_elongation : float
        u0 (preliminary if a catalogue is given), m.
    desired_radius : float
        Desired pulley radius for the spring sizing, m.
    spring_catalogue : sequence of float, optional
        Available stiffnesses, N/m.
    antagonistic : bool, optional
        Default: two pulleys if the torque changes sign over the range.
    order : int
        Polynomial order of the convex moment arm.
    n_grid : int
        Design grid size.
    n_samples : int
        Samples of g_J(q) over the range (cubic spline in between).
    methods : sequence of str
        Methods to run.

    Returns
    -------
    PulleyDesignReport
        With ``robot`` set to the robot, joint, pose and range.

    Examples
    --------
    >>> import numpy as np
    >>> rep = design_for_robot("planar6_ansaldo", 6, np.zeros(6), methods=("convex",))
    >>> rep.robot.joint, rep["convex"].feasible
    (6, True)
    """
    name = robot if isinstance(robot, str) else robot.name
    q = [float(a) for a in pose]
    if not all(math.isfinite(a) for a in q):
        raise PulleySpecError(f"pose: expected finite joint angles in rad, got "
                              f"{', '.join(f'{a:g}' for a in q)}")
    if not 1 <= joint <= len(q):
        raise PulleySpecError(f"joint must be in 1..{len(q)}, got {joint}")
    if theta_range is None:
        theta_range = (q[joint - 1] - np.pi / 3, q[joint - 1] + np.pi / 3)
    lo, hi = (float(a) for a in theta_range)
    if not hi > lo:
        raise PulleySpecError(f"{name} joint {joint}: theta_range: upper bound {hi:g} rad "
                              f"must exceed lower bound {lo:g} rad")
    th = np.linspace(lo, hi, n_samples)
    tau = gravity_torque_samples(robot, joint, q, th)
    sign_change = not (np.all(tau > 0) or np.all(tau < 0))
    two = sign_change if antagonistic is None else antagonistic
    base = PulleySpec(
        name=f"{name} joint {joint}",
        torque=DesiredTorque("samples", theta=tuple(th), values=tuple(tau)),
        theta_i=lo, theta_f=hi, stiffness=1e12, initial_elongation=initial_elongation,
        insertion_length=insertion_length, antagonistic=two, order=order, n_grid=n_grid,
        source=f"gravity torque g_{joint}(q) of {name}", origin=f"{name} joint {joint}")
    u0 = initial_elongation
    if stiffness is None:
        stiffness, u0 = _size_spring(base, desired_radius, spring_catalogue)
    spec = replace(base, stiffness=float(stiffness), initial_elongation=float(u0))
    spec = spec.with_()            # validate (one-line PulleySpecError)
    report = design_pulleys(spec, methods)
    ctx = RobotContext(name, joint, tuple(q), (lo, hi),
                       note=f"g_{joint}(q) of the multibody model, joint {joint} swept over "
                            "the range, the other joints fixed at the pose")
    return replace(report, robot=ctx)
