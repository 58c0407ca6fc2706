"""Serial rigid-body chains of revolute joints built from Denavit--Hartenberg rows.

The dynamics of the chain are generated once, symbolically, as CasADi ``SX`` Functions
(forward kinematics, recursive Newton--Euler, composite-rigid-body mass matrix, gravity,
Coriolis/centrifugal torques, articulated-body forward dynamics, potential energy and the
kinetic-energy gradient needed by the Hamiltonian (port-based) form of the equations of
motion).

Frames and conventions
----------------------
Every DH row ``i`` (0-based) is driven by one revolute joint with angle
``theta_i = theta_offset_i + (E q)_i`` where ``E`` is the joint map (identity by default).

* ``"standard"`` (distal, Corke's ``DHRobot``): ``T_{i-1,i} = RotZ(theta) TransZ(d) TransX(a)
  RotX(alpha)``. The frame of link ``i`` is the distal DH frame ``i``.
* ``"modified"`` (proximal, Craig): row ``i`` holds ``(a_{i-1}, alpha_{i-1}, d_i, theta_i)`` and
  ``T_{i-1,i} = RotX(alpha) TransX(a) RotZ(theta) TransZ(d)``. The frame of link ``i`` is at
  joint ``i``.

Internally every row is rewritten as ``P_i RotZ(theta_i) F_i`` where ``P_i`` (placement of the
joint frame in the preceding joint frame) and ``F_i`` (joint frame to DH link frame) are constant:

* standard: ``P_0 = I``, ``P_i = F_{i-1}``, ``F_i = TransZ(d_i) TransX(a_i) RotX(alpha_i)``;
* modified: ``P_i = RotX(alpha_i) TransX(a_i) TransZ(d_i)`` (``TransZ`` commutes with ``RotZ``),
  ``F_i = I``.

All recursions run in the joint frames ``J_i`` (whose z axis is the joint axis and whose origin
lies on it), with link inertias converted from the DH link frame to ``J_i``. This is the same
layout as a pinocchio model built from ``JointModelRZ`` joints with ``jointPlacement = P_i``.

Spatial vectors are ordered (angular; linear) and referred to the joint-frame origin
(Featherstone's body coordinates).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ..errors import InputError

__all__ = ["Chain", "CONVENTIONS"]

#: Accepted DH conventions.
CONVENTIONS: tuple[str, ...] = ("standard", "modified")

_SNAP_TOL = 1e-14
_SX = ca.SX


# ---------------------------------------------------------------------------------------------
# constant (numeric) homogeneous transforms
# ---------------------------------------------------------------------------------------------
def _snap(mat: np.ndarray) -> np.ndarray:
    """Round entries within ``_SNAP_TOL`` of 0 or +-1 to exactly those values.

    ``cos(pi/2)`` is ``6e-17`` in floating point; snapping lets CasADi drop the corresponding
    products from the symbolic graphs. The change is below 1e-14 (dimensionless / m).
    """
    out = np.array(mat, dtype=float, copy=True)
    for target in (0.0, 1.0, -1.0):
        out[np.abs(out - target) < _SNAP_TOL] = target
    return out


def _rot_x(angle: float) -> np.ndarray:
    """Homogeneous rotation about x by ``angle`` (rad)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]], dtype=float)


def _trans(x: float, y: float, z: float) -> np.ndarray:
    """Homogeneous translation by ``(x, y, z)`` (m)."""
    out = np.eye(4)
    out[:3, 3] = (x, y, z)
    return out


def _skew_np(v: np.ndarray) -> np.ndarray:
    """Numeric skew-symmetric matrix with ``skew(v) @ w == cross(v, w)``."""
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]], dtype=float)


# ---------------------------------------------------------------------------------------------
# small symbolic helpers (3-vectors are SX 3x1 columns)
# ---------------------------------------------------------------------------------------------
def _cmv(mat: np.ndarray, x: Any) -> Any:
    """Constant 3x3 matrix times a symbolic 3-vector, skipping exact zeros and ones."""
    rows = []
    for r in range(3):
        acc = _SX(0)
        for k in range(3):
            m = mat[r, k]
            if m == 0.0:
                continue
            acc = acc + (x[k] if m == 1.0 else (-x[k] if m == -1.0 else m * x[k]))
        rows.append(acc)
    return ca.vertcat(*rows)


def _rz(c: Any, s: Any, x: Any) -> Any:
    """``RotZ(theta) x`` with ``c = cos(theta)``, ``s = sin(theta)``."""
    return ca.vertcat(c * x[0] - s * x[1], s * x[0] + c * x[1], x[2])


def _rzt(c: Any, s: Any, x: Any) -> Any:
    """``RotZ(theta)^T x`` with ``c = cos(theta)``, ``s = sin(theta)``."""
    return ca.vertcat(c * x[0] + s * x[1], -s * x[0] + c * x[1], x[2])


def _cross_z(x: Any, k: Any) -> Any:
    """``x x (0, 0, k)`` for a scalar ``k``."""
    return ca.vertcat(x[1] * k, -x[0] * k, _SX(0))


def _zvec(k: Any) -> Any:
    """``(0, 0, k)``."""
    return ca.vertcat(_SX(0), _SX(0), k)


@dataclass(frozen=True)
class _Joint:
    """Constant geometry and inertia of one DH row, expressed in its joint frame."""

    rp: np.ndarray  # rotation of P_i (3x3)
    rpt: np.ndarray  # its transpose
    pp: np.ndarray  # translation of P_i (m, 3)
    ppx: np.ndarray  # skew(pp)
    post: np.ndarray  # F_i (4x4): joint frame -> DH link frame
    mass: float  # kg
    com: np.ndarray  # m, centre of mass in the joint frame
    icom: np.ndarray  # kg m^2, inertia about the com, joint-frame axes
    inertia6: np.ndarray  # 6x6 spatial inertia about the joint-frame origin

    @property
    def placement(self) -> np.ndarray:
        """``P_i`` as a 4x4 homogeneous transform (m)."""
        out = np.eye(4)
        out[:3, :3] = self.rp
        out[:3, 3] = self.pp
        return out


class _Kin:
    """Motion/force transforms parent joint frame <-> child joint frame for one row."""

    def __init__(self, joint: _Joint, theta: Any) -> None:
        self.j = joint
        self.c = ca.cos(theta)
        self.s = ca.sin(theta)

    # child orientation in parent: R = R_P RotZ(theta); child origin in parent: p = p_P
    def rot(self, x: Any) -> Any:
        """``R x`` (child axes -> parent axes)."""
        return _cmv(self.j.rp, _rz(self.c, self.s, x))

    def rot_t(self, x: Any) -> Any:
        """``R^T x`` (parent axes -> child axes)."""
        return _rzt(self.c, self.s, _cmv(self.j.rpt, x))

    def motion(self, w: Any, v: Any) -> tuple[Any, Any]:
        """Spatial motion vector from parent to child coordinates."""
        w_c = self.rot_t(w)
        v_c = self.rot_t(v - ca.cross(ca.DM(self.j.pp), w)) if np.any(self.j.pp) else self.rot_t(v)
        return w_c, v_c

    def force(self, n: Any, f: Any) -> tuple[Any, Any]:
        """Spatial force vector from child to parent coordinates (``X^T f``)."""
        f_p = self.rot(f)
        n_p = self.rot(n)
        if np.any(self.j.pp):
            n_p = n_p + ca.cross(ca.DM(self.j.pp), f_p)
        return n_p, f_p

    def rz_mat(self) -> Any:
        """``RotZ(theta)`` as a 3x3 SX matrix."""
        rz = _SX.eye(3)
        rz[0, 0] = self.c
        rz[0, 1] = -self.s
        rz[1, 0] = self.s
        rz[1, 1] = self.c
        return rz

    def rotate_sandwich(self, x: Any, symmetric: bool) -> Any:
        """``R X R^T`` for a 3x3 SX ``X`` (only the upper triangle is built if symmetric)."""
        rz = self.rz_mat()
        y = ca.mtimes([rz, x, rz.T])
        if symmetric:
            y = _mirror_upper(y)
        if not np.array_equal(self.j.rp, np.eye(3)):
            y = ca.mtimes([ca.DM(self.j.rp), y, ca.DM(self.j.rpt)])
            if symmetric:
                y = _mirror_upper(y)
        return y

    def inertia_to_parent(self, a: Any, b: Any, cc: Any) -> tuple[Any, Any, Any]:
        """Transform a spatial inertia ``[[A, B], [B^T, C]]`` from child to parent (``X^T I X``).

        ``A`` and ``C`` must be symmetric. With ``A_r = R A R^T`` etc. and ``px = skew(p)``:
        ``A' = A_r - (K + K^T) - px C_r px`` with ``K = B_r px``, ``B' = B_r + px C_r``,
        ``C' = C_r``.
        """
        a_r = self.rotate_sandwich(a, True)
        b_r = self.rotate_sandwich(b, False)
        c_r = self.rotate_sandwich(cc, True)
        if not np.any(self.j.pp):
            return a_r, b_r, c_r
        px = ca.DM(self.j.ppx)
        k = ca.mtimes(b_r, px)
        a_p = _mirror_upper(a_r - (k + k.T) - ca.mtimes([px, c_r, px]))
        b_p = b_r + ca.mtimes(px, c_r)
        return a_p, b_p, c_r

    def rigid_inertia_to_parent(self, mass: float, h: Any, ibar: Any) -> tuple[Any, Any]:
        """Transform a rigid-body inertia ``(m, h = m c, Ibar about the origin)`` to the parent.

        Returns ``(h', Ibar')`` (the mass is unchanged): ``h' = R h + m p`` and
        ``Ibar' = R Ibar R^T + 2 (h_r . p) 1 - (p h_r^T + h_r p^T) - m (p p^T - |p|^2 1)``.
        """
        h_r = self.rot(h)
        ib = self.rotate_sandwich(ibar, True)
        if not np.any(self.j.pp):
            return h_r, ib
        p = ca.DM(self.j.pp)
        pp = self.j.pp
        outer = ca.mtimes(p, h_r.T)
        ib = ib - (outer + outer.T) + 2.0 * ca.dot(h_r, p) * ca.DM.eye(3)
        ib = ib - mass * ca.DM(np.outer(pp, pp) - float(pp @ pp) * np.eye(3))
        return h_r + mass * p, _mirror_upper(ib)


def _mirror_upper(x: Any) -> Any:
    """Symmetric SX matrix whose lower entries are the (shared) upper-triangle nodes of ``x``."""
    n = x.shape[0]
    out = _SX.zeros(n, n)
    for i in range(n):
        for j in range(i, n):
            out[i, j] = x[i, j]
            out[j, i] = x[i, j]
    return out


def _inertia_times(joint: _Joint, w: Any, v: Any) -> tuple[Any, Any]:
    """Rigid-body spatial inertia of ``joint``'s link times the motion vector ``(w, v)``."""
    c = ca.DM(joint.com)
    lin = joint.mass * (v + ca.cross(w, c))
    ang = _cmv(joint.icom, w) + ca.cross(c, lin)
    return ang, lin


# ---------------------------------------------------------------------------------------------
# symbolic algorithms on the rows
# ---------------------------------------------------------------------------------------------
def _rnea_rows(joints: Sequence[_Joint], theta: Any, qd: Any, qdd: Any, gravity: np.ndarray) -> Any:
    """Recursive Newton--Euler on the rows: joint torques (N m) as an SX column."""
    n = len(joints)
    kins = [_Kin(joints[i], theta[i]) for i in range(n)]
    w = _SX.zeros(3, 1)
    v = _SX.zeros(3, 1)
    aw = _SX.zeros(3, 1)
    av = ca.DM(-np.asarray(gravity, dtype=float))
    forces = []
    for i in range(n):
        k = kins[i]
        w_c, v_c = k.motion(w, v)
        aw_c, av_c = k.motion(aw, av)
        w = w_c + _zvec(qd[i])
        v = v_c
        aw = aw_c + _zvec(qdd[i]) + _cross_z(w_c, qd[i])
        av = av_c + _cross_z(v, qd[i])
        h_ang, h_lin = _inertia_times(joints[i], w, v)
        f_ang, f_lin = _inertia_times(joints[i], aw, av)
        f_ang = f_ang + ca.cross(w, h_ang) + ca.cross(v, h_lin)
        f_lin = f_lin + ca.cross(w, h_lin)
        forces.append([f_ang, f_lin])
    tau = [None] * n
    for i in range(n - 1, -1, -1):
        n_i, f_i = forces[i]
        tau[i] = n_i[2]
        if i > 0:
            n_p, f_p = kins[i].force(n_i, f_i)
            forces[i - 1][0] = forces[i - 1][0] + n_p
            forces[i - 1][1] = forces[i - 1][1] + f_p
    return ca.vertcat(*tau)


def _crba_rows(joints: Sequence[_Joint], theta: Any) -> Any:
    """Composite-rigid-body algorithm: joint-space mass matrix of the rows (SX, kg m^2).

    Composite inertias are kept as rigid-body inertias ``(m, h = m c, Ibar)`` (10 numbers)
    rather than general 6x6 matrices.
    """
    n = len(joints)
    kins = [_Kin(joints[i], theta[i]) for i in range(n)]
    masses = [j.mass for j in joints]
    firsts = [_SX(ca.DM(j.mass * j.com)) for j in joints]
    ibars = [_SX(ca.DM(j.inertia6[:3, :3])) for j in joints]
    for i in range(n - 1, 0, -1):
        h_p, ib_p = kins[i].rigid_inertia_to_parent(masses[i], firsts[i], ibars[i])
        masses[i - 1] += masses[i]
        firsts[i - 1] = firsts[i - 1] + h_p
        ibars[i - 1] = _mirror_upper(ibars[i - 1] + ib_p)
    mat = _SX.zeros(n, n)
    for i in range(n):
        # F = Ic S: moment Ibar e_z, force e_z x h
        f_n = ibars[i][:, 2]
        f_f = ca.vertcat(-firsts[i][1], firsts[i][0], _SX(0))
        mat[i, i] = f_n[2]
        for j in range(i, 0, -1):
            f_n, f_f = kins[j].force(f_n, f_f)
            mat[i, j - 1] = f_n[2]
            mat[j - 1, i] = f_n[2]
    return mat


def _aba_rows(joints: Sequence[_Joint], theta: Any, qd: Any, tau: Any, gravity: np.ndarray) -> Any:
    """Articulated-body algorithm on the rows: joint accelerations (rad/s^2) as SX."""
    n = len(joints)
    kins = [_Kin(joints[i], theta[i]) for i in range(n)]
    # pass 1: velocities, velocity-product accelerations, bias forces
    w = _SX.zeros(3, 1)
    v = _SX.zeros(3, 1)
    vel, cacc, art, bias = [], [], [], []
    for i in range(n):
        w_c, v_c = kins[i].motion(w, v)
        w = w_c + _zvec(qd[i])
        v = v_c
        vel.append((w, v))
        cacc.append((_cross_z(w_c, qd[i]), _cross_z(v, qd[i])))
        h_ang, h_lin = _inertia_times(joints[i], w, v)
        bias.append([ca.cross(w, h_ang) + ca.cross(v, h_lin), ca.cross(w, h_lin)])
        ine = joints[i].inertia6
        art.append([_SX(ine[:3, :3]), _SX(ine[:3, 3:]), _SX(ine[3:, 3:])])
    # pass 2: articulated inertias
    u_w, u_v, dinv, u_s = [None] * n, [None] * n, [None] * n, [None] * n
    for i in range(n - 1, -1, -1):
        a, b, cc = art[i]
        uw = a[:, 2]
        uv = b[2, :].T
        d_inv = 1.0 / a[2, 2]
        u = tau[i] - bias[i][0][2]
        u_w[i], u_v[i], dinv[i], u_s[i] = uw, uv, d_inv, u
        if i == 0:
            continue
        a_a = a - d_inv * ca.mtimes(uw, uw.T)
        b_a = b - d_inv * ca.mtimes(uw, uv.T)
        c_a = cc - d_inv * ca.mtimes(uv, uv.T)
        cw, cv = cacc[i]
        p_ang = bias[i][0] + ca.mtimes(a_a, cw) + ca.mtimes(b_a, cv) + uw * (d_inv * u)
        p_lin = bias[i][1] + ca.mtimes(b_a.T, cw) + ca.mtimes(c_a, cv) + uv * (d_inv * u)
        a_p, b_p, c_p = kins[i].inertia_to_parent(a_a, b_a, c_a)
        art[i - 1] = [art[i - 1][0] + a_p, art[i - 1][1] + b_p, art[i - 1][2] + c_p]
        n_p, f_p = kins[i].force(p_ang, p_lin)
        bias[i - 1] = [bias[i - 1][0] + n_p, bias[i - 1][1] + f_p]
    # pass 3: accelerations
    aw = _SX.zeros(3, 1)
    av = ca.DM(-np.asarray(gravity, dtype=float))
    qdd = [None] * n
    for i in range(n):
        aw_c, av_c = kins[i].motion(aw, av)
        aw = aw_c + cacc[i][0]
        av = av_c + cacc[i][1]
        qdd[i] = dinv[i] * (u_s[i] - ca.dot(u_w[i], aw) - ca.dot(u_v[i], av))
        aw = aw + _zvec(qdd[i])
    return ca.vertcat(*qdd)


def spd_solve(mat: Any, rhs: Any) -> Any:
    """Solve ``mat x = rhs`` for a symmetric positive-definite SX ``mat`` by LDL^T (no pivoting)."""
    n = mat.shape[0]
    lo = [[None] * n for _ in range(n)]
    dg = [None] * n
    for j in range(n):
        dj = mat[j, j]
        for k in range(j):
            dj = dj - lo[j][k] * lo[j][k] * dg[k]
        dg[j] = dj
        for i in range(j + 1, n):
            lij = mat[i, j]
            for k in range(j):
                lij = lij - lo[i][k] * lo[j][k] * dg[k]
            lo[i][j] = lij / dj
    y = [None] * n
    for i in range(n):
        yi = rhs[i]
        for k in range(i):
            yi = yi - lo[i][k] * y[k]
        y[i] = yi
    x = [None] * n
    for i in range(n - 1, -1, -1):
        xi = y[i] / dg[i]
        for k in range(i + 1, n):
            xi = xi - lo[k][i] * x[k]
        x[i] = xi
    return ca.vertcat(*x)


# ---------------------------------------------------------------------------------------------
# input validation
# ---------------------------------------------------------------------------------------------
def _as_array(value: Any, name: str, shape: tuple[int, ...]) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a numeric array of shape {shape}: {exc}") from exc
    if arr.shape != shape:
        raise InputError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        where = f" (link index {bad[0]})" if arr.ndim >= 1 and name != "gravity" else ""
        raise InputError(f"{name} must be finite; non-finite entry at {tuple(bad)}{where}")
    return arr


def _validate(
    dh: Any,
    convention: Any,
    mass: Any,
    com: Any,
    inertia: Any,
    gravity: Any,
    tool: Any,
    joint_map: Any,
) -> tuple[np.ndarray, ...]:
    if not isinstance(convention, str) or convention not in CONVENTIONS:
        raise InputError(f"convention must be one of {CONVENTIONS}, got {convention!r}")
    dh_arr = np.array(dh, dtype=float) if not isinstance(dh, np.ndarray) else dh.astype(float)
    if dh_arr.ndim != 2 or dh_arr.shape[1] != 4 or dh_arr.shape[0] < 1:
        raise InputError(
            f"dh must have shape (n_rows, 4) with n_rows >= 1 (a, alpha, d, theta_offset), "
            f"got {dh_arr.shape}"
        )
    n = dh_arr.shape[0]
    dh_arr = _as_array(dh_arr, "dh", (n, 4))
    mass_arr = _as_array(mass, "mass", (n,))
    for i, m in enumerate(mass_arr):
        if m < 0.0:
            raise InputError(f"mass must be >= 0 kg; link index {i} has mass {m}")
    com_arr = _as_array(com, "com", (n, 3))
    in_arr = _as_array(inertia, "inertia", (n, 3, 3))
    for i in range(n):
        ii = in_arr[i]
        scale = max(1.0, float(np.max(np.abs(ii))))
        if not np.allclose(ii, ii.T, rtol=0.0, atol=1e-10 * scale):
            raise InputError(f"inertia of link index {i} must be symmetric, got\n{ii}")
        ii = 0.5 * (ii + ii.T)
        if np.min(np.linalg.eigvalsh(ii)) < -1e-12 * scale:
            raise InputError(
                f"inertia of link index {i} must be positive semi-definite, eigenvalues "
                f"{np.linalg.eigvalsh(ii)}"
            )
        in_arr[i] = ii
    g_arr = _as_array(gravity, "gravity", (3,))
    tool_arr = None
    if tool is not None:
        tool_arr = _as_array(tool, "tool", (4, 4))
        rot = tool_arr[:3, :3]
        if (
            not np.allclose(tool_arr[3], (0.0, 0.0, 0.0, 1.0), atol=1e-12)
            or not np.allclose(rot.T @ rot, np.eye(3), atol=1e-9)
            or np.linalg.det(rot) <= 0.0
        ):
            raise InputError("tool must be a rigid homogeneous transform (rotation in SO(3))")
    if joint_map is None:
        e_arr = np.eye(n)
    else:
        e_arr = np.array(joint_map, dtype=float)
        if e_arr.ndim != 2 or e_arr.shape[0] != n or e_arr.shape[1] < 1:
            raise InputError(
                f"joint_map must have shape (n_rows, n_q) = ({n}, n_q), got {e_arr.shape}"
            )
        e_arr = _as_array(e_arr, "joint_map", e_arr.shape)
        if np.linalg.matrix_rank(e_arr) < e_arr.shape[1]:
            raise InputError("joint_map must have full column rank (every q must drive a row)")
    return dh_arr, mass_arr, com_arr, in_arr, g_arr, tool_arr, e_arr


def _build_joints(
    dh: np.ndarray, convention: str, mass: np.ndarray, com: np.ndarray, inertia: np.ndarray
) -> list[_Joint]:
    n = dh.shape[0]
    posts, places = [], []
    for i in range(n):
        a, alpha, d, _ = dh[i]
        if convention == "standard":
            places.append(posts[i - 1] if i > 0 else np.eye(4))
            posts.append(_snap(_trans(0.0, 0.0, d) @ _trans(a, 0.0, 0.0) @ _rot_x(alpha)))
        else:
            places.append(_snap(_rot_x(alpha) @ _trans(a, 0.0, 0.0) @ _trans(0.0, 0.0, d)))
            posts.append(np.eye(4))
    joints = []
    for i in range(n):
        rf, pf = posts[i][:3, :3], posts[i][:3, 3]
        c_j = rf @ com[i] + pf
        i_j = rf @ inertia[i] @ rf.T
        i_j = 0.5 * (i_j + i_j.T)
        cx = _skew_np(c_j)
        ine6 = np.zeros((6, 6))
        ine6[:3, :3] = i_j - mass[i] * cx @ cx
        ine6[:3, 3:] = mass[i] * cx
        ine6[3:, :3] = -mass[i] * cx
        ine6[3:, 3:] = mass[i] * np.eye(3)
        ine6[:3, :3] = 0.5 * (ine6[:3, :3] + ine6[:3, :3].T)
        rp, pp = places[i][:3, :3], places[i][:3, 3]
        joints.append(
            _Joint(
                rp=rp,
                rpt=rp.T.copy(),
                pp=pp.copy(),
                ppx=_skew_np(pp),
                post=posts[i],
                mass=float(mass[i]),
                com=c_j,
                icom=i_j,
                inertia6=ine6,
            )
        )
    return joints


def _as_vec(value: Any, n: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (n,):
        raise InputError(f"{name} must have {n} entries, got shape {np.shape(value)}")
    return arr


# ---------------------------------------------------------------------------------------------
# public class
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Chain:
    """Serial chain of revolute joints from DH rows with CasADi SX dynamics.

    Build it with :meth:`from_dh`. All symbolic Functions take and return column vectors of the
    generalised coordinates ``q`` (length ``n_q``); the recursions internally run on the
    ``n_rows`` DH rows with ``theta = theta_offset + E q``, ``qd_rows = E qd``,
    ``qdd_rows = E qdd`` and torques projected with ``E^T``.

    The numeric wrappers (:meth:`mass_matrix`, :meth:`forward_dynamics`, ...) are for
    convenience: CasADi 3.8 spends about 9 us converting each NumPy argument, far more than the
    evaluation itself (about 1 us for ``aba_fn`` of a 6-joint chain in the SX virtual machine,
    0.25 us compiled). Hot loops should use ``Function.map``, ``Function.buffer`` or generated
    C code (see ``benchmarks/bench_forward_dynamics.py``).

    Attributes
    ----------
    dh : numpy.ndarray
        (n_rows, 4) DH table, rows ``(a, alpha, d, theta_offset)`` in m, rad, m, rad.
    convention : str
        ``"standard"`` or ``"modified"``.
    mass : numpy.ndarray
        (n_rows,) link masses, kg.
    com : numpy.ndarray
        (n_rows, 3) centres of mass in each link's DH frame, m.
    inertia : numpy.ndarray
        (n_rows, 3, 3) inertias about the centre of mass in each link's DH frame, kg m^2.
    gravity : numpy.ndarray
        (3,) gravitational acceleration in the base frame, m/s^2.
    tool : numpy.ndarray or None
        4x4 transform from the last link frame to the tool frame (translation in m).
    joint_map : numpy.ndarray
        (n_rows, n_q) matrix ``E`` (dimensionless).
    fk : casadi.Function
        ``chain_fk``: ``q`` (rad) -> ``T_0, ..., T_{n_rows-1}`` [, ``T_tool``]: one 4x4 output
        per link DH frame (0-based row index), each the pose of that frame in the base frame
        (translation in m), then the tool frame if a tool was given. Calling
        ``fk(q)`` from Python returns a tuple of DM (a single DM if there is one frame).
    rnea : casadi.Function
        ``chain_rnea``: ``(q, qd, qdd)`` (rad, rad/s, rad/s^2) -> ``tau`` (N m), recursive
        Newton--Euler inverse dynamics including gravity.
    mass_matrix_fn : casadi.Function
        ``chain_mass_matrix``: ``q`` -> ``M`` (n_q x n_q, kg m^2) by the composite-rigid-body
        algorithm (CRBA), with composite inertias kept as 10-parameter rigid-body inertias.
        CRBA measured cheaper than assembling ``M`` from ``n`` RNEA columns (unit
        accelerations, no velocity, no gravity): 216 vs 533 SX instructions (1.0 vs 2.0 us per
        evaluation in a ``map``) for the 6-row planar prototype, 1026 vs 2668 instructions
        (3.2 vs 11 us) for the 10-row spatial concept.
    gravity_fn : casadi.Function
        ``chain_gravity``: ``q`` -> ``g`` (N m), ``g = dU/dq``, the static holding torque
        (sign as in ``tau = M qdd + C qd + g``).
    coriolis_fn : casadi.Function
        ``chain_coriolis``: ``(q, qd)`` -> ``Cqd`` (N m), Coriolis/centrifugal torque ``C(q, qd)
        qd`` without gravity.
    aba_fn : casadi.Function
        ``chain_aba``: ``(q, qd, tau)`` -> ``qdd`` (rad/s^2). Featherstone's articulated-body
        algorithm when the joint map is the identity. For any other joint map ABA on the rows
        does not apply (coupled joints), and the Function instead solves
        ``M(q) qdd = tau - C qd - g`` with ``M`` from CRBA and a symbolic LDL^T factorisation.
    potential_fn : casadi.Function
        ``chain_potential``: ``q`` -> ``U`` (J), ``U = -sum_i m_i gravity . p_com,i``.
    dTdq_fn : casadi.Function
        ``chain_dTdq``: ``(q, qd)`` -> ``dTdq`` (N m), the gradient of the kinetic energy
        ``T = 1/2 qd^T M(q) qd`` with respect to ``q`` at fixed ``qd``, i.e.
        ``1/2 qd^T (dM/dq_k) qd``. Equal to ``Mdot qd - C qd``; it is computed by reverse-mode
        AD of ``T`` through the CRBA graph, which measured about 30 % fewer SX instructions
        than forming ``Mdot qd`` with ``ca.jtimes`` and subtracting the RNEA ``C qd``.
    aba_is_articulated : bool
        True if :attr:`aba_fn` is the articulated-body algorithm, False if it is the CRBA +
        LDL^T fallback used for a non-identity joint map.
    """

    dh: np.ndarray
    convention: str
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    gravity: np.ndarray
    tool: np.ndarray | None
    joint_map: np.ndarray
    fk: ca.Function = field(repr=False)
    rnea: ca.Function = field(repr=False)
    mass_matrix_fn: ca.Function = field(repr=False)
    gravity_fn: ca.Function = field(repr=False)
    coriolis_fn: ca.Function = field(repr=False)
    aba_fn: ca.Function = field(repr=False)
    potential_fn: ca.Function = field(repr=False)
    dTdq_fn: ca.Function = field(repr=False)
    aba_is_articulated: bool = field(default=True)

    # -------------------------------------------------------------------------------------
    @classmethod
    def from_dh(
        cls,
        dh: Any,
        convention: str,
        mass: Any,
        com: Any,
        inertia: Any,
        gravity: Any,
        tool: Any = None,
        joint_map: Any = None,
    ) -> Chain:
        """Build a chain and its symbolic dynamics from DH rows.

        Parameters
        ----------
        dh : array_like
            (n_rows, 4) DH rows ``(a, alpha, d, theta_offset)`` in m, rad, m, rad. For the
            modified convention row ``i`` holds ``(a_{i-1}, alpha_{i-1}, d_i, theta_offset_i)``.
        convention : {"standard", "modified"}
            DH convention, see the module docstring.
        mass : array_like
            (n_rows,) link masses, kg (>= 0).
        com : array_like
            (n_rows, 3) centre of mass of each link in that link's DH frame, m.
        inertia : array_like
            (n_rows, 3, 3) symmetric positive semi-definite inertia of each link about its
            centre of mass, axes of that link's DH frame, kg m^2.
        gravity : array_like
            (3,) gravitational acceleration in the base frame, m/s^2, e.g. ``(0, 0, -9.81)``.
        tool : array_like, optional
            4x4 rigid transform from the last link frame to the tool frame (translation in m).
        joint_map : array_like, optional
            (n_rows, n_q) full-column-rank matrix ``E`` (dimensionless) with
            ``theta = theta_offset + E q``. Defaults to the identity.

        Returns
        -------
        Chain
            The chain with all symbolic Functions built.

        Raises
        ------
        ValueError
            On wrong shapes, non-finite values, negative masses, non-symmetric or indefinite
            inertias, a non-rigid tool transform, a rank-deficient joint map or an unknown
            convention. The message names the argument and, where relevant, the link index.
        """
        dh_a, mass_a, com_a, in_a, g_a, tool_a, e_a = _validate(
            dh, convention, mass, com, inertia, gravity, tool, joint_map
        )
        joints = _build_joints(dh_a, convention, mass_a, com_a, in_a)
        n_rows, n_q = e_a.shape
        identity_map = n_q == n_rows and np.array_equal(e_a, np.eye(n_rows))
        offset = ca.DM(dh_a[:, 3])
        e_dm = ca.DM(_snap(e_a))

        q = _SX.sym("q", n_q)
        qd = _SX.sym("qd", n_q)
        qdd = _SX.sym("qdd", n_q)
        tau = _SX.sym("tau", n_q)

        def rows(x: Any) -> Any:
            return x if identity_map else ca.mtimes(e_dm, x)

        def proj(x: Any) -> Any:
            return x if identity_map else ca.mtimes(e_dm.T, x)

        theta = offset + rows(q)
        zeros = _SX.zeros(n_rows, 1)
        zero_g = np.zeros(3)

        # kinematics and potential energy
        pose = _SX.eye(4)
        poses = []
        potential = _SX(0)
        for i, jt in enumerate(joints):
            rz = _SX.eye(4)
            c, s = ca.cos(theta[i]), ca.sin(theta[i])
            rz[0, 0], rz[0, 1], rz[1, 0], rz[1, 1] = c, -s, s, c
            pose = ca.mtimes([pose, ca.DM(jt.placement), rz])
            if jt.mass != 0.0:
                p_com = pose[:3, 3] + ca.mtimes(pose[:3, :3], ca.DM(jt.com))
                potential = potential - jt.mass * ca.dot(ca.DM(g_a), p_com)
            poses.append(ca.mtimes(pose, ca.DM(jt.post)) if np.any(jt.post != np.eye(4)) else pose)
        names = [f"T_{i}" for i in range(n_rows)]
        if tool_a is not None:
            poses.append(ca.mtimes(poses[-1], ca.DM(tool_a)))
            names.append("T_tool")
        fk = ca.Function("chain_fk", [q], poses, ["q"], names)
        potential_fn = ca.Function("chain_potential", [q], [potential], ["q"], ["U"])

        tau_rnea = proj(_rnea_rows(joints, theta, rows(qd), rows(qdd), g_a))
        rnea = ca.Function("chain_rnea", [q, qd, qdd], [tau_rnea], ["q", "qd", "qdd"], ["tau"])
        g_expr = proj(_rnea_rows(joints, theta, zeros, zeros, g_a))
        gravity_fn = ca.Function("chain_gravity", [q], [g_expr], ["q"], ["g"])
        cqd = proj(_rnea_rows(joints, theta, rows(qd), zeros, zero_g))
        coriolis_fn = ca.Function("chain_coriolis", [q, qd], [cqd], ["q", "qd"], ["Cqd"])

        m_rows = _crba_rows(joints, theta)
        m_q = m_rows if identity_map else _mirror_upper(ca.mtimes([e_dm.T, m_rows, e_dm]))
        mass_matrix_fn = ca.Function("chain_mass_matrix", [q], [m_q], ["q"], ["M"])

        if identity_map:
            qdd_expr = _aba_rows(joints, theta, qd, tau, g_a)
        else:
            qdd_expr = spd_solve(m_q, tau - cqd - g_expr)
        aba_fn = ca.Function("chain_aba", [q, qd, tau], [qdd_expr], ["q", "qd", "tau"], ["qdd"])

        # dT/dq at fixed qd by reverse-mode AD of T = 1/2 qd^T M(q) qd. Measured cheaper than the
        # equivalent identity dT/dq = Mdot qd - C qd (Mdot qd as the forward directional
        # derivative of M(q) qd along qd, C qd from the gravity-free RNEA): 465 vs 685 SX
        # instructions for the planar prototype, 2616 vs 3656 for the spatial concept. The
        # tests check both forms and central finite differences.
        kinetic = 0.5 * ca.dot(qd, ca.mtimes(m_q, qd))
        dtdq = ca.gradient(kinetic, q)
        dtdq_fn = ca.Function("chain_dTdq", [q, qd], [dtdq], ["q", "qd"], ["dTdq"])

        return cls(
            dh=dh_a,
            convention=convention,
            mass=mass_a,
            com=com_a,
            inertia=in_a,
            gravity=g_a,
            tool=tool_a,
            joint_map=e_a,
            fk=fk,
            rnea=rnea,
            mass_matrix_fn=mass_matrix_fn,
            gravity_fn=gravity_fn,
            coriolis_fn=coriolis_fn,
            aba_fn=aba_fn,
            potential_fn=potential_fn,
            dTdq_fn=dtdq_fn,
            aba_is_articulated=identity_map,
        )

    # -------------------------------------------------------------------------------------
    @property
    def n_q(self) -> int:
        """Number of generalised coordinates ``q``."""
        return int(self.joint_map.shape[1])

    @property
    def n_rows(self) -> int:
        """Number of DH rows (rigid links / revolute row joints)."""
        return int(self.dh.shape[0])

    @property
    def n_frames(self) -> int:
        """Number of frames returned by :attr:`fk` (links plus the tool if any)."""
        return self.n_rows + (0 if self.tool is None else 1)

    # -------------------------------------------------------------------------------------
    # symbolic Hamiltonian form
    # -------------------------------------------------------------------------------------
    def kinetic_energy(self, q: Any, p: Any) -> Any:
        """Kinetic energy in momentum form, ``T = 1/2 p^T M(q)^{-1} p``.

        Parameters
        ----------
        q : casadi.SX
            (n_q,) generalised coordinates, rad.
        p : casadi.SX
            (n_q,) generalised momenta, kg m^2/s (N m s).

        Returns
        -------
        casadi.SX
            Scalar kinetic energy, J.
        """
        m = self.mass_matrix_fn(q)
        return 0.5 * ca.dot(p, ca.solve(m, p))

    def momentum_dynamics(self, q: Any, p: Any, xi: Any) -> tuple[Any, Any]:
        """Hamiltonian (port-based) equations of motion as SX expressions.

        ``qdot = M(q)^{-1} p`` and ``pdot = xi - g(q) + dT/dq(q, qdot)`` (dissertation
        eqs. (2.30), (2.33)), where ``dT/dq`` is the gradient of ``1/2 qd^T M(q) qd`` at fixed
        ``qd``; it equals ``-dT/dq`` at fixed ``p``, so ``pdot = xi - dH/dq`` with
        ``H = T + U``.

        Parameters
        ----------
        q : casadi.SX
            (n_q,) generalised coordinates, rad (``MX`` symbols work as well).
        p : casadi.SX
            (n_q,) generalised momenta ``p = M(q) qdot``, kg m^2/s (N m s).
        xi : casadi.SX
            (n_q,) generalised non-conservative input torques, N m.

        Returns
        -------
        qdot : casadi.SX
            (n_q,) joint velocities, rad/s.
        pdot : casadi.SX
            (n_q,) momentum rates, N m.
        """
        m = self.mass_matrix_fn(q)
        qdot = ca.solve(m, p)
        pdot = xi - self.gravity_fn(q) + self.dTdq_fn(q, qdot)
        return qdot, pdot

    # -------------------------------------------------------------------------------------
    # numeric wrappers
    # -------------------------------------------------------------------------------------
    def mass_matrix(self, q: Any) -> np.ndarray:
        """Joint-space mass matrix.

        Parameters
        ----------
        q : array_like
            (n_q,) generalised coordinates, rad.

        Returns
        -------
        numpy.ndarray
            (n_q, n_q) symmetric positive-definite mass matrix, kg m^2.
        """
        return np.array(self.mass_matrix_fn(_as_vec(q, self.n_q, "q")), dtype=float)

    def gravity_torque(self, q: Any) -> np.ndarray:
        """Gravity torque ``g(q) = dU/dq``.

        Parameters
        ----------
        q : array_like
            (n_q,) generalised coordinates, rad.

        Returns
        -------
        numpy.ndarray
            (n_q,) torque the joints must supply to hold the chain statically, N m.
        """
        return np.array(self.gravity_fn(_as_vec(q, self.n_q, "q")), dtype=float).reshape(-1)

    def coriolis_torque(self, q: Any, qdot: Any) -> np.ndarray:
        """Coriolis and centrifugal torque ``C(q, qdot) qdot``.

        Parameters
        ----------
        q : array_like
            (n_q,) generalised coordinates, rad.
        qdot : array_like
            (n_q,) generalised velocities, rad/s.

        Returns
        -------
        numpy.ndarray
            (n_q,) torque, N m.
        """
        out = self.coriolis_fn(_as_vec(q, self.n_q, "q"), _as_vec(qdot, self.n_q, "qdot"))
        return np.array(out, dtype=float).reshape(-1)

    def frame_poses(self, q: Any) -> list[np.ndarray]:
        """Poses of all link DH frames (and the tool frame last) in the base frame.

        Parameters
        ----------
        q : array_like
            (n_q,) generalised coordinates, rad.

        Returns
        -------
        list of numpy.ndarray
            ``n_frames`` homogeneous 4x4 transforms (translation in m), ordered by row index,
            then the tool frame if a tool was given.
        """
        out = self.fk(_as_vec(q, self.n_q, "q"))
        if isinstance(out, ca.DM):
            out = (out,)
        return [np.array(t, dtype=float) for t in out]

    def forward_dynamics(self, q: Any, qdot: Any, tau: Any) -> np.ndarray:
        """Joint accelerations from :attr:`aba_fn`.

        Parameters
        ----------
        q : array_like
            (n_q,) generalised coordinates, rad.
        qdot : array_like
            (n_q,) generalised velocities, rad/s.
        tau : array_like
            (n_q,) generalised joint torques, N m.

        Returns
        -------
        numpy.ndarray
            (n_q,) generalised accelerations, rad/s^2.
        """
        out = self.aba_fn(
            _as_vec(q, self.n_q, "q"),
            _as_vec(qdot, self.n_q, "qdot"),
            _as_vec(tau, self.n_q, "tau"),
        )
        return np.array(out, dtype=float).reshape(-1)

    def inverse_dynamics(self, q: Any, qdot: Any, qddot: Any) -> np.ndarray:
        """Joint torques from :attr:`rnea` (including gravity).

        Parameters
        ----------
        q : array_like
            (n_q,) generalised coordinates, rad.
        qdot : array_like
            (n_q,) generalised velocities, rad/s.
        qddot : array_like
            (n_q,) generalised accelerations, rad/s^2.

        Returns
        -------
        numpy.ndarray
            (n_q,) torques ``M qddot + C qdot + g``, N m.
        """
        out = self.rnea(
            _as_vec(q, self.n_q, "q"),
            _as_vec(qdot, self.n_q, "qdot"),
            _as_vec(qddot, self.n_q, "qddot"),
        )
        return np.array(out, dtype=float).reshape(-1)
