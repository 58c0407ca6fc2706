"""The null-space task-priority planner (eqs. (1.1)-(1.4)): the up-front checks of a task,
the obstacle rows of eq. (1.4), the integration loop of :func:`plan_kinematic` and the
cable-anchor trajectories of a plan (:func:`actuator_trajectory`)."""

from __future__ import annotations

import math
import time

import numpy as np

from ...errors import InputError
from ...models.routing import anchor_trajectory
from ...params import Robot, load_robot
from ..geometry import LinkKinematics, link_kinematics
from ..scenario import SOLID_SECTIONS, Scenario, ScenarioError, closest_on_segments
from .result import CheckpointReach, KinematicPlan
from .settings import IK_METHODS, IKGains
from .solvers import solve_eq11, solve_recursive

__all__ = ["actuator_trajectory", "plan_kinematic"]

#: closest points of adjacent links nearer than this [m] make one obstacle row
_MERGE_DISTANCE = 0.1
#: the recursive method considers obstacle rows up to this many activation margins beyond
#: d_act, where they bound the approach speed (velocity damper)
_ZONE = 2.0


def _robot_of(scenario: Scenario, robot: Robot | str | None) -> Robot:
    if robot is None:
        robot = scenario.robot
    if isinstance(robot, Robot):
        return robot
    return load_robot(robot)


def _clearances(scenario: Scenario, pts: np.ndarray) -> dict[str, float]:
    """Least clearance of the links (segments between ``pts``) per repulsive obstacle,
    plane and solid, m."""
    out: dict[str, float] = {}
    for ob in scenario.repulsive:
        _s, c = _segments_closest(pts[:-1], pts[1:], ob.centre)
        out[ob.name] = float(np.min(np.linalg.norm(c - ob.centre, axis=1))) - ob.radius \
            - ob.safety
    out.update({k: float(v[0]) for k, v in solid_clearances(scenario, pts[None]).items()})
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
    for solid in scenario.solids:
        if float(solid.clearance(base)) < 0:
            raise ScenarioError(f"{where}: [{SOLID_SECTIONS[type(solid).__name__]}."
                                f"{solid.name}] centre_m: the solid (with its safety "
                                "distance) encloses the robot base at "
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


def _add_candidate(cands: list, clear: float, point: np.ndarray, row: np.ndarray,
                   link: int) -> None:
    """Append the obstacle row of ``link`` (clearance [m], closest point [m], Jacobian row)
    to ``cands``; two links whose closest points (nearly) coincide at their common joint
    give one constraint, not two nearly dependent rows: the nearer one is kept."""
    if cands and np.linalg.norm(cands[-1][1] - point) < _MERGE_DISTANCE:
        if clear < cands[-1][0]:
            cands[-1] = (clear, point, row, cands[-1][3])
        return
    cands.append((clear, point, row, link))


def _segments_closest(a: np.ndarray, b: np.ndarray, p: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Closest points of the segments ``a_i``-``b_i`` ((m, 3), m) to the point ``p``:
    (m,) parameters ``s_i`` in [0, 1] and (m, 3) points (the vectorised
    :func:`~cdhr_design.trajectory.geometry.segment_closest_point`)."""
    d = b - a
    dd = np.einsum("ij,ij->i", d, d)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(dd > 0.0, np.clip(((p - a) * d).sum(axis=1) / dd, 0.0, 1.0), 0.0)
    return s, a + s[:, None] * d


def _solid_candidates(solid, pts: np.ndarray, limit: float) -> np.ndarray:
    """Indices of the link segments (between ``pts``) that may come nearer than ``limit``
    [m] to ``solid``: the signed distance is 1-Lipschitz, so no point of a segment of
    length L with end distances d_a, d_b is nearer than (d_a + d_b - L) / 2."""
    d = solid.distance(pts)
    length = np.linalg.norm(pts[1:] - pts[:-1], axis=1)
    return np.flatnonzero(0.5 * (d[:-1] + d[1:] - length) < limit)


def solid_clearances(scenario: Scenario, points: np.ndarray) -> dict[str, np.ndarray]:
    """Least clearance [m] of the links per solid (box, opening) at every sample of a plan,
    from its (samples, points, 3) link points [m] (the grid search of
    :func:`closest_on_segments` on all segments at once)."""
    a = points[:, :-1].reshape(-1, 3)
    b = points[:, 1:].reshape(-1, 3)
    out = {}
    for solid in scenario.solids:
        _s, _c, dist, _n = closest_on_segments(solid, a, b)
        out[solid.name] = dist.reshape(points.shape[0], -1).min(axis=1) - solid.safety
    return out


def _obstacle_rows(scenario: Scenario, pts: np.ndarray, jac: np.ndarray, gains: IKGains,
                   out_clear: dict[str, float], reach: float,
                   captured: dict[str, set[int]]
                   ) -> tuple[list[np.ndarray], list[float], list[tuple[str, int]]]:
    """Candidate rows of J_2 and v_2 (eq. (1.4)) and the clearances at this sample.

    A row is a candidate while its clearance is below ``d_act + reach * margin``;
    ``v_2 = v_o (d_act - d) / margin`` (negative outside ``d_act``: a bound on the
    approach speed). ``captured`` (updated in place) holds, per attractive obstacle, the
    points that have been deeper inside than its safety distance.  The clearances of the
    solids are not set here (:func:`solid_clearances` takes them for a whole plan at
    once): only the segments that may be candidates are searched.
    """
    rows: list[np.ndarray] = []
    vel: list[float] = []
    keys: list[tuple[str, int]] = []  # (obstacle or plane, link or point index)
    margin = gains.activation_margin
    k_o = gains.obstacle_speed / margin
    zone = reach * margin
    a, b = pts[:-1], pts[1:]
    for ob in scenario.repulsive:
        d_act = ob.safety + margin
        s_all, c_all = _segments_closest(a, b, ob.centre)
        diff_all = c_all - ob.centre
        dist_all = np.linalg.norm(diff_all, axis=1)
        clear_all = dist_all - ob.radius
        out_clear[ob.name] = float(np.min(clear_all)) - ob.safety
        cands: list[tuple[float, np.ndarray, np.ndarray, int]] = []  # clear, point, row, link
        for i in np.flatnonzero((clear_all < d_act + zone) & (dist_all > 1e-9)):
            s, dist = float(s_all[i]), float(dist_all[i])
            row = (diff_all[i] / dist) @ ((1.0 - s) * jac[i] + s * jac[i + 1])
            _add_candidate(cands, float(clear_all[i]), c_all[i], row, int(i))
        for clear, _c, row, i in cands:
            rows.append(row)
            vel.append(k_o * (d_act - clear))
            keys.append((ob.name, i))
    for solid in scenario.solids:
        # the same rows for a box or a plate opening: the link point of least clearance
        # (grid search, :func:`closest_on_segments`) and the outward normal there
        d_act = solid.safety + margin
        near = _solid_candidates(solid, pts, d_act + zone)
        if near.size == 0:
            continue
        s_all, c_all, dist_all, n_all = closest_on_segments(solid, a[near], b[near])
        cands = []
        for j, i in enumerate(near):
            clear = float(dist_all[j])
            if clear >= d_act + zone:
                continue
            s, c = float(s_all[j]), c_all[j]
            row = n_all[j] @ ((1.0 - s) * jac[i] + s * jac[i + 1])
            _add_candidate(cands, clear, c, row, int(i))
        for clear, _c, row, i in cands:
            rows.append(row)
            vel.append(k_o * (d_act - clear))
            keys.append((solid.name, i))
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


def _approach_task(pts: np.ndarray, jac: np.ndarray, target: np.ndarray, gain: float,
                   basis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows of the approach-direction task: the tool axis ``a`` (the unit vector of the last
    link) turned towards the target ``F``.

    ``a = (p_n - p_{n-1}) / L``, ``da/dq = (I - a a^T) (J_n - J_{n-1}) / L``; the desired
    rate is ``gain (a_d - (a . a_d) a)`` with ``a_d = (F - p_n) / |F - p_n|`` (the part of
    ``a_d`` normal to ``a``: zero when aligned). Reduced to the velocity space ``basis``
    (the plane of motion of a planar chain). Returns (J_4 (r, n) in 1/rad, v_4 (r,) in
    1/s).
    """
    link = pts[-1] - pts[-2]
    length = float(np.linalg.norm(link))
    axis = link / length
    to_target = np.asarray(target, dtype=float) - pts[-1]
    dist = float(np.linalg.norm(to_target))
    want = axis if dist < 1e-9 else to_target / dist
    proj = np.eye(3) - np.outer(axis, axis)
    j4 = proj @ (jac[-1] - jac[-2]) / length
    v4 = gain * (want - float(axis @ want) * axis)
    return basis @ j4, basis @ v4


#: most IK steps a plan may take (about 1 GB of histories for a 6-joint arm), refused
#: before anything is allocated
MAX_STEPS = 1_000_000


def plan_kinematic(scenario: Scenario, robot: Robot | str | None = None, *,
                   dt: float = 0.01, gains: IKGains | None = None,
                   method: str = "recursive", settle: float = 1.0,
                   reach_tol: float = 5e-3, start_tol: float = 0.01) -> KinematicPlan:
    """Plan the joint trajectory of an inspection task by null-space IK (eqs. (1.1)-(1.4)).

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
        Exact recursive task priority (default) or eq. (1.1) as printed.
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
        of its plane of motion, an obstacle, solid or plane encloses the base, the robot has a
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
        raise InputError(f"method must be one of {', '.join(IK_METHODS)}, got {method!r}")
    if not (dt > 0 and math.isfinite(dt)):
        raise InputError(f"dt must be a positive number of seconds, got {dt!r}")
    gains = gains or IKGains()
    aim = gains.approach > 0 and scenario.target is not None
    if gains.approach > 0 and method != "recursive":
        raise InputError("IKGains.approach (the approach-direction task) needs "
                         "method='recursive'")
    rob = _robot_of(scenario, robot)
    from ...models.robots import chain_of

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
    steps = (scenario.duration + settle) / dt
    if not steps <= MAX_STEPS:                      # also catches inf and nan
        raise ScenarioError(
            f"scenario {scenario.name!r}: {scenario.duration:.4g} s of path at dt = {dt:g} s "
            f"is {steps:.3g} IK steps, more than the {MAX_STEPS:.0e} a plan may have (raise "
            "[scenario] speed_m_s or accel_m_s2, or dt)")
    n_steps = int(math.ceil(steps))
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
        # task 1: joint limits (eqs. (1.2), (1.3))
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
            task4 = (_approach_task(pts, jac, scenario.target, gains.approach, basis)
                     if aim else None)
            qd, mask = solve_recursive(h, v1, j2, v2, j3, v3, posture, gains, warm,
                                       task4=task4)
            enforced = {key for key, on in zip(keys, mask, strict=True) if on}
            n_used = len(enforced)
        else:
            qd = solve_eq11(h, v1, j2, v2, j3, v3, posture, gains)
            n_used = len(v2)
        n_active[k] = n_used
        ratio = float(np.max(np.abs(qd) / scenario.qd_max))
        if ratio > 1.0:
            qd = qd / ratio
        qds[k] = qd
        q = q + dt * qd
    qds[-1] = qds[-2] if n_steps > 0 else 0.0
    runtime = time.perf_counter() - start

    clear.update(solid_clearances(scenario, pts_all))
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
