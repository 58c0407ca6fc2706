"""Cable routing: the Jacobian J_l(q) from joint rates to cable-anchor velocities.

- Planar prototype (section 1.2.1): the cables run along the neutral axis of each link
  over rollers, so J_l is constant and diagonal with the pulley radii.
- Spatial concept (eqs. 5.7, 5.8): anchor displacement L_i = sum_{j<=i} r_ji sin(q_j),
  so J_l[i, j] = r_ji cos(q_j) for j <= i (lower triangular, full rank on |q| < pi/2).
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def diagonal_jacobian(radius) -> callable:
    """J_l(q) = diag(r) [m/rad] for pulley radii ``radius`` [m]."""
    r = np.asarray(radius, dtype=float)

    def jl(q):
        return ca.diag(ca.DM(r)) if isinstance(q, ca.SX | ca.MX | ca.DM) else np.diag(r)

    return jl


def coupled_jacobian(coupling) -> callable:
    """J_l(q)[i, j] = r_ji cos(q_j), j <= i (eq. 5.8); ``coupling[i, j]`` = r_ji [m]."""
    c = np.tril(np.asarray(coupling, dtype=float))
    n = c.shape[0]

    def jl(q):
        if isinstance(q, ca.SX | ca.MX | ca.DM):
            out = ca.SX.zeros(n, n) if isinstance(q, ca.SX) else ca.MX.zeros(n, n)
            for i in range(n):
                for j in range(i + 1):
                    if c[i, j] != 0.0:
                        out[i, j] = c[i, j] * ca.cos(q[j])
            return out
        return c * np.cos(np.asarray(q, dtype=float))[None, :]

    return jl


def anchor_displacement(coupling, q) -> np.ndarray:
    """Anchor-point displacement L(q) of eq. 5.7 [m] (coupled routing)."""
    c = np.tril(np.asarray(coupling, dtype=float))
    return c @ np.sin(np.asarray(q, dtype=float))


def jacobian_for(robot) -> callable:
    """The J_l(q) function of a :class:`~cdhr_design.params.Robot`."""
    if robot.routing.kind == "diagonal":
        return diagonal_jacobian(robot.routing.radius)
    return coupled_jacobian(robot.routing.coupling)
