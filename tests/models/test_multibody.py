"""Tests of :mod:`cdhr_design.models.multibody` against pinocchio and physical identities.

The pinocchio reference is built here, independently of the module, as a chain of
``JointModelRZ`` joints. For the standard (distal) DH convention the fixed part of row ``i``,
``F_i = TransZ(d_i) TransX(a_i) RotX(alpha_i)``, comes after the joint rotation, so it is the
``jointPlacement`` of joint ``i + 1`` (joint 0 sits at the base), and the body frame of
pinocchio's joint ``i`` is the DH frame ``i`` times ``F_i^{-1}``: link com and inertia are
mapped into the joint frame with ``F_i`` and the DH frame pose is ``oMi[i + 1] F_i``. For the
modified (proximal) convention the fixed part ``RotX(alpha) TransX(a) TransZ(d)`` precedes the
rotation (``TransZ`` commutes with ``RotZ``), so it is the joint's own placement and the body
frame is the DH frame.
"""

from __future__ import annotations

import casadi as ca
import hypothesis.extra.numpy as hnp
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdhr_design.models.multibody import Chain

TOL = 1e-9
G = (0.0, 0.0, -9.81)


# ---------------------------------------------------------------------------------------------
# reference helpers (numpy / pinocchio only)
# ---------------------------------------------------------------------------------------------
def _rx(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _tr(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = (x, y, z)
    return out


def _dh_transform(row: np.ndarray, theta: float, convention: str) -> np.ndarray:
    """Textbook DH transform of one row with joint angle ``theta`` (rad)."""
    a, alpha, d, _ = row
    if convention == "standard":
        return _rz(theta) @ _tr(z=d) @ _tr(x=a) @ _rx(alpha)
    return _rx(alpha) @ _tr(x=a) @ _rz(theta) @ _tr(z=d)


def _dh_fk(dh: np.ndarray, convention: str, theta: np.ndarray, tool=None) -> list[np.ndarray]:
    """Poses of all DH frames by multiplying the textbook row transforms."""
    pose = np.eye(4)
    out = []
    for row, th in zip(dh, theta, strict=True):
        pose = pose @ _dh_transform(row, th, convention)
        out.append(pose)
    if tool is not None:
        out.append(pose @ tool)
    return out


def _pin_model(dh, convention, mass, com, inertia, gravity):
    """Equivalent pinocchio model; returns it with the joint-to-DH-frame offsets ``F_i``."""
    model = pin.Model()
    model.gravity.linear = np.asarray(gravity, dtype=float)
    parent = 0
    prev_post = np.eye(4)
    posts = []
    for i, (a, alpha, d, _) in enumerate(np.asarray(dh, dtype=float)):
        if convention == "standard":
            placement = prev_post
            post = _tr(z=d) @ _tr(x=a) @ _rx(alpha)
        else:
            placement = _rx(alpha) @ _tr(x=a) @ _tr(z=d)
            post = np.eye(4)
        jid = model.addJoint(
            parent, pin.JointModelRZ(), pin.SE3(placement[:3, :3], placement[:3, 3]), f"j{i}"
        )
        rot, p = post[:3, :3], post[:3, 3]
        body = pin.Inertia(
            float(mass[i]), rot @ np.asarray(com[i]) + p, rot @ np.asarray(inertia[i]) @ rot.T
        )
        model.appendBodyToJoint(jid, body, pin.SE3.Identity())
        parent = jid
        prev_post = post
        posts.append(post)
    return model, posts


class _PinRef:
    """Pinocchio reference quantities of a chain in its generalised coordinates ``q``."""

    def __init__(self, chain: Chain) -> None:
        self.chain = chain
        self.model, self.posts = _pin_model(
            chain.dh, chain.convention, chain.mass, chain.com, chain.inertia, chain.gravity
        )
        self.data = self.model.createData()
        self.e = chain.joint_map
        self.off = chain.dh[:, 3]

    def rows(self, q, qd=None):
        qr = self.off + self.e @ q
        return qr if qd is None else (qr, self.e @ qd)

    def mass_matrix(self, q):
        m = pin.crba(self.model, self.data, self.rows(q)).copy()
        m = np.triu(m) + np.triu(m, 1).T
        return self.e.T @ m @ self.e

    def gravity(self, q):
        return self.e.T @ pin.computeGeneralizedGravity(self.model, self.data, self.rows(q))

    def coriolis(self, q, qd):
        qr, vr = self.rows(q, qd)
        nle = pin.nonLinearEffects(self.model, self.data, qr, vr).copy()
        g = pin.computeGeneralizedGravity(self.model, self.data, qr).copy()
        return self.e.T @ (nle - g)

    def rnea(self, q, qd, qdd):
        qr, vr = self.rows(q, qd)
        return self.e.T @ pin.rnea(self.model, self.data, qr, vr, self.e @ qdd)

    def forward_dynamics(self, q, qd, tau):
        if self.chain.aba_is_articulated:
            return pin.aba(self.model, self.data, self.rows(q), self.e @ qd, tau).copy()
        rhs = tau - self.coriolis(q, qd) - self.gravity(q)
        return np.linalg.solve(self.mass_matrix(q), rhs)

    def frame_poses(self, q):
        pin.forwardKinematics(self.model, self.data, self.rows(q))
        out = [self.data.oMi[i + 1].homogeneous @ post for i, post in enumerate(self.posts)]
        if self.chain.tool is not None:
            out.append(out[-1] @ self.chain.tool)
        return out


def _close(actual, desired, tol: float = TOL, what: str = "") -> None:
    """Absolute tolerance ``tol``, relative for entries larger than one."""
    actual = np.asarray(actual, dtype=float)
    desired = np.asarray(desired, dtype=float)
    if actual.shape != desired.shape and actual.size == desired.size:
        actual = actual.reshape(desired.shape)  # casadi column vs numpy 1-d
    scale = max(1.0, float(np.max(np.abs(desired))))
    np.testing.assert_allclose(actual, desired, rtol=0.0, atol=tol * scale, err_msg=what)


def _compare_with_pinocchio(chain: Chain, q, qd, qdd, tau) -> None:
    ref = _PinRef(chain)
    _close(chain.mass_matrix(q), ref.mass_matrix(q), what="M")
    _close(chain.gravity_torque(q), ref.gravity(q), what="g")
    _close(chain.coriolis_torque(q, qd), ref.coriolis(q, qd), what="C qd")
    _close(chain.inverse_dynamics(q, qd, qdd), ref.rnea(q, qd, qdd), what="rnea")
    _close(chain.forward_dynamics(q, qd, tau), ref.forward_dynamics(q, qd, tau), what="aba")
    poses = chain.frame_poses(q)
    pin_poses = ref.frame_poses(q)
    dh_poses = _dh_fk(chain.dh, chain.convention, ref.rows(q), chain.tool)
    assert len(poses) == len(pin_poses) == len(dh_poses) == chain.n_frames
    for k, (t_c, t_p, t_d) in enumerate(zip(poses, pin_poses, dh_poses, strict=True)):
        _close(t_c, t_p, what=f"fk vs pinocchio, frame {k}")
        _close(t_c, t_d, what=f"fk vs DH product, frame {k}")


# ---------------------------------------------------------------------------------------------
# the two robots of the project
# ---------------------------------------------------------------------------------------------
def _planar_prototype() -> Chain:
    dh = [(0.0, np.pi / 2, 0.0, 0.0)] + [(0.5, 0.0, 0.0, 0.0)] * 5
    mass = [2.16, 2.16, 1.55, 1.55, 1.3, 1.3]
    com_x = [0.197, 0.197, 0.170, 0.170, 0.136, 0.136]
    izz = [0.067, 0.067, 0.043, 0.043, 0.030, 0.030]
    com = [(c, 0.0, 0.0) for c in com_x]
    inertia = [np.diag([0.1 * z, z, z]) for z in izz]
    return Chain.from_dh(dh, "modified", mass, com, inertia, G, tool=_tr(x=0.5))


_SPATIAL_DH = [
    (0.0, np.pi / 2, 0.0, 0.0),
    (0.150, 0.0, 0.0, 0.0),
    (0.350, -np.pi / 2, 0.0, 0.0),
    (0.150, 0.0, 0.0, 0.0),
    (0.350, np.pi / 2, 0.0, 0.0),
    (0.150, 0.0, 0.0, 0.0),
    (0.350, -np.pi / 2, 0.0, 0.0),
    (0.150, 0.0, 0.0, 0.0),
    (0.350, np.pi / 2, 0.0, 0.0),
    (0.150, 0.0, 0.0, 0.0),
]


def _spatial_concept(with_map: bool = True) -> Chain:
    n = len(_SPATIAL_DH)
    mass = [0.806 if i % 2 == 0 else 0.217 for i in range(n)]
    # standard DH: link i runs from the origin of frame i-1, at (-a, 0, 0) in frame i
    com = [(-0.5 * row[0], 0.0, 0.01) for row in _SPATIAL_DH]
    inertia = []
    for m, row in zip(mass, _SPATIAL_DH, strict=True):
        r, length = 0.03, max(row[0], 0.05)
        ixx = 0.5 * m * r**2
        iyy = m * (3 * r**2 + length**2) / 12
        inertia.append(np.diag([ixx, iyy, iyy]))
    e = None
    if with_map:
        e = np.zeros((n, n // 2))
        for k in range(n // 2):
            e[2 * k, k] = e[2 * k + 1, k] = 1.0
    return Chain.from_dh(_SPATIAL_DH, "standard", mass, com, inertia, G, joint_map=e)


@pytest.fixture(scope="module")
def planar() -> Chain:
    return _planar_prototype()


@pytest.fixture(scope="module")
def spatial() -> Chain:
    return _spatial_concept()


def _random_state(rng: np.random.Generator, n: int):
    return (
        rng.uniform(-np.pi, np.pi, n),
        rng.uniform(-2.0, 2.0, n),
        rng.uniform(-5.0, 5.0, n),
        rng.uniform(-20.0, 20.0, n),
    )


def test_planar_prototype_against_pinocchio(planar: Chain) -> None:
    assert planar.n_q == planar.n_rows == 6
    assert planar.aba_is_articulated
    rng = np.random.default_rng(1)
    for _ in range(10):
        _compare_with_pinocchio(planar, *_random_state(rng, 6))


def test_planar_prototype_is_planar(planar: Chain) -> None:
    """All joint axes are horizontal (base -y), so every frame stays in the x-z plane."""
    q = np.random.default_rng(2).uniform(-np.pi, np.pi, 6)
    for pose in planar.frame_poses(q):
        assert abs(pose[1, 3]) < 1e-12
    # stretched out along base x at q = 0: five 0.5 m links plus the 0.5 m tool
    tool = planar.frame_poses(np.zeros(6))[-1]
    _close(tool[:3, 3], (3.0, 0.0, 0.0))


def test_spatial_concept_joint_map_against_pinocchio(spatial: Chain) -> None:
    assert (spatial.n_q, spatial.n_rows) == (5, 10)
    assert not spatial.aba_is_articulated
    rng = np.random.default_rng(3)
    for _ in range(10):
        _compare_with_pinocchio(spatial, *_random_state(rng, 5))


def test_spatial_concept_rows_against_pinocchio_aba() -> None:
    """The 10-row spatial chain without joint map uses the articulated-body algorithm."""
    chain = _spatial_concept(with_map=False)
    assert chain.aba_is_articulated
    rng = np.random.default_rng(4)
    for _ in range(5):
        _compare_with_pinocchio(chain, *_random_state(rng, 10))


def test_joint_map_equals_projected_row_dynamics(spatial: Chain) -> None:
    rows = _spatial_concept(with_map=False)
    e = spatial.joint_map
    rng = np.random.default_rng(5)
    q, qd, qdd, _ = _random_state(rng, 5)
    _close(spatial.mass_matrix(q), e.T @ rows.mass_matrix(e @ q) @ e)
    _close(spatial.gravity_torque(q), e.T @ rows.gravity_torque(e @ q))
    _close(spatial.coriolis_torque(q, qd), e.T @ rows.coriolis_torque(e @ q, e @ qd))
    tau_rows = rows.inverse_dynamics(e @ q, e @ qd, e @ qdd)
    _close(spatial.inverse_dynamics(q, qd, qdd), e.T @ tau_rows)


# ---------------------------------------------------------------------------------------------
# random chains (hypothesis)
# ---------------------------------------------------------------------------------------------
def _unit(shape):
    return hnp.arrays(
        np.float64, shape, elements=st.floats(-1.0, 1.0, allow_subnormal=False, width=64)
    )


@st.composite
def _random_chain(draw, convention: str):
    n = draw(st.integers(2, 7))
    u = draw(_unit((n, 4)))
    dh = u * np.array([0.4, np.pi, 0.4, np.pi])
    mass = 1.6 + 1.4 * draw(_unit((n,)))  # 0.2 .. 3 kg
    com = 0.3 * draw(_unit((n, 3)))
    spread = 0.0275 + 0.0225 * draw(_unit((n, 3)))  # second moments per kg, m^2
    quat = draw(_unit((n, 4)))
    inertia = []
    for i in range(n):
        sigma = mass[i] * np.diag(spread[i])
        principal = np.trace(sigma) * np.eye(3) - sigma  # physically consistent moments
        qv = quat[i]
        if np.linalg.norm(qv) < 0.1:
            qv = np.array([1.0, 0.0, 0.0, 0.0])
        rot = pin.Quaternion(*(qv / np.linalg.norm(qv))).toRotationMatrix()
        inertia.append(rot @ principal @ rot.T)
    gravity = 9.81 * draw(_unit((3,)))
    tool = None
    if draw(st.booleans()):
        tool = _tr(*(0.2 * draw(_unit((3,))))) @ _rz(1.0) @ _rx(0.5)
    chain = Chain.from_dh(dh, convention, mass, com, np.array(inertia), gravity, tool=tool)
    state = (
        np.pi * draw(_unit((n,))),
        2.0 * draw(_unit((n,))),
        5.0 * draw(_unit((n,))),
        20.0 * draw(_unit((n,))),
    )
    return chain, state


_HYP = settings(
    max_examples=20,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@pytest.mark.parametrize("convention", ["standard", "modified"])
@_HYP
@given(data=st.data())
def test_random_chain_against_pinocchio(convention: str, data) -> None:
    chain, state = data.draw(_random_chain(convention))
    _compare_with_pinocchio(chain, *state)


@pytest.mark.parametrize("convention", ["standard", "modified"])
@_HYP
@given(data=st.data())
def test_random_chain_mass_matrix_spd(convention: str, data) -> None:
    chain, (q, *_) = data.draw(_random_chain(convention))
    m = chain.mass_matrix(q)
    np.testing.assert_array_equal(m, m.T)
    assert np.min(np.linalg.eigvalsh(m)) > 0.0


# ---------------------------------------------------------------------------------------------
# energy identities
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module", params=["planar", "spatial", "random-standard"])
def any_chain(request) -> Chain:
    if request.param == "planar":
        return _planar_prototype()
    if request.param == "spatial":
        return _spatial_concept()
    rng = np.random.default_rng(7)
    n = 5
    dh = np.column_stack(
        [
            rng.uniform(-0.4, 0.4, n),
            rng.uniform(-3, 3, n),
            rng.uniform(-0.4, 0.4, n),
            rng.uniform(-3, 3, n),
        ]
    )
    inertia = np.array([np.diag(rng.uniform(0.02, 0.05, 3)) for _ in range(n)])
    return Chain.from_dh(
        dh,
        "standard",
        rng.uniform(0.5, 2, n),
        rng.uniform(-0.2, 0.2, (n, 3)),
        inertia,
        (0.3, -1.0, -9.7),
    )


def test_mass_matrix_spd_at_random_q(any_chain: Chain) -> None:
    rng = np.random.default_rng(8)
    for _ in range(20):
        m = any_chain.mass_matrix(rng.uniform(-np.pi, np.pi, any_chain.n_q))
        np.testing.assert_array_equal(m, m.T)
        assert np.min(np.linalg.eigvalsh(m)) > 0.0


def test_dTdq_against_finite_differences(any_chain: Chain) -> None:
    rng = np.random.default_rng(9)
    n = any_chain.n_q
    h = 1e-6
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, n)
        qd = rng.uniform(-2, 2, n)

        def kinetic(qq, qd=qd):
            return 0.5 * qd @ any_chain.mass_matrix(qq) @ qd

        fd = np.array([(kinetic(q + h * e) - kinetic(q - h * e)) / (2 * h) for e in np.eye(n)])
        dtdq = np.array(any_chain.dTdq_fn(q, qd)).reshape(-1)
        _close(dtdq, fd, tol=1e-6)


def test_dTdq_equals_mdot_qd_minus_coriolis(any_chain: Chain) -> None:
    """dT/dq = Mdot qd - C qd with Mdot qd as a directional derivative of M(q) w along qd."""
    n = any_chain.n_q
    q = ca.SX.sym("q", n)
    qd = ca.SX.sym("qd", n)
    w = ca.SX.sym("w", n)
    mw = ca.mtimes(any_chain.mass_matrix_fn(q), w)
    mdot_qd = ca.substitute(ca.jtimes(mw, q, qd), w, qd)
    f = ca.Function("f", [q, qd], [mdot_qd - any_chain.coriolis_fn(q, qd)])
    rng = np.random.default_rng(10)
    for _ in range(5):
        qv, qdv = rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n)
        _close(any_chain.dTdq_fn(qv, qdv), f(qv, qdv))


def test_potential_gradient_is_gravity_torque(any_chain: Chain) -> None:
    n = any_chain.n_q
    q = ca.SX.sym("q", n)
    grad = ca.Function("grad", [q], [ca.gradient(any_chain.potential_fn(q), q)])
    rng = np.random.default_rng(11)
    for _ in range(10):
        qv = rng.uniform(-np.pi, np.pi, n)
        _close(grad(qv), any_chain.gravity_fn(qv))


def test_coriolis_is_rnea_without_gravity_and_acceleration(any_chain: Chain) -> None:
    rng = np.random.default_rng(12)
    n = any_chain.n_q
    q, qd, qdd, _ = _random_state(rng, n)
    m = any_chain.mass_matrix(q)
    tau = any_chain.inverse_dynamics(q, qd, qdd)
    _close(tau, m @ qdd + any_chain.coriolis_torque(q, qd) + any_chain.gravity_torque(q))
    # forward and inverse dynamics are inverse to each other
    _close(any_chain.forward_dynamics(q, qd, tau), qdd, tol=1e-8)


def _power_balance(chain: Chain):
    n = chain.n_q
    q, p, xi = ca.SX.sym("q", n), ca.SX.sym("p", n), ca.SX.sym("xi", n)
    qdot, pdot = chain.momentum_dynamics(q, p, xi)
    ham = chain.kinetic_energy(q, p) + chain.potential_fn(q)
    dhq, dhp = ca.gradient(ham, q), ca.gradient(ham, p)
    h_dot = ca.dot(dhq, qdot) + ca.dot(dhp, pdot)
    scale = ca.dot(ca.fabs(dhq), ca.fabs(qdot)) + ca.dot(ca.fabs(dhp), ca.fabs(pdot))
    return ca.Function("power", [q, p, xi], [h_dot, scale, qdot, dhp])


def test_momentum_dynamics_conserves_energy(any_chain: Chain) -> None:
    power = _power_balance(any_chain)
    rng = np.random.default_rng(13)
    n = any_chain.n_q
    for _ in range(10):
        q, qd, _, xi = _random_state(rng, n)
        p = any_chain.mass_matrix(q) @ qd
        h_dot, scale, qdot, dhp = (np.array(v).reshape(-1) for v in power(q, p, np.zeros(n)))
        _close(qdot, qd)  # qdot = M^-1 p
        _close(dhp, qd)  # dH/dp = qdot
        assert abs(h_dot[0]) <= 1e-9 * max(1.0, scale[0])
        # with an input the stored energy changes by the supplied power xi . qdot
        h_dot_xi = float(power(q, p, xi)[0])
        assert abs(h_dot_xi - xi @ qd) <= 1e-9 * max(1.0, scale[0], abs(xi) @ abs(qd))


def test_momentum_dynamics_matches_lagrangian_form(any_chain: Chain) -> None:
    """pdot = d/dt (M qdot) = Mdot qdot + M qddot along the Lagrangian solution."""
    n = any_chain.n_q
    q, p, xi = ca.SX.sym("q", n), ca.SX.sym("p", n), ca.SX.sym("xi", n)
    qdot, pdot = any_chain.momentum_dynamics(q, p, xi)
    f = ca.Function("hd", [q, p, xi], [qdot, pdot])
    qs, vs = ca.SX.sym("q", n), ca.SX.sym("v", n)
    mdot_v = ca.Function(
        "mdv", [qs, vs], [ca.jtimes(ca.mtimes(any_chain.mass_matrix_fn(qs), vs), qs, vs)]
    )
    rng = np.random.default_rng(14)
    q0, qd0, _, tau = _random_state(rng, n)
    qdd = any_chain.forward_dynamics(q0, qd0, tau)
    m = any_chain.mass_matrix(q0)
    qdot_v, pdot_v = f(q0, m @ qd0, tau)
    _close(qdot_v, qd0)
    _close(pdot_v, np.array(mdot_v(q0, qd0)).reshape(-1) + m @ qdd, tol=1e-8)


# ---------------------------------------------------------------------------------------------
# API details
# ---------------------------------------------------------------------------------------------
def test_function_signatures(planar: Chain, spatial: Chain) -> None:
    assert planar.fk.n_out() == 7
    assert planar.fk.name_out()[-1] == "T_tool"
    assert spatial.fk.n_out() == 10
    assert planar.rnea.name_in() == ["q", "qd", "qdd"]
    assert planar.aba_fn.name_in() == ["q", "qd", "tau"]
    assert spatial.mass_matrix_fn.size_out(0) == (5, 5)
    for f in (planar.rnea, planar.mass_matrix_fn, planar.aba_fn, planar.dTdq_fn):
        assert f.is_a("SXFunction")
    assert planar.tool is not None
    _close(planar.frame_poses(np.zeros(6))[-1], _tr(x=3.0) @ _rx(np.pi / 2))


def test_numeric_methods_reject_wrong_length(planar: Chain) -> None:
    with pytest.raises(ValueError, match="q"):
        planar.mass_matrix(np.zeros(5))
    with pytest.raises(ValueError, match="qdot"):
        planar.coriolis_torque(np.zeros(6), np.zeros(7))


def _good_args(n: int = 3) -> dict:
    return dict(
        dh=np.tile([0.3, 0.2, 0.1, 0.0], (n, 1)),
        convention="standard",
        mass=np.ones(n),
        com=np.zeros((n, 3)),
        inertia=np.tile(np.eye(3) * 0.01, (n, 1, 1)),
        gravity=G,
    )


def test_good_args_build() -> None:
    chain = Chain.from_dh(**_good_args())
    assert chain.n_q == 3


@pytest.mark.parametrize(
    ("key", "value", "pattern"),
    [
        ("mass", [1.0, 1.0, -0.1], r"mass.*link index 2"),
        ("mass", [1.0, 1.0], r"mass.*shape"),
        ("dh", np.zeros((3, 3)), r"dh.*shape"),
        ("dh", [[0, 0, 0, np.nan]] * 3, r"dh.*finite.*link index 0"),
        ("com", np.zeros((3, 2)), r"com.*shape"),
        ("com", [[0, 0, 0], [0, np.inf, 0], [0, 0, 0]], r"com.*finite.*link index 1"),
        ("inertia", np.zeros((3, 3)), r"inertia.*shape"),
        (
            "inertia",
            [np.eye(3), np.eye(3), [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]],
            r"inertia.*link index 2.*symmetric",
        ),
        ("inertia", [np.eye(3), -np.eye(3), np.eye(3)], r"inertia.*link index 1.*semi-definite"),
        ("gravity", (0.0, -9.81), r"gravity.*shape"),
        ("convention", "craig", r"convention"),
        ("convention", None, r"convention"),
        ("tool", np.eye(3), r"tool.*shape"),
        ("tool", 2 * np.eye(4), r"tool.*rigid"),
        ("joint_map", np.ones((2, 1)), r"joint_map.*shape"),
        ("joint_map", np.zeros((3, 2)), r"joint_map.*rank"),
    ],
)
def test_bad_input_raises(key: str, value, pattern: str) -> None:
    args = _good_args()
    args[key] = value
    with pytest.raises(ValueError, match=pattern):
        Chain.from_dh(**args)


# ---------------------------------------------------------------------------------------------
# the built-in parameter sets, as loaded from their TOML files
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["planar6_ansaldo", "spatial5_concept", "two_link_rig",
                                  "gear_joint_bench"])
def test_builtin_parameter_sets_against_pinocchio(name: str) -> None:
    from cdhr_design.models.robots import chain_of
    from cdhr_design.params import load_robot

    chain = chain_of(load_robot(name))
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, qd, qdd, tau = _random_state(rng, chain.n_q)
        _compare_with_pinocchio(chain, q, qd, qdd, tau)
