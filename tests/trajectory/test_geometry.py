"""The one link-geometry module (cdhr_design.trajectory.geometry) and the one J_l
(Routing.jacobian), each against an independent computation: explicit Denavit-Hartenberg
products written out here, a bounded scalar minimisation for the point-to-segment
distance, central differences of the anchor displacement of eq. (5.7) for J_l."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from cdhr_design.models.robots import chain_of
from cdhr_design.models.routing import anchor_displacement, jacobian_for
from cdhr_design.params import load_robot
from cdhr_design.trajectory import geometry

ROBOTS = ("planar6_ansaldo", "two_link_rig", "spatial5_concept")


def dh(convention, a, alpha, d, theta):
    """One DH transform (standard: Rz Tz Tx Rx; modified: Rx Tx Rz Tz)."""
    def rz(t):
        return np.array([[np.cos(t), -np.sin(t), 0, 0], [np.sin(t), np.cos(t), 0, 0],
                         [0, 0, 1, 0], [0, 0, 0, 1]])

    def rx(t):
        return np.array([[1, 0, 0, 0], [0, np.cos(t), -np.sin(t), 0],
                         [0, np.sin(t), np.cos(t), 0], [0, 0, 0, 1]])

    def tr(x, y, z):
        m = np.eye(4)
        m[:3, 3] = (x, y, z)
        return m

    if convention == "modified":
        return rx(alpha) @ tr(a, 0, 0) @ rz(theta) @ tr(0, 0, d)
    return rz(theta) @ tr(0, 0, d) @ tr(a, 0, 0) @ rx(alpha)


def origins_by_hand(robot, q, base):
    k = robot.kinematics
    jmap = np.eye(len(k.a)) if k.joint_map is None else np.asarray(k.joint_map, float)
    theta = np.asarray(k.theta_offset, float) + jmap @ q
    pose, pts = np.eye(4), [np.zeros(3)]
    for i in range(len(k.a)):
        pose = pose @ dh(k.convention, k.a[i], k.alpha[i], k.d[i], theta[i])
        pts.append(pose[:3, 3])
    if k.tool is not None:
        pts.append((pose @ dh(k.convention, *k.tool))[:3, 3])
    pts = np.array(pts)
    return pts @ base[:3, :3].T + base[:3, 3]


def random_base(rng):
    a, b, c = rng.uniform(-np.pi, np.pi, 3)
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rx = np.array([[1, 0, 0], [0, np.cos(c), -np.sin(c)], [0, np.sin(c), np.cos(c)]])
    base = np.eye(4)
    base[:3, :3] = rz @ ry @ rx
    base[:3, 3] = rng.normal(size=3)
    return base


@pytest.mark.parametrize("name", ROBOTS)
def test_frame_origins_equal_the_dh_products(name):
    """Numeric and symbolic world-frame points equal the DH products written out here
    (to 1e-12 m), for random joint angles and a random base pose."""
    robot = load_robot(name)
    chain = chain_of(robot)
    rng = np.random.default_rng(7)
    qs = ca.SX.sym("q", chain.n_q)
    for _ in range(3):
        q = rng.uniform(-1.0, 1.0, chain.n_q)
        base = random_base(rng)
        want = origins_by_hand(robot, q, base)
        got = geometry.frame_origins(chain, q, base)
        assert got.shape == want.shape
        np.testing.assert_allclose(got, want, atol=1e-12)
        sym = geometry.frame_origins(chain, qs, base)
        fun = ca.Function("p", [qs], [ca.horzcat(*sym)])
        np.testing.assert_allclose(np.asarray(fun(q)).T, want, atol=1e-12)


@pytest.mark.parametrize("name", ROBOTS)
def test_link_kinematics_points_and_lengths(name):
    """The kept link points are distinct DH origins; their link lengths are the
    distances between consecutive ones at any q, and the Jacobian matches central
    differences of the points (1e-6 relative)."""
    robot = load_robot(name)
    chain = chain_of(robot)
    rng = np.random.default_rng(3)
    base = random_base(rng)
    kin = geometry.link_kinematics(chain, base)
    keep, lengths = geometry.distinct_frames(chain)
    assert kin.frames == tuple(k - 1 for k in keep)
    q = rng.uniform(-1.0, 1.0, chain.n_q)
    by_hand = origins_by_hand(robot, q, base)[list(keep)]
    pts, jac = kin.evaluate(q)
    np.testing.assert_allclose(pts, by_hand, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(np.diff(pts, axis=0), axis=1), lengths,
                               atol=1e-12)
    assert np.all(lengths > 1e-9)
    eps = 1e-6
    for j in range(chain.n_q):
        dq = np.zeros(chain.n_q)
        dq[j] = eps
        fd = (origins_by_hand(robot, q + dq, base) - origins_by_hand(robot, q - dq, base))
        fd = fd[list(keep)] / (2 * eps)
        np.testing.assert_allclose(jac[:, :, j], fd, atol=1e-6 * max(1.0, np.abs(fd).max()))


def brute_distance(a, b, p):
    res = minimize_scalar(lambda s: np.linalg.norm(a + s * (b - a) - p), bounds=(0, 1),
                          method="bounded", options={"xatol": 1e-12})
    return min(res.fun, np.linalg.norm(a - p), np.linalg.norm(b - p))


def test_segment_distance_against_a_minimisation():
    """Closed-form distance (numeric and CasADi) against a bounded minimisation over the
    segment parameter, for points beside the segment and beyond both ends; a zero-length
    segment is the distance to its point."""
    rng = np.random.default_rng(11)
    sa, sb, sp = (ca.SX.sym(n, 3) for n in "abp")
    sq = ca.Function("d2", [sa, sb, sp], [geometry.segment_distance_sq(sa, sb, sp)])
    for _ in range(50):
        a, b = rng.normal(size=3), rng.normal(size=3)
        p = a + rng.uniform(-1.0, 2.0) * (b - a) + rng.normal(scale=0.5, size=3)
        want = brute_distance(a, b, p)
        assert geometry.segment_distance(a, b, p) == pytest.approx(want, abs=1e-9)
        assert float(np.sqrt(float(sq(a, b, p)))) == pytest.approx(want, abs=1e-9)
        s, c = geometry.segment_closest_point(a, b, p)
        assert 0.0 <= s <= 1.0
        assert np.linalg.norm(c - p) == pytest.approx(want, abs=1e-9)
    a = np.array([1.0, 2.0, 3.0])
    assert geometry.segment_distance(a, a, np.zeros(3)) == pytest.approx(np.linalg.norm(a))
    assert geometry.segment_closest_point(a, a, np.zeros(3))[0] == 0.0


@pytest.mark.parametrize("name", ROBOTS)
def test_one_cable_jacobian(name):
    """J_l of the parameters (numpy, no CasADi), of the routing module (numeric and
    symbolic) agree, and for a coupled routing J_l = dL/dq of eq. (5.7) (central
    differences, 1e-8 m/rad)."""
    robot = load_robot(name)
    rng = np.random.default_rng(5)
    q = rng.uniform(-1.0, 1.0, robot.n_joints)
    jl = robot.cable_jacobian_matrix(q)
    assert isinstance(jl, np.ndarray) and jl.shape == (robot.n_joints,) * 2
    fn = jacobian_for(robot)
    np.testing.assert_array_equal(np.asarray(fn(q), float), jl)
    qs = ca.SX.sym("q", robot.n_joints)
    sym = ca.Function("jl", [qs], [fn(qs)])
    np.testing.assert_allclose(np.asarray(sym(q)), jl, atol=1e-15)
    if robot.routing.kind == "coupled":
        eps = 1e-6
        fd = np.column_stack([
            (anchor_displacement(robot.routing.coupling, q + eps * e)
             - anchor_displacement(robot.routing.coupling, q - eps * e)) / (2 * eps)
            for e in np.eye(robot.n_joints)])
        np.testing.assert_allclose(jl, fd, atol=1e-8)
    else:
        np.testing.assert_allclose(jl, np.diag(robot.routing.radius))


def test_params_import_does_not_load_casadi():
    """The parameters' J_l is numpy only: importing cdhr_design.params and evaluating
    cable_jacobian_matrix does not import CasADi."""
    import subprocess
    import sys

    code = ("import sys; from cdhr_design.params import load_robot; "
            "r = load_robot('spatial5_concept'); r.cable_jacobian_matrix([0.1] * r.n_joints); "
            "print('casadi' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
