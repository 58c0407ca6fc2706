"""Harmonic-drive friction tau = alpha atan(beta omega) from a no-load velocity sweep
(eq. (5.1), section 5.2.1, Table 5.2).

Procedure: the motor runs in velocity mode with no load through a sequence of velocity
set points. The steady part of each step is detected from the data (plateaus of the
smoothed speed); per plateau the mean torque, its standard deviation and the mean speed
are computed; alpha and beta are fitted by weighted nonlinear least squares on the
plateau means (weights 1 / standard error of each mean). The motor's own viscous
damping c_m (Table A.5) is known and subtracted: the measured torque at steady speed is
c_m omega + alpha atan(beta omega).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..models.friction import harmonic_drive_torque
from .errors import IdentificationError
from .fit import result_from, weighted_least_squares
from .logs import Log
from .result import FitResult

__all__ = ["COLUMNS", "band", "friction_model", "identify_harmonic", "plateaus"]

#: points of the model curve and confidence band kept with the fit (``data["curve"]``)
CURVE_POINTS = 400

#: columns of the harmonic-drive log (name -> description with unit)
COLUMNS = {
    "time_s": "time [s]",
    "speed_rad_s": "motor speed [rad/s]",
    "torque_Nm": "motor torque k_m i [N m]",
}


def friction_model(damping: float) -> ca.Function:
    """CasADi (omega, [alpha, beta]) -> steady motor torque c_m omega - tau_f(omega) [N m],
    with tau_f the friction law of :mod:`cdhr_design.models.friction` (eq. (5.1))."""
    w = ca.MX.sym("omega")
    p = ca.MX.sym("p", 2)
    torque = damping * w - harmonic_drive_torque(w, alpha=p[0], beta=p[1])
    return ca.Function("harmonic_steady_torque", [w, p], [torque])


def plateaus(t: np.ndarray, speed: np.ndarray, *, min_duration: float = 0.3,
             settle: float = 0.3) -> list[np.ndarray]:
    """Index arrays of the steady parts of a stepped velocity log.

    The speed is averaged over blocks of k samples; a new step starts where two
    consecutive block means differ by more than six standard deviations of that
    difference (noise estimated from the sample-to-sample differences) plus 0.5 % of
    the speed range. The first ``settle`` fraction of each step (the transient) is
    dropped, then outliers beyond 5 MAD; steps shorter than ``min_duration`` [s] are
    ignored.
    """
    n = len(t)
    k = max(3, min(25, n // 50))
    blocks = speed[: n // k * k].reshape(-1, k).mean(axis=1)
    sigma = np.median(np.abs(np.diff(speed))) / 0.954 + 1e-12   # |N(0, 2 s^2)| median
    jump = 6 * sigma * np.sqrt(2 / k) + 0.005 * np.ptp(speed)
    edges = (np.flatnonzero(np.abs(np.diff(blocks)) > jump) + 1) * k
    bounds = [0, *[int(e) for e in edges], n]
    out = []
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        if b - a < 3:
            continue
        start = a + int(settle * (b - a)) + k
        stop = b - k
        if stop - start < 3 or t[stop - 1] - t[start] < min_duration * (1 - settle):
            continue
        seg = np.arange(start, stop)
        med = np.median(speed[seg])
        mad = np.median(np.abs(speed[seg] - med)) * 1.4826 + 1e-12
        seg = seg[np.abs(speed[seg] - med) < 5 * mad]
        if len(seg) >= 3:
            out.append(seg)
    return out


def identify_harmonic(logs: list[Log], *, damping: float,
                      start=(0.05, 0.01)) -> FitResult:
    """Fit alpha [N m] and beta [s/rad] of eq. (5.1) to one or more velocity-sweep logs.

    Parameters
    ----------
    logs : logs with the columns of :data:`COLUMNS`
    damping : known motor viscous damping c_m [N m s/rad], subtracted from the torque
    start : initial (alpha, beta)

    Returns
    -------
    FitResult
        ``data`` holds the plateau means (``speed`` [rad/s], ``torque``, ``torque_std``,
        ``sem`` [N m], ``samples``), the fitted torque at them (``fitted`` [N m]), the
        known ``damping`` and the model curve over the measured speeds with its 95 %
        confidence half-width (``curve``: ``speed`` [rad/s], ``torque``,
        ``half_width`` [N m]; :func:`band`).

    Raises
    ------
    IdentificationError
        If fewer than three distinct velocity set points are found (the two parameters
        are then not determined), naming the file.
    FitSolverError
        If the least-squares solver fails.
    """
    w_mean, tau_mean, tau_std, n_pts = [], [], [], []
    for log in logs:
        segs = plateaus(log["time_s"], log["speed_rad_s"])
        levels = {round(float(np.mean(log["speed_rad_s"][s])), 1) for s in segs}
        if len(levels) < 3:
            raise IdentificationError(
                f"{log.path}: {len(levels)} velocity set point(s) found in column "
                "'speed_rad_s'; alpha and beta need at least 3 distinct set points")
        for s in segs:
            tau = log["torque_Nm"][s]
            w_mean.append(float(np.mean(log["speed_rad_s"][s])))
            tau_mean.append(float(np.mean(tau)))
            tau_std.append(float(np.std(tau, ddof=1)))
            n_pts.append(len(s))
    w_mean, tau_mean = np.array(w_mean), np.array(tau_mean)
    tau_std, n_pts = np.array(tau_std), np.array(n_pts)
    sem = np.maximum(tau_std / np.sqrt(n_pts), 1e-12)
    model = friction_model(damping)
    sol = weighted_least_squares(model, w_mean, tau_mean, start, ("alpha", "beta"),
                                 sigma=sem, scale=(0.1, 0.01), what="harmonic-drive fit")
    fitted = np.asarray(model.map(len(w_mean))(w_mean[None, :], sol["p"])).ravel()
    w_curve = np.linspace(w_mean.min(), w_mean.max(), CURVE_POINTS)
    y_curve, half = _band(damping, sol["p"], sol["cov"], sol["dof"], w_curve)
    data = {"speed": w_mean, "torque": tau_mean, "torque_std": tau_std, "sem": sem,
            "samples": n_pts, "fitted": fitted, "damping": damping,
            "curve": {"speed": w_curve, "torque": y_curve, "half_width": half}}
    return result_from("Harmonic-drive friction, eq. (5.1) (Table 5.2)", "harmonic",
                       ("alpha", "beta"), ("N m", "s/rad"), sol, tau_mean, fitted, data,
                       [log.path for log in logs],
                       display={"alpha": (1e3, "mNm"), "beta": (1.0, "s/rad")})


def band(result: FitResult, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Steady motor torque of the fitted model, eq. (5.1) plus the motor's damping, and
    its 95 % confidence half-width at speeds ``omega`` [rad/s] (delta method: the
    parameter covariance propagated through the model's Jacobian, Student t with the
    fit's degrees of freedom).

    Returns
    -------
    (torque, half_width) : tuple of numpy.ndarray
        Both in N m, one value per speed.
    """
    return _band(result.data["damping"], result.values, result.covariance, result.dof,
                 omega)


def _band(damping: float, p_hat: np.ndarray, cov: np.ndarray, dof: int,
          omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    from scipy import stats

    model = friction_model(damping)
    w = ca.MX.sym("w")
    p = ca.MX.sym("p", 2)
    f = ca.Function("f", [w, p], [model(w, p), ca.jacobian(model(w, p), p)])
    fm = f.map(len(omega))
    y, jac = fm(np.asarray(omega, float)[None, :], np.asarray(p_hat, float))
    y = np.asarray(y).ravel()
    jac = np.asarray(jac).reshape(2, -1, order="F").T
    var = np.einsum("ij,jk,ik->i", jac, cov, jac)
    return y, stats.t.ppf(0.975, dof) * np.sqrt(np.maximum(var, 0.0))
