"""Outer loop PD + gravity (3.16): gain checks, and the Lyapunov function H_d (3.18)
decreasing along the nonlinear two-link model with dH_d/dt = -qdot^T K_D qdot (3.20)."""

from __future__ import annotations

import numpy as np
import pytest

from cdhr_design import params
from cdhr_design.models import cable as cab
from cdhr_design.models.joint_chain import chain_component
from cdhr_design.models.ports import assemble
from cdhr_design.models.robots import chain_of
from cdhr_design.models.routing import jacobian_for
from cdhr_design.simulation import simulate
from cdhr_design.synthesis.outer import GainError, PDGravity, outer_loop_component

ROBOT = params.load_robot("two_link_rig")


def _closed_loop(gains):
    chain = chain_of(ROBOT)
    jl = jacobian_for(ROBOT)
    parts = [outer_loop_component(gains, chain, jl),
             cab.cable_pair(2, length=ROBOT.cables.length, preload=ROBOT.cables.preload,
                            K1=1.0, kind="rigid"),
             chain_component(chain, jl)]
    sys_ = assemble("outer", parts, bonds=[("outer.cables", "cables.actuator"),
                                           ("cables.joint", "chain.cables")],
                    links=[("chain.q", "outer.q"), ("chain.qdot", "outer.qdot")])
    return sys_, chain


def test_b13_gains_are_accepted_and_bad_gains_refused():
    g = PDGravity.diagonal(225.0, 21.21, 2)          # B.13
    assert g.K_P[0, 0] == 225.0
    with pytest.raises(GainError, match="K_D: not positive definite"):
        PDGravity(np.eye(2) * 225, np.diag([21.21, -1.0]))
    with pytest.raises(GainError, match="K_P: not symmetric"):
        PDGravity(np.array([[225.0, 1.0], [0.0, 225.0]]), np.eye(2))


def test_lyapunov_function_decreases_on_the_nonlinear_model():
    gains = PDGravity.diagonal(225.0, 21.21, 2)
    sys_, chain = _closed_loop(gains)
    q_d = np.array([-np.pi / 2 + np.pi / 6, np.pi / 6])      # 30 deg up on both joints
    x0 = np.zeros(sys_.nx)
    x0[sys_.state_index("chain.q[0]")] = -np.pi / 2
    res = simulate(sys_, 3.0, x0=x0, inputs=q_d, rate=1000.0, rtol=1e-10, atol=1e-12)
    q = res.output("chain.q")
    qd = res.output("chain.qdot")
    p = res.x[:, [sys_.state_index("chain.p[0]"), sys_.state_index("chain.p[1]")]]
    hd = np.array([gains.storage(chain, qi, pi, q_d) for qi, pi in zip(q, p, strict=True)])
    assert hd[0] > 1.0
    assert np.all(np.diff(hd) <= 1e-9 * hd[0])               # non-increasing
    np.testing.assert_allclose(q[-1], q_d, atol=1e-3)        # converges to q_d
    # 3.20: dH_d/dt = -qdot^T K_D qdot along the run (central differences, after the
    # first 50 ms whose millisecond transient a 1 kHz difference does not resolve)
    dt = np.diff(res.t)[0]
    dhd = (hd[2:] - hd[:-2]) / (2 * dt)
    ref = -np.einsum("ij,jk,ik->i", qd[1:-1], gains.K_D, qd[1:-1])
    late = res.t[1:-1] > 0.05
    scale = np.abs(ref).max()
    np.testing.assert_allclose(dhd[late], ref[late], atol=1e-3 * scale)


def _static_design(reading, gains):
    from cdhr_design.validation.design import CascadeDesign, InnerController

    inner = tuple(InnerController(j, np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)),
                                  np.array([[1.0]]), 1 / 200.0) for j in (5, 6))
    return CascadeDesign(robot=ROBOT, inner=inner, outer=gains, outer_reading=reading)


@pytest.mark.parametrize("reading", ["cable", "joint"])
def test_the_cascade_outer_law_is_the_one_eq_3_16(reading):
    """The validator's cascade computes its force references with the one 3.16 of
    synthesis.outer: at random states its CasADi expression, the numpy evaluation of
    pd_gravity_force and the law written out here agree (non-diagonal gains, so a
    transposed gain or Jacobian shows)."""
    import casadi as ca

    from cdhr_design.synthesis.outer import pd_gravity_force, pd_gravity_torque
    from cdhr_design.validation.cascade import CascadeController

    gains = PDGravity(np.array([[300.0, 40.0], [40.0, 200.0]]),
                      np.array([[20.0, -3.0], [-3.0, 15.0]]))
    ctrl = CascadeController(_static_design(reading, gains))
    q, qd, q_d = (ca.SX.sym(n, 2) for n in ("q", "qd", "q_d"))
    law = ca.Function("law", [q, qd, q_d], [ctrl.force_reference_expr(q, qd, q_d)])
    chain, jl = chain_of(ROBOT), jacobian_for(ROBOT)
    rng = np.random.default_rng(16)
    for _ in range(20):
        qv, qdv, qrv = rng.uniform(-1.5, 1.5, 2), rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 2)
        g = chain.gravity_torque(qv)
        J = np.asarray(jl(qv), float)
        cascade = np.asarray(law(qv, qdv, qrv), float).ravel()
        numeric = pd_gravity_force(gains, qv, qdv, qrv, g, J, reading=reading)
        if reading == "joint":
            tau = g + gains.K_P @ (qrv - qv) - gains.K_D @ qdv
            by_hand = np.linalg.solve(J.T, tau)
            np.testing.assert_allclose(pd_gravity_torque(gains, qv, qdv, qrv, g), tau,
                                       rtol=1e-12)
            np.testing.assert_allclose(gains.torque(chain, qv, qdv, qrv), tau, rtol=1e-12)
        else:
            by_hand = (np.linalg.solve(J.T, g) + gains.K_P @ (qrv - qv)
                       - gains.K_D @ (J.T @ qdv))
        np.testing.assert_allclose(numeric, by_hand, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(cascade, by_hand, rtol=1e-10, atol=1e-9)


def test_an_unknown_reading_is_refused():
    from cdhr_design.errors import InputError
    from cdhr_design.synthesis.outer import pd_gravity_force

    with pytest.raises(InputError, match=r"reading of eq. \(3.16\)"):
        pd_gravity_force(PDGravity.diagonal(1.0, 1.0, 2), np.zeros(2), np.zeros(2),
                         np.zeros(2), np.zeros(2), np.eye(2), reading="task")
