"""The gear-joint bench of section 5.2.2 (Figs. 5.7, 5.8) and the sliding-cable friction as a
feed-forward term (section 6.2), as computations.

**Bench study** (:func:`gear_joint_bench_study`), the pipeline a user follows:

1. simulated bench logs with known truth (``cdhr simulate-bench harmonic|bushing``:
   :func:`~cdhr_design.identification.bench.harmonic_bench`,
   :func:`~cdhr_design.identification.bench.bushing_bench`);
2. identification (``cdhr identify harmonic|bushing``: eq. (5.1), Table 5.2; eq. (5.13),
   Table 5.3) and the identified parameter set (``--out``: ``FitResult.to_params``);
3. the bench model of that set (:func:`~cdhr_design.models.robots.build`: driver current
   loop, motor, identified harmonic-drive friction eq. (5.1), cable pair, gear joint
   eq. (5.5) as the two-row chain) driven along the logged trajectory by the drive's
   position loop;
4. the cable forces, joint angle and velocity beside the log, the force jumps at the
   motion reversals, the time shift T_shift of Fig. 5.8 and the friction's share of the
   actuator load.

The trajectory (three set points, trapezoidal velocity, from 5.2.2) is the bench log's:
set points 0.9, -0.9, 0 rad (assumed; 5.1.2 gives the range [-pi/3, pi/3]), 0.05 rad/s
and 0.05 rad/s^2 (assumed), 5 s at each set point (assumed), the 1 Hz filter (from
5.2.2).

**Cable forces of the simulation.**  The bench log's tensions are each cable's preload
plus its own eq. (5.13) force (the model the procedure of 5.2.2 fits); the assembled cable
pair has F_1 + F_2 = 2 T_p and cannot carry two independent friction forces.  The
simulated tensions are therefore that measurement model (:func:`bench_tensions`)
evaluated on the *simulated* joint angle and sliding velocity, with each cable's rest
tension read from the log and the identified a referred to it (the mean removal of 5.2.2
shifts the a's by mean(F) - F_rest, :class:`BenchIdentification`).  The bushing element
is not in the drive simulation: with the Table 5.3 coefficients it is an active element
(:func:`bushing_power`: its power (F_a1 - F_a2) v_j is negative for v_j < 0 over the whole
range; with ``bushing=True`` the drive run left the joint range at the end of the second
move when this study was built).  Its load on the motor, N_t (F_a1 - F_a2), is about 0.3 %
of the motor torque (``share_bushing``).

The feed-forward study of section 6.2 on this bench is
:mod:`cdhr_design.analysis.gear_joint_feedforward`.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import InputError, SolverError
from ..identification import Log, identify_bushing, identify_harmonic
from ..identification import bench as bench_logs
from ..identification.bushing import preprocess
from ..identification.result import FitResult
from ..models.friction import BUSHING_COEFFS, bushing_force, harmonic_drive_torque
from ..models.robots import build, chain_of, state_at
from ..params import BushingFriction, Robot, load_robot
from ..results import Check, Result, Status
from ..simulation import SimulationError, simulate_sampled

__all__ = ["COEFFS", "PUBLISHED", "REST_BAND_M_S", "SETPOINTS_RAD", "BenchComparison",
           "BenchIdentification", "bench_reference", "bench_tensions", "bushing_power",
           "gear_joint_bench_study", "identify_bench", "rest_state"]

#: set points [rad] (assumed; three set points over the range of 5.1.2, from 5.2.2)
SETPOINTS_RAD = (0.9, -0.9, 0.0)
#: trapezoid speed [rad/s], acceleration [rad/s^2], dwell [s] (assumed)
SPEED_RAD_S, ACCEL_RAD_S2, DWELL_S = 0.05, 0.05, 5.0
#: low-pass cut-off of the procedure [Hz] (from 5.2.2)
CUTOFF_HZ = 1.0
#: coefficients of eq. (5.13) per cable, Table 5.3's order
COEFFS = BUSHING_COEFFS
#: Table 5.2 (alpha [N m], beta [s/rad]) and Table 5.3 (cable 1, cable 2), value and
#: 95 % half-width, SI
PUBLISHED = {
    "alpha": (77.7e-3, 1.9e-3), "beta": (20e-3, 4e-3),
    "cable1.a1": (60.60, 5e-2), "cable2.a1": (-15.11, 6e-2),
    "cable1.a2": (4.35, 5e-2), "cable2.a2": (43.24, 1e-1),
    "cable1.b11": (-0.7088, 1e-3), "cable2.b11": (-1.411, 2e-3),
    "cable1.b12": (1.283, 5e-3), "cable2.b12": (0.966, 3e-3),
    "cable1.b21": (-1.5211, 2e-3), "cable2.b21": (-1.066, 3e-3),
    "cable1.b22": (0.9346, 2e-3), "cable2.b22": (-0.104, 3e-3),
    "cable1.c1": (-0.1524, 3e-4), "cable2.c1": (-0.0289, 3e-4),
    "cable1.c2": (-0.04185, 2e-4), "cable2.c2": (-0.0254, 7e-4),
}
#: dead band of the sliding direction in the simulated tensions [m/s] (assumed: 1 % of
#: the peak sliding speed r v_max = 3.25 mm/s); eq. (5.13) is 0 at rest
REST_BAND_M_S = 3.25e-5


# -- eq. (5.13) on the bench -------------------------------------------------------------
def _coef_vector(bf: BushingFriction, cable: int) -> np.ndarray:
    return np.array([float(getattr(bf, c)[cable - 1]) for c in COEFFS])


def _tension_function(n: int) -> ca.Function:
    """CasADi (T, q, v_s, p(8)) -> tension F solving F = T + F_a(F, q, v_s), eq. (5.13),
    and its Jacobian dF/dp, mapped over n samples."""
    T, q, v, p = ca.MX.sym("T"), ca.MX.sym("q"), ca.MX.sym("v"), ca.MX.sym("p", 8)
    kw = dict(zip(COEFFS, ca.vertsplit(p), strict=True))
    f0 = bushing_force(0.0, q, v, **kw)
    slope = bushing_force(1.0, q, v, **kw) - f0        # F_a = f0 + slope F (linear in F)
    F = (T + f0) / (1 - slope)
    fun = ca.Function("bench_tension", [T, q, v, p], [F, ca.jacobian(F, p)])
    return fun.map(n)


def bench_tensions(bf: BushingFriction, preload, q, v_s, *, cov=None, dof: int | None = None,
                   residual_std=(0.0, 0.0)):
    """Cable tensions of the bench in the measurement model of 5.2.2 [N]: each cable
    carries its mean ``preload[k]`` plus its friction eq. (5.13), F = T + F_a(F, q, v_s)
    (cable 1 slides with v_s, cable 2 against it; 0 at rest).

    Parameters
    ----------
    bf : the eq. (5.13) coefficients (a [N], b [-], c [rad])
    preload : (2,) mean tension of each cable [N]
    q : (N,) joint angle [rad]; v_s : (N,) sliding velocity of cable 1 [m/s]
    cov : optional (16, 16) covariance of ``cable1.*, cable2.*`` in :data:`COEFFS` order
    dof : degrees of freedom of the fit (Student t of the band)
    residual_std : per-cable residual standard deviation of the fit [N] (the band is then
        a prediction band: parameter covariance and residual scatter)

    Returns
    -------
    (F, half) : (N, 2) tensions [N] and the 95 % half-width of each [N] (zeros without
    ``cov``).
    """
    from scipy import stats

    q, v = np.asarray(q, float).ravel(), np.asarray(v_s, float).ravel()
    if q.shape != v.shape:
        raise InputError(f"bench_tensions: q and v_s differ in length ({q.size}, {v.size})")
    fun = _tension_function(q.size)
    out, half = np.zeros((q.size, 2)), np.zeros((q.size, 2))
    tq = stats.t.ppf(0.975, dof) if dof else 1.96
    for k in (1, 2):
        sgn = 1.0 if k == 1 else -1.0
        F, jac = fun(float(preload[k - 1]), q[None, :], sgn * v[None, :], _coef_vector(bf, k))
        out[:, k - 1] = np.asarray(F).ravel()
        if cov is not None:
            jm = np.asarray(jac).reshape(8, -1, order="F").T
            c = np.asarray(cov)[8 * (k - 1):8 * k, 8 * (k - 1):8 * k]
            var = np.einsum("ij,jk,ik->i", jm, c, jm) + residual_std[k - 1] ** 2
            half[:, k - 1] = tq * np.sqrt(np.maximum(var, 0.0))
    return out, half


def bushing_power(bf: BushingFriction, q, *, tension: float = 300.0, speed: float = 1e-3):
    """Power of the assembled bushing element (F_a1 - F_a2) v_j [W] at joint angles ``q``
    [rad], both cables at ``tension`` [N], sliding at +-``speed`` [m/s]: (N, 2) columns
    for v_j > 0 and v_j < 0.  A friction dissipates (>= 0); eq. (5.13)."""
    q = np.asarray(q, float).ravel()
    out = np.zeros((q.size, 2))
    for j, v in enumerate((speed, -speed)):
        for i, qq in enumerate(q):
            fa1 = float(bushing_force(tension, qq, v, **dict(zip(COEFFS, _coef_vector(bf, 1),
                                                                 strict=True))))
            fa2 = float(bushing_force(tension, qq, -v, **dict(zip(COEFFS, _coef_vector(bf, 2),
                                                                  strict=True))))
            out[i, j] = (fa1 - fa2) * v
    return out


# -- identification pipeline -------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class BenchIdentification:
    """Logs, fits and parameter sets of the bench pipeline (SI).

    Attributes
    ----------
    harmonic_log, bushing_log : the simulated logs (``BenchLog``, truth inside)
    harmonic, bushing : the fits (Tables 5.2, 5.3)
    identified : parameter set with both identified frictions, as ``cdhr identify --out``
        writes it: each a referred to the cable's rest tension, a + mean(F) - F_rest, as
        Table 5.3's are (the fit's own a's are relative to the mean tension the procedure
        removes); the set a model that starts and stops at rest needs
    referenced : the same set (the name the study's simulation and feed-forward use)
    rest_tension, mean_tension : (2,) rest and mean tension of each cable in the log [N]
    truth : the law the logs were made with (Table 5.2, Table 5.3, preload T_p)
    """

    harmonic_log: object
    bushing_log: object
    harmonic: FitResult
    bushing: FitResult
    identified: Robot
    referenced: Robot
    rest_tension: np.ndarray
    mean_tension: np.ndarray
    truth: Robot

    @property
    def truth_values(self) -> dict[str, float]:
        """True value of every identified parameter as the fit defines it (SI; the a's
        shifted by the mean removal, ``bushing_bench``)."""
        return {**self.harmonic_log.truth, **self.bushing_log.truth}


def identify_bench(robot: Robot | str = "gear_joint_bench", *, seed: int = 0,
                   noise: float = 1.0) -> BenchIdentification:
    """simulate-bench harmonic|bushing, identify harmonic|bushing, identified parameter set.

    Parameters
    ----------
    robot : the bench parameter set (default ``gear_joint_bench``)
    seed : noise seed of the logs; noise : scale of the CLI's default sensor noise [-]

    Raises
    ------
    InputError
        If the set is not a one-joint bench with both friction tables.
    """
    base = load_robot(robot) if isinstance(robot, str) else robot
    if base.n_joints != 1 or base.bushing_friction is None or base.harmonic_friction is None:
        raise InputError(f"gear-joint bench: {base.name} is not a one-joint set with "
                         "[harmonic_friction] and [bushing_friction] (use gear_joint_bench)")
    hlog = bench_logs.harmonic_bench(base, seed=seed, speed_noise=0.2 * noise,
                                     torque_noise=3e-3 * noise)
    blog = bench_logs.bushing_bench(base, setpoints=SETPOINTS_RAD, vmax=SPEED_RAD_S,
                                    amax=ACCEL_RAD_S2, dwell=DWELL_S, seed=seed,
                                    force_noise=2.0 * noise)
    fit_h = identify_harmonic([Log("simulated harmonic bench", hlog.columns)],
                              damping=float(base.motor.damping[0]))
    fit_b = identify_bushing([Log("simulated bushing bench", blog.columns)])
    # the export refers a1, a2 to the rest tension (Table 5.3's reference)
    identified = fit_b.to_params(fit_h.to_params(base))
    tension = fit_b.data["tension"]
    if tension["rest_N"] is None:
        raise InputError(f"gear-joint bench: the simulated log of {base.name} has no rest "
                         "to refer the offsets to")
    f_rest, f_mean = np.asarray(tension["rest_N"]), np.asarray(tension["mean_N"])
    return BenchIdentification(hlog, blog, fit_h, fit_b, identified, identified, f_rest,
                               f_mean, base)


# -- the drive on the logged trajectory ---------------------------------------------------
def bench_reference(log_cols: dict, robot: Robot, rate: float):
    """Joint and motor references at the simulation instants from the log's (noise-free)
    angle and actuator-velocity columns: q [rad], qdot [rad/s], theta_m [rad], omega_m
    [rad/s], alpha_m [rad/s^2]."""
    t_log = log_cols["time_s"]
    t = np.arange(int(round(t_log[-1] * rate))) / rate
    q = np.interp(t, t_log, log_cols["angle_rad"])
    v = np.interp(t, t_log, log_cols["velocity_m_s"])
    r = float(robot.routing.coupling[0, 0])
    n_t = float(robot.transmission_ratio[0])
    qd = v / (r * np.cos(q))                              # v = J_l qdot, eq. (5.8)
    theta = r * np.sin(q) / n_t                           # L = r sin q, eq. (5.7)
    omega = v / n_t
    return t, q, qd, theta, omega, np.gradient(omega, t)


def _drive_controller(robot: Robot, rate: float, bandwidth: float = 60.0) -> ca.Function:
    """The driver's position mode (PID on the motor angle, the motor angle integrated
    from the measured speed) with the identified harmonic-drive friction eq. (5.1), c_m
    omega and J_m alpha as feed-forward; gains from the motor inertia and ``bandwidth``
    [rad/s] (assumed; EPOS4 position-loop gains are not in Table A.5)."""
    dt = 1.0 / rate
    m, hf = robot.motor, robot.harmonic_friction
    jm, cm = float(robot.motor_inertia[0]), float(m.damping[0])
    kp, kd = jm * bandwidth ** 2, 2 * jm * bandwidth
    ki = kp * bandwidth / 10
    z, y, ref = ca.SX.sym("z", 2), ca.SX.sym("y", 1), ca.SX.sym("r", 3)
    e = ref[0] - z[0]
    ff = cm * ref[1] - harmonic_drive_torque(ref[1], alpha=float(hf.alpha[0]),
                                             beta=float(hf.beta[0])) + jm * ref[2]
    u = kp * e + kd * (ref[1] - y[0]) + ki * z[1] + ff
    tau_max = float(m.torque_constant[0] * robot.driver.current_max[0])
    u = ca.fmin(ca.fmax(u, -tau_max), tau_max)
    return ca.Function("drive", [z, y, ref, ca.SX.sym("w", 0)],
                       [ca.vertcat(z[0] + dt * y[0], z[1] + dt * e), u, e])


def rest_state(system, robot: Robot, q0: float) -> np.ndarray:
    """State at rest at ``q0`` [rad] with the cables stretched to hold the gravity torque
    (dF = g(q0) / J_l(q0), eqs. (5.5), (5.8); the Kelvin element relaxed)."""
    x0 = state_at(system, [q0])
    r = float(robot.routing.coupling[0, 0])
    dF = float(chain_of(robot).gravity_fn(np.array([q0]))) / (r * np.cos(q0))
    mat = robot.cable_material
    x0[system.state_index("cables.dq1[0]")] = dF / mat.K1
    x0[system.state_index("cables.dq2[0]")] = dF / mat.K3
    return x0


def _events(t: np.ndarray, v: np.ndarray, band: float) -> tuple[np.ndarray, np.ndarray]:
    """Times where the sliding direction (sign of v outside the dead band) changes, and
    the direction after each change."""
    d = np.where(v > band, 1, np.where(v < -band, -1, 0))
    k = np.flatnonzero(np.diff(d) != 0) + 1
    return t[k], d[k]


def _mean(t, y, a, b):
    m = (t >= a) & (t < b)
    return y[m].mean(axis=0) if m.any() else np.full(y.shape[1:], np.nan)


@dataclass(frozen=True, eq=False)
class BenchComparison(Result):
    """Figs. 5.7, 5.8 as numbers: the identified bench model against the log.

    Attributes
    ----------
    pipeline : BenchIdentification
    t : (N,) simulation instants [s]
    q_log, qd_log : logged angle [rad] and its numerical derivative [rad/s] at ``t``
    q_sim, qd_sim : simulated joint angle [rad] and velocity [rad/s]
    F_log : (N, 2) logged tensions [N]; F_sim, F_half : simulated tensions and the 95 %
        prediction half-width [N]
    events_log, events_sim : times of the logged and simulated direction changes [s]
    jumps_log, jumps_sim : (E, 2) force jumps at the logged events [N]
    t_shift : (E,) simulated minus logged time of each force jump [s]
    coverage : per-cable fraction of the usable filtered log samples inside the band [-]
    rms_error, rms_error_steady, max_error_reversal : per-cable force errors [N] (whole
        run against the raw log, away from the events, within 0.5 s of an event)
    angle_rms, velocity_rms : angle [rad] and velocity [rad/s] RMS errors
    share_harmonic, share_bushing : RMS of the harmonic-drive friction torque and of the
        sliding-cable load N_t (F_a1 - F_a2) over the RMS motor torque, moving samples [-]
    dissipated_harmonic : energy the harmonic-drive friction dissipates [J]
    energy_residual : stored + dissipated - supplied energy of the run, over supplied [-]
    bushing_power_min : most negative power of the bushing element with the truth [W]
    switches_no_band : direction changes of the simulated joint without the dead band
        :data:`REST_BAND_M_S` (the log has ``len(events_log)``): the spurious reversals
        "even if the joint velocity is almost zero" that 5.2.2 blames for T_shift
    """

    pipeline: BenchIdentification
    t: np.ndarray
    q_log: np.ndarray
    qd_log: np.ndarray
    q_sim: np.ndarray
    qd_sim: np.ndarray
    F_log: np.ndarray
    F_sim: np.ndarray
    F_half: np.ndarray
    events_log: np.ndarray
    events_sim: np.ndarray
    jumps_log: np.ndarray
    jumps_sim: np.ndarray
    t_shift: np.ndarray
    coverage: np.ndarray
    rms_error: np.ndarray
    rms_error_steady: np.ndarray
    max_error_reversal: np.ndarray
    angle_rms: float
    velocity_rms: float
    share_harmonic: float
    share_bushing: float
    dissipated_harmonic: float
    energy_residual: float
    bushing_power_min: float
    switches_no_band: int = 0

    def checks(self) -> tuple[Check, ...]:
        """The log inside the identified model's 95 % band (>= 95 % of the usable filtered
        samples, each cable) and the energy balance of the run (<= 1e-3)."""
        return (*(Check(f"cable {k + 1} log inside 95 % band", 0.95, float(self.coverage[k]),
                        "-", ">=") for k in range(2)),
                Check("energy balance residual", 1e-3, abs(self.energy_residual), "-"))

    @property
    def status(self) -> Status:
        """``PASSED`` when every check passes."""
        return Status.PASSED if all(c.passed for c in self.checks()) else Status.FAILED

    def parameter_rows(self) -> list[tuple]:
        """(name, unit, published, published half-width, truth of the fit, identified,
        identified half-width, rest-referenced value) for every parameter (SI)."""
        rows = []
        truth = self.pipeline.truth_values
        ref = self.pipeline.referenced.bushing_friction
        for fit in (self.pipeline.harmonic, self.pipeline.bushing):
            for i, name in enumerate(fit.names):
                pub, pub_h = PUBLISHED[name]
                val = fit.value(name)
                if "." in name:
                    cable, coef = name.split(".")
                    refd = float(getattr(ref, coef)[int(cable[-1]) - 1])
                else:
                    refd = val
                rows.append((name, fit.units[i], pub, pub_h, truth[name], val,
                             fit.half_width(name), refd))
        return rows

    def table(self) -> str:
        """Identified parameters beside Tables 5.2/5.3 and the sim-vs-log errors."""
        rows = [f"{'parameter':12s} {'unit':>5s} {'published':>10s} {'+-95%':>8s} "
                f"{'log truth':>10s} {'ours':>10s} {'+-95%':>8s} {'ours, rest':>10s}"]
        for name, unit, pub, ph, tv, val, h, refd in self.parameter_rows():
            f = 1e3 if name == "alpha" else 1.0
            u = "mN m" if name == "alpha" else unit
            rows.append(f"{name:12s} {u:>5s} {f * pub:10.4g} {f * ph:8.2g} {f * tv:10.4g} "
                        f"{f * val:10.4g} {f * h:8.2g} {f * refd:10.4g}")
        rows.append("(log truth: what the fit estimates, Table 5.3's a shifted by the mean "
                    "removal of 5.2.2; ours, rest: a referred to the rest tension, "
                    "comparable with Table 5.3; tolerance: the 95 % half-width)")
        rows.append(f"rest tension {self.pipeline.rest_tension[0]:.2f} / "
                    f"{self.pipeline.rest_tension[1]:.2f} N, mean tension "
                    f"{self.pipeline.mean_tension[0]:.2f} / "
                    f"{self.pipeline.mean_tension[1]:.2f} N (cable 1 / 2)")
        rows.append(f"{'sim vs log':28s} {'cable 1':>9s} {'cable 2':>9s}")
        for label, arr in (("force RMS, whole run [N]", self.rms_error),
                           ("force RMS, away from jumps [N]", self.rms_error_steady),
                           ("force max at reversals [N]", self.max_error_reversal),
                           ("log inside 95 % band [%]", 100 * self.coverage)):
            rows.append(f"{label:28s} {arr[0]:9.3g} {arr[1]:9.3g}")
        rows.append(f"angle RMS {1e3 * self.angle_rms:.3g} mrad, velocity RMS "
                    f"{1e3 * self.velocity_rms:.3g} mrad/s")
        rows.append("force jumps at the logged direction changes [N] and T_shift [s]:")
        for k, te in enumerate(self.events_log):
            rows.append(f"  t = {te:6.2f} s  log {self.jumps_log[k, 0]:+7.1f} "
                        f"{self.jumps_log[k, 1]:+7.1f}  sim {self.jumps_sim[k, 0]:+7.1f} "
                        f"{self.jumps_sim[k, 1]:+7.1f}  T_shift {self.t_shift[k]:+.3f} s")
        rows.append(f"T_shift includes the dead band {1e3 * REST_BAND_M_S:.3g} mm/s of the "
                    f"sliding direction; without it the simulated joint changes direction "
                    f"{self.switches_no_band} times (log: {len(self.events_log)})")
        rows.append(f"friction share of the motor torque (RMS, moving): harmonic drive "
                    f"{100 * self.share_harmonic:.1f} %, sliding cables "
                    f"{100 * self.share_bushing:.2f} %")
        rows.append(f"harmonic-drive friction dissipated {self.dissipated_harmonic:.4g} J; "
                    f"energy residual {self.energy_residual:.1e}; bushing element with "
                    f"Table 5.3: least power {self.bushing_power_min:.3g} W (active)")
        return "\n".join(rows)

    def to_dict(self) -> dict:
        """Numbers of the comparison (SI)."""
        return {"status": self.status.value,
                "parameters": {r[0]: {"unit": r[1], "published": r[2],
                                      "published_half_width": r[3], "truth": r[4],
                                      "identified": r[5], "half_width": r[6],
                                      "rest_referenced": r[7]}
                               for r in self.parameter_rows()},
                "rms_error_N": self.rms_error, "rms_error_steady_N": self.rms_error_steady,
                "max_error_reversal_N": self.max_error_reversal,
                "coverage": self.coverage, "angle_rms_rad": self.angle_rms,
                "velocity_rms_rad_s": self.velocity_rms, "events_log_s": self.events_log,
                "jumps_log_N": self.jumps_log, "jumps_sim_N": self.jumps_sim,
                "t_shift_s": self.t_shift, "share_harmonic": self.share_harmonic,
                "share_bushing": self.share_bushing,
                "dissipated_harmonic_J": self.dissipated_harmonic,
                "energy_residual": self.energy_residual,
                "bushing_power_min_W": self.bushing_power_min,
                "switches_no_band": self.switches_no_band,
                "checks": {c.name: c.to_dict() for c in self.checks()}}

    def plot(self, path=None, **kw):
        """Fig. 5.8: forces, angle and velocity, simulation against log
        (:func:`cdhr_design.plotting.gear_joint.plot_bench`)."""
        from ..plotting.gear_joint import plot_bench

        return plot_bench(self, path=path, **kw)


def gear_joint_bench_study(robot: Robot | str = "gear_joint_bench", *, seed: int = 0,
                           rate: float = 500.0, substeps: int = 2,
                           pipeline: BenchIdentification | None = None) -> BenchComparison:
    """The bench of 5.2.2 identified from its logs and simulated on its trajectory.

    Parameters
    ----------
    robot : bench parameter set; seed : log noise seed
    rate : drive and recording rate [Hz]; substeps : Rosenbrock steps per sample
    pipeline : a :func:`identify_bench` result to reuse

    Returns
    -------
    BenchComparison

    Raises
    ------
    SolverError
        If the drive simulation diverges.

    Examples
    --------
    >>> res = gear_joint_bench_study()  # doctest: +SKIP
    >>> res.coverage.min() >= 0.95  # doctest: +SKIP
    True
    """
    pipe = pipeline or identify_bench(robot, seed=seed)
    ident, cols = pipe.referenced, pipe.bushing_log.columns
    system = build(ident, actuator="torque_mode", bushing=False)
    t, q_ref, qd_ref, theta, omega, acc = bench_reference(cols, ident, rate)
    outs = ["chain.q", "chain.qdot", "chain.v_j", "actuator.torque", "actuator.speed",
            "friction.torque"]
    try:
        run = simulate_sampled(system, _drive_controller(ident, rate), len(t) / rate,
                               x0=rest_state(system, ident, q_ref[0]), z0=[theta[0], 0.0],
                               references=np.column_stack([theta, omega, acc]),
                               measurements=["actuator.speed"], rate=rate,
                               substeps=substeps, outputs=outs)
    except SimulationError as exc:
        raise SolverError(f"gear-joint bench drive simulation: {exc}") from None
    res = run.result
    q_sim, qd_sim = res.output("chain.q")[:-1], res.output("chain.qdot")[:-1]
    vj = res.output("chain.v_j")[:-1]
    fit = pipe.bushing
    f_log = np.column_stack([np.interp(t, cols["time_s"], cols[f"force{k}_N"]) for k in (1, 2)])
    pre = preprocess(Log("bench", cols), CUTOFF_HZ)
    preload = pipe.rest_tension
    resid = [float(np.std(fit.data[f"cable{k}"]["force"] - fit.data[f"cable{k}"]["fitted"]))
             for k in (1, 2)]
    names = [f"cable{k}.{c}" for k in (1, 2) for c in COEFFS]
    idx = [fit.names.index(n) for n in names]
    cov = fit.covariance[np.ix_(idx, idx)]
    vs = np.where(np.abs(vj) > REST_BAND_M_S, vj, 0.0)
    f_sim, half = bench_tensions(ident.bushing_friction, preload, q_sim, vs, cov=cov,
                                 dof=fit.dof, residual_std=resid)
    # the 95 % band against the filtered log on the samples the procedure uses
    fs_pre = np.column_stack([np.interp(pre["t"], t, f_sim[:, k]) for k in (0, 1)])
    hs_pre = np.column_stack([np.interp(pre["t"], t, half[:, k]) for k in (0, 1)])
    use = pre["use"] & (pre["t"] < t[-1])
    coverage = np.array([np.mean(np.abs(pre[f"F{k + 1}"][use] - fs_pre[use, k])
                                 <= hs_pre[use, k]) for k in (0, 1)])
    # events, jumps, T_shift
    ev_log, _ = _events(cols["time_s"], cols["velocity_m_s"], 0.0)
    ev_sim, _ = _events(t, vj, REST_BAND_M_S)
    win, gap = 0.5, 0.2
    jl, js, shift = [], [], []
    for te in ev_log:
        near = ev_sim[np.abs(ev_sim - te) < 2.0]
        ts = float(near[np.argmin(np.abs(near - te))]) if near.size else np.nan
        shift.append(ts - te)
        jl.append(_mean(t, f_log, te + gap, te + gap + win) - _mean(t, f_log, te - gap - win,
                                                                    te - gap))
        js.append(_mean(t, f_sim, te + gap, te + gap + win) - _mean(t, f_sim, te - gap - win,
                                                                    te - gap))
    err = f_sim - f_log
    near_ev = np.min(np.abs(t[:, None] - ev_log[None, :]), axis=1) < win
    steady = np.min(np.abs(t[:, None] - ev_log[None, :]), axis=1) > 1.0 / CUTOFF_HZ
    qd_log = np.gradient(q_ref, t)            # the text differentiates the angle numerically
    # the friction's share of the actuator load
    tau_m = res.output("actuator.torque")[:-1]
    tau_hd = res.output("friction.torque")[:-1]
    omega_m = res.output("actuator.speed")[:-1]
    n_t = float(ident.transmission_ratio[0])
    moving = np.abs(omega) > 0.05 * np.abs(omega).max()
    fa = f_sim - np.asarray(preload)[None, :]
    rms = np.sqrt(np.mean(tau_m[moving] ** 2))
    share_h = float(np.sqrt(np.mean(tau_hd[moving] ** 2)) / rms)
    share_b = float(np.sqrt(np.mean((n_t * (fa[moving, 0] - fa[moving, 1])) ** 2)) / rms)
    dt = 1.0 / rate
    dissipated_h = float(np.sum(-tau_hd * omega_m) * dt)
    stored = res.energy[-1] - res.energy[0]
    supplied, dissipated = res.supplied_energy[-1], res.dissipated_energy[-1]
    residual = float((stored + dissipated - supplied) / max(abs(supplied), 1e-12))
    power = bushing_power(pipe.truth.bushing_friction, np.linspace(-0.9, 0.9, 19))
    return BenchComparison(
        pipeline=pipe, t=t, q_log=q_ref, qd_log=qd_log, q_sim=q_sim, qd_sim=qd_sim,
        F_log=f_log, F_sim=f_sim, F_half=half, events_log=ev_log, events_sim=ev_sim,
        jumps_log=np.array(jl), jumps_sim=np.array(js), t_shift=np.array(shift),
        coverage=coverage, rms_error=np.sqrt(np.mean(err ** 2, axis=0)),
        rms_error_steady=np.sqrt(np.mean(err[steady] ** 2, axis=0)),
        max_error_reversal=np.abs(err[near_ev]).max(axis=0),
        angle_rms=float(np.sqrt(np.mean((q_sim - q_ref) ** 2))),
        velocity_rms=float(np.sqrt(np.mean((qd_sim - qd_log) ** 2))),
        share_harmonic=share_h, share_bushing=share_b, dissipated_harmonic=dissipated_h,
        energy_residual=residual, bushing_power_min=float(power.min()),
        switches_no_band=int(_events(t, vj, 0.0)[0].size))
