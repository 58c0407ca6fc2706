"""Pulley design: one call per method, results with profiles, checks and verified errors.

:func:`design_pulleys` runs the methods ``analytic`` (Kim et al., 4.1-4.5), ``convex``
(4.36) and ``refined`` (sequential convex refinement, see :mod:`.convex`) on a spec and
returns a :class:`PulleyDesignReport`. For every method and pulley it builds the profile
(singularity-free 4.5), closes it with a smooth convex curve into the outline that would
be manufactured, and verifies the torque from the outline points alone
(:mod:`.verify`): feasibility, failures and errors in the report all come from that check.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..fileio import atomic_write_text
from .antagonistic import SubProfile, TorqueSplit, split_torque
from .convex import (
    PulleyInfeasibleError,
    SolverInfo,
    analytic_moment_arm,
    convex_moment_arm,
    desired_force,
    refined_moment_arm,
)
from .geometry import (
    MomentArm,
    closing_curve,
    curvature_function,
    profile_points,
    reflect,
    regularity_function,
    sign_changes,
    sufficient_regularity_function,
    support_derivatives,
)
from .spec import PulleySpec
from .verify import Failure, PulleyGeometry, TorqueVerification, verify_torque

__all__ = [
    "METHODS",
    "MethodResult",
    "PulleyDesignReport",
    "PulleyResult",
    "RobotContext",
    "design_method",
    "design_pulleys",
    "verification_angles",
]

#: the design methods, in the order of the report
METHODS: tuple[str, ...] = ("analytic", "convex", "refined")
_N_VERIFY = 721
#: profile points kept per pulley in the JSON document (see ``to_json``)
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
        Torque the design formula promises on the grid, N m (4.9 ``v r_m`` for the convex
        design; realised model ``k (u0 + int r_m) r_m`` for the refined one).
    r, dr, ddr : numpy.ndarray
        Moment arm and derivatives on the grid, m, m/rad, m/rad^2.
    curvature : numpy.ndarray
        ``1 + phi'`` (4.6) on the grid.
    regularity : numpy.ndarray
        N of 4.30 on the grid, m/rad^2.
    sufficient : numpy.ndarray
        ``r'' + r/4`` of 4.35 on the grid, m/rad^2.
    predicted : tuple of (str, float)
        Sign changes of the test functions on the dense profile grid: (kind, design angle
        rad) with kind ``curvature`` (4.6), ``non_regular`` (N of 4.30) or
        ``sufficient_regularity`` (4.35, conservative). Only the geometric check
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
            raise ValueError(f"samples must be >= 2, got {samples}")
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

    def to_dict(self, points: bool = True) -> dict[str, Any]:
        """JSON-ready mapping (``points=False`` leaves the point lists out)."""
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
        return out


@dataclass(frozen=True, eq=False)
class MethodResult:
    """All pulleys of one method with their geometric torque verification.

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

    def to_dict(self, points: bool = True) -> dict[str, Any]:
        """JSON-ready mapping (layout in :meth:`PulleyDesignReport.to_dict`)."""
        return {
            "feasible": self.feasible,
            "max_abs_error_Nm": self.max_abs_error,
            "error_at_Nm": {f"{a:.6f}": e for a, e in self.error_at().items()},
            "percent_error_at": {f"{a:.6f}": e for a, e in self.percent_error_at().items()},
            "failures": [f.to_dict() for f in self.failures],
            "pulleys": [p.to_dict(points) for p in self.pulleys],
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
class PulleyDesignReport:
    """Results of every method on one spec.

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

    def to_dict(self, points: bool = True) -> dict[str, Any]:
        """JSON-ready mapping.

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
                              "profile_m": [[x, y], ...], "outline_m": [[x, y], ...]}]}}}
        """
        s = self.spec
        return {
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
            "designs": {r.method: r.to_dict(points) for r in self.results},
        }

    def to_json(self, path: str | Path | None = None, *,
                profile_samples: int = JSON_PROFILE_SAMPLES) -> dict[str, Any]:
        """The document a reader needs: summary, verification and each profile at a
        modest, stated resolution; written atomically to ``path`` if given.

        It is :meth:`to_dict` without the dense point lists (2001 profile and ~3000
        outline points per pulley, 2.2 MB for the pendulum example), each pulley with a
        ``profile`` from :meth:`PulleyResult.profile_samples` instead. Nothing dense is
        lost that a reader needs: the moment arm's Chebyshev coefficients give r(theta)
        exactly, and the manufactured outline is what ``cdhr pulley design --stl/--dxf``
        (:mod:`cdhr_design.pulley.export`) writes; :meth:`to_dict` keeps every point.

        Parameters
        ----------
        path : str or Path, optional
            JSON file to write (indent 1).
        profile_samples : int
            Most profile points kept per pulley.

        Returns
        -------
        dict
            JSON-ready mapping.
        """
        doc = self.to_dict(points=False)
        for r in self.results:
            for pulley, entry in zip(r.pulleys, doc["designs"][r.method]["pulleys"],
                                     strict=True):
                entry["profile"] = pulley.profile_samples(profile_samples)
        doc["dense_points"] = ("left out: r(theta) follows from moment_arm's Chebyshev "
                               "coefficients; the outline is written by the STL/DXF export")
        if path is not None:
            atomic_write_text(path, json.dumps(doc, indent=1, allow_nan=False))
        return doc

    def plot(self, kind: str = "profiles", path: str | Path | None = None) -> Any:
        """Figure of the report (forwards to :mod:`cdhr_design.plotting.pulley`).

        Parameters
        ----------
        kind : {"profiles", "torque", "constraints"}
            Figs. 4.4/4.7, 4.5/4.8 or 4.9.
        path : str or Path, optional
            File to save the figure to.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from cdhr_design.plotting import pulley as fig

        fn = {"profiles": fig.plot_profiles, "torque": fig.plot_torque,
              "constraints": fig.plot_constraints}[kind]
        return fn(self, path=path)


def design_pulleys(spec: PulleySpec, methods: Sequence[str] = METHODS, *,
                   refine_objective: str = "sub_profiles") -> PulleyDesignReport:
    """Design the pulleys of a spec with each method and verify them geometrically.

    Parameters
    ----------
    spec : PulleySpec
    methods : sequence of str
        Any of ``analytic``, ``convex``, ``refined`` (``refined`` starts from ``convex``).
    refine_objective : {"sub_profiles", "net"}
        Target of the refinement (see :func:`design_method`).

    Returns
    -------
    PulleyDesignReport

    Raises
    ------
    PulleyInfeasibleError
        If the convex program cannot be solved (names the constraint family).

    Examples
    --------
    >>> from cdhr_design.pulley import load_spec
    >>> rep = design_pulleys(load_spec("pendulum"), methods=("analytic",))
    >>> rep["analytic"].feasible, rep["analytic"].max_abs_error < 1e-3
    (True, True)
    """
    for m in methods:
        if m not in METHODS:
            raise ValueError(f"unknown method {m!r} (expected one of {', '.join(METHODS)})")
    split = split_torque(spec)
    done: dict[str, MethodResult] = {}
    for m in methods:
        start = None
        if m == "refined":
            start = done.get("convex") or design_method(spec, "convex", split=split)
        done[m] = design_method(spec, m, split=split, start=start,
                                objective=refine_objective)
    return PulleyDesignReport(spec, split, tuple(done[m] for m in methods))


def design_method(spec: PulleySpec, method: str, *, split: TorqueSplit | None = None,
                  start: MethodResult | None = None, v_rule: str = "trapezoid",
                  objective: str = "sub_profiles", sweeps: int = 2) -> MethodResult:
    """Design and verify the pulleys of one method.

    Parameters
    ----------
    spec : PulleySpec
    method : {"analytic", "convex", "refined"}
    split : TorqueSplit, optional
        Precomputed split (default: :func:`split_torque`).
    start : MethodResult, optional
        Convex result the refinement starts from (computed if omitted).
    v_rule : {"trapezoid", "literal"}
        Summation of v in 4.8 for the convex method (see
        :func:`cdhr_design.pulley.convex.desired_force`).
    objective : {"sub_profiles", "net"}
        Refinement target: each pulley its own sub-profile (default; keeps the split of
        Tables 4.1/4.3), or, for an antagonistic pair, the net torque: after the
        sub-profile refinement, ``sweeps`` passes refine each pulley in turn to produce
        exactly what the other leaves of tau_d (the split then only sets the start).
    sweeps : int
        Passes of the ``net`` objective.

    Returns
    -------
    MethodResult
    """
    split = split if split is not None else split_torque(spec)
    if objective not in ("sub_profiles", "net"):
        raise ValueError(f"unknown objective {objective!r} (expected sub_profiles, net)")
    theta = spec.grid()
    k, u0, L = spec.stiffness, spec.initial_elongation, spec.insertion_length
    designs = []
    for j, sub in enumerate(split.subs):
        tau = sub(theta)
        if method == "analytic":
            arm, info = analytic_moment_arm(sub, k, u0)
            promised = tau
        elif method == "convex":
            try:
                arm, info = convex_moment_arm(theta, tau, stiffness=k, initial_elongation=u0,
                                              insertion_length=L, order=spec.order,
                                              min_moment_arm=spec.moment_arm_floor,
                                              max_error=spec.max_error, v_rule=v_rule)
            except PulleyInfeasibleError as exc:
                raise PulleyInfeasibleError(f"{spec.origin}: pulley {sub.index}: {exc}",
                                            exc.families, exc.status) from None
            promised = desired_force(theta, tau, k, u0, v_rule) * arm(theta)
        elif method == "refined":
            if start is None:
                start = design_method(spec, "convex", split=split)
            arm, info = _refine(spec, theta, tau, start.pulleys[j].arm)
            promised = k * arm.elongation(theta) * arm(theta)
        else:
            raise ValueError(f"unknown method {method!r}")
        designs.append([arm, info, tau, promised])
    if method == "refined" and objective == "net" and len(designs) == 2:
        for _ in range(sweeps):
            for j, sub in enumerate(split.subs):
                other_sub, other = split.subs[1 - j], designs[1 - j][0]
                joint = sub.joint_angle(theta)
                od = other_sub.design_angle(joint)
                other_tau = other_sub.direction * k * other.elongation(od) * other(od)
                tau = sub.direction * (spec.torque(joint) - other_tau)
                arm, info = _refine(spec, theta, tau, designs[j][0])
                old = designs[j][1]
                info = replace(info, time_s=info.time_s + old.time_s,
                               solver_time_s=info.solver_time_s + old.solver_time_s,
                               iterations=info.iterations + old.iterations,
                               history=old.history + info.history)
                designs[j] = [arm, info, tau, k * arm.elongation(theta) * arm(theta)]
    pulleys = [_build_pulley(spec, sub, arm, info, theta, tau, promised)
               for sub, (arm, info, tau, promised) in zip(split.subs, designs, strict=True)]
    ver = _verify(spec, split, pulleys)
    return MethodResult(method, spec, split, tuple(pulleys), ver)


def _refine(spec: PulleySpec, theta: np.ndarray, tau: np.ndarray, arm: MomentArm):
    return refined_moment_arm(theta, tau, arm, stiffness=spec.stiffness,
                              initial_elongation=spec.initial_elongation,
                              insertion_length=spec.insertion_length,
                              min_moment_arm=spec.moment_arm_floor,
                              min_curvature_radius=spec.min_curvature_radius)


def verification_angles(spec: PulleySpec, n: int = _N_VERIFY) -> np.ndarray:
    """Joint angles of the verification: a uniform grid plus the table angles, rad."""
    grid = np.linspace(spec.theta_i, spec.theta_f, n)
    return np.unique(np.concatenate([grid, spec.tabulated_angles()]))


def _verify(spec: PulleySpec, split: TorqueSplit, pulleys: list[PulleyResult]
            ) -> TorqueVerification:
    th = verification_angles(spec)
    subs = {p.index: p.sub for p in pulleys}
    return verify_torque([p.geometry for p in pulleys], th, spec.torque(th),
                         design_angle=lambda i, a: float(subs[i].design_angle(a)))


def _build_pulley(spec: PulleySpec, sub: SubProfile, arm: MomentArm, info: SolverInfo,
                  theta: np.ndarray, tau: np.ndarray, promised: np.ndarray) -> PulleyResult:
    L = spec.insertion_length
    r, dr, ddr = arm(theta), arm(theta, 1), arm(theta, 2)
    arc_theta = np.linspace(spec.theta_i, spec.theta_f, spec.n_profile)
    ar, adr, addr = arm(arc_theta), arm(arc_theta, 1), arm(arc_theta, 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        a_curv = curvature_function(ar, adr, L)
        a_reg = regularity_function(ar, adr, addr, L)
        arc, psi = profile_points(arc_theta, ar, adr, L)
        a_suf = sufficient_regularity_function(ar, addr)
    predicted = tuple(sorted(
        [("curvature", a) for a in sign_changes(arc_theta, a_curv)]
        + [("non_regular", a) for a in sign_changes(arc_theta, a_reg)]
        + [("sufficient_regularity", a) for a in sign_changes(arc_theta, a_suf)],
        key=lambda x: x[1]))
    closure_pts = None
    if np.all(a_curv > 0) and np.all(a_reg > 0) and np.all(np.isfinite(arc)):
        closure_pts = _closure(arc_theta, ar, adr, addr, psi, L, spec.n_profile)
    closure = "smooth" if closure_pts is not None else "chord"
    outline = arc if closure_pts is None else np.vstack([arc, closure_pts])
    if sub.mirrored:
        axis = 0.5 * (spec.theta_i + spec.theta_f)
        arc, outline = reflect(arc, axis), reflect(outline, axis)
    geom = PulleyGeometry(outline, L, spec.stiffness, spec.initial_elongation,
                          float(sub.joint_angle(spec.theta_i)), wrap=-1 if sub.mirrored else 1,
                          arc_stop=arc.shape[0])
    with np.errstate(invalid="ignore", divide="ignore"):
        curv = curvature_function(r, dr, L)
        reg = regularity_function(r, dr, ddr, L)
    return PulleyResult(sub.index, sub, arm, info, theta, tau, promised, r, dr, ddr, curv, reg,
                        sufficient_regularity_function(r, ddr), predicted, arc_theta, arc,
                        geom, closure)


def _closure(th, r, dr, ddr, psi, L, n_profile) -> np.ndarray | None:
    p, dp, ddp = support_derivatives(r, dr, ddr, L)
    alpha_a = psi[-1] - 0.5 * np.pi
    alpha_b = psi[0] - 0.5 * np.pi + 2.0 * np.pi
    gap = alpha_b - alpha_a
    if gap <= 0:
        return None
    rho_min = 0.1 * float(np.min(p))
    n_close = max(64, int(n_profile * gap / max(psi[-1] - psi[0], 1e-6) / 4))
    return closing_curve(alpha_a, alpha_b, (p[-1], dp[-1], ddp[-1]), (p[0], dp[0], ddp[0]),
                         p_min=0.5 * float(np.min(p)), rho_min=rho_min, n_points=n_close)


def _points(a: np.ndarray) -> list[list[float | None]]:
    return [[_finite(x) for x in row] for row in a]


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None
