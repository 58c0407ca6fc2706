"""Link geometry of a serial chain: the one place for world-frame link points and
point-to-segment distances (section 1.2.2, eq. (1.4)).

The links of a chain are the segments between consecutive distinct frame origins of
:attr:`Chain.fk` (the base origin first, the tool last). Every tool that needs them
calls this module: the null-space IK (:mod:`.ik`, clearances and the obstacle rows of
eq. (1.4)), the OCP (:mod:`.ocp.constraints`, obstacle and plane constraints) and the
figures (:mod:`cdhr_design.plotting.ocp`).

The functions take numeric (numpy) or symbolic (CasADi SX/MX) arguments alike where
noted, so the constraint an optimiser sees and the clearance a report prints are the
same formula.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..models.multibody import Chain

__all__ = [
    "LinkKinematics",
    "distinct_frames",
    "frame_origins",
    "link_kinematics",
    "segment_closest_point",
    "segment_distance",
    "segment_distance_sq",
    "segment_parameter",
]

_SYMBOLIC = (ca.SX, ca.MX)


def _is_symbolic(*args: Any) -> bool:
    return any(isinstance(a, _SYMBOLIC) for a in args)


def frame_origins(chain: Chain, q: Any, base: np.ndarray | None = None) -> Any:
    """World positions of the base origin and of every frame origin of ``chain.fk``.

    Parameters
    ----------
    chain : Chain
        Serial chain.
    q : array_like or casadi.SX or casadi.MX
        (n_q,) joint angles [rad], numeric or symbolic.
    base : array_like, optional
        4x4 pose of the chain's base in the world (translation in m); default identity.

    Returns
    -------
    numpy.ndarray or list of casadi.SX
        Numeric ``q``: an (n_frames + 1, 3) array [m], row 0 the base origin, then the
        origin of every frame of :attr:`Chain.fk` (the tool last). Symbolic ``q``: the
        same points as a list of (3, 1) expressions [m].
    """
    base = np.eye(4) if base is None else np.asarray(base, dtype=float)
    rot, trans = base[:3, :3], base[:3, 3]
    if _is_symbolic(q):
        frames = chain.fk(q)
        frames = [frames] if isinstance(frames, _SYMBOLIC) else list(frames)
        r, t = ca.DM(rot), ca.DM(trans)
        return [t] + [r @ f[:3, 3] + t for f in frames]
    frames = chain.frame_poses(q)
    pts = np.vstack([np.zeros(3)] + [f[:3, 3] for f in frames])
    return pts @ rot.T + trans


def distinct_frames(chain: Chain, samples: int = 4, seed: int = 12345
                    ) -> tuple[tuple[int, ...], np.ndarray]:
    """The frame origins that are link end points: the base origin and every origin at a
    non-zero distance from the previous one kept.

    Checked at ``q = 0`` and at ``samples`` random configurations in [-1, 1] rad (the
    distance between consecutive origins of a revolute chain does not depend on q).

    Parameters
    ----------
    chain : Chain
    samples : int
        Random configurations checked besides q = 0.
    seed : int
        Seed of the random configurations.

    Returns
    -------
    indices : tuple of int
        Index of each kept point into :func:`frame_origins` (0: the base origin, ``k + 1``:
        frame ``k`` of ``chain.fk``).
    lengths : numpy.ndarray
        (len(indices) - 1,) link lengths between consecutive kept points [m].
    """
    rng = np.random.default_rng(seed)
    qs = [np.zeros(chain.n_q)] + [rng.uniform(-1.0, 1.0, chain.n_q) for _ in range(samples)]
    pts = [frame_origins(chain, q) for q in qs]
    keep, lengths = [0], []
    for k in range(1, pts[0].shape[0]):
        dist = [float(np.linalg.norm(p[k] - p[keep[-1]])) for p in pts]
        if max(dist) < 1e-9:
            continue
        keep.append(k)
        lengths.append(dist[0])
    return tuple(keep), np.array(lengths)


def segment_parameter(a: Any, b: Any, p: Any) -> Any:
    """Parameter ``s`` in [0, 1] of the point ``a + s (b - a)`` of the segment closest to
    ``p``: ``s = clip((p - a).(b - a) / |b - a|^2, 0, 1)`` (numeric or symbolic; points in
    m, ``s`` dimensionless; a zero-length numeric segment gives 0)."""
    if _is_symbolic(a, b, p):
        d = b - a
        return ca.fmin(ca.fmax(ca.dot(p - a, d) / ca.dot(d, d), 0), 1)
    a, b, p = (np.asarray(v, dtype=float) for v in (a, b, p))
    d = b - a
    dd = float(d @ d)
    return 0.0 if dd == 0.0 else min(1.0, max(0.0, float((p - a) @ d) / dd))


def segment_closest_point(a: np.ndarray, b: np.ndarray, p: np.ndarray
                          ) -> tuple[float, np.ndarray]:
    """Closest point of the segment ``a``-``b`` to the point ``p``.

    Parameters
    ----------
    a, b : numpy.ndarray
        (3,) segment end points, m.
    p : numpy.ndarray
        (3,) point, m.

    Returns
    -------
    s : float
        Segment parameter in [0, 1] of the closest point ``a + s (b - a)``.
    point : numpy.ndarray
        (3,) the closest point, m.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    s = segment_parameter(a, b, p)
    return s, a + s * (b - a)


def segment_distance_sq(a: Any, b: Any, p: Any) -> Any:
    """Squared distance [m^2] from the point ``p`` to the segment ``a``-``b`` (numeric or
    symbolic; C^1 in a, b, p away from the segment)."""
    s = segment_parameter(a, b, p)
    if _is_symbolic(a, b, p):
        e = a + s * (b - a) - p
        return ca.dot(e, e)
    e = np.asarray(a, float) + s * (np.asarray(b, float) - np.asarray(a, float)) \
        - np.asarray(p, float)
    return float(e @ e)


def segment_distance(a: Any, b: Any, p: Any) -> float:
    """Distance [m] from the point ``p`` to the segment from ``a`` to ``b`` (numeric)."""
    return float(np.sqrt(segment_distance_sq(a, b, p)))


# --------------------------------------------------------------------------- link points


@dataclass(frozen=True, eq=False)
class LinkKinematics:
    """Link points of a chain in the world frame and their Jacobians (one CasADi call).

    The links are the segments between consecutive distinct frame origins of
    :attr:`Chain.fk` (base origin first, tool last, :func:`distinct_frames`); ``points``
    returns those origins.

    Attributes
    ----------
    fn : casadi.Function
        ``q`` (rad) -> ``P`` (3 x m, base frame, m), ``J`` (3m x n, m/rad), the Jacobian of
        the stacked origins.
    frames : tuple of int
        Index into the frames of ``chain.fk`` of each point (-1: the base origin).
    lengths : numpy.ndarray
        (m - 1,) link lengths, m (constant for revolute chains).
    plane_basis : numpy.ndarray
        (r, 3) orthonormal rows spanning the tool's velocity space in the world frame:
        r = 2 for a planar chain (its plane of motion), 3 otherwise.
    plane_normal : numpy.ndarray or None
        (3,) world normal of the plane of motion of a planar chain, else None.
    rotation, translation : numpy.ndarray
        Base pose in the world frame (3x3, and (3,) in m).
    """

    fn: ca.Function
    frames: tuple[int, ...]
    lengths: np.ndarray
    plane_basis: np.ndarray
    plane_normal: np.ndarray | None
    rotation: np.ndarray
    translation: np.ndarray

    @property
    def n_points(self) -> int:
        """Number of link end points (base origin and tool included)."""
        return len(self.frames)

    @property
    def reach(self) -> float:
        """Sum of the link lengths: the largest distance of the tool from the base, m."""
        return float(np.sum(self.lengths))

    def evaluate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World positions of the link end points and their Jacobians.

        Parameters
        ----------
        q : array_like
            (n,) joint angles, rad.

        Returns
        -------
        P : numpy.ndarray
            (m, 3) points, world frame, m (``P[0]`` the base origin, ``P[-1]`` the tool).
        J : numpy.ndarray
            (m, 3, n) Jacobians ``dP_k/dq``, world frame, m/rad.
        """
        p_out, j_out = self.fn(np.asarray(q, dtype=float))
        p = np.array(p_out).T @ self.rotation.T + self.translation
        jac = np.array(j_out).reshape(self.n_points, 3, -1)
        return p, np.einsum("ij,kjn->kin", self.rotation, jac)

    def points(self, q: np.ndarray) -> np.ndarray:
        """World positions of the link end points, (m, 3) in m, for ``q`` in rad."""
        return self.evaluate(q)[0]


def link_kinematics(chain: Chain, base: np.ndarray | None = None) -> LinkKinematics:
    """Build the link-point Function of a chain (once per plan).

    Parameters
    ----------
    chain : Chain
        Serial chain (e.g. :func:`cdhr_design.models.robots.chain_of`).
    base : array_like, optional
        4x4 pose of the chain's base frame in the world frame (translation in m).

    Returns
    -------
    LinkKinematics
    """
    base = np.eye(4) if base is None else np.asarray(base, dtype=float)
    q = ca.SX.sym("q", chain.n_q)
    keep, lengths = distinct_frames(chain)
    origins = frame_origins(chain, q)            # base frame: world pose applied later
    exprs = [origins[k] for k in keep]
    stacked = ca.vertcat(*exprs)
    fn = ca.Function("link_points", [q], [ca.horzcat(*exprs), ca.jacobian(stacked, q)],
                     ["q"], ["P", "J"])
    rot, trans = base[:3, :3].copy(), base[:3, 3].copy()
    # velocity space of the tool: planar if the tool Jacobians of random q span a plane
    rng = np.random.default_rng(12345)
    samples = [np.zeros(chain.n_q)] + [rng.uniform(-1.0, 1.0, chain.n_q) for _ in range(4)]
    jt = np.hstack([np.array(fn(s)[1])[-3:, :] for s in samples])
    u, sv, _vt = np.linalg.svd(rot @ jt)
    rank = int(np.sum(sv > 1e-9 * sv[0]))
    normal = u[:, 2].copy() if rank == 2 else None
    basis = u[:, :rank].T.copy()
    return LinkKinematics(fn=fn, frames=tuple(k - 1 for k in keep), lengths=lengths,
                          plane_basis=basis, plane_normal=normal, rotation=rot,
                          translation=trans)
