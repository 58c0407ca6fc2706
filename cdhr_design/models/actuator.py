"""Linear actuators: DC motor + screw-nut drive (eq. (2.17)) and its variants.

Sign convention (derived from the bond graph of Fig. 2.4 so that the power balance
holds with the cable of :mod:`cable` and the chain of :mod:`multibody`):

- the nut velocity is ``v_a = +N_t omega_m`` and the cable pair loads the motor with
  ``-N_t dF`` (dF = F_c1 - F_c2). eq. (2.17) prints ``v_a = -N_t omega_m`` and ``+N_t dF``,
  which is the same model with the motor's positive direction reversed; we pick the
  direction in which a positive voltage turns the motor so that the nut pulls cable 1
  (dF grows and the joint turns positive), which is also the direction in which the
  screw-nut friction law eq. (2.22) is written (omega_m > 0 loads cable 1 with tan(phi+alpha)).
- N_t = p / (2 pi N_g) [m/rad]; the text's N_s = 2 pi p is read as p / (2 pi), the only
  reading that makes 2.17 dimensionally right.

Variants (``kind``):

``"dc_motor"``
    States p_e = L_m i (flux linkage) and p_m = J omega (momentum); input: voltage.
``"dc_motor_reduced"``
    Inductance neglected (i = (V - k omega) / R); state p_m; input: voltage.
``"torque_mode"``
    The full motor under the driver's PI current loop (EPOS4 in torque mode, Table
    A.4): input is the torque command tau_cmd [N m at the motor shaft], i_ref =
    tau_cmd / k_m, V = K_p (i_ref - i) + K_i int(i_ref - i). The integrator state is a
    controller state and stores no energy.
``"dc_motor_rigid"``
    For a rigid cable: the motor's mechanical inertia is lumped into the chain (see
    :func:`reflected_inertia`), the component keeps p_e and receives the nut velocity.
``"force_source"``
    Ideal force source: input dF [N] straight onto a rigid cable pair.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..errors import InputError, ModelError
from .ports import Component, Port, component

KINDS = ("dc_motor", "dc_motor_reduced", "torque_mode", "dc_motor_rigid", "force_source")


def _vec(name: str, n: int) -> ca.SX:
    return ca.SX.sym(name, n)


def _names(base: str, n: int) -> list[str]:
    return [f"{base}[{i}]" for i in range(n)]


def actuator(n: int, *, resistance, inductance, torque_constant, inertia, damping,
             ratio, kind: str = "dc_motor", kp=None, ki=None, friction_port: bool = True,
             voltage_limit=None, name: str = "actuator") -> Component:
    """Build ``n`` linear actuators as one vector component.

    Parameters
    ----------
    n : int
        Number of actuators (one per joint).
    resistance : array_like
        Winding resistance R_m [ohm].
    inductance : array_like
        Winding inductance L_m [H].
    torque_constant : array_like
        Torque constant k_m [N m / A].
    inertia : array_like
        Inertia at the motor shaft J_m [kg m^2].
    damping : array_like
        Viscous damping c_m [N m s / rad].
    ratio : array_like
        Total transmission ratio N_t [m / rad] (nut velocity per motor speed).
    kind : str
        One of :data:`KINDS` (see the module docstring).
    kp, ki : array_like, optional
        Driver current-loop gains [V/A], [V/(A s)] (``kind="torque_mode"``).
    voltage_limit : array_like, optional
        Driver output limit V_max [V] (``kind="torque_mode"``): the PI output is clipped
        to +-V_max and its integrator frozen while the clipped output and the error have
        the same sign (conditional anti-windup); default unlimited.
    friction_port : bool
        Give the motor a ``"friction"`` port (effort_in: the friction torque [N m],
        returns omega_m [rad/s]) to bond with a friction component.
    name : str
        Component name.

    Returns
    -------
    Component
        Ports ``"cable"`` (nut force dF in [N] and velocity out [m/s]; ``effort_in``
        except for the rigid variants, which are ``flow_in``) and optionally
        ``"friction"``; signals ``current`` [A], ``speed`` [rad/s], ``velocity`` [m/s],
        ``torque`` (k_m i) [N m], ``voltage`` [V], ``drive`` (k_m i - c_m omega) [N m].
    """
    if kind not in KINDS:
        raise InputError(f"actuator kind must be one of {KINDS}, got {kind!r}")
    par = {k: np.broadcast_to(np.asarray(v, dtype=float), (n,)) for k, v in
           dict(R=resistance, L=inductance, k=torque_constant, J=inertia, c=damping,
                Nt=ratio).items()}
    R, L, k, J, c, Nt = (ca.DM(par[s]) for s in ("R", "L", "k", "J", "c", "Nt"))
    if kind == "force_source":
        return _force_source(n, name)
    dF = _vec(f"{name}_dF", n)
    tau_f = _vec(f"{name}_tauf", n) if friction_port else ca.SX.zeros(n)
    x_names: list[str] = []
    states: list[ca.SX] = []
    derivs: list[ca.SX] = []
    inputs, input_names = _vec(f"{name}_V", n), _names("V", n)
    energy = ca.SX(0)
    if kind in ("dc_motor", "torque_mode", "dc_motor_rigid"):
        pe = _vec(f"{name}_pe", n)
        i = pe / L
        states.append(pe)
        x_names += _names("p_e", n)
        energy += ca.sum1(pe**2 / (2 * L))
    if kind == "dc_motor_rigid":
        v_in = _vec(f"{name}_v", n)  # received flow = -(nut velocity)
        omega = -v_in / Nt
    else:
        pm = _vec(f"{name}_pm", n)
        omega = pm / J
        energy += ca.sum1(pm**2 / (2 * J))
    if kind == "dc_motor_reduced":
        voltage = inputs
        i = (voltage - k * omega) / R
    elif kind == "torque_mode":
        if kp is None or ki is None:
            raise ModelError("actuator kind 'torque_mode' needs the driver gains kp, ki")
        kp_, ki_ = (ca.DM(np.broadcast_to(np.asarray(g, float), (n,))) for g in (kp, ki))
        inputs, input_names = _vec(f"{name}_tau_cmd", n), _names("tau_cmd", n)
        z = _vec(f"{name}_z", n)
        err = inputs / k - i
        voltage = kp_ * err + ki_ * z
        z_rate = err
        if voltage_limit is not None:
            vmax = ca.DM(np.broadcast_to(np.asarray(voltage_limit, float), (n,)))
            v_pi = voltage
            voltage = ca.fmin(ca.fmax(v_pi, -vmax), vmax)
            winding = ca.logic_and(ca.fabs(v_pi) >= vmax, err * v_pi > 0)
            z_rate = ca.if_else(winding, ca.SX.zeros(n), err)
    else:
        voltage = inputs
    if kind in ("dc_motor", "torque_mode", "dc_motor_rigid"):
        derivs.append(voltage - R * i - k * omega)
    torque = k * i
    ports = []
    if kind == "dc_motor_rigid":
        # massless mechanical side: the nut force balances motor torque, damping, friction
        force = (torque - c * omega + tau_f) / Nt
        ports.append(Port("cable", "flow_in", v_in, force, "N", "m/s"))
    else:
        states.append(pm)
        x_names += _names("p_m", n)
        derivs.append(torque - c * omega + tau_f - Nt * dF)
        ports.append(Port("cable", "effort_in", dF, -Nt * omega, "N", "m/s"))
    if kind == "torque_mode":
        states.append(z)
        x_names += _names("z_i", n)
        derivs.append(z_rate)
    if friction_port:
        ports.append(Port("friction", "effort_in", tau_f, omega, "N m", "rad/s"))
    dissipation = ca.sum1(R * i**2 + c * omega**2)
    return component(
        name, states=ca.vertcat(*states), state_names=x_names,
        state_derivative=ca.vertcat(*derivs), energy=energy, dissipation=dissipation,
        ports=ports, inputs=inputs, input_names=input_names,
        supplied=ca.dot(voltage, i),
        signals=[("current", i), ("speed", omega), ("velocity", Nt * omega),
                 ("torque", torque), ("voltage", voltage),
                 ("drive", torque - c * omega)],
        description=f"{n} linear actuators ({kind}), eq. (2.17)")


def _force_source(n: int, name: str) -> Component:
    u = _vec(f"{name}_dF_cmd", n)
    v = _vec(f"{name}_v", n)
    return component(
        name, ports=[Port("cable", "flow_in", v, u, "N", "m/s")], inputs=u,
        input_names=_names("dF_cmd", n), supplied=-ca.dot(u, v),
        signals=[("force", u), ("velocity", -v)],
        description=f"{n} ideal force sources")


def reflected_inertia(inertia, ratio) -> np.ndarray:
    """Motor inertia seen at the nut, J_m / N_t^2 [kg], for lumping into the chain."""
    return np.asarray(inertia, float) / np.asarray(ratio, float) ** 2


def steady_speed(voltage: float, resistance: float, torque_constant: float,
                 damping: float, load_torque: float = 0.0) -> float:
    """Closed-form steady motor speed under constant voltage [rad/s].

    From 0 = V - R i - k w and 0 = k i - c w + tau_load:
    w = (k V + R tau_load) / (k^2 + R c).
    """
    k, r = torque_constant, resistance
    return (k * voltage + r * load_torque) / (k * k + r * damping)


def stall_current(voltage: float, resistance: float) -> float:
    """Closed-form stall current V / R [A]."""
    return voltage / resistance


def current_loop_overshoot(resistance, inductance, kp, ki) -> np.ndarray:
    """Step overshoot of the driver's PI current loop (torque mode) [-], per joint.

    The loop of the ``"torque_mode"`` actuator, the back-EMF left out (the motor is slow
    against the electrical time constant L/R): i / i_ref = (K_p s + K_i) /
    (L s^2 + (R + K_p) s + K_i).  Its zero makes even an overdamped loop overshoot; this is
    the transient by which a current held at the limit (a reference step to +-i_max) may
    exceed it.

    Parameters
    ----------
    resistance [ohm], inductance [H], kp [V/A], ki [V/(A s)] : array_like per joint

    Returns
    -------
    ndarray
        max(i(t)) / i_ref - 1 of the unit step response, >= 0.
    """
    r, l_, p, i_ = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, float))
                                         for v in (resistance, inductance, kp, ki)))
    out = np.zeros(r.shape)
    for k in range(r.size):
        # y(t) = 1 + sum_j A_j exp(s_j t), A_j = (K_p s_j + K_i) / (L s_j (s_j - s_other)):
        # the step response in closed form (partial fractions), evaluated on a fine grid
        # (no time stepping); a double pole is moved apart by 1e-7 relative, which moves
        # the overshoot by as little (it is continuous in the coefficients)
        b = r[k] + p[k]
        disc = complex(b * b - 4.0 * l_[k] * i_[k])
        if abs(disc) < 1e-14 * b * b:
            disc = complex(2e-7 * b * b)
        root = np.sqrt(disc)
        poles = np.array([(-b + root) / (2 * l_[k]), (-b - root) / (2 * l_[k])])
        gains = (p[k] * poles + i_[k]) / (l_[k] * poles * (poles - poles[::-1]))
        t_end = 20.0 * max(l_[k] / b, b / i_[k])
        t = np.linspace(0.0, t_end, 20001)
        y = 1.0 + np.real(np.exp(np.outer(t, poles)) @ gains)
        out[k] = max(0.0, float(np.max(y)) - 1.0)
    return out
