"""Structural damping and plasticity of a cable sample from tensile-rig logs: the
Kelvin-Voigt time tau_d and the Bouc-Wen hysteresis element of
:mod:`~cdhr_design.models.flory`, and Flory's plastic spring K_p (Fig. 2.7a).

Same logs as the relaxation tests of A.1 (:mod:`.cable`): time, elongation of the sample,
tension.  The four-element creep parameters c_2, K_3, c_3 are taken from the material
(Table A.2: they act over seconds to hours, the cyclic tests last seconds); K_1 is fitted
with the damping, since a hysteresis element adds stiffness at small amplitude.

**Damping** (:func:`identify_cable_damping`), from cyclic tests (sinusoidal strain around
a preload, several amplitudes and frequencies) or ring-down tests (a mass on the sample
released from a displacement).  The model's force is driven by the measured strain
history (zero-phase low-pass filtered, ``cutoff``, before it is differentiated): per
sample interval the four-element state advances exactly (strain rate constant over it,
as :mod:`.cable`) and so does the Bouc-Wen strain z (with gamma = 0,
dz/de = sign(de) - beta z has the exponential solution); the force is
F0 + K_1 q_1 + k_h z + tau_d K_1 de/dt.  What separates the two kinds of damping is how the
energy lost per cycle scales: viscous loss grows with frequency and as the amplitude
squared; rate-independent hysteresis does not depend on frequency and grows from a^3 at
small amplitude to a at large.  So the tests need at least two frequencies and two
amplitudes (:func:`loss_factor`; the study ``studies/ch2_cable_damping.py`` shows which
tests pin the parameters best).  Each log has its own force offset F0 (sensor offset and
preload).  The covariance is the least-squares one, inflated for correlated residuals
(:func:`~.fit.correlation_inflation`).

**Plasticity** (:func:`identify_flory`), from loading-unloading-reloading cycles to rising
maxima on a virgin sample: with the ideal ratchet, the strain is the four-element
response to the measured force plus (running maximum of the force above the previous
maximum) / K_p.  Written for the measured force (the regressand: its noise does not bias
the estimates, as it would as a regressor) with the parallel dashpot's share,
F = F0 + K_1 (e - e_creep) - (K_1 / K_p) R + K_1 tau_d de/dt, R the running maximum of
the (filtered) force above the previous maximum: linear in (F0, K_1, K_1 / K_p,
K_1 tau_d).
"""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np
from scipy import signal, stats

from ..params import CableMaterial
from .cable import COLUMNS, step_function
from .errors import IdentificationError
from .fit import correlation_inflation, trajectory_least_squares
from .logs import Log
from .result import FitResult

__all__ = ["COLUMNS", "MODELS", "identify_cable_damping", "identify_flory", "loss_factor"]

#: the damping models a fit can use
MODELS = ("kelvin_voigt+bouc_wen", "kelvin_voigt", "bouc_wen")


def _damping_step() -> ca.Function:
    """(x, r, dt, P, fixed) -> x_next, x = (q1, q2, z), P = (K1, beta), fixed = (c2, K3,
    c3): the exact step of the four-element state and the gamma = 0 Bouc-Wen strain over
    an interval of constant strain rate r."""
    x, r, dt = ca.SX.sym("x", 3), ca.SX.sym("r"), ca.SX.sym("dt")
    P, fixed = ca.SX.sym("P", 2), ca.SX.sym("fixed", 3)
    four = step_function()(x[:2], r, dt, ca.vertcat(P[0], fixed))
    s = ca.sign(r)
    z = s / P[1] + (x[2] - s / P[1]) * ca.exp(-P[1] * ca.fabs(r) * dt)
    return ca.Function("damping_step", [x, r, dt, P, fixed], [ca.vertcat(four, z)])


def _lowpass(t: np.ndarray, y: np.ndarray, cutoff: float) -> np.ndarray:
    """``y`` zero-phase low-pass filtered at ``cutoff`` [Hz] (4th-order Butterworth);
    unchanged when the cut-off is at or above the Nyquist frequency or the record short."""
    fs = 1.0 / float(np.median(np.diff(t)))
    if cutoff >= 0.5 * fs or y.size <= 30:
        return y
    b, a = signal.butter(4, cutoff / (0.5 * fs))
    return signal.filtfilt(b, a, y - y[0]) + y[0]


def _strain(log: Log, length: float, cutoff: float) -> tuple[np.ndarray, np.ndarray]:
    """(t [s], strain [-]) of a log, the strain zero-phase low-pass filtered at
    ``cutoff`` [Hz] (4th-order Butterworth)."""
    t = log["time_s"]
    strain = (log["elongation_m"] - log["elongation_m"][0]) / length
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise IdentificationError(f"{log.path}: column 'time_s' must increase")
    return t, _lowpass(t, strain, cutoff)


def _sensitivity_step() -> ca.Function:
    """(w, r, dt, P, fixed) -> w_next, w = [x (3); vec(dx/dP) (6)]: the step of
    :func:`_damping_step` and its forward sensitivities to P = (K1, beta) (discrete
    sensitivity equations)."""
    f = _damping_step()
    w = ca.SX.sym("w", 9)
    r, dt = ca.SX.sym("r"), ca.SX.sym("dt")
    P, fixed = ca.SX.sym("P", 2), ca.SX.sym("fixed", 3)
    x, sens = w[:3], ca.reshape(w[3:], 3, 2)
    xn = f(x, r, dt, P, fixed)
    sn = ca.jacobian(xn, x) @ sens + ca.jacobian(xn, P)
    return ca.Function("damping_sens_step", [w, r, dt, P, fixed], [ca.vertcat(xn, ca.vec(sn))])


@cache
def _recursion_step() -> ca.Function:
    """:func:`_sensitivity_step`, compiled where a C compiler is (one small library for
    every record, :func:`~cdhr_design.compile_cache.compiled`; as
    :func:`cdhr_design.identification.cable._recursion_step`)."""
    from ..compile_cache import compiled_if_possible

    return compiled_if_possible(_sensitivity_step())


class _Response:
    """Force of one log and its derivatives in the parameters (K1, tau_d, k_h, beta, F0),
    by one pass of the sensitivity recursion over the record."""

    def __init__(self, t, strain, fixed):
        dt = np.diff(t)
        r = np.diff(strain) / dt
        self.acc = _recursion_step().mapaccum("roll", dt.size)
        self.r, self.dt = r[None, :], dt[None, :]
        self.fixed = np.asarray(fixed, float)
        self.rate = np.concatenate([[r[0]], 0.5 * (r[1:] + r[:-1]), [r[-1]]])

    def evaluate(self, K1, tau, kh, beta, f0) -> tuple[np.ndarray, np.ndarray]:
        """Force [N], (N,), and its derivatives by (K1 [N], tau_d [s], k_h [N], beta [-],
        F0 [N]), (N, 5): F = F0 + K1 q1 + k_h z + tau_d K1 d(strain)/dt."""
        w = np.asarray(self.acc(np.zeros(9), self.r, self.dt, np.array([K1, beta], float),
                                self.fixed))
        w = np.hstack([np.zeros((9, 1)), w])
        q1, z = w[0], w[2]
        d_k1, d_beta = w[3:6], w[6:9]                   # dx/dK1, dx/dbeta
        force = f0 + K1 * q1 + kh * z + tau * K1 * self.rate
        jac = np.column_stack([q1 + K1 * d_k1[0] + kh * d_k1[2] + tau * self.rate,
                               K1 * self.rate, z, K1 * d_beta[0] + kh * d_beta[2],
                               np.ones_like(q1)])
        return force, jac


def _rig_logs(logs, lengths):
    if len(lengths) == 1:
        lengths = list(lengths) * len(logs)
    if len(lengths) != len(logs):
        raise IdentificationError(f"{len(logs)} logs but {len(lengths)} sample lengths")
    for ln in lengths:
        if not (np.isfinite(ln) and ln > 0):
            raise IdentificationError(f"sample length must be a positive number of metres, "
                                      f"got {ln!r}")
    return [float(v) for v in lengths]


def identify_cable_damping(logs: list[Log], lengths, material: CableMaterial, *,
                           model: str = "kelvin_voigt+bouc_wen",
                           cutoff: float = 50.0) -> FitResult:
    """Identify the cable's structural damping from cyclic or ring-down logs.

    Parameters
    ----------
    logs : tensile-rig logs (columns of :data:`COLUMNS`), each starting at rest at its
        preload on a pre-stretched sample (no plastic strain during the test)
    lengths : sample length of each log [m] (one value for all, or one per log)
    material : the cable material (c_2, K_3, c_3 are taken from it; K_1 starts there)
    model : one of :data:`MODELS` -- which damping elements are fitted
    cutoff : low-pass cut-off of the strain before differentiation [Hz]

    Returns
    -------
    FitResult
        kind ``"cable_damping"``; parameters K1 [N] and, by ``model``, tau_d [s],
        k_h [N], beta [-], then the offsets F0_k [N] of the logs.

    Raises
    ------
    IdentificationError
        Bad model name or lengths, a log without motion, or parameters the data do not
        determine (named).
    """
    if model not in MODELS:
        raise IdentificationError(f"cable damping model: expected one of {MODELS}, got "
                                  f"{model!r}")
    lengths = _rig_logs(logs, lengths)
    fixed = [material.c2, material.K3, material.c3]
    responses, forces, times, strains = [], [], [], []
    for log, ln in zip(logs, lengths, strict=True):
        t, strain = _strain(log, ln, cutoff)
        if np.ptp(strain) <= 0:
            raise IdentificationError(f"{log.path}: column 'elongation_m' does not move: "
                                      "no damping can be identified from it")
        responses.append(_Response(t, strain, fixed))
        forces.append(log["force_N"])
        times.append(t)
        strains.append(strain)
    viscous, hyst = "kelvin_voigt" in model, "bouc_wen" in model
    names = ["K1"] + (["tau_d"] if viscous else []) + (["k_h", "beta"] if hyst else [])
    units = ["N"] + (["s"] if viscous else []) + (["N", "-"] if hyst else [])
    k = len(logs)
    names += [f"F0_{i + 1}" for i in range(k)]
    units += ["N"] * k
    npar = len(names)
    # where each of (K1, tau_d, k_h, beta) sits in the fit's parameter vector (None: not
    # fitted, held at 0 or, beta, at the inverse of the largest strain); the offsets F0_i
    # follow from ``first``
    beta_held = 1.0 / max(float(np.max(np.abs(np.concatenate(strains)))), 1e-9)
    where = [0, 1 if viscous else None, None, None]
    if hyst:
        where[2], where[3] = 1 + viscous, 2 + viscous
    first = 1 + viscous + 2 * hyst
    sizes = [t.size for t in times]

    def fun(pv):
        """Forces of every log [N] and their Jacobian in the fit's parameters."""
        held = (None, 0.0, 0.0, beta_held)
        k1, tau, kh, beta = (pv[w] if w is not None else held[i] for i, w in enumerate(where))
        out = np.empty(sum(sizes))
        jac = np.zeros((out.size, npar))
        start = 0
        for i, resp in enumerate(responses):
            rows = slice(start, start + sizes[i])
            out[rows], g = resp.evaluate(k1, tau, kh, beta, pv[first + i])
            for col, w in enumerate(where):
                if w is not None:
                    jac[rows, w] = g[:, col]
            jac[rows, first + i] = g[:, 4]
            start += sizes[i]
        return out, jac
    f0s = [float(np.mean(f)) for f in forces]
    amp = max(float(np.max([np.ptp(s) for s in strains])), 1e-9)
    p0 = [material.K1] + ([1e-3] if viscous else []) + \
        ([0.02 * material.K1, 2.0 / amp] if hyst else []) + f0s
    scale = [material.K1] + ([1e-3] if viscous else []) + \
        ([0.02 * material.K1, 2.0 / amp] if hyst else []) + [max(abs(f), 10.0) for f in f0s]
    lower = [1e-6 * material.K1] + ([0.0] if viscous else []) + \
        ([1e-9 * material.K1, 1e-3 / amp] if hyst else []) + [-np.inf] * k
    y = np.concatenate(forces)
    what = "cable damping fit (" + ", ".join(str(log.path) for log in logs) + ")"
    sol = trajectory_least_squares(fun, y, p0, names, scale=scale,
                                   bounds=(lower, [np.inf] * npar), what=what,
                                   correlated=True)
    fitted = fun(sol["p"])[0]
    cov = sol["cov"]
    d = np.sqrt(np.diag(cov))
    ss = float(np.sum((y - y.mean()) ** 2))
    values = dict(zip(names, sol["p"], strict=True))
    runs, start = [], 0
    for log, t, s, f in zip(logs, times, strains, forces, strict=True):
        runs.append({"t": t, "strain": s, "force": f,
                     "fitted": fitted[start:start + t.size], "source": str(log.path)})
        start += t.size
    return FitResult(
        title=f"cable structural damping ({model.replace('+', ' + ')}), "
              f"{material.name}", names=tuple(names), units=tuple(units),
        values=sol["p"], std=sol["std"], ci95=sol["ci95"], covariance=cov,
        correlation=cov / np.outer(d, d), residuals=sol["residuals"], rss=sol["rss"],
        dof=sol["dof"], r_squared=1.0 - float(np.sum((y - fitted) ** 2)) / ss,
        data={"runs": runs, "lengths": lengths, "model": model, "cutoff_Hz": cutoff,
              "fixed": {"c2": material.c2, "K3": material.K3, "c3": material.c3},
              "loss": [loss_factor(values, float(np.ptp(r["strain"])) / 2,
                                   _frequency(r["t"], r["strain"]))
                       for r in runs],
              "inflation": sol["inflation"]},
        message=sol["message"], sources=tuple(str(log.path) for log in logs),
        kind="cable_damping")


def _frequency(t: np.ndarray, strain: np.ndarray) -> float:
    """Dominant frequency of a strain record [Hz] (peak of its spectrum)."""
    s = strain - strain.mean()
    pad = 16 * s.size                          # zero padding: the peak to 1/16 of a bin
    spec = np.abs(np.fft.rfft(s * np.hanning(s.size), pad))
    freq = np.fft.rfftfreq(pad, float(np.median(np.diff(t))))
    return float(freq[1:][np.argmax(spec[1:])])


def loss_factor(params: dict, amplitude: float, frequency: float) -> dict:
    """Loss factors [-] of the damping elements at a harmonic strain of ``amplitude`` [-]
    and ``frequency`` [Hz]: eta = (energy lost per cycle) / (2 pi x peak elastic energy
    K_1 a^2 / 2), viscous eta_v = omega tau_d, hysteretic from the closed-form Bouc-Wen
    loop (gamma = 0, n = 1) W = 2 k_h (2a/beta - (z_a + 1/beta)(1 - exp(-2 beta a))/beta),
    z_a = tanh(beta a)/beta; and the equivalent damping ratio zeta = eta / 2 of a mode
    in which the cable's spring K_1 stores the energy."""
    K1 = float(params["K1"])
    omega = 2 * np.pi * frequency
    a = float(amplitude)
    eta_v = omega * float(params.get("tau_d", 0.0))
    eta_h = 0.0
    if "k_h" in params:
        kh, beta = float(params["k_h"]), float(params["beta"])
        z_a = np.tanh(beta * a) / beta
        loop = 2 * kh * (2 * a / beta - (z_a + 1 / beta) * (1 - np.exp(-2 * beta * a)) / beta)
        eta_h = loop / (np.pi * K1 * a * a) if a > 0 else 0.0
    return {"amplitude": a, "frequency_Hz": frequency, "eta_viscous": eta_v,
            "eta_hysteretic": float(eta_h), "zeta": 0.5 * (eta_v + eta_h)}


def _creep_part(t: np.ndarray, force: np.ndarray, c2: float, K3: float, c3: float):
    """Strain of the creep damper and the Kelvin element under the force history
    (deviation from the first sample) [-]: int F/c2 dt and the Kelvin strain q2 with
    c3 dq2/dt = F - K3 q2 (exact for F linear between samples)."""
    f = force - force[0]
    dt = np.diff(t)
    creep = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * dt)]) / c2
    q2 = np.zeros_like(f)
    lam = K3 / c3
    for i, h in enumerate(dt):
        e = np.exp(-lam * h)
        slope = (f[i + 1] - f[i]) / h
        # exact solution of dq/dt = (f_i + slope s - K3 q) / c3 over the interval
        q_inf = (f[i] - slope / lam) / K3
        q2[i + 1] = (q2[i] - q_inf) * e + q_inf + slope * h / K3
    return creep + q2


def identify_flory(logs: list[Log], lengths, material: CableMaterial, *,
                   cutoff: float = 20.0, previous_maximum: float | None = None) -> FitResult:
    """Identify Flory's plastic spring K_p (and K_1) from loading-unloading-reloading
    cycles to rising maxima on a virgin sample (module docstring).

    Parameters
    ----------
    logs : tensile-rig logs (columns of :data:`COLUMNS`), each on a virgin sample
    lengths : sample length(s) [m]
    material : the cable material (c_2, K_3, c_3 taken from it)
    cutoff : low-pass cut-off of the force before its running maximum is taken [Hz]
    previous_maximum : the largest tension the samples carried before the test [N]
        (default: the mean force over the first 0.1 s of each log, which must start at
        rest)

    Returns
    -------
    FitResult
        kind ``"cable_flory"``: K1 [N], Kp [N] (from their reciprocals' joint linear fit,
        intervals by the delta method), tau_d [s], then the force offsets F0_k [N].
    """
    lengths = _rig_logs(logs, lengths)
    k = len(logs)
    data = []
    for log, ln in zip(logs, lengths, strict=True):
        t = log["time_s"]
        strain = (log["elongation_m"] - log["elongation_m"][0]) / ln
        force = log["force_N"]
        smooth = _lowpass(t, force, cutoff)
        rest = t <= t[0] + 0.1
        f_prev = float(np.mean(force[rest])) if previous_maximum is None \
            else float(previous_maximum)
        if np.max(smooth) <= f_prev:
            raise IdentificationError(f"{log.path}: the force never exceeds the previous "
                                      f"maximum {f_prev:.4g} N: no plastic strain to "
                                      "identify K_p from")
        _, filtered = _strain(log, ln, max(cutoff, 1e-3))
        data.append({"t": t, "strain": strain, "force": force, "f_prev": f_prev,
                     "rate": np.gradient(filtered, t), "chain": smooth,
                     "source": str(log.path)})

    def design(i, run):
        """Regressors of log i from the series chain's force ``run["chain"]``."""
        ratchet = np.maximum(0.0, np.maximum.accumulate(run["chain"]) - run["f_prev"])
        creep = _creep_part(run["t"], run["chain"], material.c2, material.K3, material.c3)
        x = np.zeros((run["t"].size, 3 + k))
        x[:, 0] = run["strain"] - creep          # K1 x the strain the spring K1 carries
        x[:, 1] = -ratchet                       # K1 / Kp x the plastic strain's tension
        x[:, 2] = run["rate"]                    # K1 tau_d x the parallel dashpot's rate
        x[:, 3 + i] = 1.0
        run.update(ratchet=ratchet, creep=creep)
        return x

    y = np.concatenate([run["force"] for run in data])
    # the running maximum taken of the filtered measured force would carry its noise into
    # a regressor (a bias of ~1 % in K_p, measured); so it is taken of the fitted chain
    # force, and the fit repeated until that settles
    for _ in range(4):
        x = np.vstack([design(i, run) for i, run in enumerate(data)])
        coef, *_ = np.linalg.lstsq(x, y, rcond=None)
        start = 0
        for run in data:
            n = run["t"].size
            run["chain"] = (x[start:start + n] @ coef) - coef[2] * run["rate"]
            start += n
    runs = data
    r = y - x @ coef
    dof = y.size - x.shape[1]
    infl = correlation_inflation(r)
    cov_c = np.linalg.inv(x.T @ x) * float(r @ r) / dof * infl
    a, b, c = coef[:3]
    if not (a > 0 and b > 0):
        raise IdentificationError(f"Flory fit: K_1 = {a:.3g} N and K_1 / K_p = {b:.3g} are "
                                  "not both positive: the logs do not show elastic and "
                                  "plastic strain")
    # (K1, K1/Kp, K1 tau_d, F0...) -> (K1, Kp, tau_d, F0...): delta method
    jac = np.eye(x.shape[1])
    jac[1, :3] = [1 / b, -a / b**2, 0.0]
    jac[2, :3] = [-c / a**2, 0.0, 1 / a]
    values = coef.copy()
    values[1], values[2] = a / b, c / a
    cov = jac @ cov_c @ jac.T
    std = np.sqrt(np.diag(cov))
    tq = stats.t.ppf(0.975, dof)
    fitted = x @ coef
    start = 0
    for run in runs:
        n = run["t"].size
        run["fitted"] = fitted[start:start + n]
        start += n
    names = ("K1", "Kp", "tau_d", *[f"F0_{i + 1}" for i in range(k)])
    units = ("N", "N", "s", *["N"] * k)
    d = np.sqrt(np.diag(cov))
    ss = float(np.sum((y - y.mean()) ** 2))
    return FitResult(
        title=f"Flory's elasto-plastic part (Fig. 2.7a), {material.name}", names=names,
        units=units, values=values, std=std,
        ci95=np.column_stack([values - tq * std, values + tq * std]), covariance=cov,
        correlation=cov / np.outer(d, d), residuals=r, rss=float(r @ r), dof=int(dof),
        r_squared=1.0 - float(r @ r) / ss,
        data={"runs": runs, "lengths": lengths, "inflation": infl},
        message="linear least squares", sources=tuple(str(log.path) for log in logs),
        kind="cable_flory")
