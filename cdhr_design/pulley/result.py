"""The results of a pulley design: each pulley, each method with its verification, the
report over every method (the result protocol of :mod:`cdhr_design.results`).

:mod:`.design` computes them; the figures are in :mod:`cdhr_design.plotting.pulley`,
reached from ``plot()``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..fileio import atomic_write_text
from ..results import Result, Status, jsonable
from .antagonistic import SubProfile, TorqueSplit
from .convex import SolverInfo
from .errors import PulleySpecError
from .geometry import MomentArm
from .spec import PulleySpec
from .verify import Failure, PulleyGeometry, TorqueVerification

__all__ = [
    "JSON_PROFILE_SAMPLES",
    "JSON_ROUNDING_M",
    "MethodResult",
    "PulleyDesignReport",
    "PulleyResult",
    "RobotContext",
]

#: profile points kept per pulley in the JSON document (see ``PulleyDesignReport.to_dict``)
JSON_PROFILE_SAMPLES = 101
#: the JSON document's profile coordinates are rounded to this, m (0.1 um)
JSON_ROUNDING_M = 1e-7


@dataclass(frozen=True, eq=False)
class PulleyResult:
    """One designed pulley.

    Parameters
    ----------
    index : int
        Pulley number (1-based; 1 pushes towards +theta).
    sub : SubProfile
        Its torque sub-profile (design frame), N m.
    arm : MomentArm
        Moment arm r_m(theta) in the design frame, m.
    solver : SolverInfo
        How it was obtained (status, time).
    theta_design : numpy.ndarray
        Design grid (design frame), rad.
    target : numpy.ndarray
        Sub-profile on the grid, N m.
    design_torque : numpy.ndarray
        Torque the design formula promises on the grid, N m (eq. (4.9) ``v r_m`` for the convex
        design; realised model ``k (u0 + int r_m) r_m`` for the refined one).
    r, dr, ddr : numpy.ndarray
        Moment arm and derivatives on the grid, m, m/rad, m/rad^2.
    curvature : numpy.ndarray
        ``1 + phi'`` eq. (4.6) on the grid.
    regularity : numpy.ndarray
        N of eq. (4.30) on the grid, m/rad^2.
    sufficient : numpy.ndarray
        ``r'' + r/4`` of eq. (4.35) on the grid, m/rad^2.
    predicted : tuple of (str, float)
        Sign changes of the test functions on the dense profile grid: (kind, design angle
        rad) with kind ``curvature`` eq. (4.6), ``non_regular`` (N of eq. (4.30)) or
        ``sufficient_regularity`` (eq. (4.35), conservative). Only the geometric check
        (``MethodResult.failures``) decides feasibility.
    arc_theta : numpy.ndarray
        Design-frame angles of the profile points, rad.
    arc : numpy.ndarray
        (n_profile, 2) designed profile points in the joint frame, m.
    geometry : PulleyGeometry
        The closed outline (arc + closure) with the spring data, as manufactured.
    closure : str
        ``smooth`` (convex C2 closure) or ``chord`` (straight segment: the arc was not a
        convex regular curve).
    """

    index: int
    sub: SubProfile
    arm: MomentArm
    solver: SolverInfo
    theta_design: np.ndarray
    target: np.ndarray
    design_torque: np.ndarray
    r: np.ndarray
    dr: np.ndarray
    ddr: np.ndarray
    curvature: np.ndarray
    regularity: np.ndarray
    sufficient: np.ndarray
    predicted: tuple[tuple[str, float], ...]
    arc_theta: np.ndarray
    arc: np.ndarray
    geometry: PulleyGeometry
    closure: str

    @property
    def outline(self) -> np.ndarray:
        """Closed outline in the joint frame, m (first point = cable anchor)."""
        return self.geometry.outline

    @property
    def direction(self) -> int:
        """Sign of this pulley's torque on the joint."""
        return self.sub.direction

    def profile_samples(self, samples: int = JSON_PROFILE_SAMPLES) -> dict[str, Any]:
        """The designed profile at a modest, stated resolution (for the JSON document).

        Keeps ``samples`` of the dense profile points (exact points, not interpolated),
        the ones nearest to even steps of the length along the profile, with both ends;
        the coordinates are rounded to :data:`JSON_ROUNDING_M`. (Even steps in angle
        would leave a few millimetres between points where the analytic profile turns
        fast.) A radius read from the kept points is within ``spacing_m**2 / (8 r)`` of
        the dense profile's (the sag of a chord of length ``spacing_m`` on a circle of
        radius ``r`` about the axis), plus the rounding.

        Parameters
        ----------
        samples : int
            Points to keep (>= 2; all points if the profile has fewer).

        Returns
        -------
        dict
            ``samples``, ``of_points``, ``length_m`` (along the profile), ``spacing_m``
            (largest gap between kept points), ``rounded_to_m``, ``design_angle_rad``,
            ``x_m``, ``y_m`` (joint frame; None where the profile is not finite), and the
            dense profile's ``min_radius_m``, ``max_radius_m``.
        """
        if samples < 2:
            raise PulleySpecError(f"samples must be >= 2, got {samples}")
        ok = np.all(np.isfinite(self.arc), axis=1)
        arc, theta = self.arc[ok], self.arc_theta[ok]
        step = np.hypot(*np.diff(arc, axis=0).T)
        s = np.concatenate([[0.0], np.cumsum(step)])
        idx = np.unique(np.searchsorted(s, np.linspace(0.0, s[-1], samples)).clip(0,
                                                                                 len(s) - 1))
        digits = round(-math.log10(JSON_ROUNDING_M))
        pts = np.round(arc[idx], digits)
        radius = np.hypot(arc[:, 0], arc[:, 1])
        return {"samples": len(idx), "of_points": self.arc.shape[0], "length_m": float(s[-1]),
                "spacing_m": float(np.max(np.diff(s[idx]))) if len(idx) > 1 else 0.0,
                "rounded_to_m": JSON_ROUNDING_M,
                "design_angle_rad": [round(float(t), 6) for t in theta[idx]],
                "x_m": [_finite(x) for x in pts[:, 0]], "y_m": [_finite(y) for y in pts[:, 1]],
                "min_radius_m": float(radius.min()), "max_radius_m": float(radius.max())}

    def to_dict(self, points: bool = False,
                profile_samples: int = JSON_PROFILE_SAMPLES) -> dict[str, Any]:
        """JSON-ready mapping: with ``points=False`` the profile at ``profile_samples``
        points (``profile``, :meth:`profile_samples`), with ``points=True`` every dense
        point of the profile and the outline instead (``profile_m``, ``outline_m``)."""
        arm = self.arm
        out: dict[str, Any] = {
            "pulley": self.index,
            "direction": self.direction,
            "mirrored": self.sub.mirrored,
            "sub_profile": self.sub.describe(),
            "moment_arm": {
                "kind": arm.kind,
                "domain_rad": [arm.theta_i, arm.theta_f],
                "chebyshev_coefficients_m": list(arm.coefficients),
                "power_coefficients": [float(c) for c in arm.power_coefficients()],
                "min_m": float(np.min(self.r)), "max_m": float(np.max(self.r)),
            },
            "solver": self.solver.to_dict(),
            "predicted_zeros": [{"kind": k, "design_angle_rad": a} for k, a in self.predicted],
            "closure": self.closure,
            "outline_area_m2": self.geometry.area,
        }
        if points:
            out["profile_m"] = _points(self.arc)
            out["outline_m"] = _points(self.outline)
        else:
            out["profile"] = self.profile_samples(profile_samples)
        return out


@dataclass(frozen=True, eq=False)
class MethodResult(Result):
    """All pulleys of one method with their geometric torque verification.

    ``status`` is ``passed`` when every pulley passed the geometric check (``feasible``),
    ``failed`` otherwise (``failures`` says where).

    Parameters
    ----------
    method : str
        ``analytic``, ``convex`` or ``refined``.
    spec : PulleySpec
    split : TorqueSplit
    pulleys : tuple of PulleyResult
    verification : TorqueVerification
        Torque recomputed from the outlines over the range (and the table angles).
    """

    method: str
    spec: PulleySpec
    split: TorqueSplit
    pulleys: tuple[PulleyResult, ...]
    verification: TorqueVerification

    @property
    def feasible(self) -> bool:
        """True if every pulley passed the geometric check."""
        return self.verification.feasible

    @property
    def failures(self) -> tuple[Failure, ...]:
        """Geometric failures (empty if feasible)."""
        return self.verification.failures

    @property
    def max_abs_error(self) -> float | None:
        """Verified max |tau_d - tau| over the range, N m (None if infeasible)."""
        return self.verification.max_abs_error

    def error_at(self, angles: Any = None) -> dict[float, float | None]:
        """Verified error at the table angles (or given angles), N m."""
        return self.verification.error_at(self.spec.tabulated_angles() if angles is None
                                          else angles)

    def percent_error_at(self, angles: Any = None) -> dict[float, float | None]:
        """Percent error 4.38 at the table angles, %."""
        ang = self.spec.tabulated_angles() if angles is None else np.atleast_1d(angles)
        pe = self.verification.percent_error
        out: dict[float, float | None] = {}
        for a in ang:
            i = int(np.argmin(np.abs(self.verification.theta - a)))
            out[float(a)] = float(pe[i]) if self.feasible else None
        return out

    @property
    def status(self) -> Status:
        """``passed`` if feasible, else ``failed``."""
        return Status.PASSED if self.feasible else Status.FAILED

    def summary(self) -> str:
        """One line: the verified max error [N m], or the failures with their design
        angles [rad]."""
        err = ("infeasible" if not self.feasible
               else f"max |error| {self.max_abs_error:.4g} N m")
        fails = "; ".join(f"pulley {f.pulley} {f.kind} at design angle "
                          f"{f.design_angle_rad:.3f} rad" for f in self.failures)
        return f"{self.method:9s} {err}" + (f" ({fails})" if fails else "")

    def table(self) -> str:
        """The summary line and the verified error at the table angles [N m]."""
        rows = [self.summary()]
        if self.feasible:
            rows += [f"  error at {a:8.4f} rad: {e:10.4g} N m"
                     for a, e in self.error_at().items()]
        return "\n".join(rows)

    def to_dict(self, points: bool = False,
                profile_samples: int = JSON_PROFILE_SAMPLES) -> dict[str, Any]:
        """JSON-ready mapping (layout in :meth:`PulleyDesignReport.to_dict`)."""
        return {
            "feasible": self.feasible,
            "max_abs_error_Nm": self.max_abs_error,
            "error_at_Nm": {f"{a:.6f}": e for a, e in self.error_at().items()},
            "percent_error_at": {f"{a:.6f}": e for a, e in self.percent_error_at().items()},
            "failures": [f.to_dict() for f in self.failures],
            "pulleys": [p.to_dict(points, profile_samples) for p in self.pulleys],
        }

    def plot(self, path: str | Path | None = None) -> Any:
        """Profiles of this method (figure like Figs. 4.4, 4.7); see plotting.pulley.

        Parameters
        ----------
        path : str or Path, optional
            File to save the figure to.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from cdhr_design.plotting.pulley import plot_profiles

        return plot_profiles([self], path=path)


@dataclass(frozen=True)
class RobotContext:
    """Where a robot-derived design comes from.

    Parameters
    ----------
    robot : str
        Parameter-set name.
    joint : int
        Joint number J (1-based).
    pose : tuple of float
        Joint angles of all joints, rad; joint J is swept over ``theta_range``.
    theta_range : (float, float)
        Range of joint J, rad.
    note : str
        How the torque was obtained.
    """

    robot: str
    joint: int
    pose: tuple[float, ...]
    theta_range: tuple[float, float]
    note: str = ""

    def describe(self) -> str:
        """One line for a reader, angles in degrees with one decimal.

        Examples
        --------
        >>> import math
        >>> RobotContext("planar6_ansaldo", 2, (-math.pi / 2, 0.0, 0.0),
        ...              (-math.pi / 3, math.pi / 3)).describe()
        'planar6_ansaldo, joint 2 over [-60.0, 60.0] deg, pose (-90.0, 0.0, 0.0) deg'
        """
        lo, hi = (math.degrees(a) for a in self.theta_range)
        pose = ", ".join(f"{math.degrees(a):.1f}" for a in self.pose)
        text = (f"{self.robot}, joint {self.joint} over [{lo:.1f}, {hi:.1f}] deg, "
                f"pose ({pose}) deg")
        return f"{text}; {self.note}" if self.note else text

    def __str__(self) -> str:
        return self.describe()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping."""
        return {"robot": self.robot, "joint": self.joint, "pose_rad": list(self.pose),
                "theta_range_rad": list(self.theta_range), "note": self.note}


@dataclass(frozen=True, eq=False)
class PulleyDesignReport(Result):
    """Results of every method on one spec.

    ``status`` is ``passed`` when at least one method gave a feasible design (the
    methods are compared; the analytic one is expected to fail on some specs), ``failed``
    when none did.

    Parameters
    ----------
    spec : PulleySpec
    split : TorqueSplit
    results : tuple of MethodResult
        One per method, in the order run.
    robot : RobotContext or None
        Set by :func:`cdhr_design.pulley.design_for_robot`.
    """

    spec: PulleySpec
    split: TorqueSplit
    results: tuple[MethodResult, ...]
    robot: RobotContext | None = field(default=None)

    @property
    def methods(self) -> tuple[str, ...]:
        """Names of the methods in the report."""
        return tuple(r.method for r in self.results)

    def __getitem__(self, method: str) -> MethodResult:
        for r in self.results:
            if r.method == method:
                return r
        raise KeyError(f"method {method!r} not in the report (have {', '.join(self.methods)})")

    @property
    def status(self) -> Status:
        """``passed`` if some method is feasible, else ``failed``."""
        return Status.PASSED if any(r.feasible for r in self.results) else Status.FAILED

    def table(self) -> str:
        """One line per method (:meth:`MethodResult.summary`)."""
        head = f"{self.spec.name}" + (f" ({self.robot.describe()})" if self.robot else "")
        return "\n".join([head, *(f"  {r.summary()}" for r in self.results)])

    def to_dict(self, points: bool = False,
                profile_samples: int = JSON_PROFILE_SAMPLES) -> dict[str, Any]:
        """JSON-ready mapping: the document ``cdhr pulley design --json`` writes.

        With ``points=False`` (default) it is the document a reader needs: summary,
        verification and each profile at a modest, stated resolution
        (``profile_samples`` points, :meth:`PulleyResult.profile_samples`) instead of the
        dense point lists (2001 profile and ~3000 outline points per pulley, 2.2 MB for
        the pendulum example), and a ``dense_points`` note. Nothing dense is lost that
        a reader needs: the moment arm's Chebyshev coefficients give r(theta) exactly,
        and the manufactured outline is what ``cdhr pulley design --stl/--dxf``
        (:mod:`cdhr_design.pulley.export`) writes. ``points=True`` keeps every point
        (``profile_m``, ``outline_m``) instead of ``profile``.

        Layout::

            {"spec": {...}, "split": {"antagonistic", "lambda", "d_off_Nm", "d_off_rule_Nm",
             "d_off_min_Nm", "sub_profiles"}, "table_angles_rad": [...],
             "robot": {...} | null,
             "designs": {"analytic" | "convex" | "refined": {
                 "feasible": bool, "max_abs_error_Nm": float | null,
                 "error_at_Nm": {"<angle rad>": float | null}, "percent_error_at": {...},
                 "failures": [{"pulley", "kind", "angle_rad", "design_angle_rad",
                               "point_m"}],
                 "pulleys": [{"pulley", "direction", "mirrored", "sub_profile",
                              "moment_arm": {"kind", "domain_rad",
                                             "chebyshev_coefficients_m",
                                             "power_coefficients", "min_m", "max_m"},
                              "solver": {"method", "status", "time_s", "solver_time_s",
                                         "iterations", "history"},
                              "predicted_zeros", "closure", "outline_area_m2",
                              "profile": {...}   (points=False) |
                              "profile_m": [[x, y], ...], "outline_m": [[x, y], ...]
                                                 (points=True)}]}},
             "dense_points": "..." (points=False)}
        """
        s = self.spec
        doc = {
            "spec": {"name": s.name, "source": s.source, "torque_kind": s.torque.kind,
                     "theta_i_rad": s.theta_i, "theta_f_rad": s.theta_f,
                     "stiffness_N_m": s.stiffness, "initial_elongation_m": s.initial_elongation,
                     "insertion_length_m": s.insertion_length, "order": s.order,
                     "n_grid": s.n_grid, "d_alpha_rad": s.d_alpha},
            "split": {"antagonistic": self.split.antagonistic,
                      "lambda": self.split.split_lambda, "d_off_Nm": self.split.d_off,
                      "d_off_rule_Nm": self.split.d_off_rule,
                      "d_off_min_Nm": self.split.d_off_min,
                      "sub_profiles": [sp.describe() for sp in self.split.subs]},
            "table_angles_rad": [float(a) for a in s.tabulated_angles()],
            "robot": None if self.robot is None else self.robot.to_dict(),
            "designs": {r.method: r.to_dict(points, profile_samples) for r in self.results},
        }
        if not points:
            doc["dense_points"] = ("left out: r(theta) follows from moment_arm's Chebyshev "
                                   "coefficients; the outline is written by the STL/DXF "
                                   "export")
        return doc

    def to_json(self, path: str | Path | None = None, *, points: bool = False,
                profile_samples: int = JSON_PROFILE_SAMPLES, indent: int = 1) -> str:
        """The JSON text of :meth:`to_dict` (NaN as ``null``), written atomically to
        ``path`` too if given (what ``cdhr pulley design --json`` writes).

        Parameters
        ----------
        path : str or Path, optional
            JSON file to write.
        points : bool
            Every dense point instead of the sampled profiles (see :meth:`to_dict`).
        profile_samples : int
            Most profile points kept per pulley.
        indent : int
            JSON indentation.

        Returns
        -------
        str
            The JSON text.
        """
        text = json.dumps(jsonable(self.to_dict(points, profile_samples)), indent=indent,
                          allow_nan=False) + "\n"
        if path is not None:
            atomic_write_text(path, text)
        return text

    def plot(self, path: str | Path | None = None, *, kind: str = "profiles") -> Any:
        """Figure of the report (forwards to :mod:`cdhr_design.plotting.pulley`).

        Parameters
        ----------
        path : str or Path, optional
            File to save the figure to.
        kind : {"profiles", "torque", "constraints"}
            Figs. 4.4/4.7, 4.5/4.8 or 4.9.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from cdhr_design.plotting import pulley as fig

        fns = {"profiles": fig.plot_profiles, "torque": fig.plot_torque,
               "constraints": fig.plot_constraints}
        if kind not in fns:
            raise PulleySpecError(f"plot kind {kind!r}: expected one of {', '.join(fns)}")
        return fns[kind](self, path=path)


def _points(a: np.ndarray) -> list[list[float | None]]:
    return [[_finite(x) for x in row] for row in a]


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None
