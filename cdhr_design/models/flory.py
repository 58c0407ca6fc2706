"""Cable pairs with plasticity and hysteresis: Flory's model (Fig. 2.7a) and a Bouc-Wen
element for the fibre's rate-independent hysteresis (section 6.2's next step).

Per cable, strains normalised to the length l_c, deviations from the preloaded state
(as :func:`~.cable.cable_pair`'s per-cable form eq. (2.23)):

* the **series chain** of Flory's model: the four-element part (spring K_1, creep damper
  c_2, Kelvin element K_3 || c_3; strains q_1 = f / K_1 and q_2) in series with the
  **elasto-plastic part**, the spring K_p in parallel with the ratchet R_p (plastic strain
  e_p).  The ratchet is a one-way damper c_p: it slides only forwards, and only while the
  chain's force exceeds what the spring K_p holds, the largest tension applied before
  (the pre-stretch F_max, then each new maximum)::

      de_p/dt = max(0, f - K_p e_p - (F_max - T_p)) / c_p

  so the plastic strain grows only above the previous maximum and is never recovered; a
  cable pre-stretched to a tension it will not exceed again has de_p/dt = 0 and the model
  *is* the four-element model eq. (2.23).  c_p -> 0 is the ideal ratchet; c_p / K_p is the
  time the plastic strain takes to catch up with a new maximum.
* in parallel with the series chain, two optional **structural damping** elements:
  the Kelvin-Voigt dashpot tau_d K_1 (as in :func:`~.cable.cable_pair`) and a
  **Bouc-Wen** element of stiffness k_h [N] and hysteretic strain z (n = 1, A = 1)::

      dz/dt = de/dt - beta |de/dt| z - gamma de/dt |z|,    force k_h z

  rate independent (the loop depends on the strain path, not its speed), elastic with
  stiffness k_h at small amplitude, saturating at k_h / (beta + gamma); passive for
  beta >= |gamma| (Wen 1976, Ismail et al. 2009).

Energy per cable (times l_c): K_1 q_1^2 / 2 + K_3 q_2^2 / 2
+ K_p (e_p^2 / 2 + e_0 e_p) + k_h z^2 / 2, e_0 = (F_max - T_p) / K_p; dissipation
(K_1 q_1)^2 / c_2 + c_3 (dq_2/dt)^2 + c_p (de_p/dt)^2 + tau_d K_1 (de/dt)^2
+ k_h z (de/dt - dz/dt).  The power balance holds exactly (tested to 1e-9).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..errors import InputError
from .ports import Component, Port, component


def _n(x, n):
    return ca.DM(np.broadcast_to(np.asarray(x, dtype=float), (n,)))


def _check(name: str, value, *, positive: bool = True) -> None:
    if isinstance(value, ca.SX):
        return
    v = np.asarray(value, float)
    ok = np.all(np.isfinite(v)) and (np.all(v > 0) if positive else np.all(v >= 0))
    if not ok:
        raise InputError(f"{name}: expected a finite {'positive' if positive else 'non-negative'}"
                         f" value, got {value!r}")


def hysteretic_pair(n: int, *, length, preload, K1: float, c2: float, K3: float, c3: float,
                    plastic: tuple | None = None, hysteresis: tuple | None = None,
                    damping_time: float = 0.0, name: str = "cables") -> Component:
    """The cable pairs of ``n`` joints with Flory's elasto-plastic part and/or a Bouc-Wen
    hysteresis element (module docstring), per cable.

    Parameters
    ----------
    n : number of joints
    length : cable length l_c of each joint [m]
    preload : preload T_p of each cable [N]
    K1, c2, K3, c3 : four-element parameters normalised to length [N, N s, N, N s]
        (Table A.2; c2 = inf: no creep damper)
    plastic : ``(K_p [N], c_p [N s], F_max [N] per joint)`` -- Flory's spring, the ratchet's
        one-way damper and the largest tension each cable carried before (the pre-stretch,
        >= T_p); None: no plastic part
    hysteresis : ``(k_h [N], beta [-], gamma [-])`` of the Bouc-Wen element (strain units,
        beta >= |gamma|); None: none
    damping_time : tau_d [s] of the parallel Kelvin-Voigt dashpot tau_d K_1 / l_c
    name : component name

    Returns
    -------
    Component
        Ports ``"actuator"`` and ``"joint"`` (flow_in: velocity [m/s], force dF [N]);
        signals ``dF``, ``F1``, ``F2`` [N] and, per cable, the plastic strain ``ep1``,
        ``ep2`` and the hysteretic strain ``z1``, ``z2`` [-] where present.
        States per joint and cable: q_c1, q_c2 (as 2.23), then e_p, then z.
    """
    for label, v in (("K1", K1), ("K3", K3), ("c3", c3)):
        _check(label, v)
    if not isinstance(c2, ca.SX) and not (np.isinf(c2) or c2 > 0):
        raise InputError(f"c2: expected a positive value or inf, got {c2!r}")
    _check("damping_time", damping_time, positive=False)
    lc, tp = _n(length, n), _n(preload, n)
    va = ca.SX.sym(f"{name}_va", n)
    vj = ca.SX.sym(f"{name}_vj", n)
    rate = (va + vj) / lc                 # strain rate of cable 1; cable 2: -rate
    creep = np.isfinite(c2) if not isinstance(c2, ca.SX) else True
    states, names, xdot = [], [], []
    energy, dissipation = ca.SX(0), ca.SX(0)
    forces, signals = [], []
    if plastic is not None:
        Kp, cp, fmax = plastic
        _check("K_p", Kp)
        _check("c_p", cp)
        fmax = _n(fmax, n)
        if np.any(np.asarray(fmax).ravel() < np.asarray(tp).ravel() - 1e-9):
            raise InputError("plastic: the previous maximum tension F_max must be at least "
                             "the preload T_p of each cable")
        e0 = (fmax - tp) / Kp
    if hysteresis is not None:
        kh, beta, gamma = hysteresis
        _check("k_h", kh)
        if not beta >= abs(gamma):
            raise InputError(f"Bouc-Wen: passive only for beta >= |gamma|, got beta {beta!r}, "
                             f"gamma {gamma!r}")
    for c, sign in ((1, 1.0), (2, -1.0)):
        e_dot = sign * rate
        q1 = ca.SX.sym(f"{name}_qc{c}1", n)
        q2 = ca.SX.sym(f"{name}_qc{c}2", n)
        f = K1 * q1                                   # force of the series chain
        dq2 = (f - K3 * q2) / c3
        chain_rate = e_dot - dq2 - (f / c2 if creep else 0)
        states += [q1, q2]
        names += [f"q1_c{c}[{i}]" for i in range(n)] + [f"q2_c{c}[{i}]" for i in range(n)]
        energy += ca.sum1(lc * (K1 * q1**2 + K3 * q2**2) / 2)
        dissipation += ca.sum1(lc * c3 * dq2**2)
        if creep:
            dissipation += ca.sum1(lc * f**2 / c2)
        dep = None
        if plastic is not None:
            ep = ca.SX.sym(f"{name}_ep{c}", n)
            dep = ca.fmax(0, f - Kp * (ep + e0)) / cp
            chain_rate = chain_rate - dep
            energy += ca.sum1(lc * Kp * (ep**2 / 2 + e0 * ep))
            dissipation += ca.sum1(lc * cp * dep**2)
            signals.append((f"ep{c}", ep))
        xdot_c = [chain_rate, dq2]
        states_c = []
        if plastic is not None:
            states_c.append(ep)
            names += [f"ep_c{c}[{i}]" for i in range(n)]
            xdot_c.append(dep)
        total = f + damping_time * K1 * e_dot
        dissipation += ca.sum1(lc * damping_time * K1 * e_dot**2)
        if hysteresis is not None:
            z = ca.SX.sym(f"{name}_z{c}", n)
            dz = e_dot - beta * ca.fabs(e_dot) * z - gamma * e_dot * ca.fabs(z)
            states_c.append(z)
            names += [f"z_c{c}[{i}]" for i in range(n)]
            xdot_c.append(dz)
            total = total + kh * z
            energy += ca.sum1(lc * kh * z**2 / 2)
            dissipation += ca.sum1(lc * kh * z * (e_dot - dz))
            signals.append((f"z{c}", z))
        states += states_c
        xdot += xdot_c
        forces.append(total)
    # order the derivatives as the states: per cable q1, q2, [e_p], [z]
    dF = forces[0] - forces[1]
    syms = [v for v in (K1, c2, K3, c3, damping_time) if isinstance(v, ca.SX)]
    parts = []
    if plastic is not None:
        parts.append("Flory elasto-plastic part")
    if hysteresis is not None:
        parts.append("Bouc-Wen hysteresis")
    return component(
        name, parameters=ca.vertcat(*syms) if syms else None,
        states=ca.vertcat(*states), state_names=names, state_derivative=ca.vertcat(*xdot),
        energy=energy, dissipation=dissipation,
        ports=[Port("actuator", "flow_in", va, dF, "N", "m/s"),
               Port("joint", "flow_in", vj, dF, "N", "m/s")],
        signals=[("dF", dF), ("F1", tp + forces[0]), ("F2", tp + forces[1]), *signals],
        description=f"{n} four-element cable pairs per cable with "
                    f"{' and '.join(parts) or 'no extra element'}")
