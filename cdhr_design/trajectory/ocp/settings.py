"""Settings of the OCP (:func:`~.plan.plan_optimal`): the objective weights
(:class:`OcpWeights`) and every option of the transcription and the solver
(:class:`OcpSettings`), each a documented frozen dataclass that checks its values."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

from ...errors import InputError

__all__ = [
    "GAUSS_NEWTON_ITERATIONS",
    "HESSIANS",
    "HOLDS",
    "METHODS",
    "MS_INTEGRATORS",
    "MUMPS_ORDERING",
    "SCHEMES",
    "WARM_STARTS",
    "OcpSettings",
    "OcpWeights",
]

#: transcriptions of the OCP
METHODS: tuple[str, ...] = ("collocation", "multiple-shooting")
#: collocation points (both transcriptions' implicit schemes)
SCHEMES: tuple[str, ...] = ("radau", "legendre")
#: integrators of the multiple-shooting transcription
MS_INTEGRATORS: tuple[str, ...] = ("radau", "rk4")
#: Hessians IPOPT may use
HESSIANS: tuple[str, ...] = ("auto", "gauss-newton", "exact", "limited-memory")
#: input parameterisations between the grid points
HOLDS: tuple[str, ...] = ("linear", "zero")
#: initial guesses from the joint plan
WARM_STARTS: tuple[str, ...] = ("simulate", "inverse-dynamics")
#: iterations the "auto" Hessian gives Gauss-Newton before it switches to the exact one
GAUSS_NEWTON_ITERATIONS = 60
#: MUMPS fill-reducing ordering IPOPT uses (5: METIS). IPOPT's own time on the manhole
#: tasks, N = 100, collocation, 2026-12-18: planar six joints AMD 5.6 s, METIS 6.4 s,
#: automatic 11.3 s (12 iterations against 9); spatial five joints AMD 26.8 s, METIS
#: 16.1 s, automatic 13.8 s (constraint Jacobian then included)
MUMPS_ORDERING = 5


@dataclass(frozen=True)
class OcpWeights:
    """Weights of the OCP objective by Bryson's rule (each term over its acceptable value).

    Attributes
    ----------
    path_tolerance : float
        End-effector deviation [m] that costs 1 as a root-mean-square over the horizon,
        and as the error at the target.
    rate_tolerance : float
        Residual joint-rate error and cable stretch rate at the end [rad/s] that cost 1.
    joint_tolerance : float
        RMS distance of the joints from the kinematic plan [rad] that costs 1. The
        robot is redundant (six joints for a planar path): without this term the
        optimum is not unique, and the plan's resolution of the redundancy (obstacle
        and limit avoidance) is what the joints should keep. 0.01 rad moves the end
        effector of the 3 m prototype by up to 30 mm, so the path term dominates.
    path : float
        Weight of the mean squared path deviation [-] (the target error has weight 1).
    joint : float
        Weight of the mean squared joint distance from the plan [-].
    effort : float
        Weight of the mean squared voltage over V_max [-]: small, it only regularises.
    time : float
        Weight of the final time over the reference duration [-] (``free_time`` only):
        1 means that finishing the whole reference duration earlier is worth an RMS path
        deviation of ``path_tolerance``.
    """

    path_tolerance: float = 1e-3
    rate_tolerance: float = 1e-3
    joint_tolerance: float = 1e-2
    path: float = 1.0
    joint: float = 1.0
    effort: float = 1e-3
    time: float = 1.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            positive = f.name.endswith("tolerance")
            if not (isinstance(value, int | float) and math.isfinite(value)
                    and (value > 0 if positive else value >= 0)):
                raise InputError(f"OcpWeights.{f.name}: expected a "
                                 f"{'positive' if positive else 'non-negative'} number, "
                                 f"got {value!r}")


def _choice(name: str, value: Any, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise InputError(f"{name} must be one of {choices}, got {value!r}")


@dataclass(frozen=True)
class OcpSettings:
    """Every option of :func:`~.plan.plan_optimal` but the task and the model.

    Attributes
    ----------
    time_scale : float or "auto"
        Uniform slow-down of the reference [-]. ``"auto"`` (default): the smallest one
        the drive can follow with ``voltage_fraction`` of V_max
        (:func:`~.feedforward.drive_time_scale`; 1 if the reference is slow enough, and
        1 on a rigid-cable model). A kinematic plan may ask for joint speeds far beyond
        the drive's (about 0.035 rad/s at 48 V on the prototype).
    voltage_fraction : float
        Share of V_max the slowed-down rigid-model plan may use [-], in (0, 1].
    cable : str
        Cable model of the default system: ``"four_element"``, ``"spring"``, ``"rigid"``.
    method : str
        Transcription, one of :data:`METHODS`: ``"collocation"`` or
        ``"multiple-shooting"``.
    intervals : int
        Number N of intervals (voltage samples).
    degree : int
        Degree of the collocation polynomials (both transcriptions' implicit scheme).
    scheme : str
        ``"radau"`` (Radau IIA, L-stable: the default for this stiff model) or
        ``"legendre"``.
    integrator : str
        Multiple shooting only: ``"radau"`` (implicit collocation steps solved by Newton's
        method inside each interval, ``substeps`` of them) or ``"rk4"`` (``substeps``
        explicit RK4 steps per interval: stable only while step x fastest eigenvalue stays
        in RK4's region, i.e. for short intervals).
    substeps : int
        Integration steps per interval (multiple shooting).
    hold : str
        The voltage between grid points: ``"zero"`` (default: held constant over each
        interval) or ``"linear"`` (continuous, piecewise linear, sent as the samples of
        the controller). Steps of the held voltage excite the cable-link modes, which a
        grid of seconds does not resolve: on the manhole task (N = 100, 1.47 s
        intervals) the zero-order-hold plan re-simulated on its own model is up to
        1.3 mm from its prediction, the linear one 0.2 mm; but IPOPT needs 206
        exact-Hessian iterations (113 s) for the linear one against 7 Gauss-Newton
        iterations (3.5 s), and on the full model (Karnopp friction, full motor) the
        linear plan is no better (3.4 against 2.3 mm RMS).
    weights : OcpWeights
        Objective weights.
    free_time : bool
        Optimise the final time T too (bounds ``time_bounds`` x the reference duration;
        the reference path is traversed in proportion); its cost is ``weights.time``.
    time_bounds : (float, float)
        Bounds of T over the reference duration [-].
    voltage_max, current_max : float or array_like, optional
        Limits [V], [A] per joint (default: the driver's ``voltage_max`` and
        ``current_max`` of the parameter set, Table A.4).
    target_tolerance : float, optional
        If given, a hard constraint |ee(T) - ee_ref(T)| <= target_tolerance [m].
    hessian : str
        ``"gauss-newton"`` (2 J_r^T J_r of the objective's residuals, the constraint
        curvature left out: positive semi-definite, cheap), ``"exact"`` (Hessian of the
        Lagrangian), ``"limited-memory"`` (IPOPT's L-BFGS: measured not to converge on
        these problems) or ``"auto"`` (default): Gauss-Newton for up to
        :data:`GAUSS_NEWTON_ITERATIONS` iterations, then, if it has not converged, the
        exact Hessian from the same initial guess (the friction's curvature can make
        Gauss-Newton cycle: measured on a 4 s window of the manhole plan, where the exact
        Hessian needs 22 iterations).
    max_iter : int
        IPOPT iteration limit.
    tol : float
        IPOPT tolerance (the objective is O(1) at the tolerances of ``weights``).
    warm_start : str
        Initial guess from the inverse dynamics of the joint plan
        (:func:`~.feedforward.feedforward`): ``"inverse-dynamics"`` (default) takes its
        states and its voltages averaged over each interval; ``"simulate"`` the states the
        model reaches with those voltages (a dynamically consistent guess, but the
        open-loop run costs more than it saves: on the spatial manhole task, N = 100,
        8.0 s in all and 12 iterations against 18.2 s and 18, the same optimum to 2e-6;
        planar 8.5 s against 9.8 s).
    threads : int, optional
        Threads evaluating the intervals (CasADi's thread map; default: the cores this
        process may use). The result does not depend on it.
    """

    time_scale: float | str = "auto"
    voltage_fraction: float = 0.75
    cable: str = "four_element"
    method: str = "collocation"
    intervals: int = 100
    degree: int = 3
    scheme: str = "radau"
    integrator: str = "radau"
    substeps: int = 1
    hold: str = "zero"
    weights: OcpWeights = field(default_factory=OcpWeights)
    free_time: bool = False
    time_bounds: tuple[float, float] = (0.5, 2.0)
    voltage_max: Any = None
    current_max: Any = None
    target_tolerance: float | None = None
    hessian: str = "auto"
    max_iter: int = 300
    tol: float = 1e-6
    warm_start: str = "inverse-dynamics"
    threads: int | None = None

    def __post_init__(self) -> None:
        _choice("method", self.method, METHODS)
        _choice("scheme", self.scheme, SCHEMES)
        _choice("integrator", self.integrator, MS_INTEGRATORS)
        _choice("hold", self.hold, HOLDS)
        _choice("hessian", self.hessian, HESSIANS)
        _choice("warm_start", self.warm_start, WARM_STARTS)
        _choice("cable", self.cable, ("four_element", "spring", "rigid"))
        if self.weights is None:
            object.__setattr__(self, "weights", OcpWeights())
        if self.threads is not None and int(self.threads) < 1:
            raise InputError(f"threads must be at least 1, got {self.threads}")
        if self.intervals < 1 or self.degree < 1 or self.substeps < 1:
            raise InputError("intervals, degree and substeps must be positive")
        if self.time_scale != "auto" and not (isinstance(self.time_scale, int | float)
                                              and self.time_scale > 0):
            raise InputError(f"time_scale must be 'auto' or a positive number, got "
                             f"{self.time_scale!r}")
        if not 0 < self.voltage_fraction <= 1:
            raise InputError(f"voltage_fraction must be in (0, 1], got "
                             f"{self.voltage_fraction!r}")
        lo, hi = self.time_bounds
        if not 0 < lo <= hi:
            raise InputError(f"time_bounds must be 0 < lower <= upper, got {self.time_bounds}")
        if self.target_tolerance is not None and not self.target_tolerance > 0:
            raise InputError(f"target_tolerance must be positive, got "
                             f"{self.target_tolerance!r}")
        if self.max_iter < 1 or not self.tol > 0:
            raise InputError("max_iter must be at least 1 and tol positive")

    def with_(self, **changes: Any) -> OcpSettings:
        """A copy with some options changed (checked again); an unknown name is an
        :class:`~cdhr_design.errors.InputError` naming it."""
        known = {f.name for f in fields(self)}
        bad = sorted(set(changes) - known)
        if bad:
            raise InputError(f"unknown OCP option(s) {', '.join(bad)} (known: "
                             f"{', '.join(sorted(known))})")
        return replace(self, **changes) if changes else self
