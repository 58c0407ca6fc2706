"""The coupled arm as its inner loops see it: sampled linear models at poses, and the
closed loop they make with any set of inner controllers.

:mod:`.stability` linearises the validator's whole period map (plant over one sample by
RODAS3, sensors, outer law, inner controllers) for one design.  A designer who wants to
*change* the inner controllers needs the pieces apart, so that the closed loop of a new
candidate is a matrix product and not a new CasADi model:

    x_{k+1} = A x_k + B tau_k                     plant over one sample, zero-order hold
    e_k     = E x_k + E_p qm_{k-1}                force errors dF_ref - dF_measured [N]
    tau_k   = diag(s) u_k + F x_k + F_p qm_{k-1}  motor torque commands [N m]
    u_k     = K_i(z) e_k,i                        the inner controllers [per mille]

with qm_{k-1} the previous sample's measured angles (the encoders' backward-difference
velocity), s = k_m i_n / 1000 [N m per per mille].  A and B are the exact zero-order-hold
discretisation (matrix exponential) of the plant's continuous linearisation at the static
equilibrium of the pose (the plant the validator integrates: torque-mode drivers, cables
with the structural damping tau_d, pulleys; drive sliding without friction, sensors without
rounding or noise, no limits -- the assumptions of :mod:`.stability`); E, E_p, F, F_p are
the Jacobians of the validator's own control-law expressions
(:class:`~.cascade.CascadeController`), so the outer law eq. (3.16), its gravity term and
the sensor calibration enter exactly as the validator runs them.

The closed-loop matrix of :meth:`CoupledModel.closed_loop` has the same eigenvalues as
the Jacobian of the validator's period map, up to RODAS3's discretisation error against
the exact exponential (tested: the spectral radii agree to 1e-4).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.linalg import expm

from ..models import robots
from ..params.schema import Robot
from .design import CascadeDesign, InnerController, ValidationError, joint_numbers
from .stability import LINEARISED_HARDWARE

__all__ = ["CoupledModel", "CoupledModels", "coupled_models", "interaction_bound", "law_key"]


@dataclass(frozen=True, eq=False)
class CoupledModel:
    """The sampled coupled plant at one pose, for one plant parameter set and cable damping.

    Attributes
    ----------
    q : the pose [rad]
    cable_damping_time : tau_d of the plant [s]
    plant : name of the plant's parameter set (a label)
    A, B : (nx, nx), (nx, n) zero-order-hold plant over one sample (torque commands [N m])
    E, E_p : (n, nx), (n, n) force errors [N] from the plant state and the previous
        measured angles [rad]
    F, F_p : (n, nx), (n, n) linear part of the feed-forward [N m] (zero at rest)
    C_q : (n, nx) the joint angles [rad] from the plant state
    scale : (n,) motor torque per unit of inner-controller output [N m per per mille]
    dt : sample time [s]
    state_names : the plant's state names
    law : key of the control law linearised (outer gains and reading, feed-forward and
        gravity switches, pulleys): :func:`law_key`
    """

    q: np.ndarray
    cable_damping_time: float
    plant: str
    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    E_p: np.ndarray
    F: np.ndarray
    F_p: np.ndarray
    C_q: np.ndarray
    scale: np.ndarray
    dt: float
    state_names: tuple[str, ...]
    law: str = ""

    @property
    def n(self) -> int:
        """Number of joints (inner loops)."""
        return self.B.shape[1]

    @property
    def nx(self) -> int:
        """Number of plant states."""
        return self.A.shape[0]

    def open_loop(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Phi, Gamma, H): the plant with the previous-angle memory as one discrete
        system from the inner-controller outputs u [per mille] to the force errors e [N],
        s_{k+1} = Phi s_k + Gamma u_k, e_k = H s_k, s = [x; qm_{k-1}]."""
        n, nx = self.n, self.nx
        bs = self.B * self.scale[None, :]
        phi = np.zeros((nx + n, nx + n))
        phi[:nx, :nx] = self.A + self.B @ self.F
        phi[:nx, nx:] = self.B @ self.F_p
        phi[nx:, :nx] = self.C_q
        gamma = np.vstack([bs, np.zeros((n, n))])
        h = np.hstack([self.E, self.E_p])
        return phi, gamma, h

    def closed_loop(self, inner) -> np.ndarray:
        """The closed-loop matrix with the inner controllers ``inner`` (one per joint, in
        joint order: :class:`~.design.InnerController` or (A, B, C, D) tuples, error [N] ->
        command [per mille] at this model's sample time).  State [x; qm_{k-1}; xi]."""
        mats = [_abcd(c) for c in inner]
        if len(mats) != self.n:
            raise ValidationError(f"{len(mats)} inner controllers for {self.n} joints")
        phi, gamma, h = self.open_loop()
        ns = phi.shape[0]
        orders = [a.shape[0] for a, _, _, _ in mats]
        nk = int(sum(orders))
        ak = np.zeros((nk, nk))
        bk = np.zeros((nk, self.n))
        ck = np.zeros((self.n, nk))
        dk = np.zeros((self.n, self.n))
        k0 = 0
        for i, (a, b, c, d) in enumerate(mats):
            o = a.shape[0]
            ak[k0:k0 + o, k0:k0 + o] = a
            bk[k0:k0 + o, i] = b[:, 0]
            ck[i, k0:k0 + o] = c[0]
            dk[i, i] = d[0, 0]
            k0 += o
        m = np.zeros((ns + nk, ns + nk))
        m[:ns, :ns] = phi + gamma @ dk @ h
        m[:ns, ns:] = gamma @ ck
        m[ns:, :ns] = bk @ h
        m[ns:, ns:] = ak
        return m

    def spectral_radius(self, inner) -> float:
        """max |lambda| of :meth:`closed_loop` [-] (< 1: stable)."""
        return float(np.max(np.abs(np.linalg.eigvals(self.closed_loop(inner)))))


def law_key(design: CascadeDesign) -> str:
    """What of a design enters E, E_p, F, F_p (everything but the inner controllers), as
    a short hash: models built for one law must not be used with another's."""
    import hashlib

    h = hashlib.sha1()
    for m in (design.outer.K_P, design.outer.K_D):
        h.update(np.ascontiguousarray(m, float).tobytes())
    h.update(repr((design.outer_reading, design.gravity_compensation,
                   design.friction_feedforward, design.velocity_feedforward, design.rate,
                   design.robot.name, design.bushing_feedforward,
                   design.bushing_band)).encode())
    for j, (theta, torque) in sorted(design.pulleys.items()):
        h.update(f"{j}".encode() + np.asarray(theta, float).tobytes() +
                 np.asarray(torque, float).tobytes())
    return h.hexdigest()[:16]


def _abcd(c) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    if isinstance(c, InnerController):
        a, b, cc, d = c.A, c.B, c.C, c.D
    else:
        a, b, cc, d = c
    a = np.atleast_2d(np.asarray(a, float)) if np.size(a) else np.zeros((0, 0))
    o = a.shape[0]
    b = np.asarray(b, float).reshape(o, 1)
    cc = np.asarray(cc, float).reshape(1, o)
    d = np.asarray(d, float).reshape(1, 1)
    return a, b, cc, d


@dataclass(frozen=True, eq=False)
class CoupledModels:
    """A set of :class:`CoupledModel` (poses x plants x cable dampings) for one control
    law (outer gains, feed-forward, sensors) -- what a whole-arm design is checked on."""

    models: tuple[CoupledModel, ...]

    def __len__(self) -> int:
        return len(self.models)

    def __iter__(self):
        return iter(self.models)

    def spectral_radii(self, inner) -> np.ndarray:
        """max |lambda| of the closed loop of every model [-]."""
        return np.array([m.spectral_radius(inner) for m in self.models])


def _law_functions(design: CascadeDesign, system) -> ca.Function:
    """(x, qm_prev, q_ref) -> (e [N], feed-forward torque [N m]) of the validator's control
    law (:class:`~.cascade.CascadeController` with the linearisable sensors), and their
    Jacobians in x and qm_prev."""
    from .cascade import CascadeController

    ctrl = CascadeController(design, LINEARISED_HARDWARE)
    n = design.robot.n_joints
    x = ca.SX.sym("x", system.nx)
    qp = ca.SX.sym("qp", n)
    q_d = ca.SX.sym("q_d", n)
    out = system.output_function(list(ctrl.measurements))
    y = out(x, ca.DM.zeros(system.nu))
    y = ca.vertcat(*y) if isinstance(y, (list, tuple)) else y
    q, qdot, F1, F2 = y[:n], y[n:2 * n], y[2 * n:3 * n], y[3 * n:]
    q_m, qd_m = ctrl.sensors.joint_expr(q, qdot, qp, 1.0)
    F1_m, F2_m = ctrl.sensors.force_expr(F1, F2, ca.DM.zeros(n), ca.DM.zeros(n))
    e = ctrl.force_reference_expr(q_m, qd_m, q_d) - (F1_m - F2_m)
    ff = ctrl.feedforward_expr(q_m, ca.DM.zeros(n), F1_m, F2_m)
    return ca.Function("law", [x, qp, q_d],
                       [ca.jacobian(e, x), ca.jacobian(e, qp), ca.jacobian(ff, x),
                        ca.jacobian(ff, qp)]), ctrl


def coupled_models(design: CascadeDesign, poses, *, plants: tuple[Robot, ...] | None = None,
                   cable_damping_times=None, progress=None) -> CoupledModels:
    """The coupled sampled plant of ``design``'s control law at every pose, for every plant
    parameter set and cable damping.

    Parameters
    ----------
    design : the cascade whose outer law, feed-forward and sensors are linearised (its
        inner controllers are not used: they are what a design changes)
    poses : (K, n) joint angles [rad]
    plants : parameter sets of the plant (default the design's robot); each must have the
        design's joint count
    cable_damping_times : structural cable damping tau_d of the plant [s], each a model
        (default: both ends of the interval in the design robot's parameter set,
        ``[material] damping_time_min_s`` and ``damping_time_max_s``)
    progress : optional ``progress(done, total)``

    Returns
    -------
    CoupledModels
        len(plants) x len(cable_damping_times) x K models, in that nesting order.
    """
    from .validator import rest_state

    poses = np.atleast_2d(np.asarray(poses, float))
    n = design.robot.n_joints
    if poses.shape[1] != n:
        raise ValidationError(f"poses have {poses.shape[1]} angles, the robot {n} joints")
    plants = (design.robot,) if plants is None else tuple(plants)
    if cable_damping_times is None:
        cable_damping_times = tuple(sorted(set(design.robot.cable_material.damping_interval)))
    dt = 1.0 / design.rate
    out = []
    total = len(plants) * len(cable_damping_times) * len(poses)
    law = ctrl = None
    key = law_key(design)
    pulleys = design.pulley_tables() or None
    for plant in plants:
        if plant.n_joints != n:
            raise ValidationError(f"plant {plant.name} has {plant.n_joints} joints, the "
                                  f"design {n}")
        for tau_d in cable_damping_times:
            system = robots.build(plant, robots.ModelOptions(
                actuator="torque_mode", friction=False, cable_damping_time=float(tau_d),
                pulleys=pulleys, cable=robots.cable_model_of(plant)))
            if law is None:
                law, ctrl = _law_functions(design, system)
            lin = ca.Function("lin", [system.x, system.u],
                              [ca.jacobian(system.xdot, system.x),
                               ca.jacobian(system.xdot, system.u)])
            names = list(system.state_names)
            c_q = np.zeros((n, system.nx))
            for i in range(n):
                c_q[i, names.index(f"chain.q[{i}]")] = 1.0
            for q in poses:
                x0, tau0 = rest_state(system, plant, q)
                a_c, b_c = (np.asarray(m, float) for m in lin(x0, tau0))
                nx = a_c.shape[0]
                aug = np.zeros((nx + n, nx + n))
                aug[:nx, :nx], aug[:nx, nx:] = a_c, b_c
                phi = expm(aug * dt)
                e_x, e_p, f_x, f_p = (np.asarray(m, float) for m in law(x0, q, q))
                out.append(CoupledModel(
                    q=q.copy(), cable_damping_time=float(tau_d), plant=plant.name,
                    A=phi[:nx, :nx], B=phi[:nx, nx:], E=e_x, E_p=e_p, F=f_x, F_p=f_p,
                    C_q=c_q, scale=np.asarray(ctrl.scale, float).copy(), dt=dt,
                    state_names=tuple(names), law=key))
                if progress is not None:
                    progress(len(out), total)
    return CoupledModels(tuple(out))


def joint_labels(design: CascadeDesign) -> tuple[str, ...]:
    """J1..Jn (J5, J6 on the rig)."""
    return tuple(f"J{j}" for j in joint_numbers(design.robot))


def interaction_bound(models: CoupledModels, held, frequencies) -> np.ndarray:
    """The relative interaction of the coupled plant against the held-joint plants, as the
    small-gain bound a per-joint design would have to respect: at each frequency the
    largest over the models of rho(|E(e^{jwT})|), E = (G - G_d) G_d^-1, G the coupled plant
    from the controller outputs u [per mille] to the force errors e [N] (with the
    previous-angle memory, :meth:`CoupledModel.open_loop`), G_d = diag(-P_i) the held-joint
    loops P_i (command -> dF, continuous, zero-order-hold sampled here).  The Perron root
    of |E| bounds the structured singular value of E for a diagonal uncertainty, so the
    decentralised loops are stable if |T_i(jw)| < 1 / rho(|E|) at every w (Grosdidier and
    Morari's interaction measure); where the bound exceeds 1 at a frequency the loops must
    pass, no per-joint design with it as a weight exists.

    Parameters
    ----------
    models : the coupled models
    held : per joint, the continuous held-joint loop P_i (python-control)
    frequencies : (F,) [rad/s], below the Nyquist frequency

    Returns
    -------
    ndarray (F,) [-]
    """
    import control

    w = np.asarray(frequencies, float)
    dt = models.models[0].dt
    z = np.exp(1j * w * dt)
    g_d = np.array([-np.ravel(control.sample_system(control.ss(p), dt, method="zoh")
                              .frequency_response(w, squeeze=False).complex) for p in held])
    out = np.zeros(w.size)
    for m in models:
        phi, gamma, h = m.open_loop()
        eye = np.eye(phi.shape[0])
        for k, zk in enumerate(z):
            g = h @ np.linalg.solve(zk * eye - phi, gamma)
            e = (g - np.diag(g_d[:, k])) / g_d[None, :, k]
            out[k] = max(out[k], float(np.max(np.abs(np.linalg.eigvals(np.abs(e))))))
    return out
