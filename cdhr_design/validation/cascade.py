"""The cascade controller of Fig. 3.10 as a discrete controller for the simulator.

Every sample (200 Hz, zero-order hold as on the real-time target):

1. sensors: joint angles and velocity estimates from the encoders, cable tensions from
   the force sensors (:class:`~.hardware.Sensors`);
2. outer loop (eq. (3.16) as printed, u = dF,
   :func:`~cdhr_design.synthesis.outer.pd_gravity_force`): dF_ref = J_l^-T (g(q) -
   tau_pulley(q)) + K_P (q_d - q) - K_D J_l^T qdot, K_P [N/rad], K_D [N s/m] (B.13's units are not
   given; this is the reading in which 3.16 is dimensionally consistent, and the
   joint-space reading tau = g + K_P e - K_D qdot [N m/rad] with B.13's numbers makes the
   cascade unstable on the two-link rig: the outer loop at ~16 rad/s against an inner
   force loop of about the same bandwidth, measured); a passive pulley pair already
   supplies tau_pulley (xi = J_l^T dF, 2.34); a planned path may add a force
   feed-forward dF_ff (the planned cable forces the law does not already produce,
   :func:`~cdhr_design.trajectory.closed_loop.plan_feedforward`);
3. inner loops: e = dF_ref - dF_measured through each joint's discrete H-infinity
   controller, u in per mille of the rated torque k_m i_n (the EPOS4 torque unit);
4. feed-forward (section 3.3: "friction and the disturbance induced by the joint velocity
   are compensated in feed-forward"): the screw-nut friction eq. (2.22) at the reference motor
   speed omega_r = (J_l qdot_d) / N_t with the measured tensions (smoothed sign, width
   ``friction_band``), or for a harmonic-drive robot (chapter 5) the friction eq. (5.1)
   alpha atan(beta omega_r) (already smooth), and the viscous torque c_m omega_r that
   makes the nut follow the joint (the d_a disturbance of Fig. 3.5);
   with ``bushing_feedforward`` (section 6.2, a chapter 5 robot) the force reference also
   gets the sliding-cable friction of eq. (5.13) the bushings will take away,
   F_a1(F_1, q_d, v_d) - F_a2(F_2, q_d, -v_d), passive reading, at the reference sliding
   velocity v_d = J_l(q_d) qdot_d (eq. (5.8)) with the measured tensions and the
   direction tanh(v_d / ``bushing_band``);
5. the motor torque command u k_m i_n / 1000 + feed-forward, clipped at k_m i_max when
   the current limit is on.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..models.friction import (
    BUSHING_COEFFS,
    harmonic_drive_torque,
    passive_bushing_force,
    screw_nut_torque,
)
from ..models.robots import chain_of
from ..models.routing import jacobian_for
from ..synthesis.outer import pd_gravity_force
from .design import CascadeDesign, ValidationError, joint_numbers
from .hardware import HardwareModel, Sensors

#: tanh width of the 5.13 feed-forward's sliding direction as a fraction of each cable
#: pair's peak reference sliding speed [-] (the bench's rule: 5e-4 m/s at 3.3 mm/s; ASSUMED)
BAND_FRACTION = 0.15


def sliding_band(robot, trajectory, fraction: float = BAND_FRACTION,
                 points: int = 400) -> tuple[float, ...]:
    """Per cable pair ``fraction`` of the peak reference sliding speed |J_l(q_d) qdot_d|
    (eq. (5.8)) over ``trajectory`` [m/s], sampled at ``points`` instants: the widths
    ``CascadeDesign.bushing_band`` of the 5.13 feed-forward for that move."""
    jl = jacobian_for(robot)
    n = robot.n_joints
    ref = trajectory.samples(np.linspace(0.0, trajectory.duration, points))
    v = np.array([np.asarray(jl(r[:n]), float) @ r[n:2 * n] for r in ref])
    peak = np.max(np.abs(v), axis=0)
    return tuple(float(fraction * max(p, 1e-9)) for p in peak)


def _table(x, theta: np.ndarray, value: np.ndarray):
    """np.interp(x, theta, value) as a CasADi expression: linear between the points,
    constant beyond the ends (a sum of ramps)."""
    theta, value = np.asarray(theta, float), np.asarray(value, float)
    slopes = np.diff(value) / np.diff(theta)
    out = value[0] + slopes[0] * (ca.fmin(ca.fmax(x, theta[0]), theta[1]) - theta[0])
    for k in range(1, len(slopes)):
        out += slopes[k] * (ca.fmin(ca.fmax(x, theta[k]), theta[k + 1]) - theta[k])
    return out


class CascadeController:
    """Discrete cascade controller (simulator protocol: ``measurements``, ``reset``,
    ``step``); the reference is ``[q_d (n), qdot_d (n), dF_ff (n)]`` [rad, rad/s, N]
    (a reference of 2n values has no force feed-forward).

    The whole control step -- sensors, outer law, inner controllers, feed-forward,
    clip -- is one CasADi Function (:attr:`function`), evaluated sample by sample by
    :meth:`step` or composed with the plant over a whole run by
    :func:`~cdhr_design.simulation.sampled.simulate_sampled`.
    """

    measurements = ("chain.q", "chain.qdot", "cables.F1", "cables.F2")

    def __init__(self, design: CascadeDesign, hardware: HardwareModel | None = None,
                 friction_band: float = 1.0):
        self.design = design
        self.hw = hardware or HardwareModel()
        r = design.robot
        self.n = r.n_joints
        self.chain = chain_of(r)
        self.jl = jacobian_for(r)
        self.sensors = Sensors(self.hw, r, 1.0 / design.rate)
        m = r.motor
        self.k_m = np.asarray(m.torque_constant, float) * np.ones(self.n)
        self.scale = self.k_m * np.asarray(m.nominal_current, float) * np.ones(self.n) / 1000
        self.tau_max = self.k_m * np.asarray(r.driver.current_max, float) * np.ones(self.n)
        self.c_m = np.asarray(m.damping, float) * np.ones(self.n)
        self.n_t = np.asarray(r.transmission_ratio, float) * np.ones(self.n)
        self.band = friction_band
        s = r.screw
        self._fric = None
        if r.actuator_friction == "screw_nut" and design.friction_feedforward:
            self._fric = dict(mean_diameter=ca.DM(s.mean_diameter * np.ones(self.n)),
                              friction_angle=s.friction_angle, lead_angle=s.lead_angle,
                              gear_ratio=ca.DM(m.gear_ratio * np.ones(self.n)))
        self._harmonic = None
        if r.actuator_friction == "harmonic" and design.friction_feedforward:
            h = r.harmonic_friction
            self._harmonic = dict(alpha=ca.DM(np.asarray(h.alpha, float) * np.ones(self.n)),
                                  beta=ca.DM(np.asarray(h.beta, float) * np.ones(self.n)))
        self._bushing = None
        if design.bushing_feedforward:
            bf = r.bushing_friction
            self._bushing = [{k: float(np.asarray(getattr(bf, k), float)[c])
                              for k in BUSHING_COEFFS} for c in (0, 1)]
        self.n_inner = int(sum(c.order for c in design.inner))
        #: controller state: inner-controller states, last measured angles, started flag
        self.nz = self.n_inner + self.n + 1
        self.function = self._build()
        self._z0 = np.zeros(self.nz)
        self.reset()

    # -- the control law as CasADi expressions ------------------------------------------
    def _gravity(self, q):
        d = self.design
        grav = ca.SX.zeros(self.n)
        if d.gravity_compensation:
            grav = self.chain.gravity_fn(q)
            numbers = joint_numbers(d.robot)
            for j, (theta, torque) in d.pulleys.items():
                i = numbers.index(j)
                grav[i] -= _table(q[i], theta, torque)
        return grav

    def force_reference_expr(self, q, qdot, q_d):
        """Cable force references dF_ref [N] of the outer law, eq. (3.16), CasADi
        (:func:`~cdhr_design.synthesis.outer.pd_gravity_force` in the design's reading,
        with the gravity torque less what the pulley pairs supply).

        ``outer_reading="cable"`` (default): 3.16 as printed, u = dF,
        dF_ref = J_l^-T (g(q) - tau_pulley(q)) + K_P (q_d - q) - K_D J_l^T qdot with K_P
        [N/rad] and K_D [N s/m]; ``"joint"``: tau = g - tau_pulley + K_P (q_d - q)
        - K_D qdot in joint space [N m/rad, N m s/rad], dF_ref = J_l^-T tau.
        """
        d = self.design
        return pd_gravity_force(d.outer, q, qdot, q_d, self._gravity(q), self.jl(q),
                                reading=d.outer_reading)

    def feedforward_expr(self, q, qdot_d, F1, F2):
        """Motor torque feed-forward [N m] (friction and viscous terms), CasADi."""
        omega = (self.jl(q) @ qdot_d) / ca.DM(self.n_t)
        ff = ca.SX.zeros(self.n)
        if self.design.velocity_feedforward:
            ff += ca.DM(self.c_m) * omega
        if self._fric is not None:
            ff -= screw_nut_torque(omega, F1, F2, smoothing=self.band, **self._fric)
        if self._harmonic is not None:
            ff -= harmonic_drive_torque(omega, **self._harmonic)
        return ff

    def bushing_feedforward_expr(self, q_d, qdot_d, F1, F2):
        """Force-reference feed-forward of the sliding-cable friction [N], eq. (5.13),
        CasADi: per joint F_a1(F_1, q_d, v_d) - F_a2(F_2, q_d, -v_d) (passive reading,
        :func:`~cdhr_design.models.friction.passive_bushing_force`), v_d = J_l(q_d) qdot_d
        [m/s]; zero without ``design.bushing_feedforward``."""
        if self._bushing is None:
            return ca.SX.zeros(self.n)
        v_d = self.jl(q_d) @ qdot_d
        w = np.broadcast_to(np.asarray(self.design.bushing_band, float), (self.n,))
        c1, c2 = self._bushing
        return ca.vertcat(*[
            passive_bushing_force(F1[i], q_d[i], v_d[i], smoothing=float(w[i]), **c1)
            - passive_bushing_force(F2[i], q_d[i], -v_d[i], smoothing=float(w[i]), **c2)
            for i in range(self.n)])

    def _build(self) -> ca.Function:
        n = self.n
        z = ca.SX.sym("z", self.nz)
        y = ca.SX.sym("y", 4 * n)
        ref = ca.SX.sym("r", 3 * n)
        w = ca.SX.sym("w", 2 * n)
        q, qdot, F1, F2 = y[:n], y[n:2 * n], y[2 * n:3 * n], y[3 * n:]
        q_d, qdot_d, dF_ff = ref[:n], ref[n:2 * n], ref[2 * n:]
        xi, q_prev, started = z[:self.n_inner], z[self.n_inner:self.n_inner + n], z[-1]
        q_m, qd_m = self.sensors.joint_expr(q, qdot, q_prev, started)
        F1_m, F2_m = self.sensors.force_expr(F1, F2, w[:n], w[n:])
        dF_bush = self.bushing_feedforward_expr(q_d, qdot_d, F1_m, F2_m)
        dF_ref = self.force_reference_expr(q_m, qd_m, q_d) + dF_ff + dF_bush
        e = dF_ref - (F1_m - F2_m)
        u, xi_next, k0 = [], [], 0
        for i, c in enumerate(self.design.inner):
            ui = c.D[0, 0] * e[i]
            if c.order:
                xk = xi[k0:k0 + c.order]
                ui += ca.mtimes(ca.DM(c.C), xk)
                xi_next.append(ca.mtimes(ca.DM(c.A), xk) + ca.DM(c.B[:, 0]) * e[i])
                k0 += c.order
            u.append(ui)
        u = ca.vertcat(*u)
        cmd = u * ca.DM(self.scale) + self.feedforward_expr(q_m, qdot_d, F1_m, F2_m)
        if self.hw.current_limit:
            cmd = ca.fmin(ca.fmax(cmd, -ca.DM(self.tau_max)), ca.DM(self.tau_max))
        z_next = ca.vertcat(*xi_next, q_m, 1.0)
        log = ca.vertcat(dF_ref, F1_m - F2_m, u, cmd)
        return ca.Function("cascade_step", [z, y, ref, w], [z_next, cmd, log],
                           ["z", "y", "r", "w"], ["z_next", "u", "log"])

    # -- state, reset, numeric step --------------------------------------------------------
    @property
    def initial_state(self) -> np.ndarray:
        """Controller state at the start of a run (inner states, no previous sample)."""
        return self._z0.copy()

    def reset(self) -> None:
        """Inner controllers back to their initial states (zero unless :meth:`hold`
        was called), sensors restarted, log cleared."""
        self.z = self._z0.copy()
        self.sensors.reset()
        self.log: list[np.ndarray] = []

    def hold(self, commands: np.ndarray) -> np.ndarray:
        """Start each inner controller (now and after every :meth:`reset`) at a steady
        state in which it outputs ``commands`` [per mille], one per joint, and return the
        constant errors [N] that hold it there.

        The state x and error e solve x = A x + B e, C x + D e = u: with an integrator
        (A has an eigenvalue 1) that is e = 0 and x = u v / (C v) on the integrator's
        direction v (solved so even when a zero nearly cancels the integrator and C v is
        small, as the whole-arm optimiser can leave it); with a near-integrator, the small
        error its finite DC gain needs; with an integrator a zero cancels (C v ~ 0,
        1e-12 of |C|), the error the other modes' DC gain needs, x off v (the integrator
        drifts unseen at the output).
        """
        errors = np.zeros(self.n)
        k0 = 0
        for i, c in enumerate(self.design.inner):
            o = c.order
            if o == 0:
                errors[i] = commands[i] / c.D[0, 0]
                continue
            direction = _integrator_direction(c.A)
            if direction is not None:
                gain = float(c.C[0] @ direction)
                if abs(gain) > 1e-12 * max(np.linalg.norm(c.C[0]), 1e-300):
                    self._z0[k0:k0 + o] = commands[i] / gain * direction
                    errors[i] = 0.0
                    k0 += o
                    continue
            # no integrator, or one its zero cancels (not seen at the output: the
            # whole-arm optimiser can take its residue to ~0): the steady state of the
            # other modes, x off the integrator's direction (w^T x = 0, w its left
            # eigenvector); the cancelled integrator then drifts unseen
            m = np.zeros((o + 1, o + 1))
            m[:o, :o] = np.eye(o) - c.A
            m[:o, o] = -c.B[:, 0]
            m[o, :o] = c.C[0]
            m[o, o] = c.D[0, 0]
            rhs = np.zeros(o + 1)
            rhs[o] = commands[i]
            if direction is not None:
                lam, left = np.linalg.eig(c.A.T)
                w = np.real(left[:, int(np.argmin(np.abs(lam - 1.0)))])
                w = w / (w @ direction)
                m[:o, o] = -(c.B[:, 0] - direction * (w @ c.B[:, 0]))
                m = np.vstack([m, np.append(w, 0.0)])
                rhs = np.append(rhs, 0.0)
            sol = np.linalg.lstsq(m, rhs, rcond=None)[0]
            if not np.allclose(m @ sol, rhs, rtol=1e-8, atol=1e-10 * max(1.0, abs(commands[i]))):
                raise ValidationError(f"inner controller of joint {c.joint} ({c.source}) has "
                                      f"no steady state giving the command "
                                      f"{commands[i]:.4g}")
            self._z0[k0:k0 + o] = sol[:o]
            errors[i] = sol[o]
            k0 += o
        self.reset()
        return errors

    def noise(self, steps: int) -> np.ndarray:
        """Force-sensor noise for ``steps`` samples, (steps, 2n) [N] (cables 1 then 2)."""
        w = self.sensors.noise(steps)
        return np.concatenate([w[:, :, 0], w[:, :, 1]], axis=1)

    def step(self, t: float, y: np.ndarray, reference: np.ndarray | None) -> np.ndarray:
        """Motor torque commands [N m] at sample time ``t`` [s]."""
        ref = np.zeros(3 * self.n)
        if reference is not None:
            r = np.asarray(reference, float).reshape(-1)
            ref[:r.size] = r
        z, cmd, log = self.function(self.z, y, ref, self.noise(1)[0])
        self.z = np.asarray(z).ravel()
        self.log.append(np.concatenate([[t], np.asarray(log).ravel()]))
        return np.asarray(cmd).ravel()

    def record(self, t: np.ndarray, logs: np.ndarray) -> None:
        """Replace the log by the samples of a whole run (times [s], (steps, 4n) logs)."""
        self.log = list(np.column_stack([t, logs]))

    def history(self) -> dict[str, np.ndarray]:
        """Logged samples: t, dF_ref, dF_measured [N], u [per mille], command [N m]."""
        arr = np.array(self.log) if self.log else np.zeros((0, 1 + 4 * self.n))
        n = self.n
        return {"t": arr[:, 0], "dF_ref": arr[:, 1:1 + n], "dF_measured": arr[:, 1 + n:1 + 2 * n],
                "u": arr[:, 1 + 2 * n:1 + 3 * n], "command": arr[:, 1 + 3 * n:]}


def _integrator_direction(a: np.ndarray) -> np.ndarray | None:
    """The unit right eigenvector of a discrete controller's integrator (eigenvalue 1 of A
    to 1e-9), or None when A has none."""
    a = np.asarray(a, float)
    w, v = np.linalg.eig(a)
    k = int(np.argmin(np.abs(w - 1.0)))
    if abs(w[k] - 1.0) > 1e-9:
        return None
    _, _, vt = np.linalg.svd(np.eye(a.shape[0]) - a)
    return vt[-1]

