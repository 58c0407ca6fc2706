"""Joint reference trajectories for validation, with the phases of Table 3.2.

A :class:`JointTrajectory` is a hold at the start pose, a synchronised trapezoidal-velocity
move of every joint (all joints reach their targets together), and a rest period.  The
phases are labelled acceleration (including deceleration), constant velocity and rest.
A :class:`PathTrajectory` is a sampled joint path (a planned move) with the same
interface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..params import Robot


class TrajectoryError(InputError):
    """A trajectory the robot cannot follow (one line, names the joint and the limit)."""


#: longest validation run [s] (hold + move + rest, simulated at the 200 Hz control rate):
#: the Table 3.2 move takes 34 s
MAX_DURATION_S = 900.0


@dataclass(frozen=True, eq=False)
class JointTrajectory:
    """Synchronised trapezoidal move ``q0 -> q1``.

    Attributes
    ----------
    q0, q1 : (n,) start and end angles [rad]
    vmax, amax : peak speed [rad/s] and acceleration [rad/s^2] of the joint with the
        longest move (the others are scaled to finish together)
    hold : time at q0 before the move [s]
    rest : time at q1 after the move [s]
    settle_window : the last part of the rest period used for the residual vibration [s]
    """

    q0: np.ndarray
    q1: np.ndarray
    vmax: float
    amax: float
    hold: float = 1.0
    rest: float = 5.0
    settle_window: float = 2.0

    def __post_init__(self):
        q0 = np.atleast_1d(np.asarray(self.q0, float))
        q1 = np.atleast_1d(np.asarray(self.q1, float))
        if q0.shape != q1.shape:
            raise TrajectoryError(f"trajectory: q0 has {q0.size} joints, q1 {q1.size}")
        for name in ("vmax", "amax"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise TrajectoryError(f"trajectory {name}: expected a positive number, got {v}")
        if not (self.hold >= 0 and self.rest > self.settle_window > 0):
            raise TrajectoryError("trajectory: need hold >= 0 and rest > settle_window > 0")
        object.__setattr__(self, "q0", q0)
        object.__setattr__(self, "q1", q1)
        dist = float(np.abs(q1 - q0).max())
        ta = self.vmax / self.amax
        vpk = self.vmax
        if self.amax * ta**2 > dist:            # triangular profile
            ta = np.sqrt(dist / self.amax) if dist > 0 else 0.0
            vpk = self.amax * ta
        tc = dist / vpk - ta if vpk > 0 else 0.0
        object.__setattr__(self, "_ta", float(ta))
        object.__setattr__(self, "_tc", float(max(tc, 0.0)))
        object.__setattr__(self, "_vpk", float(vpk))
        object.__setattr__(self, "_dist", dist)

    @classmethod
    def table_3_2(cls, n: int = 2) -> JointTrajectory:
        """The move of section 3.3: every joint 0 -> pi/6 rad, 0.02 rad/s, 0.01 rad/s^2."""
        return cls(np.zeros(n), np.full(n, np.pi / 6), 0.02, 0.01)

    @property
    def n_joints(self) -> int:
        """Number of joints."""
        return self.q0.size

    @property
    def move_time(self) -> float:
        """Duration of the move [s]."""
        return 2 * self._ta + self._tc

    @property
    def q_range(self) -> tuple[np.ndarray, np.ndarray]:
        """Smallest and largest angle of each joint along the move [rad]."""
        return np.minimum(self.q0, self.q1), np.maximum(self.q0, self.q1)

    @property
    def duration(self) -> float:
        """hold + move + rest [s]."""
        return self.hold + self.move_time + self.rest

    def _s(self, t: float) -> tuple[float, float]:
        """Normalised progress s in [0, 1] and its rate [1/s] at time t [s]."""
        tau = t - self.hold
        ta, tc, v, a = self._ta, self._tc, self._vpk, self.amax
        if self._dist == 0 or tau <= 0:
            return 0.0, 0.0
        if tau < ta:
            pos, vel = 0.5 * a * tau**2, a * tau
        elif tau < ta + tc:
            pos, vel = 0.5 * a * ta**2 + v * (tau - ta), v
        elif tau < 2 * ta + tc:
            r = 2 * ta + tc - tau
            pos, vel = self._dist - 0.5 * a * r**2, a * r
        else:
            return 1.0, 0.0
        return pos / self._dist, vel / self._dist

    def q_ref(self, t: float) -> np.ndarray:
        """Reference angles [rad] at t [s]."""
        s, _ = self._s(t)
        return self.q0 + s * (self.q1 - self.q0)

    def reference(self, t: float) -> np.ndarray:
        """``[q_d, qdot_d, dF_ff]`` [rad, rad/s, N] at t [s] (the cascade controller's
        reference; no force feed-forward: dF_ff = 0)."""
        return self.samples([t])[0]

    def samples(self, t: np.ndarray) -> np.ndarray:
        """:meth:`reference` at every time of ``t`` [s], (len(t), 3n), vectorised."""
        t = np.asarray(t, float).reshape(-1)
        tau = t - self.hold
        ta, tc, v, a, dist = self._ta, self._tc, self._vpk, self.amax, self._dist
        zero = np.zeros((t.size, self.n_joints))
        if dist == 0:
            return np.hstack([np.tile(self.q0, (t.size, 1)), zero, zero])
        r = 2 * ta + tc - tau
        pos = np.select([tau <= 0, tau < ta, tau < ta + tc, tau < 2 * ta + tc],
                        [0.0, 0.5 * a * tau**2, 0.5 * a * ta**2 + v * (tau - ta),
                         dist - 0.5 * a * r**2], dist)
        vel = np.select([tau <= 0, tau < ta, tau < ta + tc, tau < 2 * ta + tc],
                        [0.0, a * tau, v, a * r], 0.0)
        dq = self.q1 - self.q0
        return np.hstack([self.q0 + np.outer(pos / dist, dq), np.outer(vel / dist, dq), zero])

    def phases(self, t: np.ndarray) -> dict[str, np.ndarray]:
        """Boolean masks over ``t`` [s]: acceleration (speeding up or slowing down),
        constant velocity, rest (after the move) and hold (before)."""
        tau = np.asarray(t, float) - self.hold
        ta, tc = self._ta, self._tc
        acc = ((tau >= 0) & (tau < ta)) | ((tau >= ta + tc) & (tau < 2 * ta + tc))
        return {"hold": tau < 0, "acceleration": acc,
                "constant velocity": (tau >= ta) & (tau < ta + tc),
                "rest": tau >= 2 * ta + tc}

    def check(self, robot: Robot) -> None:
        """Refuse a move the actuators cannot make: the joint speed needs a motor speed
        beyond its nominal speed (Table A.4; omega = J_l qdot / N_t).

        Raises
        ------
        TrajectoryError
            Naming the joint, the speed needed and the motor's nominal speed.
        """
        if self.n_joints != robot.n_joints:
            raise TrajectoryError(f"trajectory has {self.n_joints} joints, {robot.name} has "
                                  f"{robot.n_joints}")
        far = np.abs(np.concatenate([self.q0, self.q1]))
        if np.any(far > 2 * np.pi):
            raise TrajectoryError(f"trajectory: a joint angle of {far.max():.4g} rad; a "
                                  "revolute joint of these robots turns less than one turn "
                                  "(|q| <= 2 pi)")
        if self.duration > MAX_DURATION_S:
            raise TrajectoryError(f"trajectory: {self.duration:.4g} s to simulate, more "
                                  f"than the {MAX_DURATION_S:g} s a validation run may take "
                                  "(raise vmax and amax or shorten the move)")
        qd = self._vpk / max(self._dist, 1e-300) * np.abs(self.q1 - self.q0)
        w_n = np.asarray(robot.motor.nominal_speed, float) * np.ones(robot.n_joints)
        for q in (self.q0, self.q1, 0.5 * (self.q0 + self.q1)):
            omega = np.abs(robot.cable_jacobian_matrix(q) @ qd) / robot.transmission_ratio
            bad = np.nonzero(omega > w_n)[0]
            if bad.size:
                i = int(bad[0])
                name = robot.joint_names[i] if robot.joint_names else f"joint {i + 1}"
                raise TrajectoryError(
                    f"trajectory unreachable: {name} at {qd[i]:.4g} rad/s needs the "
                    f"motor at {omega[i]:.4g} rad/s, above its nominal speed {w_n[i]:.4g} "
                    "rad/s (Table A.4); lower vmax")


@dataclass(frozen=True, eq=False)
class PathTrajectory:
    """A sampled joint path (e.g. a planned inspection move) as a validation reference:
    a hold at the start, the path, a rest at its end.

    The path is a cubic Hermite spline through the samples ``q`` with rates ``qd`` (or
    a not-a-knot cubic spline when no rates are given).  Phases: ``acceleration`` where
    the reference acceleration exceeds 10 % of its peak (largest over the joints),
    ``constant velocity`` for the rest of the path (the Table 3.2 labels, so the same
    requirements apply).

    Attributes
    ----------
    t : (K,) increasing sample times from 0 [s]
    q : (K, n) joint angles [rad]
    qd : (K, n) joint rates [rad/s] or None
    hold, rest, settle_window : as :class:`JointTrajectory` [s]
    dF_ff : (K, n) cable force feed-forward along the path [N] (linear between the
        samples, zero in the hold and the rest), or None: none
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray | None = None
    hold: float = 1.0
    rest: float = 5.0
    settle_window: float = 2.0
    dF_ff: np.ndarray | None = None

    def __post_init__(self):
        from scipy.interpolate import CubicHermiteSpline, CubicSpline

        t = np.asarray(self.t, float).reshape(-1)
        q = np.asarray(self.q, float)
        q = q.reshape(-1, 1) if q.ndim == 1 else q
        if t.size < 2 or q.shape[0] != t.size or not np.all(np.isfinite(q)):
            raise TrajectoryError(f"path: expected finite q with one row per sample time "
                                  f"(>= 2), got t {t.shape} and q {q.shape}")
        if abs(t[0]) > 1e-12 or not np.all(np.diff(t) > 0):
            raise TrajectoryError("path: sample times must start at 0 s and increase")
        if not (self.hold >= 0 and self.rest > self.settle_window > 0):
            raise TrajectoryError("path: need hold >= 0 and rest > settle_window > 0")
        if self.qd is None:
            spline = CubicSpline(t, q, axis=0)
        else:
            qd = np.asarray(self.qd, float).reshape(q.shape)
            spline = CubicHermiteSpline(t, q, qd, axis=0)
        if self.dF_ff is not None:
            ff = np.asarray(self.dF_ff, float)
            if ff.shape != q.shape or not np.all(np.isfinite(ff)):
                raise TrajectoryError(f"path: the force feed-forward dF_ff must be finite with "
                                      f"the shape of q {q.shape}, got {ff.shape}")
            object.__setattr__(self, "dF_ff", ff)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "_spline", spline)
        fine = np.linspace(0.0, t[-1], max(400, 4 * t.size))
        object.__setattr__(self, "_acc_peak",
                           float(np.abs(spline(fine, 2)).max(axis=1).max()))

    @property
    def n_joints(self) -> int:
        """Number of joints."""
        return self.q.shape[1]

    @property
    def q0(self) -> np.ndarray:
        """Start angles [rad]."""
        return self.q[0]

    @property
    def q1(self) -> np.ndarray:
        """End angles [rad]."""
        return self.q[-1]

    @property
    def q_range(self) -> tuple[np.ndarray, np.ndarray]:
        """Smallest and largest angle of each joint along the path [rad]."""
        fine = self._spline(np.linspace(0.0, self.t[-1], max(400, 4 * self.t.size)))
        return fine.min(axis=0), fine.max(axis=0)

    @property
    def move_time(self) -> float:
        """Duration of the path [s]."""
        return float(self.t[-1])

    @property
    def duration(self) -> float:
        """hold + path + rest [s]."""
        return self.hold + self.move_time + self.rest

    def samples(self, t: np.ndarray) -> np.ndarray:
        """``[q_d, qdot_d, dF_ff]`` [rad, rad/s, N] at every time of ``t`` [s],
        (len(t), 3n)."""
        tau = np.asarray(t, float).reshape(-1) - self.hold
        inside = (tau > 0) & (tau < self.move_time)
        tt = np.clip(tau, 0.0, self.move_time)
        q = self._spline(tt)
        qd = self._spline(tt, 1) * inside[:, None]
        ff = np.zeros_like(q)
        if self.dF_ff is not None:
            for i in range(self.n_joints):
                ff[:, i] = np.interp(tt, self.t, self.dF_ff[:, i]) * inside
        return np.hstack([q, qd, ff])

    def q_ref(self, t: float) -> np.ndarray:
        """Reference angles [rad] at t [s]."""
        return self.samples([t])[0, :self.n_joints]

    def reference(self, t: float) -> np.ndarray:
        """``[q_d, qdot_d, dF_ff]`` [rad, rad/s, N] at t [s]."""
        return self.samples([t])[0]

    def phases(self, t: np.ndarray) -> dict[str, np.ndarray]:
        """Boolean masks over ``t`` [s]: hold, acceleration, constant velocity, rest."""
        tau = np.asarray(t, float) - self.hold
        moving = (tau >= 0) & (tau < self.move_time)
        acc = np.zeros_like(moving)
        if moving.any() and self._acc_peak > 0:
            a = np.abs(self._spline(np.clip(tau, 0.0, self.move_time), 2)).max(axis=1)
            acc = moving & (a >= 0.1 * self._acc_peak)
        return {"hold": tau < 0, "acceleration": acc, "constant velocity": moving & ~acc,
                "rest": tau >= self.move_time}

    def check(self, robot: Robot) -> None:
        """Refuse a path the actuators cannot follow: a motor speed beyond its nominal
        speed anywhere along it (Table A.4; omega = J_l qdot / N_t).

        Raises
        ------
        TrajectoryError
            Naming the joint, the time, the speed needed and the nominal speed.
        """
        if self.n_joints != robot.n_joints:
            raise TrajectoryError(f"path has {self.n_joints} joints, {robot.name} has "
                                  f"{robot.n_joints}")
        ratio, k, i, omega, qd = self._speed(robot)
        if ratio > 1.0:
            name = robot.joint_names[i] if robot.joint_names else f"joint {i + 1}"
            w_n = omega / ratio
            raise TrajectoryError(
                f"path unreachable: {name} at t = {k:.3g} s moves at {qd:.4g} rad/s, "
                f"which needs the motor at {omega:.4g} rad/s, above its nominal speed "
                f"{w_n:.4g} rad/s (Table A.4); slow it down by {ratio:.3g} x")

    def speed_ratio(self, robot: Robot) -> float:
        """Largest motor speed along the path over the motor's nominal speed [-] (> 1:
        the path must be slowed down by at least this factor)."""
        return self._speed(robot)[0]

    def _speed(self, robot: Robot):
        w_n = np.asarray(robot.motor.nominal_speed, float) * np.ones(robot.n_joints)
        fine = np.linspace(0.0, self.move_time, max(400, 4 * self.t.size))
        q, qd = self._spline(fine), self._spline(fine, 1)
        best = (0.0, 0.0, 0, 0.0, 0.0)
        for k in range(fine.size):
            omega = np.abs(robot.cable_jacobian_matrix(q[k]) @ qd[k]) / \
                robot.transmission_ratio
            i = int(np.argmax(omega / w_n))
            if omega[i] / w_n[i] > best[0]:
                best = (float(omega[i] / w_n[i]), float(fine[k]), i, float(omega[i]),
                        float(qd[k, i]))
        return best

    def time_scaled(self, factor: float) -> PathTrajectory:
        """The same path traversed ``factor`` times slower [-], without force feed-forward
        (the planned forces belong to the planned timing)."""
        if not factor > 0:
            raise TrajectoryError(f"path time scale must be positive, got {factor!r}")
        qd = None if self.qd is None else np.asarray(self.qd, float) / factor
        return PathTrajectory(self.t * factor, self.q, qd, hold=self.hold, rest=self.rest,
                              settle_window=self.settle_window)
