"""Weighted nonlinear least squares on CasADi model functions (the result type is
:class:`~cdhr_design.identification.result.FitResult`).

The model is a CasADi Function ``(x, p) -> y`` (the same equations the simulator runs),
mapped over the data; its exact Jacobian in p drives scipy's ``least_squares``
(trust-region reflective, Jacobian-scaled). Measured on the harmonic-drive fit, it is as
fast as IPOPT through CasADi (4.6 ms against 4.4 ms, set-up included, same optimum), so
speed does not decide; least_squares is chosen because it returns the residual Jacobian
at the optimum that the covariance needs, takes bounds, and accepts a Python model with
its own Jacobian (the cable fit's forward sensitivities) without wrapping it as a CasADi
callback.

Uncertainty: covariance ``s^2 (J^T W J)^{-1}`` with ``s^2`` the weighted residual variance
(the weights fix the relative accuracy of the points, the scatter fixes the level), and
95 % intervals ``value +- t_{0.975, n-p} std``, as in Matlab's curve fitting toolbox used
for Tables 5.2 and 5.3.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np
from scipy import optimize, stats

from .errors import FitSolverError, IdentificationError
from .result import FitResult

__all__ = ["FitResult", "FitSolverError", "IdentificationError", "correlation_inflation",
           "result_from", "trajectory_least_squares", "weighted_least_squares"]


def weighted_least_squares(model: ca.Function, x: np.ndarray, y: np.ndarray,
                           p0: Sequence[float], names: Sequence[str], *,
                           sigma: np.ndarray | None = None, scale: Sequence[float] | None = None,
                           bounds: tuple | None = None, what: str = "fit",
                           correlated: bool = False) -> dict:
    """Minimise sum(((y - model(x, p)) / sigma)^2) over p.

    Parameters
    ----------
    model : CasADi Function (x_i, p) -> y_i for one data point (x_i may be a vector)
    x : (N,) or (N, k) inputs; y : (N,) measurements; sigma : (N,) standard deviations
    p0 : start values; names : parameter names (for error messages)
    scale : typical magnitude of each parameter (the solver works in p / scale)
    correlated : the residuals are time-correlated (filtered data): inflate the
        covariance by their integrated autocorrelation time

    Returns
    -------
    dict with ``p``, ``cov``, ``std``, ``ci95``, ``residuals``, ``rss``, ``dof``,
    ``message`` (the solver's), ``jacobian``, ``inflation``.

    Raises
    ------
    IdentificationError
        If there are no more data points than parameters, or the Jacobian is
        (numerically) rank deficient, naming the parameters the data cannot separate.
    FitSolverError
        If the solver fails (with its status).
    """
    x = np.asarray(x, dtype=float)
    xm = x.reshape(len(x), -1).T
    y = np.asarray(y, dtype=float).ravel()
    n, npar = y.size, len(p0)
    p_sym = ca.MX.sym("p", npar)
    x_sym = ca.MX.sym("x", xm.shape[0])
    yi = model(x_sym, p_sym)
    jac = ca.Function("model_jac", [x_sym, p_sym], [yi, ca.jacobian(yi, p_sym)])
    mapped = jac.map(n)

    def evaluate(p):
        yv, jv = mapped(xm, p)
        return np.asarray(yv).ravel(), np.asarray(jv).reshape(npar, n, order="F").T

    return _solve(evaluate, y, p0, names, sigma=sigma, scale=scale, bounds=bounds,
                  what=what, correlated=correlated)


def trajectory_least_squares(model, y: np.ndarray, p0: Sequence[float],
                             names: Sequence[str], *, sigma: np.ndarray | None = None,
                             scale: Sequence[float] | None = None, bounds: tuple | None = None,
                             what: str = "fit", correlated: bool = False) -> dict:
    """As :func:`weighted_least_squares` for a model p -> y (N) evaluated as a whole,
    e.g. the response of an ODE to a measured input history.

    ``model`` is a CasADi Function p -> y, or a callable p -> (y, dy/dp) that computes
    its own Jacobian (e.g. by forward sensitivities)."""
    y = np.asarray(y, dtype=float).ravel()
    npar = len(p0)
    if not isinstance(model, ca.Function):
        return _solve(model, y, p0, names, sigma=sigma, scale=scale, bounds=bounds,
                      what=what, correlated=correlated)
    sym = ca.SX if model.is_a("SXFunction") else ca.MX
    p_sym = sym.sym("p", npar)
    yp = model(p_sym)
    jac = ca.Function("traj_jac", [p_sym], [yp, ca.jacobian(yp, p_sym)])

    def evaluate(p):
        yv, jv = jac(p)
        return np.asarray(yv).ravel(), np.asarray(jv)

    return _solve(evaluate, y, p0, names, sigma=sigma, scale=scale, bounds=bounds,
                  what=what, correlated=correlated)


def _solve(evaluate, y, p0, names, *, sigma, scale, bounds, what, correlated) -> dict:
    n, npar = y.size, len(p0)
    w = np.ones(n) if sigma is None else 1.0 / np.asarray(sigma, dtype=float)
    if n <= npar:
        raise IdentificationError(f"{what}: {n} data points for {npar} parameters")
    s = np.ones(npar) if scale is None else np.asarray(scale, dtype=float)

    last: dict = {}

    def evaluated(z):
        """The model and its Jacobian at z, once per point: least_squares asks for the
        residuals and then the Jacobian at the same point, and one evaluation gives both
        (a forward-sensitivity pass of the whole record)."""
        key = np.asarray(z, float).tobytes()
        if last.get("key") != key:
            last["key"], last["value"] = key, evaluate(z * s)
        return last["value"]

    def fun(z):
        return w * (y - evaluated(z)[0])

    def jacobian(z):
        return -(w[:, None] * evaluated(z)[1]) * s[None, :]

    lb, ub = (-np.inf, np.inf) if bounds is None else bounds
    try:
        sol = optimize.least_squares(fun, np.asarray(p0, float) / s, jac=jacobian,
                                     bounds=(np.asarray(lb) / s, np.asarray(ub) / s),
                                     method="trf", x_scale="jac", xtol=1e-12, ftol=1e-12,
                                     gtol=1e-12, max_nfev=2000)
    except ValueError as exc:
        raise FitSolverError(f"{what}: solver failed: {exc}", status="error") from None
    if sol.status <= 0:
        raise FitSolverError(f"{what}: solver failed (status {sol.status}): {sol.message}",
                             status=str(sol.status))
    p = sol.x * s
    j = -jacobian(sol.x) / s[None, :]          # d(weighted model)/dp, physical units
    _check_identifiable(j, p, names, what)
    r = fun(sol.x)
    dof = n - npar
    rss = float(r @ r)
    cov = np.linalg.inv(j.T @ j) * rss / dof
    inflation = correlation_inflation(r) if correlated else 1.0
    cov = cov * inflation
    std = np.sqrt(np.diag(cov))
    t = stats.t.ppf(0.975, dof)
    return {"p": p, "cov": cov, "std": std, "ci95": np.column_stack([p - t * std,
                                                                     p + t * std]),
            "residuals": r, "rss": rss, "dof": dof, "message": sol.message, "jacobian": j,
            "inflation": inflation}


def correlation_inflation(residuals: np.ndarray, max_lag: int | None = None) -> float:
    """Integrated autocorrelation time of time-ordered residuals (>= 1).

    Filtered or otherwise correlated residuals carry fewer independent samples than
    their count; the least-squares covariance is multiplied by this factor
    1 + 2 sum_k rho_k (summed up to the first non-positive autocorrelation), the
    effective-sample-size correction used for correlated data.
    """
    r = np.asarray(residuals, dtype=float) - np.mean(residuals)
    n = r.size
    if n < 4:
        return 1.0
    max_lag = min(n // 4, 20000) if max_lag is None else max_lag
    spec = np.fft.rfft(r, 2 * n)
    acf = np.fft.irfft(spec * np.conj(spec))[: max_lag + 1]
    acf /= acf[0]
    stop = np.flatnonzero(acf[1:] <= 0)
    k = stop[0] + 1 if stop.size else len(acf)
    return float(max(1.0, 1.0 + 2.0 * acf[1:k].sum()))


def _check_identifiable(j: np.ndarray, p: np.ndarray, names: Sequence[str], what: str):
    """Refuse a rank-deficient problem, naming the parameters in the null direction."""
    mag = np.where(np.abs(p) > 0, np.abs(p), 1.0)
    js = j * mag[None, :]
    sv, vt = np.linalg.svd(js, full_matrices=False)[1:]
    if sv[-1] <= 1e-9 * sv[0]:
        null = np.abs(vt[-1])
        bad = [names[i] for i in np.argsort(null)[::-1] if null[i] > 0.2]
        raise IdentificationError(f"{what}: covariance singular -- the data do not "
                                  f"determine {', '.join(bad)} (condition number "
                                  f"{sv[0] / max(sv[-1], 1e-300):.2g})")


def result_from(title: str, kind: str, names, units, sol: dict, y: np.ndarray,
                y_model: np.ndarray, data: dict, sources, display=None) -> FitResult:
    """Assemble a :class:`FitResult` from a :func:`weighted_least_squares` solution."""
    cov = sol["cov"]
    d = np.sqrt(np.diag(cov))
    corr = cov / np.outer(d, d)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum((y - y_model) ** 2)) / ss_tot if ss_tot > 0 else float("nan")
    return FitResult(title=title, names=tuple(names), units=tuple(units), values=sol["p"],
                     std=sol["std"], ci95=sol["ci95"], covariance=cov, correlation=corr,
                     residuals=sol["residuals"], rss=sol["rss"], dof=sol["dof"],
                     r_squared=r2, data=data, message=sol["message"],
                     sources=tuple(str(s) for s in sources), kind=kind,
                     display=display or {})
