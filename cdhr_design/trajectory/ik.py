"""Null-space task-priority differential inverse kinematics (section 1.2.2, eqs. 1.1-1.4).

Three tasks, in order of priority (the text: "setting as primary task joint limits
satisfaction, as secondary task obstacles avoidance, and as tertiary task following the
desired trajectory"):

1. **Joint limits** (1.2, 1.3). ``J_1^dagger = H``, a diagonal activation matrix with
   ``h_ii = 1`` when joint ``i`` is at or beyond its (activation) limit, and
   ``v_1,i = +qd_l`` below the lower limit, ``-qd_l`` above the upper one. The text's
   symmetric ``|q_i| >= q_i,max`` is generalised to ``q_i <= q_min,i + delta_q`` or
   ``q_i >= q_max,i - delta_q``: the task activates ``delta_q`` inside the hard limits so
   that the fixed-step integration never crosses them.
2. **Obstacle avoidance** (1.4). For every repulsive sphere and every link (the segment
   between consecutive frame origins), ``p_o`` is the point of the link closest to the
   centre ``p_c`` (closest points of adjacent links less than 0.1 m apart, i.e. at their
   common joint, give one row); for every plane and every frame origin, the origin
   itself. Each gives a row ``n_o^T J(p_o)`` of ``J_2`` (``n_o`` of 1.4, or the plane
   normal) and ``v_2 = v_o (d_act - d) / margin``, with ``d = |p_o - p_c| - r_o`` (plane:
   the signed distance) and ``d_act = safety + margin``: inside ``d_act`` it is the
   velocity away from the obstacle of the text (``v_o`` at the safety distance); outside,
   up to ``d_act + 2 margin``, it is negative and bounds the speed of approach (a
   velocity damper), so the obstacle rows come into play without a jump. The rows are
   lower bounds ``n_o^T J qd >= v_2``: a row is enforced as an equality only while the
   motion would otherwise violate it (see ``"recursive"`` below), so a point already
   moving away is left alone. An attractive sphere acts on the link end points (joints
   and tool) inside it: such a point is pulled back towards the centre (``-n_o``) when
   its depth ``r_o - |p_o - p_c|`` drops below ``d_act``; once deeper than the safety
   distance it is held inside (a convex sphere then holds the links between such points
   too). Points outside an attractive sphere are free.
3. **End-effector tracking**: ``J_3`` the position Jacobian of the tool point, ``v_3 =
   v_ref + K_p (p_ref - p)`` (velocity feed-forward and position feedback) on the
   reference :meth:`Scenario.path`. For a planar chain both are reduced to the plane of
   motion (the out-of-plane row of ``J_3`` is identically zero).

Two solution methods (``method=``):

* ``"recursive"`` (default): the exact task-priority form of Siciliano and Slotine (1991),
  ``qd_1 = H v_1``, ``qd_2 = qd_1 + (J_2 N_1)^# (v_2 - J_2 qd_1)``,
  ``qd = qd_2 + (J_3 N_12)^# (v_3 - J_3 qd_2)`` with ``N_1 = I - H`` and ``N_12`` the
  projector onto the null space of ``[H; J_2]``, where ``J_2`` holds the enforced rows. A
  lower-priority task never changes a higher-priority task velocity, so the enforced
  rows hold exactly (up to damping). The enforced set is found by a primal active-set
  iteration warm-started from the previous step: add the most violated row, release an
  enforced row when the solution without it satisfies it.
* ``"eq1_1"``: eq. 1.1 as printed, ``qd = J_1^# v_1 + N_1 J_2^# v_2 + N_1 N_2 J_3^# v_3``,
  every row inside ``d_act`` enforced. When ``N_1`` and ``N_2`` do not commute its
  tertiary term can disturb the secondary task, and an enforced row pushes a point away
  even when the tracking task already moves it away; clearances and checkpoints are not
  guaranteed. It is kept for comparison with the text.

An optional fourth, lowest-priority posture task (``IKGains.posture``, off by default)
pulls the joints towards the middle of their ranges in the remaining null space.

``^#`` is a damped least-squares pseudo-inverse (singularity-robust inverse of Nakamura
and Hanafusa) with the variable damping of Chiaverini: with ``sigma_min`` the least
non-zero singular value, ``lambda^2 = 0`` if ``sigma_min >= eps`` and ``lambda^2 =
lambda_max^2 (1 - (sigma_min / eps)^2)`` otherwise (``eps`` and ``lambda_max`` in m/rad,
:class:`IKGains`). Null-space projectors use the undamped pseudo-inverse (singular values
below ``1e-9 sigma_max`` count as zero). The joint velocity is then scaled uniformly so
that no ``|qd_i|`` exceeds ``qd_max,i`` (the direction of every task is kept), and
integrated with a fixed-step explicit Euler rule ``q_{k+1} = q_k + dt qd_k``.
"""

from __future__ import annotations

import csv
import io
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from ..fileio import atomic_write_text
from ..models.multibody import Chain
from ..params import Robot, load_robot
from .scenario import Scenario, ScenarioError

__all__ = [
    "IK_METHODS",
    "Check",
    "CheckpointReach",
    "IKGains",
    "KinematicPlan",
    "LinkKinematics",
    "actuator_trajectory",
    "anchor_trajectory",
    "link_kinematics",
    "plan_kinematic",
    "segment_closest_point",
]

#: solution methods of :func:`plan_kinematic`
IK_METHODS: tuple[str, ...] = ("recursive", "eq1_1")

#: closest points of adjacent links nearer than this [m] make one obstacle row
_MERGE_DISTANCE = 0.1
#: the recursive method considers obstacle rows up to this many activation margins beyond
#: d_act, where they bound the approach speed (velocity damper)
_ZONE = 2.0


# --------------------------------------------------------------------------- settings


@dataclass(frozen=True)
class IKGains:
    """Gains and thresholds of the null-space IK.

    Attributes
    ----------
    kp : float
        Position feedback gain of the tracking task, 1/s.
    qd_l : float
        Joint velocity ``qd_l`` of eq. 1.3 that brings a joint back into its range, rad/s
        (clipped to the joint's ``qd_max``).
    limit_margin : float
        ``delta_q``: the limit task activates this far inside the hard limits, rad.
    obstacle_speed : float
        ``v_o``: speed away from an obstacle at the safety distance, m/s.
    activation_margin : float
        ``margin``, m: points are held at ``d_act = safety + margin`` from an obstacle
        (``v_2 = 0`` there), pushed away inside it and slowed down on approach from
        ``d_act + 2 margin``.
    posture : float
        Gain of the optional lowest-priority posture task, 1/s: ``k (q_c - q)`` with ``q_c``
        the middle of the joint ranges, projected into the null space of the three tasks
        (gradient projection, Liegeois 1977). It only resolves the redundancy the three
        tasks of eq. 1.1 leave free (the minimum-norm solution lets the posture drift);
        0, the default, is the three-task scheme of the text, which the built-in task
        needs no more than.
    eps : float
        Singular-value threshold below which damping starts, m/rad.
    lambda_max : float
        Largest damping factor, m/rad.
    """

    kp: float = 10.0
    qd_l: float = 0.2
    limit_margin: float = 0.05
    obstacle_speed: float = 0.1
    activation_margin: float = 0.05
    posture: float = 0.0
    eps: float = 0.05
    lambda_max: float = 0.05

    def __post_init__(self) -> None:
        for name in ("kp", "qd_l", "limit_margin", "obstacle_speed", "activation_margin",
                     "eps", "lambda_max"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"IKGains.{name}: expected a positive number, got {value!r}")
        if not (isinstance(self.posture, int | float) and math.isfinite(self.posture)
                and self.posture >= 0):
            raise ValueError(f"IKGains.posture: expected a non-negative number, got "
                             f"{self.posture!r}")


# --------------------------------------------------------------------------- kinematics


@dataclass(frozen=True, eq=False)
class LinkKinematics:
    """Link points of a chain in the world frame and their Jacobians (one CasADi call).

    The links are the segments between consecutive distinct frame origins of
    :attr:`Chain.fk` (base origin first, tool last); ``points`` returns those origins.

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
    poses = chain.fk(q)
    poses = [poses] if not isinstance(poses, list | tuple) else list(poses)
    rng = np.random.default_rng(12345)
    samples = [np.zeros(chain.n_q)] + [rng.uniform(-1.0, 1.0, chain.n_q) for _ in range(4)]
    numeric = [chain.frame_poses(s) for s in samples]
    # keep the base origin and every frame origin at a non-zero (constant) distance from the
    # previous kept point
    frames, exprs = [-1], [ca.SX.zeros(3, 1)]
    prev = [np.zeros(3) for _ in samples]
    lengths = []
    for k in range(len(poses)):
        here = [numeric[i][k][:3, 3] for i in range(len(samples))]
        dist = [float(np.linalg.norm(h - p)) for h, p in zip(here, prev, strict=True)]
        if max(dist) < 1e-9:
            continue
        frames.append(k)
        exprs.append(poses[k][:3, 3])
        lengths.append(dist[0])
        prev = here
    stacked = ca.vertcat(*exprs)
    fn = ca.Function("link_points", [q], [ca.horzcat(*exprs), ca.jacobian(stacked, q)],
                     ["q"], ["P", "J"])
    rot, trans = base[:3, :3].copy(), base[:3, 3].copy()
    # velocity space of the tool: planar if the tool Jacobians of random q span a plane
    jt = np.hstack([np.array(fn(s)[1])[-3:, :] for s in samples])
    u, sv, _vt = np.linalg.svd(rot @ jt)
    rank = int(np.sum(sv > 1e-9 * sv[0]))
    normal = u[:, 2].copy() if rank == 2 else None
    basis = u[:, :rank].T.copy()
    return LinkKinematics(fn=fn, frames=tuple(frames), lengths=np.array(lengths),
                          plane_basis=basis, plane_normal=normal, rotation=rot,
                          translation=trans)


def segment_closest_point(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> tuple[float,
                                                                                 np.ndarray]:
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
    d = b - a
    dd = float(d @ d)
    s = 0.0 if dd == 0.0 else min(1.0, max(0.0, float((p - a) @ d) / dd))
    return s, a + s * d


# --------------------------------------------------------------------------- linear algebra


def _dls(mat: np.ndarray, eps: float, lambda_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Damped pseudo-inverse (variable damping) and the undamped row-space projector."""
    u, sv, vt = np.linalg.svd(mat, full_matrices=False)
    if sv.size == 0 or sv[0] <= 0.0:
        n = mat.shape[1]
        return np.zeros((n, mat.shape[0])), np.zeros((n, n))
    keep = sv > 1e-9 * sv[0]
    u, sv, vt = u[:, keep], sv[keep], vt[keep]
    smin = float(sv[-1])
    lam2 = 0.0 if smin >= eps else lambda_max**2 * (1.0 - (smin / eps) ** 2)
    inv = (vt.T * (sv / (sv**2 + lam2))) @ u.T
    return inv, vt.T @ vt


def _solve_recursive(h: np.ndarray, v1: np.ndarray, j2: np.ndarray, v2: np.ndarray,
                     j3: np.ndarray, v3: np.ndarray, posture: np.ndarray | None,
                     gains: IKGains, warm: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Exact task priority with the obstacle rows as lower bounds (primal active set).

    A candidate row of J_2 is enforced (``n_o^T J qd = v_2``) only where the solution
    without it would move that point towards the obstacle faster than ``v_2`` allows
    (``n_o^T J qd < v_2``). Starting from ``warm`` (the rows enforced at the previous
    step), violated rows are added, then an enforced row is released when the solution
    without it satisfies it anyway. Keeping the set from step to step avoids chattering.
    Returns the joint velocity (rad/s) and the enforced-row mask.
    """
    n = h.shape[0]
    qd1 = h * v1
    n1 = np.eye(n) - np.diag(h)

    def solve(active: np.ndarray) -> np.ndarray:
        qd, n12 = qd1, n1
        if active.any():
            ja, va = j2[active], v2[active]
            inv2, proj2 = _dls(ja @ n1, gains.eps, gains.lambda_max)
            qd = qd + inv2 @ (va - ja @ qd)
            n12 = n1 - proj2
        inv3, proj3 = _dls(j3 @ n12, gains.eps, gains.lambda_max)
        qd = qd + inv3 @ (v3 - j3 @ qd)
        if posture is not None:
            qd = qd + (n12 - proj3) @ posture
        return qd

    m = v2.shape[0]
    active = np.zeros(m, dtype=bool) if warm is None else warm.copy()
    qd = solve(active)
    if m == 0:
        return qd, active
    for _ in range(2 * m + 2):
        short = (j2 @ qd < v2 - 1e-9) & ~active
        if short.any():
            active[int(np.argmin(np.where(short, j2 @ qd - v2, np.inf)))] = True
            qd = solve(active)
            continue
        released = False
        for i in np.flatnonzero(active):
            trial = active.copy()
            trial[i] = False
            qd_t = solve(trial)
            free = ~trial
            if (np.all(j2[free] @ qd_t >= v2[free] - 1e-9)
                    and j2[i] @ qd_t >= v2[i] + 1e-9):
                active, qd, released = trial, qd_t, True
                break
        if not released:
            break
    return qd, active


def _solve_eq11(h: np.ndarray, v1: np.ndarray, j2: np.ndarray, v2: np.ndarray,
                j3: np.ndarray, v3: np.ndarray, posture: np.ndarray | None,
                gains: IKGains) -> np.ndarray:
    """Eq. 1.1 as printed, every candidate row of J_2 enforced. Returns qd (rad/s)."""
    n = h.shape[0]
    eye = np.eye(n)
    n1 = eye - np.diag(h)
    qd = h * v1
    n2 = eye
    if v2.shape[0]:
        inv2, proj2 = _dls(j2, gains.eps, gains.lambda_max)
        qd = qd + n1 @ (inv2 @ v2)
        n2 = eye - proj2
    inv3, proj3 = _dls(j3, gains.eps, gains.lambda_max)
    qd = qd + n1 @ (n2 @ (inv3 @ v3))
    if posture is not None:
        qd = qd + n1 @ (n2 @ ((eye - proj3) @ posture))
    return qd


# --------------------------------------------------------------------------- result


@dataclass(frozen=True)
class Check:
    """One verified property of a plan."""

    name: str
    required: float
    achieved: float
    unit: str
    passed: bool


@dataclass(frozen=True)
class CheckpointReach:
    """How close the end effector came to one checkpoint.

    Attributes
    ----------
    name : str
        Checkpoint label.
    position : tuple of float
        Checkpoint, world frame, m.
    reached : bool
        ``distance <= tolerance``.
    distance : float
        Least distance of the end effector from the checkpoint over the plan, m.
    time : float
        Time of that least distance, s.
    reference_time : float
        Time at which the reference passes the checkpoint, s.
    tolerance : float
        Reach tolerance, m.
    """

    name: str
    position: tuple[float, float, float]
    reached: bool
    distance: float
    time: float
    reference_time: float
    tolerance: float


@dataclass(frozen=True, eq=False)
class KinematicPlan:
    """Joint trajectory of an inspection task from :func:`plan_kinematic`.

    Attributes
    ----------
    scenario : Scenario
        The task.
    robot : Robot
        Parameter set planned for.
    method : str
        One of :data:`IK_METHODS`.
    gains : IKGains
        Gains used.
    dt : float
        Integration step, s.
    t : numpy.ndarray
        (m,) times, s.
    q, qd : numpy.ndarray
        (m, n) joint angles (rad) and velocities (rad/s); ``qd[k]`` drives step k -> k+1
        (the last row repeats the one before).
    ee, ee_ref : numpy.ndarray
        (m, 3) actual and reference end-effector positions, world frame, m.
    tracking_error : numpy.ndarray
        (m,) ``|ee - ee_ref|``, m.
    clearance : dict of str to numpy.ndarray
        Per obstacle and plane, the (m,) least clearance over the links beyond the safety
        distance, m (negative = violation; attractive obstacles: over the points held
        inside, NaN while there is none).
    checkpoints : tuple of CheckpointReach
        Reach table.
    joint_margin : numpy.ndarray
        (n,) least distance of each joint from its nearer hard limit over the plan, rad
        (negative = violation).
    speed_ratio : numpy.ndarray
        (n,) largest ``|qd_i| / qd_max,i`` over the plan.
    n_active : numpy.ndarray
        (m,) number of active obstacle rows (J_2) at each sample.
    limit_active : numpy.ndarray
        (m,) number of joints whose limit task is active at each sample.
    points : numpy.ndarray
        (m, p, 3) link end points (base origin first, tool last) at every sample, m.
    plane_normal : numpy.ndarray or None
        (3,) world normal of the plane of motion of a planar robot, else None.
    runtime_s : float
        Wall time of the planning loop, s.
    """

    scenario: Scenario
    robot: Robot = field(repr=False)
    method: str
    gains: IKGains
    dt: float
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    ee: np.ndarray
    ee_ref: np.ndarray
    tracking_error: np.ndarray
    clearance: dict[str, np.ndarray]
    checkpoints: tuple[CheckpointReach, ...]
    joint_margin: np.ndarray
    speed_ratio: np.ndarray
    n_active: np.ndarray
    limit_active: np.ndarray
    points: np.ndarray = field(repr=False)
    plane_normal: np.ndarray | None = None
    runtime_s: float = 0.0

    # ------------------------------------------------------------------ summaries
    def poses(self, count: int = 11) -> np.ndarray:
        """``count`` poses evenly spaced in time along the plan, first and last included,
        (count, n) [rad] (the design and verification poses of a task)."""
        if count < 1:
            raise ValueError(f"poses: count must be >= 1, got {count}")
        idx = np.linspace(0, len(self.t) - 1, int(count)).round().astype(int)
        return self.q[idx].copy()

    @property
    def min_clearance(self) -> dict[str, float]:
        """Least clearance beyond the safety distance per obstacle and plane, m."""
        out = {}
        for name, arr in self.clearance.items():
            finite = arr[np.isfinite(arr)]
            out[name] = float(finite.min()) if finite.size else math.inf
        return out

    @property
    def tracking_max(self) -> float:
        """Largest tracking error, m."""
        return float(np.max(self.tracking_error))

    @property
    def tracking_rms(self) -> float:
        """Root-mean-square tracking error over the samples, m."""
        return float(np.sqrt(np.mean(self.tracking_error**2)))

    @property
    def limit_violations(self) -> tuple[str, ...]:
        """Human-readable list of joint position and speed limit violations (empty if none)."""
        out = []
        for i, m in enumerate(self.joint_margin):
            if m < 0:
                out.append(f"joint {i + 1}: {-m:.3g} rad beyond its position limit")
        for i, r in enumerate(self.speed_ratio):
            if r > 1.0 + 1e-9:
                out.append(f"joint {i + 1}: speed {r:.3g} x qd_max")
        return tuple(out)

    def checks(self) -> tuple[Check, ...]:
        """Every checkpoint reached, every clearance non-negative, limits respected."""
        out = [Check(f"checkpoint {c.name}", c.tolerance, c.distance, "m", c.reached)
               for c in self.checkpoints]
        for name, value in self.min_clearance.items():
            out.append(Check(f"clearance {name}", 0.0, value, "m", value >= 0.0))
        margin = float(np.min(self.joint_margin))
        out.append(Check("joint limits (margin)", 0.0, margin, "rad", margin >= 0.0))
        ratio = float(np.max(self.speed_ratio))
        out.append(Check("joint speed / qd_max", 1.0, ratio, "-", ratio <= 1.0 + 1e-9))
        return tuple(out)

    @property
    def passed(self) -> bool:
        """All :meth:`checks` pass."""
        return all(c.passed for c in self.checks())

    def table(self) -> str:
        """Checkpoint table, clearances, limits and tracking statistics as text."""
        rows = [f"Kinematic plan: {self.scenario.name} on {self.robot.name} "
                f"(method {self.method}, dt {self.dt:g} s, {self.t[-1]:.2f} s)",
                f"{'checkpoint':10s} {'x [m]':>7s} {'y [m]':>7s} {'z [m]':>7s} "
                f"{'closest [mm]':>12s} {'at t [s]':>8s} {'ref t [s]':>9s}  reached"]
        for c in self.checkpoints:
            x, y, z = c.position
            rows.append(f"{c.name:10s} {x:7.3f} {y:7.3f} {z:7.3f} {1e3 * c.distance:12.2f} "
                        f"{c.time:8.2f} {c.reference_time:9.2f}  "
                        f"{'yes' if c.reached else 'NO'}")
        rows.append(f"{'obstacle':16s} {'min clearance [mm]':>18s}")
        for name, value in self.min_clearance.items():
            rows.append(f"{name:16s} {1e3 * value:18.1f}  {'ok' if value >= 0 else 'VIOLATED'}")
        rows.append(f"tracking error: max {1e3 * self.tracking_max:.2f} mm, "
                    f"RMS {1e3 * self.tracking_rms:.2f} mm")
        rows.append(f"joint limit margin: {np.degrees(np.min(self.joint_margin)):.2f} deg; "
                    f"max speed ratio {np.max(self.speed_ratio):.3f}")
        viol = self.limit_violations
        rows.append("limit violations: " + ("none" if not viol else "; ".join(viol)))
        rows.append(f"all checks passed: {'yes' if self.passed else 'NO'}")
        return "\n".join(rows)

    def to_json(self, samples: bool = False) -> dict[str, Any]:
        """Summary as a JSON-ready dict (SI units); ``samples=True`` adds the time series."""
        out: dict[str, Any] = {
            "scenario": self.scenario.name, "robot": self.robot.name, "method": self.method,
            "dt_s": self.dt, "duration_s": float(self.t[-1]), "passed": self.passed,
            "tracking_error_max_m": self.tracking_max,
            "tracking_error_rms_m": self.tracking_rms,
            "min_clearance_m": self.min_clearance,
            "checkpoints": [{"name": c.name, "position_m": list(c.position),
                             "reached": c.reached, "distance_m": c.distance,
                             "time_s": c.time, "reference_time_s": c.reference_time}
                            for c in self.checkpoints],
            "joint_margin_rad": self.joint_margin.tolist(),
            "speed_ratio": self.speed_ratio.tolist(),
            "limit_violations": list(self.limit_violations),
            "checks": [{"name": c.name, "required": c.required, "achieved": c.achieved,
                        "unit": c.unit, "pass": c.passed} for c in self.checks()],
            "gains": {k: getattr(self.gains, k) for k in self.gains.__dataclass_fields__},
            "runtime_s": self.runtime_s,
        }
        if samples:
            out["samples"] = {"t_s": self.t.tolist(), "q_rad": self.q.tolist(),
                              "qd_rad_s": self.qd.tolist(), "ee_m": self.ee.tolist(),
                              "ee_ref_m": self.ee_ref.tolist(),
                              "tracking_error_m": self.tracking_error.tolist()}
        return out

    def to_csv(self, path: str | Path) -> Path:
        """Write the time series to a CSV file (atomically).

        Columns: ``t_s``, ``q<i>_rad``, ``qd<i>_rad_s``, ``ee_{x,y,z}_m``,
        ``ref_{x,y,z}_m``, ``tracking_error_m``, ``clearance_<name>_m``.

        Parameters
        ----------
        path : str or Path
            Output file.

        Returns
        -------
        Path
        """
        n = self.q.shape[1]
        head = (["t_s"] + [f"q{i + 1}_rad" for i in range(n)]
                + [f"qd{i + 1}_rad_s" for i in range(n)]
                + [f"ee_{a}_m" for a in "xyz"] + [f"ref_{a}_m" for a in "xyz"]
                + ["tracking_error_m"] + [f"clearance_{k}_m" for k in self.clearance])
        cols = np.column_stack([self.t, self.q, self.qd, self.ee, self.ee_ref,
                                self.tracking_error] + list(self.clearance.values()))
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(head)
        for row in cols:
            writer.writerow([f"{x:.9g}" for x in row])
        return atomic_write_text(path, buf.getvalue())

    def plot(self, kind: str = "scenario", path: str | Path | None = None, **kw: Any) -> Any:
        """Draw the plan (forwards to :mod:`cdhr_design.plotting.trajectory`).

        Parameters
        ----------
        kind : {"scenario", "joints", "errors", "strip"}
            Fig. 1.2-style scene with the robot poses, joint trajectories, tracking error
            and clearances, or a strip of animation frames.
        path : str or Path, optional
            File to save the figure to.
        **kw
            Passed to the plotting function.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from ..plotting import trajectory as tp

        funcs = {"scenario": tp.plot_scenario, "joints": tp.plot_joints,
                 "errors": tp.plot_errors, "strip": tp.plot_frames}
        if kind not in funcs:
            raise ValueError(f"kind must be one of {', '.join(funcs)}, got {kind!r}")
        return funcs[kind](self, path=path, **kw)


# --------------------------------------------------------------------------- planner


def _robot_of(scenario: Scenario, robot: Robot | str | None) -> Robot:
    if robot is None:
        robot = scenario.robot
    if isinstance(robot, Robot):
        return robot
    return load_robot(robot)


def _clearances(scenario: Scenario, pts: np.ndarray) -> dict[str, float]:
    """Least clearance of the links (segments between ``pts``) per repulsive obstacle and
    plane, m."""
    out: dict[str, float] = {}
    for ob in scenario.repulsive:
        vals = []
        for i in range(len(pts) - 1):
            _s, c = segment_closest_point(pts[i], pts[i + 1], ob.centre)
            vals.append(float(np.linalg.norm(c - ob.centre)) - ob.radius - ob.safety)
        out[ob.name] = min(vals)
    for pl in scenario.planes:
        out[pl.name] = float(np.min(pl.clearance(pts)))
    return out


def _check_upfront(scenario: Scenario, kin: LinkKinematics, q0: np.ndarray,
                   start_tol: float) -> None:
    """Refuse tasks that cannot be planned, with one line naming the field."""
    where = scenario.origin
    base = kin.translation
    for ob in scenario.repulsive:
        if np.linalg.norm(base - ob.centre) < ob.radius + ob.safety:
            raise ScenarioError(f"{where}: [obstacles.{ob.name}] centre_m: the obstacle "
                                "(with its safety distance) encloses the robot base at "
                                f"{np.round(base, 3).tolist()} m")
    for pl in scenario.planes:
        if float(pl.clearance(base)) < 0:
            raise ScenarioError(f"{where}: [planes.{pl.name}] point_m: the robot base at "
                                f"{np.round(base, 3).tolist()} m is within the safety "
                                "distance or on the wrong side of the plane")
    for name, c in zip(scenario.checkpoint_names, scenario.checkpoints, strict=True):
        dist = float(np.linalg.norm(c - base))
        if dist > kin.reach:
            raise ScenarioError(f"{where}: [checkpoints.{name}] position_m: {dist:.3f} m from "
                                f"the robot base, beyond the reach {kin.reach:.3f} m")
        if kin.plane_normal is not None:
            off = float(abs((c - base) @ kin.plane_normal))
            if off > 1e-3:
                raise ScenarioError(f"{where}: [checkpoints.{name}] position_m: {off:.4f} m "
                                    "out of the plane of motion of the planar robot")
    _t, p_ref, _v = scenario.sample(max(200, int(scenario.length / 0.005)))
    dist = np.linalg.norm(p_ref - base, axis=1)
    if np.max(dist) > kin.reach:
        k = int(np.argmax(dist))
        times = scenario.checkpoint_times
        seg = int(np.searchsorted(times, _t[k])) - 1
        seg = min(max(seg, 0), len(times) - 2)
        names = scenario.checkpoint_names
        raise ScenarioError(f"{where}: [checkpoints.{names[seg + 1]}] position_m: the spline "
                            f"between {names[seg]} and {names[seg + 1]} leaves the reach "
                            f"({dist[k]:.3f} m > {kin.reach:.3f} m)")
    pts = kin.points(q0)
    ee_err = float(np.linalg.norm(pts[-1] - scenario.checkpoints[0]))
    if ee_err > start_tol:
        raise ScenarioError(f"{where}: [joints] q0_rad: the end effector of q0 is "
                            f"{ee_err:.4f} m from the first checkpoint "
                            f"{scenario.checkpoint_names[0]} (the path starts there; "
                            f"tolerance {start_tol} m)")
    for name, value in _clearances(scenario, pts).items():
        if value < 0:
            raise ScenarioError(f"{where}: [joints] q0_rad: the initial configuration is "
                                f"{-value:.4f} m inside the safety distance of {name}")


def _obstacle_rows(scenario: Scenario, pts: np.ndarray, jac: np.ndarray, gains: IKGains,
                   out_clear: dict[str, float], reach: float,
                   captured: dict[str, set[int]]
                   ) -> tuple[list[np.ndarray], list[float], list[tuple[str, int]]]:
    """Candidate rows of J_2 and v_2 (eq. 1.4) and the clearances at this sample.

    A row is a candidate while its clearance is below ``d_act + reach * margin``;
    ``v_2 = v_o (d_act - d) / margin`` (negative outside ``d_act``: a bound on the
    approach speed). ``captured`` (updated in place) holds, per attractive obstacle, the
    points that have been deeper inside than its safety distance.
    """
    rows: list[np.ndarray] = []
    vel: list[float] = []
    keys: list[tuple[str, int]] = []  # (obstacle or plane, link or point index)
    margin = gains.activation_margin
    k_o = gains.obstacle_speed / margin
    zone = reach * margin
    n_links = len(pts) - 1
    for ob in scenario.repulsive:
        best = math.inf
        d_act = ob.safety + margin
        cands: list[tuple[float, np.ndarray, np.ndarray, int]] = []  # clear, point, row, link
        for i in range(n_links):
            s, c = segment_closest_point(pts[i], pts[i + 1], ob.centre)
            diff = c - ob.centre
            dist = float(np.linalg.norm(diff))
            clear = dist - ob.radius
            best = min(best, clear - ob.safety)
            if clear >= d_act + zone or dist <= 1e-9:
                continue
            row = (diff / dist) @ ((1.0 - s) * jac[i] + s * jac[i + 1])
            # two links whose closest points (nearly) coincide at their common joint give
            # one constraint, not two nearly dependent rows: keep the nearer one
            if cands and np.linalg.norm(cands[-1][1] - c) < _MERGE_DISTANCE:
                if clear < cands[-1][0]:
                    cands[-1] = (clear, c, row, cands[-1][3])
                continue
            cands.append((clear, c, row, i))
        for clear, _c, row, i in cands:
            rows.append(row)
            vel.append(k_o * (d_act - clear))
            keys.append((ob.name, i))
        out_clear[ob.name] = best
    for ob in scenario.attractive:
        # link end points inside the sphere are pulled back towards the centre near its
        # surface; clearance counts the points captured (once deeper than the safety)
        d_act = ob.safety + margin
        held = captured.setdefault(ob.name, set())
        diff = pts - ob.centre
        dist = np.linalg.norm(diff, axis=1)
        depth = ob.radius - dist
        for k in np.flatnonzero((depth > 0) & (dist > 1e-9)):
            if k == 0 or depth[k] >= d_act + zone:
                continue
            rows.append(-(diff[k] / dist[k]) @ jac[k])
            vel.append(k_o * (d_act - float(depth[k])))
            keys.append((ob.name, int(k)))
        held.update(int(k) for k in np.flatnonzero(depth >= ob.safety))
        out_clear[ob.name] = (float(min(depth[k] for k in held)) - ob.safety if held
                              else math.nan)
    for pl in scenario.planes:
        dist = (pts - pl.point) @ pl.normal
        out_clear[pl.name] = float(np.min(dist)) - pl.safety
        d_act = pl.safety + margin
        for k in np.flatnonzero(dist < d_act + zone):
            if k == 0:  # the base origin does not move
                continue
            rows.append(pl.normal @ jac[k])
            vel.append(k_o * (d_act - float(dist[k])))
            keys.append((pl.name, int(k)))
    return rows, vel, keys


def plan_kinematic(scenario: Scenario, robot: Robot | str | None = None, *,
                   dt: float = 0.01, gains: IKGains | None = None,
                   method: str = "recursive", settle: float = 1.0,
                   reach_tol: float = 5e-3, start_tol: float = 0.01) -> KinematicPlan:
    """Plan the joint trajectory of an inspection task by null-space IK (eqs. 1.1-1.4).

    Parameters
    ----------
    scenario : Scenario
        The task (checkpoints, obstacles, planes, limits); see :func:`load_scenario`.
    robot : Robot or str, optional
        Parameter set; defaults to ``scenario.robot``.
    dt : float
        Fixed integration step, s.
    gains : IKGains, optional
        Gains and thresholds (defaults of :class:`IKGains`).
    method : {"recursive", "eq1_1"}
        Exact recursive task priority (default) or eq. 1.1 as printed.
    settle : float
        Time the reference holds the last checkpoint after the path ends, s.
    reach_tol : float
        A checkpoint counts as reached when the end effector comes within this distance, m.
    start_tol : float
        Largest allowed distance of the end effector of ``q0`` from the first checkpoint, m.

    Returns
    -------
    KinematicPlan
        Joint trajectory, tracking errors, clearances and the checkpoint reach table. A
        checkpoint that cannot be reached without violating a safety distance is reported
        as not reached (with its distance); the plan keeps clear.

    Raises
    ------
    ScenarioError
        Before planning, if a checkpoint or the path is beyond the reach of the robot or out
        of its plane of motion, an obstacle or plane encloses the base, the robot has a
        different number of joints, or ``q0`` is not at the first checkpoint or starts in
        collision.

    Examples
    --------
    >>> from cdhr_design.trajectory import load_scenario, plan_kinematic
    >>> plan = plan_kinematic(load_scenario("manhole_inspection"))
    >>> plan.passed
    True
    """
    if method not in IK_METHODS:
        raise ValueError(f"method must be one of {', '.join(IK_METHODS)}, got {method!r}")
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
    gains = gains or IKGains()
    rob = _robot_of(scenario, robot)
    from ..models.robots import chain_of

    chain = chain_of(rob)
    if chain.n_q != scenario.n_joints:
        raise ScenarioError(f"{scenario.origin}: [joints] q0_rad: {scenario.n_joints} angles "
                            f"but robot {rob.name} has {chain.n_q} joints")
    kin = link_kinematics(chain, scenario.base)
    q = scenario.q0.astype(float).copy()
    _check_upfront(scenario, kin, q, start_tol)

    n = chain.n_q
    basis = kin.plane_basis
    q_lo = scenario.q_min + gains.limit_margin
    q_hi = scenario.q_max - gains.limit_margin
    qd_l = np.minimum(gains.qd_l, scenario.qd_max)
    q_mid = 0.5 * (scenario.q_min + scenario.q_max)
    n_steps = int(math.ceil((scenario.duration + settle) / dt))
    t = np.arange(n_steps + 1) * dt
    p_ref, v_ref = scenario.path(t)
    names = [o.name for o in scenario.obstacles] + [p.name for p in scenario.planes]
    qs = np.empty((n_steps + 1, n))
    qds = np.zeros((n_steps + 1, n))
    pts_all = np.empty((n_steps + 1, kin.n_points, 3))
    clear = {k: np.empty(n_steps + 1) for k in names}
    n_active = np.zeros(n_steps + 1, dtype=int)
    lim_active = np.zeros(n_steps + 1, dtype=int)
    enforced: set[tuple[str, int]] = set()
    captured: dict[str, set[int]] = {}
    start = time.perf_counter()
    for k in range(n_steps + 1):
        pts, jac = kin.evaluate(q)
        qs[k] = q
        pts_all[k] = pts
        here: dict[str, float] = {}
        rows, vel, keys = _obstacle_rows(scenario, pts, jac, gains, here,
                                         _ZONE if method == "recursive" else 0.0, captured)
        for name in names:
            clear[name][k] = here[name]
        if k == n_steps:
            break
        # task 1: joint limits (1.2, 1.3)
        h = ((q <= q_lo) | (q >= q_hi)).astype(float)
        v1 = np.where(q <= q_lo, qd_l, np.where(q >= q_hi, -qd_l, 0.0))
        lim_active[k] = int(h.sum())
        # task 3 data
        j3 = basis @ jac[-1]
        v3 = basis @ (v_ref[k] + gains.kp * (p_ref[k] - pts[-1]))
        posture = gains.posture * (q_mid - q) if gains.posture > 0 else None
        j2 = np.array(rows).reshape(-1, n)
        v2 = np.array(vel)
        if method == "recursive":
            warm = np.array([key in enforced for key in keys], dtype=bool)
            qd, mask = _solve_recursive(h, v1, j2, v2, j3, v3, posture, gains, warm)
            enforced = {key for key, on in zip(keys, mask, strict=True) if on}
            n_used = len(enforced)
        else:
            qd = _solve_eq11(h, v1, j2, v2, j3, v3, posture, gains)
            n_used = len(v2)
        n_active[k] = n_used
        ratio = float(np.max(np.abs(qd) / scenario.qd_max))
        if ratio > 1.0:
            qd = qd / ratio
        qds[k] = qd
        q = q + dt * qd
    qds[-1] = qds[-2] if n_steps > 0 else 0.0
    runtime = time.perf_counter() - start

    ee = pts_all[:, -1, :]
    err = np.linalg.norm(ee - p_ref, axis=1)
    ref_times = scenario.checkpoint_times
    reach = []
    for name, c, tr in zip(scenario.checkpoint_names, scenario.checkpoints, ref_times,
                           strict=True):
        d = np.linalg.norm(ee - c, axis=1)
        i = int(np.argmin(d))
        reach.append(CheckpointReach(name=name, position=tuple(float(x) for x in c),
                                     reached=bool(d[i] <= reach_tol), distance=float(d[i]),
                                     time=float(t[i]), reference_time=float(tr),
                                     tolerance=reach_tol))
    margin = np.minimum(qs - scenario.q_min, scenario.q_max - qs).min(axis=0)
    speed = (np.abs(qds) / scenario.qd_max).max(axis=0)
    for arr in [t, qs, qds, ee, p_ref, err, margin, speed, pts_all, n_active, lim_active,
                *clear.values()]:
        arr.setflags(write=False)
    return KinematicPlan(scenario=scenario, robot=rob, method=method, gains=gains,
                         dt=float(dt), t=t, q=qs, qd=qds, ee=ee, ee_ref=p_ref,
                         tracking_error=err, clearance=clear, checkpoints=tuple(reach),
                         joint_margin=margin, speed_ratio=speed, n_active=n_active,
                         limit_active=lim_active, points=pts_all,
                         plane_normal=kin.plane_normal, runtime_s=runtime)


# --------------------------------------------------------------------------- actuators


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
        coupled routing of eqs. 5.7, 5.8).

    Returns
    -------
    displacement : numpy.ndarray
        (m, n) anchor displacement from the first sample, m: ``r_i (q_i - q_i(0))`` for a
        diagonal routing, ``L(q) - L(q(0))`` of eq. 5.7 for a coupled one.
    velocity : numpy.ndarray
        (m, n) anchor velocity ``J_l(q) qd``, m/s.
    """
    from ..models.routing import anchor_displacement, jacobian_for

    rob = robot if isinstance(robot, Robot) else load_robot(robot)
    q = np.atleast_2d(np.asarray(q, dtype=float))
    qd = np.atleast_2d(np.asarray(qd, dtype=float))
    if q.shape != qd.shape or q.shape[1] != rob.n_joints:
        raise ValueError(f"q and qd must both have shape (m, {rob.n_joints}), got {q.shape} "
                         f"and {qd.shape}")
    jl = jacobian_for(rob)
    vel = np.array([np.asarray(jl(qk), dtype=float) @ qdk for qk, qdk in zip(q, qd,
                                                                            strict=True)])
    if rob.routing.kind == "diagonal":
        disp = (q - q[0]) * np.asarray(rob.routing.radius, dtype=float)
    else:
        lq = np.array([anchor_displacement(rob.routing.coupling, qk) for qk in q])
        disp = lq - lq[0]
    return disp, vel


def actuator_trajectory(plan: KinematicPlan, robot: Robot | str | None = None
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cable-anchor trajectories the actuators must follow for a plan (section 1.2.2).

    Parameters
    ----------
    plan : KinematicPlan
        Result of :func:`plan_kinematic`.
    robot : Robot or str, optional
        Parameter set; defaults to the one planned for.

    Returns
    -------
    t : numpy.ndarray
        (m,) times, s.
    displacement : numpy.ndarray
        (m, n) anchor displacement from the start, m.
    velocity : numpy.ndarray
        (m, n) anchor velocity ``J_l(q) qd``, m/s.
    """
    disp, vel = anchor_trajectory(plan.q, plan.qd, plan.robot if robot is None else robot)
    return plan.t, disp, vel
