"""Outer position loop: PD + gravity compensation, eq. (3.16), and its passivity check
(eqs. (3.18)-(3.20)).

With the inner force loop closed, the actuator-cable system is taken as a unit gain
(section 3.2.2): the outer loop commands the cable force differences dF directly.  The
law is coded once, in :func:`pd_gravity_torque` and :func:`pd_gravity_force` (numpy
arrays or CasADi expressions alike); the numeric torque of :meth:`PDGravity.torque`, the
continuous-time component :func:`outer_loop_component` and the validator's discrete
cascade (:class:`cdhr_design.validation.cascade.CascadeController`) all call them.  Two
readings:

* **joint** (this module's components): the law in joint space, mapped to the anchors
  through the cable Jacobian,

      tau = g(q) + K_P (q_d - q) - K_D qdot,     dF = J_l(q)^-T tau

  so that xi = J_l^T dF = tau eq. (2.34).  K_P [N m/rad] and K_D [N m s/rad] must be
  symmetric positive definite; then H_d = 1/2 p^T M^-1 p + 1/2 (q_d - q)^T K_P (q_d - q)
  eq. (3.18) is a Lyapunov function with dH_d/dt = -qdot^T K_D qdot eq. (3.20).
* **cable** (eq. (3.16) as printed, u = dF; the validator's default):

      dF = J_l(q)^-T g(q) + K_P (q_d - q) - K_D J_l(q)^T qdot

  with K_P [N/rad] and K_D [N s/m].

The dissertation's units for K_P, K_D eq. (B.13) are not given; the cable-space gains of the
printed form are K_P,cable = J_l^-T K_P J_l^-1 for a diagonal J_l.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import InputError
from ..models.multibody import Chain
from ..models.ports import Component, Port, component

#: The readings of eq. (3.16): ``"joint"`` (torque law, dF = J_l^-T tau) and ``"cable"``
#: (as printed, u = dF).
READINGS = ("joint", "cable")


class GainError(InputError):
    """Gains that violate the stability conditions of 3.2.2."""


@dataclass(frozen=True, eq=False)
class PDGravity:
    """PD + gravity compensation gains (joint space).

    Attributes
    ----------
    K_P : (n, n) stiffness [N m/rad], symmetric positive definite
    K_D : (n, n) damping [N m s/rad], symmetric positive definite
    """

    K_P: np.ndarray
    K_D: np.ndarray

    def __post_init__(self):
        for name in ("K_P", "K_D"):
            m = np.atleast_2d(np.asarray(getattr(self, name), dtype=float))
            if m.shape[0] != m.shape[1]:
                raise GainError(f"{name}: expected a square matrix, got shape {m.shape}")
            if not np.allclose(m, m.T, rtol=1e-12, atol=1e-12 * np.abs(m).max()):
                raise GainError(f"{name}: not symmetric (eq. (3.16) needs {name} = {name}^T)")
            eig = np.linalg.eigvalsh(m)
            if eig.min() <= 0:
                raise GainError(f"{name}: not positive definite (smallest eigenvalue "
                                f"{eig.min():.3g}); 3.20 needs {name} > 0")
            object.__setattr__(self, name, m)
        if self.K_P.shape != self.K_D.shape:
            raise GainError(f"K_P {self.K_P.shape} and K_D {self.K_D.shape} differ in size")

    @classmethod
    def diagonal(cls, kp, kd, n: int) -> PDGravity:
        """Diagonal gains, e.g. ``PDGravity.diagonal(225, 21.21, 2)`` eq. (B.13)."""
        return cls(np.eye(n) * kp, np.eye(n) * kd)

    def torque(self, chain: Chain, q, qdot, q_d) -> np.ndarray:
        """Joint torque of the law [N m] at q [rad], qdot [rad/s], q_d [rad]
        (:func:`pd_gravity_torque` with the chain's gravity torque, eq. (3.16))."""
        q, qdot, q_d = (np.asarray(v, dtype=float) for v in (q, qdot, q_d))
        return pd_gravity_torque(self, q, qdot, q_d, chain.gravity_torque(q))

    def storage(self, chain: Chain, q, p, q_d) -> float:
        """H_d of eq. (3.18) [J] at q [rad], momenta p [N m s], q_d [rad]."""
        q, p, q_d = (np.asarray(v, dtype=float) for v in (q, p, q_d))
        e = q_d - q
        return float(0.5 * p @ np.linalg.solve(chain.mass_matrix(q), p)
                     + 0.5 * e @ self.K_P @ e)


def _symbolic(*values) -> bool:
    return any(isinstance(v, (ca.SX, ca.MX)) for v in values)


def _operands(symbolic: bool, *values):
    """The values as CasADi operands (numbers -> DM) when the law is built symbolically,
    else as float arrays: numpy and CasADi operands must not meet in one expression."""
    if symbolic:
        return [v if isinstance(v, (ca.SX, ca.MX, ca.DM)) else ca.DM(np.asarray(v, float))
                for v in values]
    return [np.asarray(v, dtype=float) for v in values]


def pd_gravity_torque(gains: PDGravity, q, qdot, q_d, gravity):
    """Joint torque of the PD + gravity law in the joint reading, eq. (3.16):
    tau = g(q) + K_P (q_d - q) - K_D qdot [N m].

    Parameters
    ----------
    gains : K_P [N m/rad], K_D [N m s/rad]
    q, qdot, q_d : joint angles [rad], velocities [rad/s], reference angles [rad] --
        numpy arrays or CasADi expressions (SX/MX)
    gravity : the gravity torque g(q) the law compensates [N m] (e.g.
        :meth:`~cdhr_design.models.multibody.Chain.gravity_torque`, less what a passive
        pulley pair supplies; zeros for no compensation)

    Returns
    -------
    (n,) numpy array, or a CasADi expression if any argument is one.
    """
    kp, kd, q, qdot, q_d, gravity = _operands(_symbolic(q, qdot, q_d, gravity), gains.K_P,
                                              gains.K_D, q, qdot, q_d, gravity)
    return gravity + kp @ (q_d - q) - kd @ qdot


def pd_gravity_force(gains: PDGravity, q, qdot, q_d, gravity, jacobian,
                     reading: str = "joint"):
    """Cable force differences dF [N] the PD + gravity law commands, eq. (3.16).

    ``reading="joint"``: dF = J_l^-T tau with tau of :func:`pd_gravity_torque`
    (K_P [N m/rad], K_D [N m s/rad]); ``"cable"`` (eq. (3.16) as printed, u = dF):
    dF = J_l^-T g(q) + K_P (q_d - q) - K_D J_l^T qdot (K_P [N/rad], K_D [N s/m]).

    Parameters
    ----------
    gains : K_P, K_D in the units of ``reading``
    q, qdot, q_d : joint angles [rad], velocities [rad/s], reference angles [rad] --
        numpy arrays or CasADi expressions
    gravity : the gravity torque compensated [N m] (see :func:`pd_gravity_torque`)
    jacobian : the cable Jacobian J_l(q) (n, n) [m/rad] at ``q`` (a value, not a function)
    reading : ``"joint"`` or ``"cable"``

    Returns
    -------
    (n,) numpy array, or a CasADi expression if any argument is one.
    """
    if reading not in READINGS:
        raise InputError(f"reading of eq. (3.16): expected one of {READINGS}, got {reading!r}")
    symbolic = _symbolic(q, qdot, q_d, gravity, jacobian)
    solve = ca.solve if symbolic else np.linalg.solve
    kp, kd, q, qdot, q_d, gravity, jl = _operands(symbolic, gains.K_P, gains.K_D, q, qdot,
                                                  q_d, gravity, jacobian)
    if reading == "joint":
        return solve(jl.T, pd_gravity_torque(gains, q, qdot, q_d, gravity))
    return solve(jl.T, gravity) + kp @ (q_d - q) - kd @ (jl.T @ qdot)


def stiffness_for(force_error_N: float, position_error_rad: float, margin: float = 2.0
                  ) -> float:
    """The outer stiffness K_P [N/rad] of eq. (3.16) as printed (u = dF) that turns the force
    error the inner loop is allowed into at most 1/``margin`` of the position error
    allowed: K_P = margin e_dF / e_q.

    In the printed reading a steady force error e_dF [N] of the inner loop (the
    screw-nut friction the feed-forward misses, mostly) leaves the joint e_q = e_dF / K_P
    [rad] from its reference; B.13's 225 N/rad turns the rig's ~2.8 N into 1.2e-2 rad
    (measured), six times Table 3.2's constant-velocity error.  With Table 3.2's
    experimental column (10 N, 2e-3 rad) and ``margin`` 2: 10^4 N/rad.
    """
    for name, v in (("force_error_N", force_error_N), ("position_error_rad",
                                                       position_error_rad),
                    ("margin", margin)):
        if not (np.isfinite(v) and v > 0):
            raise GainError(f"{name}: expected a positive number, got {v!r}")
    return float(margin * force_error_N / position_error_rad)


def outer_gains(n: int, force_error_N: float = 10.0, position_error_rad: float = 2e-3,
                margin: float = 2.0) -> PDGravity:
    """Diagonal outer gains of eq. (3.16) as printed: K_P from :func:`stiffness_for` [N/rad],
    K_D = sqrt(2 K_P) [N s/m] (B.13's own ratio, 21.21 = sqrt(2 x 225)).  Whether the
    cascade is stable with them on the coupled arm is the arm design's verification
    (:mod:`cdhr_design.validation.arm`), not assumed here."""
    kp = stiffness_for(force_error_N, position_error_rad, margin)
    return PDGravity.diagonal(kp, float(np.sqrt(2.0 * kp)), n)


def outer_loop_component(gains: PDGravity, chain: Chain, jacobian, *,
                         name: str = "outer") -> Component:
    """The law (joint reading of eq. (3.16), :func:`pd_gravity_torque`) as an ideal force
    source on the cable anchors, driven by the chain's signals q, qdot (continuous time);
    input q_d [rad].

    Port ``"cables"`` (flow_in: receives -v_j, returns dF = J_l^-T tau [N]); signal
    inputs ``q``, ``qdot``; signals ``tau`` [N m].
    """
    n = chain.n_q
    q, qd = ca.SX.sym(f"{name}_q", n), ca.SX.sym(f"{name}_qd", n)
    q_ref = ca.SX.sym(f"{name}_qref", n)
    v = ca.SX.sym(f"{name}_v", n)
    tau = pd_gravity_torque(gains, q, qd, q_ref, chain.gravity_fn(q))
    dF = ca.solve(jacobian(q).T, tau)                  # xi = J_l^T dF = tau eq. (2.34)
    return component(name, ports=[Port("cables", "flow_in", v, dF, "N", "m/s")],
                     inputs=q_ref, input_names=[f"q_d[{i}]" for i in range(n)],
                     supplied=-ca.dot(dF, v), signal_inputs=[("q", q), ("qdot", qd)],
                     signals=[("tau", tau)], description="PD + gravity compensation eq. (3.16)")
