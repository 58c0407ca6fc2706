"""Moment-arm design: analytic baseline eq. (4.1), convex program eq. (4.36), refinement.

**Analytic (Kim et al., 4.1).** ``r_m = tau / v`` with ``v = sqrt(2 k int tau + k^2 u0^2)``
exactly; nothing guarantees a feasible profile.

**Convex eq. (4.36).** ``r_m = L H z`` in a Chebyshev basis of order m on the mapped angle
(the monomials of eq. (4.7) span the same space but are ill-conditioned), with the discrete
``v`` of eq. (4.8) taken by the trapezoidal rule so that ``v(theta_i) = k u0``. Minimise
``||diag(v) r_m - tau||^2`` (eq. (4.10), reduced by a Cholesky factor of the normal equations to
m + 1 rows, so that the size of the program grows only with the constraints) subject to,
elementwise on the grid, the constraint families

    moment_arm_lower  eq. (4.12)  r_m >= r_min
    moment_arm_upper  eq. (4.11)  r_m <= (1 - eps) L
    curvature         eq. (4.17)  ||(r_m, r_m')|| <= (1 - eps) L           (second-order cones)
    non_regular       eq. (4.35)  r_m'' + r_m / 4 >= eps L
    torque_tolerance  (opt.)  |v r_m - tau| <= max_error

solved by cvxpy + Clarabel. A non-optimal status raises :class:`PulleyInfeasibleError`
naming the family (or families) whose removal makes the program solvable.

**Refined (beyond the paper).** The convex design fits ``v r_m`` with ``v`` computed from
the *desired* torque, whereas the realised spring force is ``k (u0 + int r_m)``; and 4.35
is only sufficient. The refinement solves, by sequential convex programming from the
convex solution,

    min ||k (u0 + G z L) (L H z) - tau||^2     (realised torque, exact for the polynomial)
    s.t. 4.11, 4.12,
         1 + phi' >= eps, i.e. r' >= -(1 - eps) sqrt(L^2 - r^2)   (exact convex form of eq. (4.6))
         N - rho_min psi'^3 >= 0    (eq. (4.30) itself, radius of curvature >= rho_min)

Each step linearises the torque (Gauss-Newton) and N, adds a Levenberg-Marquardt term and
is accepted only if the exact N stays feasible on a grid four times finer and the cost
decreases; the final design is checked geometrically like every other.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
from scipy.integrate import cumulative_trapezoid
from scipy.linalg import LinAlgError, cholesky, solve_triangular

from ..errors import SolverError
from .antagonistic import SubProfile
from .errors import PulleyProfileError, PulleySpecError
from .geometry import MomentArm, chebyshev_basis, chebyshev_integral_basis

__all__ = [
    "CONSTRAINT_FAMILIES",
    "PulleyInfeasibleError",
    "SolverInfo",
    "analytic_moment_arm",
    "convex_moment_arm",
    "desired_force",
    "refined_moment_arm",
]

#: constraint family -> equation of chapter 4
CONSTRAINT_FAMILIES: dict[str, str] = {
    "moment_arm_lower": "4.12",
    "moment_arm_upper": "4.11",
    "curvature": "4.17",
    "non_regular": "4.35",
    "torque_tolerance": "max_error",
}
_EPS = 1e-3          # relative margin of the strict inequalities of eq. (4.36)
_SOLVER = "CLARABEL"


class PulleyInfeasibleError(SolverError):
    """The convex pulley program has no solution.

    Attributes
    ----------
    families : tuple of str
        Constraint families whose removal (any one of them) makes the program solvable.
    status : str
        Solver status of the full program.
    """

    def __init__(self, message: str, families: tuple[str, ...], status: str) -> None:
        super().__init__(message, status=status,
                         requirement=", ".join(families) or None)
        self.families = families


@dataclass(frozen=True)
class SolverInfo:
    """How a moment arm was obtained.

    Parameters
    ----------
    method : str
        ``analytic``, ``convex`` or ``refined``.
    status : str
        Solver status (``optimal``; ``closed_form``; ``converged`` / ``max_iterations``
        for the refinement).
    time_s : float
        Wall time including problem construction, s.
    solver_time_s : float
        Time reported by the solver, s (sum over iterations for the refinement).
    iterations : int
        Solver iterations (refinement: convex subproblems solved).
    history : tuple of float
        Refinement: realised-torque cost after each accepted step, N^2 m^2.
    rounds : int
        Convex: cutting-plane rounds (1 for the full program).
    constrained_points : int
        Convex: grid points whose constraints were handed to the solver.
    """

    method: str
    status: str
    time_s: float
    solver_time_s: float = 0.0
    iterations: int = 0
    history: tuple[float, ...] = ()
    rounds: int = 1
    constrained_points: int = 0

    def to_dict(self) -> dict:
        """JSON-ready mapping."""
        return {"method": self.method, "status": self.status, "time_s": self.time_s,
                "solver_time_s": self.solver_time_s, "iterations": self.iterations,
                "rounds": self.rounds, "constrained_points": self.constrained_points,
                "history": list(self.history)}


def analytic_moment_arm(sub: SubProfile, stiffness: float, initial_elongation: float
                        ) -> tuple[MomentArm, SolverInfo]:
    """Closed-form moment arm of Kim et al., eq. (4.1).

    Parameters
    ----------
    sub : SubProfile
        Torque of the pulley in its design frame, N m.
    stiffness : float
        k, N/m.
    initial_elongation : float
        u0, m.

    Returns
    -------
    MomentArm, SolverInfo
    """
    t0 = time.perf_counter()
    arm = MomentArm("closed_form", sub.theta_i, sub.theta_f, sub=sub, stiffness=stiffness,
                    initial_elongation=initial_elongation)
    return arm, SolverInfo("analytic", "closed_form", time.perf_counter() - t0)


def desired_force(theta: np.ndarray, tau: np.ndarray, stiffness: float,
                  initial_elongation: float, rule: str = "trapezoid") -> np.ndarray:
    """Discrete spring force v of eq. (4.8), N.

    Parameters
    ----------
    theta : numpy.ndarray
        Design grid, rad.
    tau : numpy.ndarray
        Sub-profile on the grid, N m.
    stiffness : float
        k, N/m.
    initial_elongation : float
        u0, m.
    rule : {"trapezoid", "literal"}
        ``trapezoid`` (default) meets the boundary condition ``v(theta_i) = k u0``;
        ``literal`` is the sum of eq. (4.8) as printed (``sum_{alpha=0}^{i} tau d_alpha``,
        which already includes ``tau(theta_i) d_alpha`` in ``v_0``).

    Returns
    -------
    numpy.ndarray
        v, N.
    """
    k = stiffness
    if rule == "trapezoid":
        integral = cumulative_trapezoid(tau, theta, initial=0.0)
    elif rule == "literal":
        integral = np.cumsum(tau) * (theta[-1] - theta[0]) / (theta.size - 1)
    else:
        raise PulleySpecError(f"unknown rule {rule!r} (expected trapezoid, literal)")
    return np.sqrt(2.0 * k * integral + (k * initial_elongation) ** 2)


def convex_moment_arm(theta: np.ndarray, tau: np.ndarray, *, stiffness: float,
                      initial_elongation: float, insertion_length: float, order: int,
                      min_moment_arm: float, max_error: float | None = None,
                      families: tuple[str, ...] | None = None, v_rule: str = "trapezoid",
                      strategy: str = "auto") -> tuple[MomentArm, SolverInfo]:
    """Solve the convex program 4.36 for one pulley.

    Parameters
    ----------
    theta : numpy.ndarray
        Design grid (design frame), rad, endpoints = range of motion.
    tau : numpy.ndarray
        Sub-profile at ``theta``, N m (positive).
    stiffness : float
        k, N/m.
    initial_elongation : float
        u0, m.
    insertion_length : float
        L, m.
    order : int
        Polynomial order m.
    min_moment_arm : float
        Lower bound of the moment arm, m.
    max_error : float, optional
        Bound on ``|v r_m - tau|``, N m (constraint family ``torque_tolerance``).
    families : tuple of str, optional
        Constraint families to impose (default: all that apply).
    v_rule : {"trapezoid", "literal"}
        How v of eq. (4.8) is summed (see :func:`desired_force`).
    strategy : {"auto", "full", "cutting_plane"}
        ``full`` hands every grid constraint to the solver at once. ``cutting_plane``
        solves on a subset of the grid, adds the grid points where any family is
        violated and repeats until none is (the objective always uses the whole grid):
        the result is the optimum of the full program, at a cost nearly independent of
        the grid size. ``auto``: ``full`` up to 1000 angles.

    Returns
    -------
    MomentArm, SolverInfo

    Raises
    ------
    PulleyInfeasibleError
        On any non-optimal status, naming the family that makes it infeasible.

    Examples
    --------
    >>> th = np.linspace(0.5, 2.5, 101)
    >>> arm, info = convex_moment_arm(th, 20 + 0 * th, stiffness=3e4, initial_elongation=0.015,
    ...     insertion_length=0.25, order=3, min_moment_arm=2.5e-4)
    >>> info.status
    'optimal'
    """
    t0 = time.perf_counter()
    if strategy not in ("auto", "full", "cutting_plane"):
        raise PulleySpecError(f"unknown strategy {strategy!r} (expected auto, full, "
                              "cutting_plane)")
    data = _ConvexData(theta, tau, stiffness, initial_elongation, insertion_length, order,
                       min_moment_arm, max_error, v_rule)
    used = families if families is not None else _default_families(max_error)
    n = data.n
    cutting = strategy == "cutting_plane" or (strategy == "auto" and n > _FULL_MAX)
    rows = np.unique(np.linspace(0, n - 1, min(n, _SEED_ROWS)).round().astype(int)) \
        if cutting else np.arange(n)
    solver_time, iters, rounds = 0.0, 0, 0
    while True:
        rounds += 1
        prob, z = data.program(rows, used)
        status, stime, it = _solve(prob)
        solver_time += stime
        iters += it
        if status != cp.OPTIMAL:
            raise _diagnose(status, used, data, rows)
        if not cutting:
            break
        extra = data.violated(np.asarray(z.value), used, rows)
        if extra.size == 0 or rounds >= _MAX_ROUNDS:
            break
        rows = np.union1d(rows, extra)
    arm = MomentArm("chebyshev", float(data.theta[0]), float(data.theta[-1]),
                    coefficients=tuple(float(c) for c in insertion_length * z.value),
                    stiffness=stiffness, initial_elongation=initial_elongation)
    return arm, SolverInfo("convex", status, time.perf_counter() - t0, solver_time, iters,
                           rounds=rounds, constrained_points=int(rows.size))


_FULL_MAX = 1000     # grid size up to which "auto" hands all constraints to the solver
_SEED_ROWS = 96      # first subset of the cutting-plane strategy
_MAX_ROUNDS = 30
#: violation (scaled units r / L: 25 nm for L = 0.25 m) above which a point is added;
#: above the solver's own feasibility tolerance
_VIOLATION_TOL = 1e-7
#: offsets (grid steps) of the points added around each violated peak
_NEIGHBOURS = np.array([-64, -16, -4, -1, 0, 1, 4, 16, 64])


def _default_families(max_error: float | None) -> tuple[str, ...]:
    fam = ("moment_arm_lower", "moment_arm_upper", "curvature", "non_regular")
    return fam + (("torque_tolerance",) if max_error is not None else ())


class _ConvexData:
    """Matrices of eq. (4.36) on the full grid (scaled: r = L H z, residuals / max tau)."""

    def __init__(self, theta, tau, k, u0, L, order, r_min, max_error, v_rule):
        self.theta = np.asarray(theta, dtype=float)
        self.tau = np.asarray(tau, dtype=float)
        self.n = self.theta.size
        self.order, self.L, self.r_min, self.max_error = order, L, r_min, max_error
        rng = (float(self.theta[0]), float(self.theta[-1]))
        self.h = chebyshev_basis(self.theta, rng, order)
        self.hd = chebyshev_basis(self.theta, rng, order, 1)
        self.hdd = chebyshev_basis(self.theta, rng, order, 2)
        self.v = desired_force(self.theta, self.tau, k, u0, v_rule)
        self.ts = float(np.max(np.abs(self.tau)))
        self.a = (self.v * L)[:, None] * self.h / self.ts
        self.rr, self.y = _reduce_least_squares(self.a, self.tau / self.ts)

    def program(self, rows: np.ndarray, families: tuple[str, ...]):
        z = cp.Variable(self.order + 1)
        h, hd, hdd, a = self.h[rows], self.hd[rows], self.hdd[rows], self.a[rows]
        r = h @ z
        build = {
            "moment_arm_lower": lambda: [r >= self.r_min / self.L],
            "moment_arm_upper": lambda: [r <= 1.0 - _EPS],
            "curvature": lambda: [cp.SOC(np.full(rows.size, 1.0 - _EPS),
                                         cp.vstack([r, hd @ z]), axis=0)],
            "non_regular": lambda: [(hdd + 0.25 * h) @ z >= _EPS],
            "torque_tolerance": lambda: [cp.abs(a @ z - self.tau[rows] / self.ts)
                                         <= self.max_error / self.ts],
        }
        cons = [c for f in families for c in build[f]()]
        return cp.Problem(cp.Minimize(cp.sum_squares(self.rr @ z - self.y)), cons), z

    def violated(self, z: np.ndarray, families: tuple[str, ...], rows: np.ndarray
                 ) -> np.ndarray:
        """Grid points (not yet constrained) where a family is violated: local maxima."""
        r, rp, rpp = self.h @ z, self.hd @ z, self.hdd @ z
        viol = {
            "moment_arm_lower": self.r_min / self.L - r,
            "moment_arm_upper": r - (1.0 - _EPS),
            "curvature": np.hypot(r, rp) - (1.0 - _EPS),
            "non_regular": _EPS - (rpp + 0.25 * r),
            "torque_tolerance": (np.abs(self.a @ z - self.tau / self.ts)
                                 - (self.max_error or 0.0) / self.ts),
        }
        out = []
        for fam in families:
            g = viol[fam]
            bad = g > _VIOLATION_TOL
            if not np.any(bad):
                continue
            peak = bad & (g >= np.r_[-np.inf, g[:-1]]) & (g >= np.r_[g[1:], -np.inf])
            idx = np.nonzero(peak)[0]
            out.append(np.clip(idx[:, None] + _NEIGHBOURS[None, :], 0, self.n - 1).ravel())
        if not out:
            return np.zeros(0, dtype=int)
        return np.setdiff1d(np.concatenate(out), rows)


def _reduce_least_squares(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, y) with ``||a z - b||^2 = ||R z - y||^2 + const`` and R of size (m+1, m+1).

    Normal equations with a Cholesky factor: O(n m^2) with one BLAS product, and well
    conditioned here because the Chebyshev columns are (cond(R) ~ 20 for the examples).
    """
    gram = a.T @ a
    rhs = a.T @ b
    try:
        upper = cholesky(gram, lower=False)
    except LinAlgError:            # rank-deficient or badly conditioned: thin QR instead
        q, upper = np.linalg.qr(a)
        return upper, q.T @ b
    return upper, solve_triangular(upper, rhs, trans="T")


def _solve(prob: cp.Problem) -> tuple[str, float, int]:
    try:
        prob.solve(solver=_SOLVER)
    except cp.error.SolverError:
        return "solver_error", 0.0, 0
    stats = prob.solver_stats
    return prob.status, float(stats.solve_time or 0.0), int(stats.num_iters or 0)


def _diagnose(status: str, used: tuple[str, ...], data: _ConvexData, rows: np.ndarray
              ) -> PulleyInfeasibleError:
    """Solve relaxations without each family; name those whose removal helps."""
    culprits = []
    for fam in used:
        rest = tuple(f for f in used if f != fam)
        prob, _ = data.program(rows, rest)
        if _solve(prob)[0] == cp.OPTIMAL:
            culprits.append(fam)
    if len(culprits) == len(used) and status != cp.INFEASIBLE:
        return PulleyInfeasibleError(
            f"convex pulley design not solved (status '{status}'): numerical difficulty, not "
            "an infeasibility - every relaxation without one constraint family is solvable",
            (), status)
    if len(culprits) == 1:
        what = (f"the constraint family '{culprits[0]}' ({CONSTRAINT_FAMILIES[culprits[0]]}) "
                "cannot be met: without it the program is solvable")
    elif culprits:
        names = ", ".join(f"'{f}' ({CONSTRAINT_FAMILIES[f]})" for f in culprits)
        what = (f"the constraint families {names} conflict: dropping any one of them makes "
                "the program solvable")
    else:
        what = ("no single constraint family explains it: every relaxation without one of "
                f"{', '.join(used)} fails too")
    return PulleyInfeasibleError(f"convex pulley design not solved (status '{status}'): "
                                 f"{what}", tuple(culprits), status)


def refined_moment_arm(theta: np.ndarray, tau: np.ndarray, start: MomentArm, *,
                       stiffness: float, initial_elongation: float, insertion_length: float,
                       min_moment_arm: float, min_curvature_radius: float,
                       max_iterations: int = 60, tolerance: float = 1e-9
                       ) -> tuple[MomentArm, SolverInfo]:
    """Refine a convex moment arm on the realised torque with the exact conditions.

    Parameters
    ----------
    theta : numpy.ndarray
        Design grid (design frame), rad.
    tau : numpy.ndarray
        Sub-profile at ``theta``, N m.
    start : MomentArm
        Feasible polynomial moment arm to start from (the convex solution).
    stiffness : float
        k, N/m.
    initial_elongation : float
        u0, m.
    insertion_length : float
        L, m.
    min_moment_arm : float
        Lower bound of the moment arm, m.
    min_curvature_radius : float
        Least radius of curvature of the profile, m.
    max_iterations : int
        Largest number of convex subproblems.
    tolerance : float
        Stop when an accepted step lowers the cost by less than this fraction.

    Returns
    -------
    MomentArm, SolverInfo
        The best feasible moment arm found (the start if no step was accepted).
    """
    t0 = time.perf_counter()
    k, u0, L = stiffness, initial_elongation, insertion_length
    theta = np.asarray(theta, dtype=float)
    tau = np.asarray(tau, dtype=float)
    rng = (float(theta[0]), float(theta[-1]))
    order = len(start.coefficients) - 1
    n = theta.size
    h = chebyshev_basis(theta, rng, order)
    hd = chebyshev_basis(theta, rng, order, 1)
    hdd = chebyshev_basis(theta, rng, order, 2)
    g = chebyshev_integral_basis(theta, rng, order) * L
    fine = np.linspace(rng[0], rng[1], 4 * n)
    fh = [chebyshev_basis(fine, rng, order, d) for d in range(3)]
    rho = min_curvature_radius / L
    ts = float(np.max(np.abs(tau)))

    def torque(z):
        return k * (u0 + g @ z) * (L * (h @ z))

    def cost(z):
        return float(np.sum((torque(z) - tau) ** 2))

    def regular(z, mats):
        r, rp, rpp = (m @ z for m in mats)
        s = np.sqrt(1.0 - r**2)
        w = rp / s
        return rpp + r * (1 + 3 * w + 3 * w**2) - rho * (1 + w) ** 3, w

    def regular_jac(z):
        r, rp = h @ z, hd @ z
        s = np.sqrt(1.0 - r**2)
        w = rp / s
        q, dq = 1 + 3 * w + 3 * w**2, 3 + 6 * w
        dw_dr, dw_drp = rp * r / s**3, 1.0 / s
        c = r * dq - 3.0 * rho * (1 + w) ** 2
        return hdd + (q + c * dw_dr)[:, None] * h + (c * dw_drp)[:, None] * hd

    z = np.asarray(start.coefficients) / L
    val0, w0 = regular(z, fh)
    if np.min(1 + w0) <= 0 or np.min(val0 + rho * (1 + w0) ** 3) <= 0:
        raise PulleyProfileError("refinement start is not a convex regular profile")
    if np.min(val0) < 0:      # the start is sharper than asked: do not ask more of the steps
        rho = float(np.min((val0 + rho * (1 + w0) ** 3) / (1 + w0) ** 3))
    c_now = cost(z)
    history = [c_now]
    mu, solver_time, solved, status = 1e-2, 0.0, 0, "max_iterations"
    for _ in range(max_iterations):
        nk = regular(z, (h, hd, hdd))[0]
        jn = regular_jac(z)
        jt = k * L * ((h @ z)[:, None] * g + (u0 + g @ z)[:, None] * h) / ts
        b = (tau - torque(z)) / ts + jt @ z
        rr, y = _reduce_least_squares(jt, b)
        zz = cp.Variable(order + 1)
        tt = cp.Variable(n)
        r, rp = h @ zz, hd @ zz
        cons = [r >= min_moment_arm / L, r <= 1.0 - _EPS,
                cp.SOC(np.ones(n), cp.vstack([r, tt]), axis=0), rp + (1.0 - _EPS) * tt >= 0,
                nk + jn @ (zz - z) >= np.minimum(2.0 * _EPS, nk)]
        prob = cp.Problem(cp.Minimize(cp.sum_squares(rr @ zz - y)
                                      + mu * cp.sum_squares(zz - z)), cons)
        st, stime, _ = _solve(prob)
        solved += 1
        solver_time += stime
        if st != cp.OPTIMAL:
            mu *= 10.0
        else:
            cand = np.asarray(zz.value)
            val, w = regular(cand, fh)
            r_f = fh[0] @ cand
            ok = (np.min(val) >= 0 and np.min(1 + w) > 0 and np.min(r_f) > 0
                  and np.max(r_f) < 1)
            c_new = cost(cand)
            if ok and c_new < c_now:
                gain = (c_now - c_new) / c_now
                z, c_now = cand, c_new
                history.append(c_now)
                mu = max(mu / 3.0, 1e-8)
                if gain < tolerance:
                    status = "converged"
                    break
            else:
                mu *= 10.0
        if mu > 1e8:
            status = "converged"
            break
    arm = MomentArm("chebyshev", rng[0], rng[1],
                    coefficients=tuple(float(c) for c in L * z),
                    initial_elongation=u0, stiffness=k)
    return arm, SolverInfo("refined", status, time.perf_counter() - t0, solver_time, solved,
                           tuple(history))
