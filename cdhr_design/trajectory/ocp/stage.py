"""The SX functions of one model that both transcriptions of the OCP evaluate per
interval: the end effector, the weighted path residuals against the reference's Hermite
data, and the terminal quantities (end effector, joint rates, cable stretch rate)."""

from __future__ import annotations

import math

import casadi as ca

from ...models.routing import jacobian_for
from ...models.system import System
from .reference import TrackingReference
from .settings import OcpWeights

__all__ = ["Stage", "hermite"]


def hermite(tau: float, rd: ca.SX) -> ca.SX:
    """Cubic Hermite through (p0, m0, p1, m1), the four quarters of ``rd``, at the
    normalised time tau in [0, 1] (m0, m1: derivatives with respect to tau)."""
    m = rd.numel() // 4
    t2, t3 = tau * tau, tau * tau * tau
    return ((2 * t3 - 3 * t2 + 1) * rd[0:m] + (t3 - 2 * t2 + tau) * rd[m:2 * m]
            + (-2 * t3 + 3 * t2) * rd[2 * m:3 * m] + (t3 - t2) * rd[3 * m:4 * m])


class Stage:
    """The SX functions of one model used by the transcriptions.

    ``residual(x, tau, rd)``: the path residuals at normalised time tau of an interval
    whose reference Hermite data is ``rd`` (end effector over ``path_tolerance``, joints
    over ``joint_tolerance``, each times the square root of its weight); the path cost is
    the mean over the horizon of their squared norm.

    ``terminal(x)``: the end effector [m], the joint rates [rad/s] and the cable stretch
    rate ``s = J_l^{-1} (v_a - v_j)`` [rad/s] (eq. (5.8) J_l; empty for rigid cables).
    """

    def __init__(self, system: System, ref: TrackingReference, weights: OcpWeights):
        self.system = system
        x = system.x
        n = system.robot_model.n_joints
        rot, trans = ca.DM(ref.base[:3, :3]), ca.DM(ref.base[:3, 3])
        self.ee_expr = rot @ system.outputs["chain.ee"] + trans
        self.ee = ca.Function("ee", [x], [self.ee_expr])
        self.n_ref = 4 * (3 + n)
        self.n_res = 3 + n
        rd = ca.SX.sym("rd", self.n_ref)
        tau = ca.SX.sym("tau")
        err = self.ee_expr - hermite(tau, rd[:12])
        derr = system.outputs["chain.q"] - hermite(tau, rd[12:])
        res = ca.vertcat(math.sqrt(weights.path) / weights.path_tolerance * err,
                         math.sqrt(weights.joint) / weights.joint_tolerance * derr)
        self.residual = ca.Function("r", [x, tau, rd], [res])
        out = system.outputs
        qdot = out["chain.qdot"]
        if "cables" in system.component_states:
            robot = system.robot_model.robot
            jl = jacobian_for(robot)(out["chain.q"])
            stretch = ca.solve(jl, out["actuator.velocity"] - out["chain.v_j"])
        else:
            stretch = ca.SX.zeros(0, 1)
        self.terminal = ca.Function("term", [x], [self.ee_expr, qdot, stretch])
