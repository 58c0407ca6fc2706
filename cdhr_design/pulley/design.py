"""Pulley design: one call per method, results with profiles, checks and verified errors.

:func:`design_pulleys` runs the methods ``analytic`` (Kim et al., 4.1-4.5), ``convex``
eq. (4.36) and ``refined`` (sequential convex refinement, see :mod:`.convex`) on a spec and
returns a :class:`~.result.PulleyDesignReport`. For every method and pulley it builds
the profile (singularity-free 4.5), closes it with a smooth convex curve into the outline
that would be manufactured, and verifies the torque from the outline points alone
(:mod:`.verify`): feasibility, failures and errors in the report all come from that check.
The result types are in :mod:`.result`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from .antagonistic import SubProfile, TorqueSplit, split_torque
from .convex import (
    PulleyInfeasibleError,
    SolverInfo,
    analytic_moment_arm,
    convex_moment_arm,
    desired_force,
    refined_moment_arm,
)
from .errors import PulleySpecError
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
from .result import MethodResult, PulleyDesignReport, PulleyResult, RobotContext
from .spec import PulleySpec
from .verify import PulleyGeometry, TorqueVerification, verify_torque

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
            raise PulleySpecError(f"unknown method {m!r} (expected one of "
                                  f"{', '.join(METHODS)})")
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
        raise PulleySpecError(f"unknown objective {objective!r} (expected sub_profiles, "
                              "net)")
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
            raise PulleySpecError(f"unknown method {method!r} (expected one of "
                                  f"{', '.join(METHODS)})")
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
