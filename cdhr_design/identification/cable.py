"""Four-element cable model from tensile tests (appendix A.1, eq. (2.23), Table A.2).

One log per experiment on a sample of known length l: the sample is loaded at a constant
low velocity up to ~950 N, then its length is held and the force relaxes (the free
response). Parameters are normalised to length (strain = elongation / l).

- Step 1, K1: linear regression of force on strain over the loading ramp
  (F = K1 eps + F0, F0 absorbing the sensor offset).
- Step 2, c2, K3, c3: starting from K1 of step 1, the response of the single-cable model
  2.23 to the measured strain history (exact discretisation for a strain rate constant
  between samples, a CasADi function of the parameters, with forward sensitivities) is
  fitted to the whole force record by least squares, F0 again a nuisance parameter.
  K1 is refined in this step too: the regression of step 1 is biased low by the creep of
  the Kelvin element during the ramp (about 0.3 % for a 2 s ramp, measured on simulated
  logs), a bias the joint fit does not have. Step 1's value is kept in the result data.
- Several experiments (on several samples) are combined as in Table A.2: the value is
  the mean over experiments, the uncertainty the 95 % half-width of that mean
  (Student t with n - 1 degrees of freedom), e% = uncertainty / value. With a single
  experiment the fit's own 95 % intervals are reported instead.
"""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np
from scipy import stats

from .errors import IdentificationError
from .fit import trajectory_least_squares
from .logs import Log
from .result import FitResult

COLUMNS = {
    "time_s": "time [s]",
    "elongation_m": "elongation of the sample [m]",
    "force_N": "cable tension [N]",
}
NAMES = ("K1", "c2", "K3", "c3")
UNITS = ("N", "N s", "N", "N s")


def step_function() -> ca.Function:
    """CasADi (x, u, dt, P) -> x_next: the exact discretisation of the four-element cable
    model, eq. (2.23), for one cable over a step of ``dt`` [s].

    ``P = [K1, c2, K3, c3]`` (N, N s, N, N s); the state ``x = (q1, q2)`` is the pair of
    internal strains (-), the input ``u`` the strain rate [1/s] held over the step."""
    x = ca.SX.sym("x", 2)
    u, dt = ca.SX.sym("u"), ca.SX.sym("dt")
    P = ca.SX.sym("P", 4)
    k1, c2, k3, c3 = P[0], P[1], P[2], P[3]
    a, b, e = k1 * (c2 + c3) / (c2 * c3), k3 / c3, k1 / c3
    A = ca.vertcat(ca.horzcat(-a, b), ca.horzcat(e, -b))
    tr, det = -(a + b), b * (a - e)
    disc = ca.sqrt(tr**2 / 4 - det)
    l1, l2 = tr / 2 + disc, tr / 2 - disc
    eye = ca.DM.eye(2)
    phi = (ca.exp(l1 * dt) * (A - l2 * eye) - ca.exp(l2 * dt) * (A - l1 * eye)) / (l1 - l2)
    adj = ca.vertcat(ca.horzcat(-b, -b), ca.horzcat(-e, -a))      # A^-1 = adj / det
    gamma = (adj / det) @ (phi - eye) @ ca.DM([1.0, 0.0])
    return ca.Function("cable_step", [x, u, dt, P], [phi @ x + gamma * u])


def _sensitivity_step() -> ca.Function:
    """(z, u, dt, P) -> z_next, z = [x (2); vec(dx/dP) (8)]: the step and its forward
    sensitivities (discrete sensitivity equations)."""
    f = step_function()
    z = ca.SX.sym("z", 10)
    u, dt, P = ca.SX.sym("u"), ca.SX.sym("dt"), ca.SX.sym("P", 4)
    x, sens = z[:2], ca.reshape(z[2:], 2, 4)
    xn = f(x, u, dt, P)
    sn = ca.jacobian(xn, x) @ sens + ca.jacobian(xn, P)
    return ca.Function("cable_sens_step", [z, u, dt, P], [ca.vertcat(xn, ca.vec(sn))])


@cache
def _recursion_step() -> ca.Function:
    """:func:`_sensitivity_step`, compiled where a C compiler is (one small library for
    every record length, :func:`~cdhr_design.compile_cache.compiled`): the recursion over
    a record then calls compiled code per sample instead of the virtual machine's
    instructions, 3x faster with the same numbers to the last bit (measured on 6e4
    samples)."""
    from ..compile_cache import compiled_if_possible

    return compiled_if_possible(_sensitivity_step())


class ResponseModel:
    """Force history of eq. (2.23) driven by a strain history, with its Jacobian.

    ``evaluate([K1, c2, K3, c3, F0])`` -> (force (N,), d force / d params (N, 5)), by one
    pass of the discrete sensitivity recursion (CasADi mapaccum of the compiled step,
    :func:`_recursion_step`), linear in the log length: a 10^6-sample record costs about
    as much as 10^6 model steps.
    """

    def __init__(self, t: np.ndarray, strain: np.ndarray):
        dt = np.diff(t)
        self.rate = np.diff(strain) / dt
        self.dt = dt
        self.acc = _recursion_step().mapaccum("cable_sens", len(dt))

    def evaluate(self, params) -> tuple[np.ndarray, np.ndarray]:
        """Force [N] and Jacobian for params (K1 [N], c2 [N s], K3 [N], c3 [N s], F0 [N])."""
        k1, f0 = params[0], params[4]
        z = np.asarray(self.acc(np.zeros(10), self.rate[None, :], self.dt[None, :],
                                np.asarray(params[:4], float)))
        z = np.hstack([np.zeros((10, 1)), z])
        q1 = z[0]
        s_q1 = z[2:].reshape(4, 2, -1)[:, 0, :]          # d q1 / d P, (4, N)
        force = k1 * q1 + f0
        jac = np.empty((q1.size, 5))
        jac[:, 0] = q1 + k1 * s_q1[0]
        jac[:, 1:4] = (k1 * s_q1[1:4]).T
        jac[:, 4] = 1.0
        return force, jac


def _ramp_end(elong: np.ndarray) -> int:
    """Index where the loading ramp ends (the elongation reaches its hold value)."""
    top = elong.max()
    noise = np.median(np.abs(np.diff(elong))) + 1e-15
    return int(np.argmax(elong >= top - 3 * noise))


def fit_experiment(log: Log, length: float) -> dict:
    """Steps 1 and 2 on one experiment; returns per-parameter estimates and curves."""
    if not length > 0:
        raise IdentificationError(f"{log.path}: sample length must be positive, got "
                                  f"{length}")
    t, elong, force = log["time_s"], log["elongation_m"] - log["elongation_m"][0], \
        log["force_N"]
    strain = elong / length
    end = _ramp_end(elong)
    if end < 10 or end > len(t) - 20:
        raise IdentificationError(f"{log.path}: column 'elongation_m' shows no loading "
                                  "ramp followed by a hold: K1 (ramp) and c2, K3, c3 "
                                  "(free response) cannot be identified")
    ramp = slice(0, end)
    a = np.column_stack([strain[ramp], np.ones(end)])
    coef, *_ = np.linalg.lstsq(a, force[ramp], rcond=None)
    k1, f0 = float(coef[0]), float(coef[1])
    resid = force[ramp] - a @ coef
    cov1 = np.linalg.inv(a.T @ a) * float(resid @ resid) / (end - 2)
    model = ResponseModel(t, strain)
    sol = trajectory_least_squares(
        model.evaluate, force, [k1, 2e4 * k1, 20 * k1, 200 * k1, f0],
        ("K1", "c2", "K3", "c3", "F0"),
        scale=(k1, 1e4 * k1, 10 * k1, 100 * k1, max(abs(f0), 10.0)),
        bounds=([1e-6, 1e-6, 1e-6, 1e-6, -np.inf], [np.inf] * 5),
        what=f"{log.path}: cable free-response fit", correlated=True)
    fitted = model.evaluate(sol["p"])[0]
    return {"values": sol["p"][:4], "std": sol["std"][:4], "ci95": sol["ci95"][:4],
            "K1_regression": (k1, float(np.sqrt(cov1[0, 0]))),
            "residuals": sol["residuals"], "rss": sol["rss"], "dof": sol["dof"],
            "stiffness": {"strain": strain[ramp], "force": force[ramp],
                          "fitted": a @ coef},
            "relaxation": {"t": t, "force": force, "fitted": fitted}}


def identify_cable(logs: list[Log], lengths: list[float]) -> FitResult:
    """Identify K1, c2, K3, c3 (normalised, Table A.2) from tensile-test logs.

    Parameters
    ----------
    logs : one log per experiment (columns of :data:`COLUMNS`)
    lengths : sample length of each experiment [m] (one value for all, or one per log)
    """
    if len(lengths) == 1:
        lengths = list(lengths) * len(logs)
    if len(lengths) != len(logs):
        raise IdentificationError(f"{len(logs)} logs but {len(lengths)} sample lengths")
    fits = [fit_experiment(log, float(ln)) for log, ln in zip(logs, lengths, strict=True)]
    vals = np.array([f["values"] for f in fits])
    n = len(fits)
    if n >= 2:
        mean = vals.mean(axis=0)
        cov = np.cov(vals.T, ddof=1) / n
        std = np.sqrt(np.diag(cov))
        t = stats.t.ppf(0.975, n - 1)
        ci = np.column_stack([mean - t * std, mean + t * std])
        status = f"{n} experiments combined (mean, t-interval with {n - 1} dof)"
        dof = n - 1
    else:
        mean, std, ci = fits[0]["values"], fits[0]["std"], fits[0]["ci95"]
        cov = np.diag(std**2)
        status = "single experiment: intervals of the fit itself"
        dof = fits[0]["dof"]
    d = np.sqrt(np.diag(cov))
    corr = cov / np.outer(d, d)
    forces = np.concatenate([f["relaxation"]["force"] for f in fits])
    fitted = np.concatenate([f["relaxation"]["fitted"] for f in fits])
    r2 = 1 - np.sum((forces - fitted) ** 2) / np.sum((forces - forces.mean()) ** 2)
    return FitResult(
        title="Zylon-type cable, four-element model eq. (2.23) (Table A.2)", names=NAMES,
        units=UNITS, values=mean, std=std, ci95=ci, covariance=cov, correlation=corr,
        residuals=np.concatenate([f["residuals"] for f in fits]),
        rss=float(sum(f["rss"] for f in fits)), dof=int(dof), r_squared=float(r2),
        data={"stiffness_runs": [f["stiffness"] for f in fits],
              "relaxation_runs": [f["relaxation"] for f in fits],
              "per_experiment": vals, "lengths": list(lengths),
              "per_experiment_ci95": np.array([f["ci95"] for f in fits])},
        message=status, kind="cable", sources=tuple(str(log.path) for log in logs))
