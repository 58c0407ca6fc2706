"""Sliding-cable friction eq. (5.13) as a feed-forward term of the chapter 3 cascade on the
gear-joint bench (section 6.2: "test the control algorithm of chapter 3 including the
friction model of sliding cables as feedforward term").

The plant is the bench with the law its logs were made with (``gear_joint_bench``:
Table 5.2 harmonic-drive friction eq. (5.1), Table 5.3 bushing friction eq. (5.13) in the
loop, tanh width :data:`BUSHING_SMOOTHING_M_S` for the sliding direction, driver current
loop, four-element cable pair, gear joint eq. (5.5)) in the reading of eq. (5.13) chosen
(:data:`LAWS`, :func:`bench_plant`: as printed, the element is active with Table 5.3's
coefficients and the bench is unstable at rest, so the default is 5.13's magnitude
opposing the sliding); the controller knows only the
identified parameters (:func:`~cdhr_design.analysis.gear_joint.identify_bench`, rest
referenced).  Every sample:

1. outer loop, eq. (3.16) as printed (``pd_gravity_force``, cable reading):
   dF_out = J_l^-T g(q) + K_P (q_d - q) - K_D J_l^T qdot;
2. optional feed-forward of eq. (5.13): dF_ff = F_a1(F_1, q_d, v_d) - F_a2(F_2, q_d, -v_d)
   with the reference sliding velocity v_d = J_l(q_d) qdot_d (eq. (5.8)) and the measured
   tensions -- the joint receives dF - (F_a1 - F_a2), so this is the force the bushings
   take away; the direction from tanh(v_d / :data:`FF_SMOOTHING_M_S`);
3. inner force loop (not the H-infinity design of chapter 3, whose plants are built for
   the screw-nut drive of the planar robot): a PI on e = dF_out + dF_ff - dF_measured with
   motor speed damping, tau = K_F e + K_I int(e) - K_w (omega - omega_r), gains placed on
   J_m s^2 + (c_hd + K_w) s + K_F k N_t (:func:`cascade_gains`);
4. motor feed-forward in both runs: c_m omega_r and the identified harmonic-drive friction
   eq. (5.1) at the reference motor speed omega_r = v_d / N_t.

Metrics: the *joint force error* e_J = dF_out - (dF - (F_a1 - F_a2)) -- what the outer loop
asks at the joint against what reaches it through the bushings, the error the
feed-forward is for (acceptance: halved); the inner-loop error e = dF_ref - dF (the
validator's e_dF) and the joint tracking error q_d - q.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import InputError
from ..models.friction import (
    BUSHING_LAWS,
    BUSHING_SMOOTHING_M_S,
    bushing_force,
    harmonic_drive_torque,
    passive_bushing_force,
)
from ..models.robots import build, chain_of
from ..models.routing import jacobian_for
from ..models.system import System
from ..params import BushingFriction, Robot
from ..results import Check, Result, Status
from ..simulation import SimulationError, simulate_sampled
from ..synthesis.outer import PDGravity, pd_gravity_force
from .gear_joint import COEFFS, BenchIdentification, bench_reference, rest_state

__all__ = ["BUSHING_SMOOTHING_M_S", "FF_SMOOTHING_M_S", "LAWS", "CascadeGains", "CascadeRun",
           "FeedforwardComparison", "bench_plant", "cascade_gains", "feedforward_comparison",
           "passive_bushing_force"]

#: readings of eq. (5.13) in the plant: ``"table"`` (the library's element, F_a as
#: printed) and ``"passive"`` (5.13's magnitude, opposing the sliding)
LAWS = BUSHING_LAWS
#: tanh width of the reference sliding direction in the feed-forward [m/s] (assumed: 15 %
#: of the peak sliding speed; the drive cannot step the cable force by the 400 N of a
#: reversal, and with 1e-4 m/s the loop saturates and loses the joint, measured)
FF_SMOOTHING_M_S = 5e-4
#: a run whose tracking error exceeds this [rad] counts as diverged (a quarter of the
#: joint range of 5.1.2)
DIVERGED_RAD = 0.5



def bench_plant(robot: Robot, law: str = "passive",
                smoothing: float = BUSHING_SMOOTHING_M_S) -> System:
    """The bench in torque mode (driver current loop, motor, harmonic-drive friction
    eq. (5.1), four-element cable pair, gear joint eq. (5.5)) with the bushing element of
    ``law`` (:data:`LAWS`): :func:`~cdhr_design.models.robots.build` with ``bushing=True``
    and that reading of eq. (5.13) (:func:`~cdhr_design.models.friction.bushing_friction`).

    Raises
    ------
    InputError
        If ``law`` is not one of :data:`LAWS`.
    """
    if law not in LAWS:
        raise InputError(f"bushing law must be one of {LAWS}, got {law!r}")
    return build(robot, actuator="torque_mode", bushing=True, bushing_law=law,
                 bushing_smoothing=smoothing)


@dataclass(frozen=True)
class CascadeGains:
    """Gains of the bench cascade (SI).

    Attributes
    ----------
    K_P : outer stiffness [N/rad]; K_D : outer damping [N s/m] (eq. (3.16), cable reading)
    K_F : inner proportional gain [N m/N]; K_I : inner integral gain [N m/(N s)]
    K_w : motor speed damping [N m s/rad]
    """

    K_P: float
    K_D: float
    K_F: float
    K_I: float
    K_w: float


def cascade_gains(robot: Robot, *, inner_bandwidth: float = 250.0,
                  outer_bandwidth: float = 50.0) -> CascadeGains:
    """Gains from the bench's parameters (assumed bandwidths [rad/s]).

    Inner: the motor J_m driving the cable pair of stiffness k = 2 K_1 / l_c through N_t,
    the joint side held: J_m s^2 + (c_hd + K_w) s + K_F k N_t with c_hd = alpha beta the
    slope of eq. (5.1) at rest; natural frequency ``inner_bandwidth``, damping 0.7,
    K_I = K_F inner_bandwidth / 10.  Outer (eq. (3.16), cable reading): joint stiffness
    r K_P and damping r^2 K_D on the gear joint's inertia M(0) of eq. (5.5), natural
    frequency ``outer_bandwidth``, critically damped.  The defaults are the softest
    pair (of 150/30 and 250/50 rad/s tried) that keeps the joint on the bench move with
    the feed-forward: at 150/30 rad/s the friction of 5.13 (up to 400 N) throws it off.
    """
    chain = chain_of(robot)
    m = float(chain.mass_matrix(np.zeros(1))[0, 0])
    r = float(robot.routing.coupling[0, 0])
    jm = float(robot.motor_inertia[0])
    n_t = float(robot.transmission_ratio[0])
    hf = robot.harmonic_friction
    c_hd = float(hf.alpha[0] * hf.beta[0])
    k = 2 * robot.cable_material.K1 / float(robot.cables.length[0])
    w = inner_bandwidth
    k_f = jm * w ** 2 / (k * n_t)
    k_w = max(2 * 0.7 * w * jm - c_hd, 0.0)
    wo = outer_bandwidth
    return CascadeGains(K_P=m * wo ** 2 / r, K_D=2 * wo * m / r ** 2, K_F=k_f,
                        K_I=k_f * w / 10, K_w=k_w)


def _controller(plant: Robot, model: Robot, gains: CascadeGains, rate: float,
                law: str, smoothing: float | None = FF_SMOOTHING_M_S) -> ca.Function:
    """The cascade step (z, y, r, w) -> (z_next, tau, log); y = [q, qdot, F1, F2, omega],
    r = [q_d, qdot_d, feed-forward on (0/1), the 16 coefficients of eq. (5.13)]; log =
    [dF_out, dF_ff, e]."""
    dt = 1.0 / rate
    z, y, ref = ca.SX.sym("z", 1), ca.SX.sym("y", 5), ca.SX.sym("r", 19)
    q, qd, f1, f2, omega = (y[i] for i in range(5))
    q_d, qd_d, on, p = ref[0], ref[1], ref[2], ref[3:]
    chain, jl = chain_of(model), jacobian_for(model)
    outer = PDGravity.diagonal(gains.K_P, gains.K_D, 1)
    dF_out = pd_gravity_force(outer, q, qd, q_d, chain.gravity_fn(q), jl(q), reading="cable")
    v_d = (jl(q_d) @ qd_d)[0]
    c1 = dict(zip(COEFFS, ca.vertsplit(p[:8]), strict=True))
    c2 = dict(zip(COEFFS, ca.vertsplit(p[8:]), strict=True))
    fa = bushing_force if law == "table" else passive_bushing_force
    dF_ff = on * (fa(f1, q_d, v_d, smoothing=smoothing, **c1)
                  - fa(f2, q_d, -v_d, smoothing=smoothing, **c2))
    e = dF_out + dF_ff - (f1 - f2)
    n_t = float(model.transmission_ratio[0])
    w_r = v_d / n_t
    hf, mot = model.harmonic_friction, model.motor
    tau = (gains.K_F * e + gains.K_I * z[0] - gains.K_w * (omega - w_r)
           + float(mot.damping[0]) * w_r
           - harmonic_drive_torque(w_r, alpha=float(hf.alpha[0]), beta=float(hf.beta[0])))
    tau_max = float(plant.motor.torque_constant[0] * plant.driver.current_max[0])
    tau = ca.fmin(ca.fmax(tau, -tau_max), tau_max)
    return ca.Function("bench_cascade", [z, y, ref, ca.SX.sym("w", 0)],
                       [z + dt * e, tau, ca.vertcat(dF_out, dF_ff, e)])


def _coefficients(bf: BushingFriction) -> np.ndarray:
    return np.array([float(getattr(bf, c)[k]) for k in (0, 1) for c in COEFFS])


@dataclass(frozen=True, eq=False)
class CascadeRun:
    """One cascade run on the bench (SI).

    Attributes
    ----------
    feedforward : whether eq. (5.13) was fed forward
    t : (N,) [s]; q, q_d : [rad]; dF, dF_out, dF_ff : [N]; Fa : (N, 2) bushing forces [N]
    e_joint, e_inner, e_q : the error histories [N, N, rad]
    diverged_at : time the run stopped [s] (NaN when it completed)
    """

    feedforward: bool
    t: np.ndarray
    q: np.ndarray
    q_d: np.ndarray
    dF: np.ndarray
    dF_out: np.ndarray
    dF_ff: np.ndarray
    Fa: np.ndarray
    e_joint: np.ndarray
    e_inner: np.ndarray
    e_q: np.ndarray
    diverged_at: float = float("nan")

    def metrics(self) -> dict[str, float]:
        """RMS and max of each error (NaN for a diverged run) [N, N, rad]."""
        out = {}
        for name, e in (("e_joint", self.e_joint), ("e_inner", self.e_inner),
                        ("e_q", self.e_q)):
            ok = e.size and np.isnan(self.diverged_at)
            out[f"{name}_rms"] = float(np.sqrt(np.mean(e ** 2))) if ok else float("nan")
            out[f"{name}_max"] = float(np.abs(e).max()) if ok else float("nan")
        return out


def _run(plant_sys, ctrl, rate, substeps, refs, x0, coef, feedforward: bool,
         compile_c: bool) -> CascadeRun:
    t, q_d, qd_d = refs
    r = np.column_stack([q_d, qd_d, np.full_like(t, float(feedforward)),
                         np.tile(coef, (t.size, 1))])
    outs = ["chain.q", "cables.dF", "bushing.Fa1", "bushing.Fa2"]
    try:
        run = simulate_sampled(plant_sys, ctrl, t.size / rate, x0=x0, z0=[0.0], references=r,
                               measurements=["chain.q", "chain.qdot", "cables.F1",
                                             "cables.F2", "actuator.speed"],
                               rate=rate, substeps=substeps, outputs=outs,
                               compile_c=compile_c)
    except SimulationError as exc:
        empty = np.zeros(0)
        msg = str(exc)
        at = float(msg.split("[")[1].split(",")[0]) if "[" in msg else 0.0
        return CascadeRun(feedforward, empty, empty, empty, empty, empty, empty,
                          np.zeros((0, 2)), empty, empty, empty, diverged_at=at)
    res = run.result
    q, dF = res.output("chain.q")[:-1], res.output("cables.dF")[:-1]
    fa = np.column_stack([res.output("bushing.Fa1")[:-1], res.output("bushing.Fa2")[:-1]])
    dF_out, dF_ff, e = run.logs[:, 0], run.logs[:, 1], run.logs[:, 2]
    off = np.flatnonzero(~(np.abs(q_d - q) < DIVERGED_RAD))
    return CascadeRun(feedforward, t, q, q_d, dF, dF_out, dF_ff, fa,
                      e_joint=dF_out - (dF - (fa[:, 0] - fa[:, 1])), e_inner=e, e_q=q_d - q,
                      diverged_at=float(t[off[0]]) if off.size else float("nan"))


@dataclass(frozen=True, eq=False)
class FeedforwardComparison(Result):
    """The cascade on the bench with and without the eq. (5.13) feed-forward.

    Attributes
    ----------
    gains : CascadeGains; rate : controller rate [Hz]
    law : reading of eq. (5.13) in plant and feed-forward (:data:`LAWS`)
    without, with_ff : CascadeRun
    other_law, other_runs : the other reading, without and with feed-forward
    sweep : (S, 16) feed-forward coefficients drawn in the identified 95 % intervals
    sweep_metrics : list of :meth:`CascadeRun.metrics` of each sample (with feed-forward)
    """

    gains: CascadeGains
    rate: float
    law: str
    without: CascadeRun
    with_ff: CascadeRun
    sweep: np.ndarray
    sweep_metrics: tuple
    other_law: str = ""
    other_runs: tuple = ()

    @property
    def ratio(self) -> float:
        """RMS joint force error without over with the feed-forward [-]."""
        return self.without.metrics()["e_joint_rms"] / self.with_ff.metrics()["e_joint_rms"]

    @property
    def sweep_ratios(self) -> np.ndarray:
        """The same ratio for every sample of the sweep [-]."""
        base = self.without.metrics()["e_joint_rms"]
        return np.array([base / m["e_joint_rms"] for m in self.sweep_metrics])

    def checks(self) -> tuple[Check, ...]:
        """RMS joint force error at least halved, nominally and for every sweep sample."""
        worst = float(self.sweep_ratios.min()) if self.sweep_metrics else float("nan")
        rows = [Check("e_J RMS without / with feed-forward", 2.0, self.ratio, "-", ">=")]
        if self.sweep_metrics:
            rows.append(Check("same, worst sample of the 95 % sweep", 2.0, worst, "-", ">="))
        return tuple(rows)

    @property
    def status(self) -> Status:
        """``PASSED`` when every check passes."""
        return Status.PASSED if all(c.passed for c in self.checks()) else Status.FAILED

    def table(self) -> str:
        """Errors with and without the feed-forward, and the sweep."""
        g = self.gains
        rows = [f"plant and feed-forward: {self.law!r} reading of eq. (5.13)",
                f"cascade on the bench at {self.rate:g} Hz: K_P {g.K_P:.4g} N/rad, K_D "
                f"{g.K_D:.4g} N s/m (3.16), K_F {g.K_F:.3g} N m/N, K_I {g.K_I:.3g} N m/(N s), "
                f"K_w {g.K_w:.3g} N m s/rad",
                f"{'':30s} {'without':>10s} {'with 5.13':>10s}"]
        a, b = self.without.metrics(), self.with_ff.metrics()
        for key, label, f in (("e_joint_rms", "joint force error RMS [N]", 1.0),
                              ("e_joint_max", "joint force error max [N]", 1.0),
                              ("e_inner_rms", "inner-loop error RMS [N]", 1.0),
                              ("e_inner_max", "inner-loop error max [N]", 1.0),
                              ("e_q_rms", "tracking error RMS [mrad]", 1e3),
                              ("e_q_max", "tracking error max [mrad]", 1e3)):
            rows.append(f"{label:30s} {f * a[key]:10.4g} {f * b[key]:10.4g}")
        for law, group in ((self.law, (self.without, self.with_ff)),
                           (self.other_law, self.other_runs)):
            for run in group:
                state = "completed" if np.isnan(run.diverged_at) else \
                    f"diverged (|q_d - q| > {DIVERGED_RAD} rad) at {run.diverged_at:.3g} s"
                rows.append(f"plant with the {law!r} reading of 5.13, "
                            f"{'with' if run.feedforward else 'without'} feed-forward: "
                            f"{state}")
        rows.append(f"ratio e_J RMS without / with: {self.ratio:.3g}")
        if self.sweep_metrics:
            r = self.sweep_ratios
            rows.append(f"sweep of {len(r)} feed-forward parameter sets in the identified 95 % "
                        f"intervals: ratio {r.min():.3g} to {r.max():.3g} (median "
                        f"{np.median(r):.3g})")
        return "\n".join(rows)

    def to_dict(self) -> dict:
        """Metrics of both runs, the ratio and the sweep (SI)."""
        return {"status": self.status.value, "gains": self.gains.__dict__, "rate_Hz": self.rate,
                "law": self.law,
                "other_law": {"law": self.other_law,
                              "diverged_at_s": [r.diverged_at for r in self.other_runs]},
                "without": self.without.metrics(), "with_feedforward": self.with_ff.metrics(),
                "ratio": self.ratio, "sweep_ratios": self.sweep_ratios,
                "checks": {c.name: c.to_dict() for c in self.checks()}}

    def plot(self, path=None, **kw):
        """Forces and errors with and without the feed-forward
        (:func:`cdhr_design.plotting.gear_joint.plot_feedforward`)."""
        from ..plotting.gear_joint import plot_feedforward

        return plot_feedforward(self, path=path, **kw)


def feedforward_comparison(pipeline: BenchIdentification, *, law: str = "passive",
                           samples: int = 20, seed: int = 1, rate: float = 500.0,
                           substeps: int = 2, gains: CascadeGains | None = None,
                           other_window: float | None = 40.0,
                           compile_c: bool = False) -> FeedforwardComparison:
    """The cascade on the bench move with and without the eq. (5.13) feed-forward, and a
    sweep of ``samples`` feed-forward parameter sets drawn uniformly and independently in
    the identified 95 % intervals (the plant keeps its truth).

    Parameters
    ----------
    pipeline : :func:`~cdhr_design.analysis.gear_joint.identify_bench` result
    law : the plant's and the feed-forward's reading of eq. (5.13) (:data:`LAWS`); the
        other reading is run too, without and with feed-forward, for the record
        (``other_runs``: with Table 5.3 the printed law loses the joint at the reversal
        at 0.9 rad, with or without feed-forward, measured)
    samples : sweep size (0: none); seed : sweep seed
    rate : controller rate [Hz]; substeps : Rosenbrock steps per sample
    gains : default :func:`cascade_gains` of the identified set
    other_window : duration of the other reading's runs [s] (None: the whole move; the
        printed reading diverges at the reversal at 29 s)
    compile_c : compile the runs (see :func:`~cdhr_design.simulation.simulate_sampled`)

    Returns
    -------
    FeedforwardComparison
    """
    plant, model = pipeline.truth, pipeline.referenced
    gains = gains or cascade_gains(model)
    t, q_d, qd_d, *_ = bench_reference(pipeline.bushing_log.columns, plant, rate)
    coef = _coefficients(model.bushing_friction)

    def runs(reading, draws=(), window=None):
        plant_sys = bench_plant(plant, reading)
        x0 = rest_state(plant_sys, plant, float(q_d[0]))
        ctrl = _controller(plant, model, gains, rate, reading)
        k = t.size if window is None else min(t.size, int(window * rate))
        common = (plant_sys, ctrl, rate, substeps, (t[:k], q_d[:k], qd_d[:k]), x0)
        return (_run(*common, coef, False, compile_c), _run(*common, coef, True, compile_c),
                tuple(_run(*common, d, True, compile_c).metrics() for d in draws))

    fit = pipeline.bushing
    names = [f"cable{k}.{c}" for k in (1, 2) for c in COEFFS]
    lo = np.array([fit.interval(n)[0] for n in names])
    hi = np.array([fit.interval(n)[1] for n in names])
    shift = coef - np.array([fit.value(n) for n in names])   # the rest referencing of a
    draws = np.random.default_rng(seed).uniform(lo, hi, size=(samples, lo.size)) + shift
    without, with_ff, metrics = runs(law, draws)
    other = [k for k in LAWS if k != law][0]
    o_without, o_with, _ = runs(other, window=other_window)
    return FeedforwardComparison(gains=gains, rate=rate, law=law, without=without,
                                 with_ff=with_ff, sweep=draws, sweep_metrics=metrics,
                                 other_law=other, other_runs=(o_without, o_with))
