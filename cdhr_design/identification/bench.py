"""Simulated test-bench logs with known true parameters (the demo and test data).

Each generator runs the package's models (the same equations as the simulator and the
fits), adds sensor noise and, where the procedure removes it, a sensor offset, and
samples at the rates of appendix C.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..models import actuator as act
from ..models import friction as fri
from ..models.ports import assemble
from ..models.sources import free_end
from ..params import ParameterError, Robot, load_robot
from ..simulation import simulate


@dataclass(frozen=True, eq=False)
class BenchLog:
    """A simulated log: columns (SI) and the true parameter values used."""

    kind: str
    columns: dict[str, np.ndarray]
    truth: dict[str, float]
    rate: float


class _VelocityPI:
    """Velocity-mode loop of the motor driver: PI on speed giving the torque command."""

    measurements = ("actuator.speed",)

    def __init__(self, setpoint, kp: float, ki: float, dt: float, limit: float):
        self.setpoint, self.kp, self.ki, self.dt, self.limit = setpoint, kp, ki, dt, limit
        self.integral = 0.0

    def reset(self) -> None:
        self.integral = 0.0

    def step(self, t, y, _r):
        err = self.setpoint(t) - y[0]
        u = self.kp * err + self.ki * self.integral
        if abs(u) < self.limit:                      # conditional anti-windup
            self.integral += err * self.dt
        return np.array([np.clip(u, -self.limit, self.limit)])


def harmonic_bench(robot: Robot | str = "gear_joint_bench", *,
                   setpoints=(5, 10, 20, 35, 50, 75, 100, 150, 200, 300), dwell: float = 1.5,
                   both_directions: bool = True, speed_noise: float = 0.2,
                   torque_noise: float = 3e-3, seed: int = 0, rate: float = 200.0,
                   alpha: float | None = None, beta: float | None = None) -> BenchLog:
    """No-load velocity sweep of the bench actuator (Table A.5, friction of Table 5.2).

    The motor (full model eq. (2.17) under the driver's PI current loop, Table A.5 gains) with
    its harmonic-drive friction and a free output is driven in velocity mode through the
    set points [rad/s at the motor], each held ``dwell`` seconds, at the 200 Hz of the
    real-time target (the driver's states reach it over CANopen, appendix C). Logged: time,
    measured speed (noise ``speed_noise`` [rad/s]) and motor torque k_m i (noise
    ``torque_noise`` [N m]). No offset is added: the driver's current measurement is
    zero-calibrated, and the fit of eq. (5.1) has no term that would absorb one.
    """
    robot = load_robot(robot) if isinstance(robot, str) else robot
    h = robot.harmonic_friction
    if h is None and (alpha is None or beta is None):
        raise ParameterError(f"harmonic bench: {robot.name} has no [harmonic_friction] "
                             "parameters (alpha, beta of eq. (5.1)); use a set that has, "
                             "e.g. gear_joint_bench")
    alpha = float(h.alpha[0]) if alpha is None else alpha
    beta = float(h.beta[0]) if beta is None else beta
    m = robot.motor
    levels = list(setpoints)
    if both_directions:
        levels = [-v for v in levels[::-1]] + levels
    # the noise-free run depends on these numbers only (not on the seed): kept per process
    key = (tuple(float(v) for v in levels), float(dwell), float(rate), float(alpha),
           float(beta), *(float(np.asarray(v, float).ravel()[0]) for v in (
               m.resistance, m.inductance, m.torque_constant, robot.motor_inertia, m.damping,
               robot.transmission_ratio, robot.driver.kp, robot.driver.ki,
               robot.driver.current_max)))
    t, speed, torque = _harmonic_run(key)
    rng = np.random.default_rng(seed)
    n = len(t)
    cols = {"time_s": t.copy(),
            "speed_rad_s": speed + speed_noise * rng.standard_normal(n),
            "torque_Nm": torque + torque_noise * rng.standard_normal(n)}
    return BenchLog("harmonic", cols, {"alpha": alpha, "beta": beta}, rate)


@functools.lru_cache(maxsize=8)
def _harmonic_run(key: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The noise-free velocity sweep of :func:`harmonic_bench`: (t, speed, torque), read
    only. ``key``: set-point levels [rad/s], dwell [s], rate [Hz], alpha, beta, and the
    motor's R, L, k_m, J_m, c_m, N_t and the driver's kp, ki, i_max (joint 1)."""
    levels, dwell, rate, alpha, beta, res_, ind, k_m, j_m, c_m, ratio, kp, ki, i_max = key
    def one(v):
        return np.array([v])

    a = act.actuator(1, resistance=one(res_), inductance=one(ind), torque_constant=one(k_m),
                     inertia=one(j_m), damping=one(c_m), ratio=one(ratio), kind="torque_mode",
                     kp=one(kp), ki=one(ki))
    sys_ = assemble("harmonic_bench", [a, fri.harmonic_friction(1, alpha=alpha, beta=beta),
                                       free_end(1, name="nut")],
                    bonds=[("actuator.cable", "nut.port"),
                           ("actuator.friction", "friction.motor")])
    t_final = dwell * len(levels)

    def setpoint(t):
        return float(levels[min(int(t / dwell), len(levels) - 1)])

    dt = 1.0 / rate
    ctrl = _VelocityPI(setpoint, kp=5e-3, ki=0.1, dt=dt, limit=float(k_m * i_max))
    res = simulate(sys_, t_final, controller=ctrl, rate=rate, rtol=1e-7, atol=1e-10,
                   outputs=["actuator.speed", "actuator.torque"])
    out = (np.asarray(res.t, float), np.asarray(res.output("actuator.speed"), float),
           np.asarray(res.output("actuator.torque"), float))
    for arr in out:
        arr.setflags(write=False)
    return out


def trapezoid(q0: float, q1: float, vmax: float, amax: float, dt: float):
    """Trapezoidal-velocity move q0 -> q1 sampled every dt: (q, qdot) arrays."""
    dist = abs(q1 - q0)
    sgn = np.sign(q1 - q0)
    ta = vmax / amax
    if amax * ta**2 > dist:                      # triangular profile
        ta = np.sqrt(dist / amax)
        vmax = amax * ta
    tc = max(dist / vmax - ta, 0.0)
    total = 2 * ta + tc
    t = np.arange(0.0, total + dt / 2, dt)
    v = np.where(t < ta, amax * t, np.where(t < ta + tc, vmax, np.maximum(
        vmax - amax * (t - ta - tc), 0.0)))
    pos = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * dt)])
    pos *= dist / max(pos[-1], 1e-300)
    return q0 + sgn * pos, sgn * v


def bushing_bench(robot: Robot | str = "gear_joint_bench", *, setpoints=(0.9, -0.9, 0.0),
                  vmax: float = 0.05, amax: float = 0.05, dwell: float = 5.0,
                  preload=(300.0, 300.0), force_noise: float = 2.0, seed: int = 0,
                  rate: float = 5000.0) -> BenchLog:
    """Three-set-point trapezoidal run of the gear joint with bushing friction eq. (5.13).

    The joint follows trapezoidal moves through ``setpoints`` [rad] (``vmax`` [rad/s],
    ``amax`` [rad/s^2], ``dwell`` [s] at each); the nut velocity is J_l(q) qdot =
    r cos(q) qdot (Table A.5, eq. (5.8)). Each cable tension is its preload plus its
    bushing friction eq. (5.13) with the Table 5.3 coefficients (cable 1 slides with the nut,
    cable 2 against it), solved for the tension that appears on both sides of eq. (5.13),
    plus white sensor noise ``force_noise`` [N], sampled at the 5 kHz at which the FPGA reads
    the force sensors (appendix C). No sensor offset is added: it would enter the
    regressor F of eq. (5.13), which the procedure of 5.2.2 cannot separate.

    The returned truth has the coefficients of Table 5.3, except that each ``a`` is
    shifted by the mean removal of the procedure: a - (mean(F) - T_p).
    """
    robot = load_robot(robot) if isinstance(robot, str) else robot
    bf = robot.bushing_friction
    if bf is None:
        raise ParameterError(f"bushing bench: {robot.name} has no [bushing_friction] "
                             "parameters (Table 5.3's coefficients of eq. (5.13)); use a set "
                             "that has, e.g. gear_joint_bench")
    r = float(robot.routing.coupling[0, 0])
    dt = 1.0 / rate
    qs, vs = [np.zeros(int(dwell * rate))], [np.zeros(int(dwell * rate))]
    q_now = 0.0
    for target in setpoints:
        q, v = trapezoid(q_now, target, vmax, amax, dt)
        qs += [q, np.full(int(dwell * rate), target)]
        vs += [v, np.zeros(int(dwell * rate))]
        q_now = target
    q = np.concatenate(qs)
    qd = np.concatenate(vs)
    t = np.arange(len(q)) * dt
    v_nut = r * np.cos(q) * qd
    rng = np.random.default_rng(seed)
    cols = {"time_s": t, "angle_rad": q, "velocity_m_s": v_nut}
    truth = {}
    for k, tp in zip((1, 2), preload, strict=True):
        co = {c: float(getattr(bf, c)[k - 1]) for c in ("a1", "a2", "b11", "b12", "b21",
                                                         "b22", "c1", "c2")}
        slide = np.sign(v_nut) * (1 if k == 1 else -1)
        force = np.full_like(q, tp)
        for direction, (a, bh, bl, c) in ((1, ("a1", "b11", "b12", "c1")),
                                          (-1, ("a2", "b21", "b22", "c2"))):
            m = slide == direction
            s = np.sin((q[m] - co[c]) / 2)
            b = np.where(q[m] >= co[c], co[bh], co[bl])
            force[m] = (tp + co[a]) / (1 - b * s)       # F = T_p + a + b F s
        # check with the model law itself
        law = np.asarray(fri.bushing_force(ca.DM(force[::97]), ca.DM(q[::97]),
                                           ca.DM(slide[::97].astype(float)), **co)).ravel()
        assert np.allclose(force[::97], tp + law)
        cols[f"force{k}_N"] = force + force_noise * rng.standard_normal(len(q))
        shift = float(force.mean()) - tp
        for name, value in co.items():
            truth[f"cable{k}.{name}"] = value - shift if name in ("a1", "a2") else value
    return BenchLog("bushing", {n: cols[n] for n in ("time_s", "force1_N", "force2_N",
                                                    "angle_rad", "velocity_m_s")},
                    truth, rate)


def cable_bench(*, lengths=(1.27, 1.27, 1.27, 1.65, 1.65, 1.65), material="zylon_pbo",
                scatter: bool = True, force_max: float = 950.0, ramp_time: float = 2.0,
                hold: float = 120.0, rate: float = 100.0, force_noise: float = 1.0,
                elongation_noise: float = 1e-6, seed: int = 0) -> list[BenchLog]:
    """Tensile tests of cable samples (appendix A.1): ramp to ``force_max`` in
    ``ramp_time`` at constant velocity, then hold the length for ``hold`` seconds.

    Each experiment runs the single-cable four-element model (eq. (2.23), the
    ``four_element_per_cable`` component) between a moving and a fixed end. With
    ``scatter`` each experiment's cable has its own parameters, drawn around the Table
    A.2 values with the table's relative uncertainty e% as standard deviation (samples
    differ; that spread is what Table A.2's uncertainty describes). Logged at ``rate``:
    elongation (noise ``elongation_noise`` [m]) and force (noise ``force_noise`` [N],
    plus a constant sensor offset up to +-5 N). The truth of every log is the Table A.2
    value (the population the samples are drawn from); ``BenchLog.truth`` also holds the
    experiment's own draw under ``sample.*``.
    """
    from ..models import cable as cab
    from ..models.sources import flow_source

    mat = load_robot("planar6_ansaldo").cable_material if material == "zylon_pbo" else \
        material
    table = {"K1": (mat.K1, mat.K1_uncertainty), "c2": (mat.c2, mat.c2_uncertainty),
             "K3": (mat.K3, mat.K3_uncertainty), "c3": (mat.c3, mat.c3_uncertainty)}
    rng = np.random.default_rng(seed)
    out = []
    for length in lengths:
        draw = {k: v * (1 + (rng.normal() * u / v if scatter else 0.0))
                for k, (v, u) in table.items()}
        pair = cab.cable_pair(1, length=length, preload=0.0, kind="four_element_per_cable",
                              **draw)
        ends = [flow_source(1, name="mover"), flow_source(1, name="anchor")]
        sys_ = assemble("tensile", [pair, *ends], bonds=[("cables.actuator", "mover.port"),
                                                         ("cables.joint", "anchor.port")])
        speed = force_max / draw["K1"] * length / ramp_time

        def inputs(t, v=speed):
            return [-(v if t < ramp_time else 0.0), 0.0]   # source flow = -(velocity)

        res = simulate(sys_, ramp_time + hold, rate=rate, inputs=inputs, rtol=1e-10,
                       atol=1e-14, outputs=["cables.F1"])
        n = len(res.t)
        elong = np.concatenate([[0.0], np.cumsum(-res.u[:-1, 0] / rate)])
        cols = {"time_s": res.t,
                "elongation_m": elong + elongation_noise * rng.standard_normal(n),
                "force_N": res.output("cables.F1") + rng.uniform(-5, 5)
                + force_noise * rng.standard_normal(n)}
        truth = {k: v for k, (v, _u) in table.items()}
        truth.update({f"sample.{k}": v for k, v in draw.items()})
        truth["length"] = length
        out.append(BenchLog("cable", cols, truth, rate))
    return out
