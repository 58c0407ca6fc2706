"""Sliding-cable bushing friction (eq. (5.13), section 5.2.2, Table 5.3).

Procedure: the two cable tensions, the joint angle and the actuator velocity are logged
over a three-set-point trapezoidal trajectory. Forces are low-pass filtered at 1 Hz
(zero-phase Butterworth), their mean is removed (the preload bias), the samples are
split by direction of sliding (cable 1 slides with the actuator velocity, cable 2
against it) and, within a direction, by the breakpoint c: y = a + b_hi F sin((q - c)/2)
for q >= c, a + b_lo F sin((q - c)/2) below. For fixed c the model is linear in
(a, b_hi, b_lo): c is found by a bounded 1-D search of the linear least-squares residual
(variable projection), then all four parameters are refined together with their
covariance by weighted least squares on the CasADi law of
:func:`cdhr_design.models.friction.bushing_force`.

Samples closer than one filter time constant (1 s) to a stop or reversal of the
actuator, where the filter smears the jump of eq. (5.13) between branches, and samples at
rest are not used. After the filter the record is decimated to 20 samples per cutoff
period (the information above the cutoff is gone); the residual correlation left is
accounted for in the covariance (integrated autocorrelation time).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from scipy import optimize, signal

from ..models.friction import bushing_force
from .errors import IdentificationError
from .fit import weighted_least_squares
from .logs import Log
from .result import FitResult

COLUMNS = {
    "time_s": "time [s]",
    "force1_N": "tension of cable 1 [N]",
    "force2_N": "tension of cable 2 [N]",
    "angle_rad": "joint angle [rad]",
    "velocity_m_s": "actuator (nut) velocity [m/s]",
}
COEFFS = ("a1", "b11", "b12", "c1", "a2", "b21", "b22", "c2")
UNITS = {"a": "N", "b": "-", "c": "rad"}


def branch_model(direction: int) -> ca.Function:
    """CasADi ([F, q], [a, b_hi, b_lo, c]) -> F_a of eq. (5.13) on one sliding direction."""
    x = ca.MX.sym("x", 2)
    p = ca.MX.sym("p", 4)
    kw = dict(a1=p[0], b11=p[1], b12=p[2], c1=p[3], a2=p[0], b21=p[1], b22=p[2], c2=p[3])
    y = bushing_force(x[0], x[1], float(direction), **kw)
    return ca.Function(f"bushing_branch_{'pos' if direction > 0 else 'neg'}", [x, p], [y])


def preprocess(log: Log, cutoff: float = 1.0) -> dict[str, np.ndarray]:
    """Filter the forces at ``cutoff`` [Hz], remove their means, mark usable samples."""
    t = log["time_s"]
    fs = 1.0 / np.median(np.diff(t))
    if fs <= 4 * cutoff:
        raise IdentificationError(f"{log.path}: sample rate {fs:.3g} Hz too low for the "
                                  f"{cutoff:g} Hz filter")
    sos = signal.butter(2, cutoff, fs=fs, output="sos")
    # after the low-pass the record is oversampled: keep ~20 samples per cutoff period
    step = max(1, int(fs / (20 * cutoff)))
    t = t[::step]
    out = {"t": t, "q": log["angle_rad"][::step], "v": log["velocity_m_s"][::step]}
    for k in (1, 2):
        f = signal.sosfiltfilt(sos, log[f"force{k}_N"])[::step]
        out[f"F{k}"] = f
        out[f"y{k}"] = f - f.mean()
    v = out["v"]
    vmax = np.abs(v).max()
    if vmax <= 0:
        raise IdentificationError(f"{log.path}: column 'velocity_m_s' is zero: no motion")
    moving = np.abs(v) > 0.05 * vmax
    # distance in time to the nearest stop / reversal
    changes = t[np.flatnonzero(np.diff(moving.astype(int) * np.sign(v)) != 0)]
    if changes.size:
        near = np.min(np.abs(t[:, None] - changes[None, :]), axis=1) < 1.0 / cutoff
    else:
        near = np.zeros_like(moving)
    out["use"] = moving & ~near
    out["direction"] = np.sign(v).astype(int)
    return out


def _profile_c(F, q, y, c_lo, c_hi):
    """Breakpoint by variable projection: minimise the linear LS residual over c."""
    def rss(c):
        s = F * np.sin((q - c) / 2)
        hi = q >= c
        a = np.column_stack([np.ones_like(q), np.where(hi, s, 0.0), np.where(hi, 0.0, s)])
        coef, *_ = np.linalg.lstsq(a, y, rcond=None)
        r = y - a @ coef
        return float(r @ r), coef

    grid = np.linspace(c_lo, c_hi, 41)
    vals = [rss(c)[0] for c in grid]
    k = int(np.argmin(vals))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    res = optimize.minimize_scalar(lambda c: rss(c)[0], bounds=(lo, hi), method="bounded",
                                   options={"xatol": 1e-8})
    return res.x, rss(res.x)[1]


def identify_bushing(logs: list[Log]) -> FitResult:
    """Fit the 16 coefficients of Table 5.3 (a, b, c of both branches, both cables).

    Raises
    ------
    IdentificationError
        If a sliding direction has no usable samples (e.g. motion in one direction only),
        or the joint angle does not cover both sides of the breakpoint, naming the log
        and the coefficients that cannot be identified.
    """
    pre = [preprocess(log) for log in logs]
    names, units, values, stds, ci, covs, resid = [], [], [], [], [], [], []
    data: dict = {}
    dof = 0
    rss_total = 0.0
    for cable in (1, 2):
        cat = {k: np.concatenate([p[k] for p in pre]) for k in ("q", "use", "direction")}
        F = np.concatenate([p[f"F{cable}"] for p in pre])
        y = np.concatenate([p[f"y{cable}"] for p in pre])
        slide = cat["direction"] * (1 if cable == 1 else -1)
        fitted = np.full_like(y, np.nan)
        lo_band, hi_band = np.full_like(y, np.nan), np.full_like(y, np.nan)
        for direction, coefs in ((1, COEFFS[:4]), (-1, COEFFS[4:])):
            m = cat["use"] & (slide == direction)
            label = [f"cable{cable}.{c}" for c in coefs]
            if m.sum() < 20:
                raise IdentificationError(
                    f"{', '.join(str(log.path) for log in logs)}: no usable motion with "
                    f"cable {cable} sliding {'forward' if direction > 0 else 'backward'} "
                    f"(v_s {'>' if direction > 0 else '<'} 0): {', '.join(label)} cannot "
                    "be identified")
            q, f_m, y_m = cat["q"][m], F[m], y[m]
            span = np.ptp(q)
            c0, lin = _profile_c(f_m, q, y_m, q.min() + 0.1 * span, q.max() - 0.1 * span)
            model = branch_model(direction)
            sol = weighted_least_squares(model, np.column_stack([f_m, q]), y_m,
                                         [lin[0], lin[1], lin[2], c0], label,
                                         scale=(max(abs(lin[0]), 1.0), 1.0, 1.0, 0.1),
                                         what=f"bushing fit, cable {cable}",
                                         correlated=True)
            pred = np.asarray(model.map(m.sum())(np.vstack([f_m, q]), sol["p"])).ravel()
            fitted[m] = pred
            half = _band(model, f_m, q, sol)
            lo_band[m], hi_band[m] = pred - half, pred + half
            names += label
            units += [UNITS[c[0]] for c in coefs]
            values.append(sol["p"])
            stds.append(sol["std"])
            ci.append(sol["ci95"])
            covs.append(sol["cov"])
            resid.append(sol["residuals"])
            dof += sol["dof"]
            rss_total += sol["rss"]
        use = cat["use"]
        data[f"cable{cable}"] = {"q": cat["q"][use], "force": y[use], "fitted": fitted[use],
                                 "direction": slide[use],
                                 "band": (lo_band[use], hi_band[use])}
    cov = _block_diag(covs)
    d = np.sqrt(np.diag(cov))
    y_all = np.concatenate([data[f"cable{k}"]["force"] for k in (1, 2)])
    f_all = np.concatenate([data[f"cable{k}"]["fitted"] for k in (1, 2)])
    r2 = 1 - np.sum((y_all - f_all) ** 2) / np.sum((y_all - y_all.mean()) ** 2)
    data["tension"] = reference_tensions(logs, pre)
    rest = data["tension"]["rest_N"]
    refer = ("a1, a2 referred to the rest tension on export" if rest is not None else
             "no rest of >= 1 s in the logs: a1, a2 stay referred to the mean tension")
    return FitResult(
        title="Sliding-cable bushing friction, eq. (5.13) (Table 5.3)", names=tuple(names),
        units=tuple(units), values=np.concatenate(values), std=np.concatenate(stds),
        ci95=np.vstack(ci), covariance=cov, correlation=cov / np.outer(d, d),
        residuals=np.concatenate(resid), rss=rss_total, dof=dof, r_squared=float(r2),
        data=data, message=f"4 branch fits converged; {refer}", kind="bushing",
        sources=tuple(str(log.path) for log in logs))


def reference_tensions(logs: list[Log], pre: list[dict] | None = None,
                       rest_time: float = 1.0) -> dict:
    """The tensions the fit's offsets a1, a2 are referred to: ``mean_N`` (2,), the mean of
    the filtered forces the procedure of 5.2.2 subtracts, and ``rest_N`` (2,), the mean
    logged force while the actuator stands still at least ``rest_time`` [s] from any motion
    (|v| <= 1e-3 max |v|), each averaged over the logs; ``rest_N`` is None when no log
    rests that long. Table 5.3's a's are referred to the rest tension: a_rest = a_mean +
    mean - rest."""
    pre = pre if pre is not None else [preprocess(log) for log in logs]
    means, rests = [], []
    for log, p in zip(logs, pre, strict=True):
        means.append([p[f"F{k}"].mean() for k in (1, 2)])
        t, v = log["time_s"], log["velocity_m_s"]
        still = np.abs(v) <= 1e-3 * np.abs(v).max()
        moving_t = t[~still]
        if moving_t.size == 0 or not still.any():
            continue
        ts = t[still]
        i = np.clip(np.searchsorted(moving_t, ts), 1, moving_t.size)   # t is increasing
        gap = np.minimum(np.abs(ts - moving_t[i - 1]),
                         np.abs(moving_t[np.minimum(i, moving_t.size - 1)] - ts))
        rest = np.flatnonzero(still)[gap >= rest_time]
        if rest.size:
            rests.append([log[f"force{k}_N"][rest].mean() for k in (1, 2)])
    return {"mean_N": np.mean(means, axis=0),
            "rest_N": np.mean(rests, axis=0) if rests else None}


def _band(model, f_m, q, sol):
    from scipy import stats

    x = ca.MX.sym("x", 2)
    p = ca.MX.sym("p", 4)
    jf = ca.Function("band_jac", [x, p], [ca.jacobian(model(x, p), p)])
    jac = np.asarray(jf.map(len(q))(np.vstack([f_m, q]), sol["p"])).reshape(4, -1,
                                                                            order="F").T
    var = np.einsum("ij,jk,ik->i", jac, sol["cov"], jac)
    return stats.t.ppf(0.975, sol["dof"]) * np.sqrt(np.maximum(var, 0))


def _block_diag(blocks):
    n = sum(b.shape[0] for b in blocks)
    out = np.zeros((n, n))
    k = 0
    for b in blocks:
        m = b.shape[0]
        out[k:k + m, k:k + m] = b
        k += m
    return out
