"""The result of the null-space IK: :class:`KinematicPlan` (the joint trajectory, its
tracking errors, clearances, limits and checkpoint reach table) and :class:`CheckpointReach`.

The plan speaks the result protocol of :mod:`cdhr_design.results`: ``status``,
``passed``, ``checks()`` (one :class:`~cdhr_design.results.Check` per requirement),
``table()``, ``to_dict()``, ``to_json(path=None)`` and ``plot(kind, path)``.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import InputError
from ...fileio import atomic_write_text
from ...params import Robot
from ...results import Check, Result, Status, jsonable
from ..scenario import Scenario
from .settings import IKGains

__all__ = ["CheckpointReach", "KinematicPlan"]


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
class KinematicPlan(Result):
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
            raise InputError(f"poses: count must be >= 1, got {count}")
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
        """The requirements of the task, each a :class:`~cdhr_design.results.Check`: every
        checkpoint within its reach tolerance [m] (``<=``), every clearance beyond the
        safety distance non-negative [m] (``>=``; an attractive obstacle no link point
        ever entered is not a requirement yet and gives no check), the least joint-limit
        margin non-negative [rad] (``>=``) and the largest speed ratio at most 1 [-]
        (``<=``, round-off slack 1e-9)."""
        out = [Check(f"checkpoint {c.name}", c.tolerance, c.distance, "m", "<=")
               for c in self.checkpoints]
        for name, value in self.min_clearance.items():
            if value == math.inf:
                continue
            out.append(Check(f"clearance {name}", 0.0, value, "m", ">="))
        margin = float(np.min(self.joint_margin))
        out.append(Check("joint limits (margin)", 0.0, margin, "rad", ">="))
        ratio = float(np.max(self.speed_ratio))
        out.append(Check("joint speed / qd_max", 1.0, ratio, "-", "<=", slack=1e-9))
        return tuple(out)

    @property
    def status(self) -> Status:
        """``PASSED`` when every :meth:`checks` passes, else ``FAILED``."""
        return Status.PASSED if all(c.passed for c in self.checks()) else Status.FAILED

    @property
    def passed(self) -> bool:
        """All :meth:`checks` pass."""
        return self.status is Status.PASSED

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

    def to_dict(self, samples: bool = False) -> dict[str, Any]:
        """Summary as a JSON-ready dict (SI units); ``samples=True`` adds the time series
        (``t_s``, ``q_rad``, ``qd_rad_s``, ``ee_m``, ``ee_ref_m``, ``tracking_error_m``)."""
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

    def to_json(self, path: str | Path | None = None, *, indent: int = 2,
                samples: bool = False) -> str:
        """JSON text of :meth:`to_dict` (``samples`` as there); written atomically to
        ``path`` too when one is given."""
        text = json.dumps(jsonable(self.to_dict(samples)), indent=indent,
                          allow_nan=False) + "\n"
        if path is not None:
            atomic_write_text(path, text)
        return text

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
        from ...plotting import trajectory as tp

        funcs = {"scenario": tp.plot_scenario, "joints": tp.plot_joints,
                 "errors": tp.plot_errors, "strip": tp.plot_frames}
        if kind not in funcs:
            raise InputError(f"kind must be one of {', '.join(funcs)}, got {kind!r}")
        return funcs[kind](self, path=path, **kw)

