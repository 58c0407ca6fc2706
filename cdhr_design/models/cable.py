"""Cable pairs: rigid, linear spring, four-element model (eqs. (2.23), (2.25)).

Each joint is driven by an antagonistic pair; cable 1 is the one the actuator pulls
when the nut moves with v_a > 0. With the joint moving at v_j (anchor velocity,
``v_j = J_l qdot``), cable 1 lengthens at ``(v_a - v_j)`` and cable 2 at
``-(v_a - v_j)``. (eq. (2.23) prints ``v_j - v_a``; with 2.35's ``xi = +J_l^T dF`` that
would give the cable-joint coupling a negative stiffness, so the sign is taken from the
bond graph instead: the elongation is driven by the actuator minus the joint.)

Four-element model per cable, states normalised to the length l_c (strains): q_1 is the
strain of the spring K_1, q_2 of the Kelvin element (K_3 || c_3); the damper c_2 carries
the creep. The force is F = T_p + K_1 q_1: the states are deviations from the preloaded
state, whose own (very slow, T_p / c_2) creep is outside the model.

Stored energy per cable ``l_c (K_1 q_1^2 + K_3 q_2^2) / 2``; dissipated power
``l_c (K_1 q_1)^2 / c_2 + l_c c_3 qdot_2^2``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..errors import InputError
from .ports import Component, Port, component

KINDS = ("four_element", "four_element_per_cable", "spring", "rigid")


def _n(x, n):
    return ca.DM(np.broadcast_to(np.asarray(x, dtype=float), (n,)))


def _parameters(*values) -> ca.SX | None:
    """The symbolic ones among the material parameters (None if all are numbers)."""
    syms = [v for v in values if isinstance(v, ca.SX)]
    return ca.vertcat(*syms) if syms else None


def _finite(v) -> bool:
    """A finite number, or a CasADi symbol (a parameter, taken as finite)."""
    return isinstance(v, ca.SX | ca.MX) or bool(np.isfinite(v))


def cable_pair(n: int, *, length, preload, K1: float, c2: float = np.inf,
               K3: float = 0.0, c3: float = 1.0, kind: str = "four_element",
               damping_time: float = 0.0, name: str = "cables") -> Component:
    """Build the cable pairs of ``n`` joints as one vector component.

    Parameters
    ----------
    n : int
        Number of joints.
    length : array_like
        Cable length l_c of each joint [m].
    preload : array_like
        Preload T_p of each cable [N] (both cables of a pair carry it).
    K1, c2, K3, c3 : float
        Four-element parameters normalised to length: K_1, K_3 [N], c_2, c_3 [N s]
        (Table A.2). ``kind="spring"`` uses K_1 only.
    kind : str
        ``"four_element"`` (reduced pair form eq. (2.25), states dq_1, dq_2 per joint),
        ``"four_element_per_cable"`` (eq. (2.23), states q_c1, q_c2, q_c12, q_c22 per joint),
        ``"spring"`` (linear spring K_1 / l_c per cable, state dq per joint) or
        ``"rigid"`` (inextensible: a unit transformer between actuator and joint).
    damping_time : float or CasADi symbol
        tau_d [s] of an optional dashpot c_d = tau_d K_1 / l_c [N s/m] in parallel with each
        elastic cable (Kelvin-Voigt structural damping, damping ratio omega tau_d / 2 at
        omega): the relaxation tests of A.1 identify the slow creep and relaxation
        (rates <= 0.1 rad/s) but not the damping at the cable-link modes (5-30 Hz), which
        the published parameters leave almost undamped (zeta ~ 1e-5).  Default 0: the
        published model.
    name : str
        Component name.

    Returns
    -------
    Component
        Ports ``"actuator"`` and ``"joint"`` (flow_in: velocity in [m/s], force dF out
        [N]; the rigid pair's actuator port is effort_in); signals ``dF``, ``F1``, ``F2``
        [N].
    """
    if kind not in KINDS:
        raise InputError(f"cable kind must be one of {KINDS}, got {kind!r}")
    if not isinstance(damping_time, ca.SX) and not (np.isfinite(damping_time)
                                                    and damping_time >= 0):
        raise InputError(f"damping_time must be a finite number >= 0 s, got {damping_time!r}")
    lc, tp = _n(length, n), _n(preload, n)
    va = ca.SX.sym(f"{name}_va", n)   # received at the actuator end: +v_a
    vj = ca.SX.sym(f"{name}_vj", n)   # received at the joint end: -v_j
    strain_rate = (va + vj) / lc      # elongation rate of cable 1, (v_a - v_j) / l_c
    a = K1 * (c2 + c3) / (c2 * c3) if _finite(c2) else K1 / c3
    b, e = K3 / c3, K1 / c3
    if kind == "rigid":
        dF = ca.SX.sym(f"{name}_dF", n)
        return component(
            name, ports=[Port("actuator", "effort_in", dF, -vj, "N", "m/s"),
                         Port("joint", "flow_in", vj, dF, "N", "m/s")],
            signals=[("dF", dF), ("F1", tp + dF / 2), ("F2", tp - dF / 2)],
            description=f"{n} rigid cable pairs")
    # parallel dashpots (one per cable): force tau_d K1 strain_rate on cable 1, minus that
    # on cable 2; dissipated power 2 tau_d K1 l_c strain_rate^2
    f_d = damping_time * K1 * strain_rate
    p_d = ca.sum1(2 * damping_time * K1 * lc * strain_rate**2)
    if kind == "spring":
        dq = ca.SX.sym(f"{name}_dq", n)
        dF = K1 * dq + 2 * f_d
        return component(
            name, parameters=_parameters(K1, c2, K3, c3, damping_time), states=dq,
            state_names=[f"dq[{i}]" for i in range(n)],
            state_derivative=2 * strain_rate, energy=ca.sum1(lc * K1 * dq**2 / 4),
            dissipation=p_d,
            ports=_flow_ports(va, vj, dF),
            signals=[("dF", dF), ("F1", tp + dF / 2), ("F2", tp - dF / 2)],
            description=f"{n} linear-spring cable pairs")
    if kind == "four_element":
        q1 = ca.SX.sym(f"{name}_dq1", n)
        q2 = ca.SX.sym(f"{name}_dq2", n)
        dq1 = -a * q1 + b * q2 + 2 * strain_rate
        dq2 = e * q1 - b * q2
        creep = ca.sum1(lc * (K1 * q1)**2 / (2 * c2)) if _finite(c2) else ca.SX(0)
        dF = K1 * q1 + 2 * f_d
        return component(
            name, parameters=_parameters(K1, c2, K3, c3, damping_time), states=ca.vertcat(q1, q2),
            state_names=[f"dq1[{i}]" for i in range(n)] + [f"dq2[{i}]" for i in range(n)],
            state_derivative=ca.vertcat(dq1, dq2),
            energy=ca.sum1(lc * (K1 * q1**2 + K3 * q2**2) / 4),
            dissipation=creep + ca.sum1(lc * c3 * dq2**2 / 2) + p_d,
            ports=_flow_ports(va, vj, dF),
            signals=[("dF", dF), ("F1", tp + dF / 2), ("F2", tp - dF / 2)],
            description=f"{n} four-element cable pairs, reduced form eq. (2.25)")
    # per-cable form eq. (2.23)
    s = [ca.SX.sym(f"{name}_{tag}", n) for tag in ("qc1", "qc2", "qc12", "qc22")]
    qc1, qc2, qc12, qc22 = s
    d = [-a * qc1 + b * qc2 + strain_rate, e * qc1 - b * qc2,
         -a * qc12 + b * qc22 - strain_rate, e * qc12 - b * qc22]
    creep = ca.sum1(lc * ((K1 * qc1)**2 + (K1 * qc12)**2) / c2) if _finite(c2) \
        else ca.SX(0)
    f1, f2 = K1 * qc1 + f_d, K1 * qc12 - f_d
    dF = f1 - f2
    return component(
        name, parameters=_parameters(K1, c2, K3, c3, damping_time), states=ca.vertcat(*s),
        state_names=[f"{tag}[{i}]" for tag in ("q_c1", "q_c2", "q_c12", "q_c22")
                     for i in range(n)],
        state_derivative=ca.vertcat(*d),
        energy=ca.sum1(lc * (K1 * (qc1**2 + qc12**2) + K3 * (qc2**2 + qc22**2)) / 2),
        dissipation=creep + ca.sum1(lc * c3 * (d[1]**2 + d[3]**2)) + p_d,
        ports=_flow_ports(va, vj, dF),
        signals=[("dF", dF), ("F1", tp + f1), ("F2", tp + f2)],
        description=f"{n} four-element cable pairs, per-cable form eq. (2.23)")


def _flow_ports(va: ca.SX, vj: ca.SX, dF: ca.SX) -> list[Port]:
    return [Port("actuator", "flow_in", va, dF, "N", "m/s"),
            Port("joint", "flow_in", vj, dF, "N", "m/s")]


def creep_compliance(t, K1: float, c2: float, K3: float, c3: float):
    """Strain of one four-element cable under a unit force step, per newton [1/N].

    epsilon(t) / F = 1/K_1 + t/c_2 + (1 - exp(-K_3 t / c_3)) / K_3  (Burgers model).
    """
    t = np.asarray(t, dtype=float)
    return 1.0 / K1 + t / c2 + (1.0 - np.exp(-K3 * t / c3)) / K3


def relaxation_rates(K1: float, c2: float, K3: float, c3: float) -> np.ndarray:
    """Decay rates [1/s] of the force of a four-element cable held at constant length.

    The roots of s^2 + (K_1 (c_2 + c_3)/(c_2 c_3) + K_3/c_3) s + K_1 K_3 / (c_2 c_3) = 0,
    i.e. the eigenvalues (negated) of the state matrix of eq. (2.23) with zero input.
    """
    a = K1 * (c2 + c3) / (c2 * c3) + K3 / c3
    b = K1 * K3 / (c2 * c3)
    disc = np.sqrt(a * a - 4 * b)
    return np.array([(a - disc) / 2, (a + disc) / 2])


def relaxation_force(t, strain: float, K1: float, c2: float, K3: float, c3: float):
    """Force [N] of one four-element cable after a strain step, length then held fixed.

    Closed form of eq. (2.23) with zero input from q_1(0) = strain, q_2(0) = 0:
    F(t) = K_1 (k_1 exp(-s_1 t) + k_2 exp(-s_2 t)) with the rates s_i of
    :func:`relaxation_rates`, k_1 = strain (s_2 - a) / (s_2 - s_1), k_2 = strain - k_1,
    a = K_1 (c_2 + c_3) / (c_2 c_3). F(0+) = K_1 strain; the slow plateau is close to the
    series stiffness K_1 K_3 / (K_1 + K_3) times the strain.
    """
    t = np.asarray(t, dtype=float)
    s1, s2 = relaxation_rates(K1, c2, K3, c3)
    a = K1 * (c2 + c3) / (c2 * c3)
    k1 = strain * (s2 - a) / (s2 - s1)
    k2 = strain - k1
    return K1 * (k1 * np.exp(-s1 * t) + k2 * np.exp(-s2 * t))
