"""Multiple shooting: the transcription :class:`MultipleShooting` and its intervals
(:func:`~.plan.plan_optimal` with ``method="multiple-shooting"``).

:func:`shooting_interval` is one interval: x(t_k) and the interval's input to x(t_{k+1})
and the path residuals along it, by implicit collocation steps solved with Newton's method
(or explicit RK4 steps).

:func:`shooting_intervals` maps it over the grid (threads over the intervals) and wraps the
map in :class:`CachedIntervals`, a CasADi Callback that evaluates each point once.  IPOPT
asks, at every point, for the constraints, then for their Jacobian (with the constraints
again) and the Hessian; each of these CasADi functions would repeat every interval's Newton
solve.  And CasADi's colouring of the constraint Jacobian needs twice the interval's inputs
as seed directions, because the continuity rows x_{k+1} - x_end(x_k, u_k) couple
neighbouring nodes, so the intervals' forward derivatives would be swept twice per
Jacobian.  The Callback keeps its last point; its Jacobian is a second such Callback (the
mapped function's own Jacobian: one sweep per point), kept likewise.  Higher derivatives
(the exact Hessian) are CasADi's symbolic ones, not kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .kept import Kept, KeptJacobian
from .transcription import Transcribed, Transcription

__all__ = ["ROOTFINDER", "CachedIntervals", "MultipleShooting", "shooting_interval",
           "shooting_intervals"]

#: Newton solver of the implicit stages of the multiple-shooting integrator
ROOTFINDER = "newton"
ROOTFINDER_OPTIONS = {"max_iter": 50, "abstol": 1e-10, "error_on_fail": False}


class CachedIntervals(Kept):
    """``fun`` (a mapped interval function) evaluated once per point, its Jacobian too.

    Parameters
    ----------
    fun : CasADi Function of the node values only (constants already substituted); its
        inputs and outputs in the units of the NLP (scaled states, volts, seconds).

    ``counts`` records the evaluations done and those served from the kept point.
    """

    def __init__(self, name: str, fun: ca.Function):
        counts = {"function": 0, "function_kept": 0, "jacobian": 0, "jacobian_kept": 0}
        super().__init__(name, fun, counts, "function")

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        jac = KeptJacobian(name, self.fun.jacobian(), self.fun.n_in(), self.counts)
        self._children.append(jac)   # CasADi holds a reference only to the C++ side
        return jac


def shooting_interval(stage, sx: np.ndarray, integrator: str, substeps: int,
                       degree: int, scheme: str) -> ca.Function:
    """(x0, u0, u1, h, rd) -> (x(1), path residuals (r, k)) on the normalised interval,
    the input (1 - tau) u0 + tau u1.

    ``"radau"``: ``substeps`` implicit collocation steps (the scheme and degree of the
    collocation transcription), their stage equations solved by Newton's method inside
    the interval (a CasADi rootfinder; its derivatives by the implicit-function theorem),
    the residuals at the stage points with the quadrature weights; ``"rk4"``:
    ``substeps`` RK4 steps, the residuals at their ends with the trapezoidal weights.
    """
    sys_ = stage.system
    nx, nu = sys_.nx, sys_.nu
    x0 = ca.SX.sym("x0", nx)
    u0, u1 = ca.SX.sym("u0", nu), ca.SX.sym("u1", nu)
    h = ca.SX.sym("h")
    rd = ca.SX.sym("rd", stage.n_ref)
    m = substeps

    def u_at(t):
        return (1 - t) * u0 + t * u1

    if integrator == "radau":
        tau = np.asarray(ca.collocation_points(degree, scheme), float)
        cmat, dvec, bvec = (np.asarray(v, float) for v in ca.collocation_coeff(list(tau)))
        bvec, dvec = bvec.ravel(), dvec.ravel()
        zs = ca.SX.sym("z", nx, degree * m)
        inv = ca.DM(1.0 / sx)
        xk, defects, res = x0, [], []
        for e in range(m):
            cols = [zs[:, e * degree + j] for j in range(degree)]
            z = [xk] + cols
            for j in range(degree):
                slope = sum(z[r] * cmat[r, j] for r in range(degree + 1))
                uj = u_at((e + tau[j]) / m)
                defects.append(inv * (slope - (h / m) * sys_.f(cols[j], uj)))
                res.append(math.sqrt(bvec[j] / m)
                           * stage.residual(cols[j], (e + tau[j]) / m, rd))
            xk = sum(z[r] * dvec[r] for r in range(degree + 1))
        par = ca.vertcat(x0, u0, u1, h)
        equations = ca.Function("stages", [ca.vec(zs), par], [ca.vertcat(*defects)])
        solver = ca.rootfinder("stages_newton", ROOTFINDER, equations, ROOTFINDER_OPTIONS)
        post = ca.Function("post", [ca.vec(zs), x0, h, rd], [xk, ca.horzcat(*res)])
        x0m, u0m, u1m, hm, rdm = (ca.MX.sym(n_, k) for n_, k in
                                  (("x0", nx), ("u0", nu), ("u1", nu), ("h", 1),
                                   ("rd", stage.n_ref)))
        zsol = solver(ca.repmat(x0m, degree * m, 1), ca.vertcat(x0m, u0m, u1m, hm))
        xend, resid = post(zsol, x0m, hm, rdm)
        return ca.Function("interval", [x0m, u0m, u1m, hm, rdm], [xend, resid])
    rhs = ca.Function("rhs", [sys_.x, sys_.u, h], [h * sys_.xdot])
    dt = 1.0 / m
    xk = x0
    res = [math.sqrt(dt / 2) * stage.residual(x0, 0.0, rd)]
    for step in range(m):
        t0 = step * dt
        k1 = rhs(xk, u_at(t0), h)
        k2 = rhs(xk + dt / 2 * k1, u_at(t0 + dt / 2), h)
        k3 = rhs(xk + dt / 2 * k2, u_at(t0 + dt / 2), h)
        k4 = rhs(xk + dt * k3, u_at(t0 + dt), h)
        xk = xk + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        wk = dt / 2 if step == m - 1 else dt
        res.append(math.sqrt(wk) * stage.residual(xk, (step + 1) * dt, rd))
    return ca.Function("interval", [x0, u0, u1, h, rd], [xk, ca.horzcat(*res)])


def shooting_intervals(stage, sx: np.ndarray, intervals: int, refdata: np.ndarray,
                       integrator: str, substeps: int, degree: int, scheme: str,
                       threads: int = 1) -> CachedIntervals:
    """All intervals of the grid: (X0 (nx, N), U0 (nu, N), U1 (nu, N), H (1, N)) ->
    (X_end (nx, N), path residuals (r, k N)), evaluated once per point.

    ``X0`` and ``X_end`` in the model's units (the NLP scales them), the inputs in volts,
    ``H`` the interval lengths [s]; ``refdata`` (n_ref, N) the reference's Hermite data of
    every interval.  ``threads`` > 1 evaluates the intervals on that many threads
    (CasADi's thread map).
    """
    fint = shooting_interval(stage, sx, integrator, substeps, degree, scheme)
    sys_ = stage.system
    n = int(intervals)
    args = [ca.MX.sym("x0", sys_.nx, n), ca.MX.sym("u0", sys_.nu, n),
            ca.MX.sym("u1", sys_.nu, n), ca.MX.sym("h", 1, n)]
    mapped = fint.map(n, "thread", int(threads)) if threads > 1 else fint.map(n)
    fun = ca.Function("intervals", args, mapped(*args, ca.DM(refdata)),
                      ["x0", "u0", "u1", "h"], ["x_end", "residuals"])
    return CachedIntervals("intervals_kept", fun)


@dataclass(frozen=True)
class MultipleShooting(Transcription):
    """Multiple shooting: the node states only are NLP variables; every interval is
    integrated inside the NLP functions by ``integrator`` (``"radau"``: ``substeps``
    implicit collocation steps of ``degree`` at the ``scheme`` points solved by Newton's
    method; ``"rk4"``: ``substeps`` explicit RK4 steps), evaluated once per point
    (:class:`CachedIntervals`). The path residuals are lifted to NLP variables so that
    the objective does not call the intervals."""

    integrator: str = "radau"
    substeps: int = 1
    degree: int = 3
    scheme: str = "radau"
    method = "multiple-shooting"

    def transcribe(self, opti, stage, sx, xm, u_start, u_end, hrow, refdata, threads
                   ) -> Transcribed:
        """Add the kept intervals and the lifted residuals to ``opti`` (see
        :meth:`~.transcription.Transcription.transcribe`)."""
        n = xm.shape[1] - 1
        kept = shooting_intervals(stage, sx, n, refdata, self.integrator, self.substeps,
                                  self.degree, self.scheme, threads)
        xend, res_intervals = kept(xm[:, :-1], u_start, u_end, hrow)
        # the path residuals as variables: the objective is then a sum of squares of
        # variables, its gradient and Hessian free of the intervals' Newton solves
        path_res = opti.variable(*res_intervals.shape)
        opti.subject_to(ca.vec(path_res - res_intervals) == 0)

        def initialise(opti_, interp, nodes, h_ref):
            opti_.set_initial(path_res, opti_.value(res_intervals, opti_.initial()))

        plural = "s" if self.substeps > 1 else ""
        label = (f"multiple-shooting ({self.integrator}, {self.substeps} step{plural}"
                 + (f", {self.scheme} degree {self.degree})" if self.integrator == "radau"
                    else ")"))
        return Transcribed(x_end=xend, path_residuals=path_res, defects=[],
                           initialise=initialise, label=label, owned=[kept])
