"""The multibody chain as a power-port component: Hamiltonian form, eqs. (2.33)-(2.35).

States q (joint angles [rad]) and p = M_tot(q) qdot (generalised momenta [N m s]);
port ``"cables"`` (effort_in: dF [N] of each joint's cable pair, returns the anchor
velocities v_j = J_l(q) qdot [m/s]); xi = J_l^T dF eq. (2.34).

    qdot = M_tot^{-1} p
    pdot = J_l^T dF - g(q) + dT/dq |_qdot

with dT/dq = 1/2 qdot^T (dM_tot/dq) qdot, the form of eq. (2.30) that follows from
H = 1/2 p^T M_tot^{-1} p + U(q). ``rotor_inertia`` B [kg] (diagonal, at the anchors)
adds J_l^T B J_l to the chain inertia: the motors' inertia seen through rigid cables.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np

from .multibody import Chain, spd_solve
from .ports import Component, Port, component


def chain_component(chain: Chain, jacobian: Callable, *, rotor_inertia=None,
                    extra_torque: bool = False, name: str = "chain") -> Component:
    """Build the chain component.

    Parameters
    ----------
    chain : Chain
        Rigid multibody chain (M, g, dT/dq, U, forward kinematics).
    jacobian : callable
        q -> J_l(q) [m/rad] (see :mod:`cdhr_design.models.routing`).
    rotor_inertia : array_like, optional
        Reflected actuator inertia at the anchors J_m / N_t^2 [kg], lumped into the chain
        (rigid cables only).
    extra_torque : bool
        Add a second port ``"torque"`` (effort_in: joint torques [N m], returns qdot
        [rad/s]) for passive elements acting directly on the joints (pulleys, springs).
    name : str
        Component name.

    Returns
    -------
    Component
        Signals ``q`` [rad], ``qdot`` [rad/s], ``v_j`` [m/s], ``gravity`` g(q) [N m],
        ``ee`` end-effector position [m].
    """
    n = chain.n_q
    q = ca.SX.sym(f"{name}_q", n)
    p = ca.SX.sym(f"{name}_p", n)
    dF = ca.SX.sym(f"{name}_dF", n)
    jl = jacobian(q)
    m = chain.mass_matrix_fn(q)
    if rotor_inertia is not None:
        b = ca.diag(ca.DM(np.broadcast_to(np.asarray(rotor_inertia, float), (n,))))
        m = m + jl.T @ b @ jl
    qdot = spd_solve(m, p)          # symbolic LDL^T: M is symmetric positive definite
    w = ca.SX.sym("w", n)
    dtdq = chain.dTdq_fn(q, qdot)
    if rotor_inertia is not None:
        jw = jacobian(q) @ w
        extra = ca.gradient(0.5 * ca.dot(jw, b @ jw), q)
        dtdq = dtdq + ca.substitute(extra, w, qdot)
    xi = jl.T @ dF
    ports = [Port("cables", "effort_in", dF, jl @ qdot, "N", "m/s")]
    if extra_torque:
        tau = ca.SX.sym(f"{name}_tau", n)
        xi = xi + tau
        ports.append(Port("torque", "effort_in", tau, qdot, "N m", "rad/s"))
    pdot = xi - chain.gravity_fn(q) + dtdq
    energy = 0.5 * ca.dot(p, qdot) + chain.potential_fn(q)
    frames = chain.fk(q)
    frames = [frames] if isinstance(frames, ca.SX) else list(frames)
    ee = frames[-1][:3, 3]
    return component(
        name, states=ca.vertcat(q, p),
        state_names=[f"q[{i}]" for i in range(n)] + [f"p[{i}]" for i in range(n)],
        state_derivative=ca.vertcat(qdot, pdot), energy=energy, ports=ports,
        signals=[("q", q), ("qdot", qdot), ("v_j", jl @ qdot),
                 ("gravity", chain.gravity_fn(q)), ("ee", ee)],
        description=f"{n}-joint Hamiltonian chain eq. (2.35)")
