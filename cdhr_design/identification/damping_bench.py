"""Simulated tensile-rig tests of a cable sample with known truth, for the damping and
plasticity identification (:mod:`.cable_damping`):

* :func:`cyclic_bench` -- sinusoidal strain around a preload on a pre-stretched sample,
  at several amplitudes and frequencies;
* :func:`ringdown_bench` -- a mass hanging on the sample, released from a displacement;
* :func:`lur_bench` -- loading-unloading-reloading to rising maxima on a virgin sample
  (Flory's plastic strain).

The truth model is the continuous per-cable model of :mod:`~cdhr_design.models.flory`
(four-element cable, Kelvin-Voigt dashpot, Bouc-Wen element, Flory's ratchet), integrated
with Radau at tight tolerances from the exact strain input (not the identification's
sampled-data model), then sampled and corrupted with sensor noise.  The default truth
(:data:`TRUTH`) is a choice for testing: the cable's real damping has not been measured.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..models.flory import hysteretic_pair
from ..models.ports import assemble
from ..models.sources import flow_source
from ..params import CableMaterial, ParameterError, load
from .bench import BenchLog

#: truth of the simulated benches (a test choice, not a measurement): tau_d [s],
#: Bouc-Wen k_h [N] (relative to K_1) and beta [-], Flory K_p [N] (relative to K_1)
#: and its ratchet time c_p / K_p [s]
TRUTH = {"tau_d": 1e-3, "k_h_rel": 0.02, "beta": 5e3, "Kp_rel": 10.0, "ratchet_time": 1e-3}


def _material(material) -> CableMaterial:
    mat = load(material) if isinstance(material, str) else material
    if not isinstance(mat, CableMaterial):
        raise ParameterError(f"{material!r} is not a cable material set")
    return mat


def _sample(mat: CableMaterial, length: float, preload: float, truth: dict, *,
            plastic: bool, hysteresis: bool = True):
    kh = truth["k_h_rel"] * mat.K1
    kp = truth["Kp_rel"] * mat.K1
    pair = hysteretic_pair(
        1, length=length, preload=preload, K1=mat.K1, c2=mat.c2, K3=mat.K3, c3=mat.c3,
        plastic=(kp, truth["ratchet_time"] * kp, preload) if plastic else None,
        hysteresis=(kh, truth["beta"], 0.0) if hysteresis else None,
        damping_time=truth["tau_d"])
    sys_ = assemble("tensile", [pair, flow_source(1, name="mover"),
                                flow_source(1, name="anchor")],
                    bonds=[("cables.actuator", "mover.port"), ("cables.joint", "anchor.port")])
    return sys_, {"tau_d": truth["tau_d"], "k_h": kh, "beta": truth["beta"], "Kp": kp,
                  "K1": mat.K1}


def _run(sys_, length, t_end, strain_rate, rate, extra=None, breaks=()):
    """Integrate the sample (CVODES, tight tolerances) with cable 1's strain rate
    ``strain_rate(t, X)`` [1/s], a CasADi expression of time and state (positive flow of
    the mover pulls cable 2: it is driven with minus l_c times it); ``extra`` =
    (n, rhs(t, X, F1), x0) appends states (the ring-down mass); the integration restarts
    at the times ``breaks`` [s] (where the input has a kink); ``length`` is the sample's
    [m].  Returns the log times [s], states and cable 1's tension [N]."""
    nx = sys_.nx
    n_extra, rhs_extra, x_extra = extra if extra is not None else (0, None, [])
    X = ca.SX.sym("X", nx + n_extra)
    t = ca.SX.sym("t")
    u = ca.vertcat(-length * strain_rate(t, X), 0.0)
    force = sys_.output_function(["cables.F1"])(X[:nx], u)
    ode = sys_.f(X[:nx], u)
    if n_extra:
        ode = ca.vertcat(ode, rhs_extra(t, X, force))
    grid = np.arange(0.0, t_end, 1.0 / rate)
    cuts = [0.0, *sorted(b for b in breaks if 0 < b < grid[-1]), grid[-1]]
    x = np.concatenate([np.zeros(nx), x_extra])
    states = [x[None, :]]
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        out = grid[(grid > a + 1e-12) & (grid <= b + 1e-12)]
        if out.size and out[-1] < b - 1e-12:
            out = np.append(out, b)
        pts = np.unique(np.append(out, b))
        integ = ca.integrator("bench", "cvodes", {"x": X, "t": t, "ode": ode}, a,
                              list(pts), {"abstol": 1e-13, "reltol": 1e-10,
                                          "max_num_steps": 200000})
        xs = np.asarray(integ(x0=x)["xf"]).T
        x = xs[-1]
        keep = np.isin(pts, grid[(grid > a + 1e-12) & (grid <= b + 1e-12)])
        states.append(xs[keep])
    Xs = np.vstack(states)[:grid.size]
    f_force = ca.Function("F1", [t, X], [force])
    F1 = np.asarray(f_force.map(grid.size)(grid[None, :], Xs.T)).ravel()
    return grid, Xs, F1


def _log(kind, t, elongation, force, truth, rate, rng, force_noise, elongation_noise,
         **extra) -> BenchLog:
    cols = {"time_s": t,
            "elongation_m": elongation + elongation_noise * rng.standard_normal(t.size),
            "force_N": force + rng.uniform(-5, 5) + force_noise * rng.standard_normal(t.size)}
    return BenchLog(kind, cols, {**truth, **extra}, rate)


def cyclic_bench(*, amplitudes=(1e-4, 4e-4, 1e-3), frequencies=(1.0, 4.0, 10.0),
                 cycles: int = 4, length: float = 1.27, preload: float = 300.0,
                 material="zylon_pbo", truth: dict | None = None, rate: float = 1000.0,
                 force_noise: float = 1.0, elongation_noise: float = 1e-6,
                 seed: int = 0) -> list[BenchLog]:
    """Sinusoidal strain tests: for each amplitude [-] and frequency [Hz], a 0.2 s rest at
    the preload [N], then ``cycles`` cycles of a sin(2 pi f t) with raised-cosine ramps
    over the first and the last, and 0.1 s of rest; a pre-stretched sample of ``length``
    [m]; logged at ``rate`` [Hz] with force noise [N], a constant force offset up to
    +-5 N and elongation noise [m]."""
    mat = _material(material)
    tr = dict(TRUTH, **(truth or {}))
    rng = np.random.default_rng(seed)
    sys_, values = _sample(mat, length, preload, tr, plastic=False)
    out = []
    for a in amplitudes:
        for fr in frequencies:
            w, rest, period = 2 * np.pi * fr, 0.2, 1.0 / fr

            span = cycles * period

            def envelope(tau, lib, period=period, span=span):
                """Raised-cosine ramps over the first and the last cycle, and its rate."""
                s_in = lib.fmin(lib.fmax(tau / period, 0.0), 1.0)
                s_out = lib.fmin(lib.fmax((span - tau) / period, 0.0), 1.0)
                e_in, e_out = 0.5 * (1 - lib.cos(np.pi * s_in)), 0.5 * (1 - lib.cos(np.pi * s_out))
                d_in = 0.5 * np.pi / period * lib.sin(np.pi * s_in)
                d_out = -0.5 * np.pi / period * lib.sin(np.pi * s_out)
                return e_in * e_out, d_in * e_out + e_in * d_out

            def strain(t, a=a, w=w, rest=rest):
                env, _ = envelope(t - rest, np)
                return a * env * np.sin(w * (t - rest))

            def strain_rate(t, _X, a=a, w=w, rest=rest, span=span):
                tau = t - rest
                env, denv = envelope(tau, ca)
                inside = ca.logic_and(tau > 0, tau < span)
                return ca.if_else(inside, a * (denv * ca.sin(w * tau)
                                               + env * w * ca.cos(w * tau)), 0.0)

            t_end = rest + span + 0.1
            t, _, F1 = _run(sys_, length, t_end, strain_rate, rate, breaks=(rest, rest + period))
            elong = length * np.array([strain(tk) for tk in t])
            out.append(_log("cable_cyclic", t, elong, F1, values, rate, rng, force_noise,
                            elongation_noise, length=length, amplitude=a, frequency_Hz=fr))
    return out


def ringdown_bench(*, masses=(50.0, 100.0), displacement: float = 2e-4,
                   duration: float = 3.0, length: float = 1.27, material="zylon_pbo",
                   truth: dict | None = None, rate: float = 1000.0, force_noise: float = 1.0,
                   elongation_noise: float = 1e-6, seed: int = 0) -> list[BenchLog]:
    """Ring-down tests: a mass [kg] hangs on the (pre-stretched) sample, preloading it with
    its weight; it is pulled down by ``displacement`` [m] over 0.5 s (raised cosine) and
    released; the elongation and force are logged for ``duration`` [s]."""
    mat = _material(material)
    tr = dict(TRUTH, **(truth or {}))
    rng = np.random.default_rng(seed)
    out = []
    pull = 0.5
    for m in masses:
        sys_, values = _sample(mat, length, m * 9.81, tr, plastic=False)
        nx = sys_.nx

        def strain_rate(t, X, nx=nx):
            return X[nx + 1] / length

        def rhs_mass(t, X, F1, m=m, nx=nx):
            w = np.pi / pull           # pulled down along a raised cosine, then released
            acc = ca.if_else(t < pull, 0.5 * displacement * w * w * ca.cos(w * t),
                             -(F1 - m * 9.81) / m)
            return ca.vertcat(X[nx + 1], acc)

        t, X, F1 = _run(sys_, length, duration, strain_rate, rate,
                        extra=(2, rhs_mass, [0.0, 0.0]), breaks=(pull,))
        out.append(_log("cable_ringdown", t, X[:, nx], F1, values, rate, rng, force_noise,
                        elongation_noise, length=length, mass_kg=m,
                        frequency_Hz=float(np.sqrt(mat.K1 / length / m) / (2 * np.pi))))
    return out


def lur_bench(*, maxima=(4e-4, 4e-4, 8e-4, 1.2e-3), ramp_time: float = 1.0,
              length: float = 1.27, preload: float = 100.0, material="zylon_pbo",
              truth: dict | None = None, rate: float = 200.0, force_noise: float = 1.0,
              elongation_noise: float = 1e-6, seed: int = 0) -> BenchLog:
    """Loading-unloading-reloading on a virgin sample (it has carried only its preload
    [N]): triangles of strain from 0 to each of ``maxima`` [-] and back, each ramp
    ``ramp_time`` [s]; the repeated maximum shows no new plastic strain, the rising ones
    do (Flory's ratchet)."""
    mat = _material(material)
    tr = dict(TRUTH, **(truth or {}))
    rng = np.random.default_rng(seed)
    sys_, values = _sample(mat, length, preload, tr, plastic=True, hysteresis=False)
    knots_t = [0.0, 0.2]
    knots_e = [0.0, 0.0]
    for e in maxima:
        knots_t += [knots_t[-1] + ramp_time, knots_t[-1] + 2 * ramp_time]
        knots_e += [e, 0.0]
    knots_t.append(knots_t[-1] + 0.2)
    knots_e.append(0.0)
    kt, ke = np.array(knots_t), np.array(knots_e)
    slopes = np.diff(ke) / np.diff(kt)

    def strain_rate(t, _X):
        out = slopes[0]
        for k in range(1, slopes.size):
            out = ca.if_else(t >= kt[k], slopes[k], out)
        return out

    t, _, F1 = _run(sys_, length, kt[-1], strain_rate, rate, breaks=tuple(kt[1:-1]))
    elong = length * np.interp(t, kt, ke)
    return _log("cable_lur", t, elong, F1, values, rate, rng, force_noise, elongation_noise,
                length=length, preload=preload)
