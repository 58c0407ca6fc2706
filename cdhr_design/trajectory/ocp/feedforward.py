"""Inverse dynamics through the model's own equations (:func:`feedforward`): the states and
voltages that make the joints follow a plan, the OCP's warm start and the rigid-model
planner of Fig. 1.3; and the slow-down a drive needs to follow a reference
(:func:`drive_time_scale`)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...errors import InputError
from ...models.system import System
from .diagnosis import OcpError
from .grid import dense_grid
from .models import drive_limits, ocp_model
from .reference import TrackingReference
from .statemap import batched, cable_groups, depends, solve_for, state_rows

__all__ = ["drive_time_scale", "feedforward", "integrate_states"]


def feedforward(system: System, t, q, qd, qdd=None, *, kinematics: str = "elastic"
                ) -> tuple[np.ndarray, np.ndarray]:
    """States and inputs of ``system`` that make its joints follow ``q(t)`` (inverse
    dynamics through the model's own equations).

    In order: the momenta from ``chain.qdot``; the cable force states that make the chain
    momentum rate match ``d(M q')/dt`` (rigid-body torques, gravity included, carried by
    the cables), the remaining cable states (four-element: the retarded strain) by
    integrating their own equations from their steady value; the motor momentum from
    the cable equations (``kinematics="elastic"``: the nut travels the joint motion plus
    the cable stretch) or from ``v_a = v_j`` (``"rigid"``: what a planner that takes the
    cables as inextensible commands; the cable states still carry the forces, so the
    friction law sees the right tensions); the current (full DC motor) from the motor
    equation; last the input from the equation it enters. Time derivatives of the
    sampled trajectories are central differences, so ``t`` should be a fine grid.

    Parameters
    ----------
    system : System
        A robot model (:func:`cdhr_design.models.robots.build`) with an elastic or rigid
        cable and a voltage-driven DC motor.
    t : array_like
        (K,) sample times [s], increasing.
    q, qd : array_like
        (K, n) joint angles [rad] and rates [rad/s].
    qdd : array_like, optional
        (K, n) joint accelerations [rad/s^2] (default: differences of ``qd``).
    kinematics : str
        ``"elastic"`` or ``"rigid"`` (see above; ``"rigid"`` on a rigid-cable model is the
        same as ``"elastic"``).

    Returns
    -------
    x : numpy.ndarray
        (K, nx) states.
    u : numpy.ndarray
        (K, nu) inputs [V] (not clipped to the driver's limit).
    """
    if kinematics not in ("elastic", "rigid"):
        raise InputError(f"kinematics must be 'elastic' or 'rigid', got {kinematics!r}")
    t = np.asarray(t, float).reshape(-1)
    q = np.asarray(q, float)
    qd = np.asarray(qd, float)
    k = t.size
    n = system.robot_model.n_joints
    if q.shape != (k, n) or qd.shape != (k, n):
        raise InputError(f"q and qd must be ({k}, {n}), got {q.shape} and {qd.shape}")
    x = np.zeros((k, system.nx))
    u = np.zeros((k, system.nu))
    iq, ip = state_rows(system, "chain.q["), state_rows(system, "chain.p[")
    x[:, iq] = q
    out = system.outputs
    # chain momenta: qdot(x) = qd
    solve_for(system, out["chain.qdot"], x, u, qd, states=ip)
    pdot = np.gradient(x[:, ip], t, axis=0)
    act = state_rows(system, "actuator.")
    ipm, ipe = state_rows(system, "actuator.p_m["), state_rows(system, "actuator.p_e[")
    rows = lambda idx: ca.vertcat(*[system.xdot[i] for i in idx])  # noqa: E731
    force, other = cable_groups(system)
    if force:
        solve_for(system, rows(ip), x, u, pdot, states=force)
        if other:
            integrate_states(system, t, x, u, other)
        if kinematics == "elastic":
            dforce = np.gradient(x[:, force], t, axis=0)
            solve_for(system, rows(force), x, u, dforce, states=ipm)
        else:
            solve_for(system, out["actuator.velocity"] - out["chain.v_j"], x, u, 0.0,
                       states=ipm)
        if ipe:
            solve_for(system, rows(ipm), x, u, np.gradient(x[:, ipm], t, axis=0),
                       states=ipe)
    else:   # rigid cable: the chain momentum rate fixes the current
        solve_for(system, rows(ip), x, u, pdot, states=ipe)
    last = [i for i in act if depends(system.xdot[i], system.u)]
    solve_for(system, rows(last), x, u, np.gradient(x[:, last], t, axis=0), inputs=True)
    del qdd   # accelerations enter through the differences of the momenta
    return x, u


def integrate_states(system: System, t, x, u, idx: list[int]) -> None:
    """Fill ``x[:, idx]`` by integrating their own equations, the other states given, from
    their steady value at t[0]. Equations linear in these states (the four-element
    retarded strain) are integrated exactly for the homogeneous part and with the
    trapezoidal rule for the forcing; others by implicit Euler."""
    sub = ca.vertcat(*[system.x[i] for i in idx])
    expr = ca.vertcat(*[system.xdot[i] for i in idx])
    first = x[:1].copy()
    solve_for(system, expr, first, u[:1].copy(), 0.0, states=idx)
    x[0, idx] = first[0, idx]
    jac = ca.jacobian(expr, sub)
    k = t.size
    if not ca.depends_on(jac, ca.vertcat(system.x, system.u)):
        from scipy.linalg import expm

        a = np.asarray(ca.Function("a", [], [jac])()["o0"], float)
        xz = x.copy()
        xz[:, idx] = 0.0
        forcing = batched(ca.Function("b", [system.x, system.u], [expr]), k, xz.T, u.T)
        b = forcing[0][:, :, 0]
        dts = np.diff(t)
        cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        z = x[0, idx].copy()
        eye = np.eye(len(idx))
        for j in range(1, k):
            key = round(float(dts[j - 1]), 15)
            if key not in cache:
                phi = expm(a * dts[j - 1])
                gam = np.linalg.solve(a, phi - eye) if np.linalg.matrix_rank(a) == len(idx) \
                    else dts[j - 1] * eye
                cache[key] = (phi, gam)
            phi, gam = cache[key]
            z = phi @ z + gam @ (0.5 * (b[j - 1] + b[j]))
            x[j, idx] = z
        return
    fun = ca.Function("sub", [system.x, system.u], [expr, jac])
    for j in range(1, k):
        dt = t[j] - t[j - 1]
        z = x[j - 1, idx].copy()
        for _ in range(4):
            x[j, idx] = z
            f, jk = (np.asarray(v, float) for v in fun(x[j], u[j]))
            res = z - x[j - 1, idx] - dt * f.ravel()
            z = z - np.linalg.solve(np.eye(len(idx)) - dt * jk, res)
        x[j, idx] = z


def drive_time_scale(reference: TrackingReference, system: System | None = None, *,
                     voltage_fraction: float = 0.75) -> float:
    """Smallest uniform slow-down of the reference that the drive can follow.

    The rigid-model inverse dynamics (:func:`feedforward` with ``kinematics="rigid"``)
    of the reference slowed down by the returned factor needs at most
    ``voltage_fraction`` of each joint's V_max; the rest is left to the corrections of
    the OCP. The voltage is affine in the speed (back EMF plus friction; the inertial
    terms are negligible at these speeds), so two evaluations give the factor.

    Parameters
    ----------
    reference : TrackingReference
    system : System, optional
        Model (default :func:`ocp_model` of the reference's robot).
    voltage_fraction : float
        Share of V_max the plan may use [-].

    Returns
    -------
    float
        The factor (1 if the reference is already slow enough) [-].
    """
    system = ocp_model(reference.robot) if system is None else system
    vmax, _ = drive_limits(system.robot_model.robot)
    peaks = []
    for factor in (1.0, 2.0):
        ref = reference.time_scaled(factor)
        t = dense_grid(ref, 100)
        q, qd, _ = ref.joints_at(t)
        _, u = feedforward(system, t, q, qd, kinematics="rigid")
        peaks.append(np.max(np.abs(u), axis=0))
    v1, v2 = peaks
    speed_part = 2.0 * (v1 - v2)                 # V = a + b / factor: b = 2 (V1 - V2)
    static = v1 - speed_part
    room = voltage_fraction * vmax - static
    if np.any(room <= 0):
        j = int(np.argmin(room))
        raise OcpError(f"joint {j + 1} needs {static[j]:.3g} V at rest-like speeds, more "
                       f"than {voltage_fraction:.0%} of its {vmax[j]:.3g} V limit",
                       status="drive_too_weak",
                       violations=[f"voltage limit on joint {j + 1}"])
    return float(max(1.0, np.max(speed_part / room)))
