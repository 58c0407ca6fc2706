"""Cable routing: the Jacobian J_l(q) from joint rates to cable-anchor velocities, and the
cable mapping of a joint trajectory to the anchors the actuators drive.

- Planar prototype (section 1.2.1): the cables run along the neutral axis of each link
  over rollers, so J_l is constant and diagonal with the pulley radii.
- Spatial concept (eqs. (5.7), (5.8)): anchor displacement L_i = sum_{j<=i} r_ji sin(q_j),
  so J_l[i, j] = r_ji cos(q_j) for j <= i (lower triangular, full rank on |q| < pi/2).

The numeric J_l is :meth:`cdhr_design.params.Routing.jacobian` (numpy only, so parameter
code can use it without CasADi); the functions here return a callable that gives it for
numeric q and the same expression in CasADi for symbolic q.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np

from ..errors import InputError
from ..params import Robot, load_robot
from ..params.schema import Routing

__all__ = ["anchor_displacement", "anchor_trajectory", "coupled_jacobian",
           "diagonal_jacobian", "jacobian_for", "routing_jacobian"]

_CASADI = (ca.SX, ca.MX, ca.DM)


def routing_jacobian(routing: Routing) -> Callable:
    """The J_l(q) function [m/rad] of a routing, q [rad] numeric or symbolic (eq. (5.8)).

    Numeric q: :meth:`Routing.jacobian`. Symbolic q (CasADi SX/MX): the same matrix as an
    expression; DM q: a DM.
    """
    if routing.kind == "diagonal":
        r = np.asarray(routing.radius, dtype=float)

        def jl_diag(q):
            return ca.diag(ca.DM(r)) if isinstance(q, _CASADI) else routing.jacobian(q)

        return jl_diag
    c = np.tril(np.asarray(routing.coupling, dtype=float))
    n = c.shape[0]

    def jl(q):
        if isinstance(q, ca.DM):
            return ca.DM(routing.jacobian(np.asarray(q, dtype=float).ravel()))
        if isinstance(q, ca.SX | ca.MX):
            out = ca.SX.zeros(n, n) if isinstance(q, ca.SX) else ca.MX.zeros(n, n)
            for i in range(n):
                for j in range(i + 1):
                    if c[i, j] != 0.0:
                        out[i, j] = c[i, j] * ca.cos(q[j])
            return out
        return routing.jacobian(q)

    return jl


def diagonal_jacobian(radius) -> Callable:
    """J_l(q) = diag(r) [m/rad] for pulley radii ``radius`` [m]."""
    return routing_jacobian(Routing(kind="diagonal", radius=np.asarray(radius, dtype=float)))


def coupled_jacobian(coupling) -> Callable:
    """J_l(q)[i, j] = r_ji cos(q_j), j <= i (eq. (5.8)); ``coupling[i, j]`` = r_ji [m]."""
    return routing_jacobian(Routing(kind="coupled",
                                    coupling=np.asarray(coupling, dtype=float)))


def anchor_displacement(coupling, q) -> np.ndarray:
    """Anchor-point displacement L(q) of eq. (5.7) [m] (coupled routing; q in rad)."""
    c = np.tril(np.asarray(coupling, dtype=float))
    return c @ np.sin(np.asarray(q, dtype=float))


def jacobian_for(robot: Robot) -> Callable:
    """The J_l(q) function [m/rad] of a :class:`~cdhr_design.params.Robot` (eq. (5.8))."""
    return routing_jacobian(robot.routing)


def anchor_trajectory(q: np.ndarray, qd: np.ndarray, robot: Robot | str
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Cable-anchor displacement and velocity of a joint trajectory through ``J_l``.

    Parameters
    ----------
    q : array_like
        (m, n) joint angles, rad.
    qd : array_like
        (m, n) joint velocities, rad/s.
    robot : Robot or str
        Parameter set (its ``[routing]``: diagonal pulley radii, section 1.2.1, or the
        coupled routing of eqs. (5.7), (5.8)).

    Returns
    -------
    displacement : numpy.ndarray
        (m, n) anchor displacement from the first sample, m: ``r_i (q_i - q_i(0))`` for a
        diagonal routing, ``L(q) - L(q(0))`` of eq. (5.7) for a coupled one.
    velocity : numpy.ndarray
        (m, n) anchor velocity ``J_l(q) qd``, m/s.

    Raises
    ------
    InputError
        If ``q`` and ``qd`` do not both have one column per joint of the robot.
    """
    rob = robot if isinstance(robot, Robot) else load_robot(robot)
    q = np.atleast_2d(np.asarray(q, dtype=float))
    qd = np.atleast_2d(np.asarray(qd, dtype=float))
    if q.shape != qd.shape or q.shape[1] != rob.n_joints:
        raise InputError(f"q and qd must both have shape (m, {rob.n_joints}), got {q.shape} "
                         f"and {qd.shape}")
    vel = np.array([rob.routing.jacobian(qk) @ qdk for qk, qdk in zip(q, qd, strict=True)])
    if rob.routing.kind == "diagonal":
        disp = (q - q[0]) * np.asarray(rob.routing.radius, dtype=float)
    else:
        lq = np.array([anchor_displacement(rob.routing.coupling, qk) for qk in q])
        disp = lq - lq[0]
    return disp, vel
