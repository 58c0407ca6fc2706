"""Friction laws and friction components: screw-nut eq. (2.22), harmonic drive eq. (5.1),
sliding-cable bushing eq. (5.13).

The laws are written once as functions that accept CasADi expressions or numbers, so the
simulator, the identification fits and the feed-forward terms use the same equations.

``sign`` is exact (``casadi.sign``, 0 at 0 as in 2.22 and 5.13) by default;
``smoothing=eps`` replaces it with ``tanh(x / eps)`` -- an option for integrators that
do not cope with the discontinuity, never the silent default.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..errors import InputError
from .ports import Component, Port, component


def _sign(x, smoothing: float | None):
    if smoothing is None:
        return ca.sign(x)
    return ca.tanh(x / smoothing)


def _dm(x, n):
    return ca.DM(np.broadcast_to(np.asarray(x, dtype=float), (n,)))


def screw_nut_torque(omega, F1, F2, *, mean_diameter, friction_angle, lead_angle,
                     gear_ratio, smoothing: float | None = None):
    """Total cable load torque of the double screw-nut drive at the motor, eq. (2.22) [N m].

    For omega > 0 (the nut pulls cable 1): -(d / 2 N_g)(F1 tan(phi+alpha) + F2 tan(phi-alpha));
    for omega < 0: +(d / 2 N_g)(F1 tan(phi-alpha) + F2 tan(phi+alpha)); 0 at rest. The
    printed factor N_t d / 2 is read as d / (2 N_g): the thread torque d/2 F tan(.) is
    reduced by the gearbox, which makes the expression a torque.

    Parameters
    ----------
    omega : motor speed [rad/s]; F1, F2 : cable tensions [N];
    mean_diameter : d [m]; friction_angle, lead_angle : phi, alpha [rad];
    gear_ratio : N_g [-]; smoothing : optional tanh width [rad/s].
    """
    h = mean_diameter / (2.0 * gear_ratio)
    tp, tm = np.tan(friction_angle + lead_angle), np.tan(friction_angle - lead_angle)
    fwd = -h * (F1 * tp + F2 * tm)
    bwd = h * (F1 * tm + F2 * tp)
    if smoothing is None:
        return ca.if_else(omega > 0, fwd, ca.if_else(omega < 0, bwd, 0))
    # smooth: -s (A (1 + s) + B (1 - s)) / 2 with A = -fwd, B = bwd: equals 2.22 for
    # |omega| >> smoothing, vanishes at rest and always opposes the motion.
    s = _sign(omega, smoothing)
    return s * (fwd * (1 + s) - bwd * (1 - s)) / 2


def harmonic_drive_torque(omega, *, alpha, beta):
    """Harmonic-drive friction torque acting on the motor, -alpha atan(beta omega) [N m].

    eq. (5.1) gives the magnitude law alpha atan(beta omega) [alpha in N m, beta in
    s/rad, omega in rad/s]; the torque opposes the motion.
    """
    return -alpha * ca.atan(beta * omega)


def bushing_force(F, q, v_s, *, a1, a2, b11, b12, b21, b22, c1, c2,
                  smoothing: float | None = None):
    """Sliding-cable bushing friction force F_a of one cable, eq. (5.13) [N].

    Parameters
    ----------
    F : cable tension [N]; q : joint angle [rad]; v_s : cable-bushing sliding velocity
    [m/s]; a1, a2 [N]; b11..b22 [-]; c1, c2 [rad] (Table 5.3); smoothing : optional tanh
    width for the direction switch [m/s] (the breakpoints in q stay exact).
    """
    pos = a1 + ca.if_else(q >= c1, b11, b12) * F * ca.sin((q - c1) / 2)
    neg = a2 + ca.if_else(q >= c2, b21, b22) * F * ca.sin((q - c2) / 2)
    if smoothing is None:
        return ca.if_else(v_s > 0, pos, ca.if_else(v_s < 0, neg, 0))
    s = _sign(v_s, smoothing)
    # smooth blend of the two branches that vanishes at rest like 5.13
    return s**2 * ((1 + s) / 2 * pos + (1 - s) / 2 * neg)


def passive_bushing_force(F, q, v_s, *, smoothing: float | None = None, **coeffs):
    """Sliding-cable friction with the magnitude of eq. (5.13), always opposing the
    sliding: sign(v_s) |F_a(F, q, v_s)| [N] (0 at rest).

    With Table 5.3's coefficients eq. (5.13) as printed changes sign inside the range
    (the fit describes the measured tension deviation, not only friction), so the
    element it gives supplies energy; this reading keeps 5.13's magnitude and makes
    F_a v_s >= 0.  ``smoothing``: tanh width of the direction switch [m/s]; the
    coefficients as in :func:`bushing_force`.
    """
    pos = ca.fabs(bushing_force(F, q, 1.0, **coeffs))
    neg = ca.fabs(bushing_force(F, q, -1.0, **coeffs))
    s = ca.sign(v_s) if smoothing is None else ca.tanh(v_s / smoothing)
    return s * ((1 + s) / 2 * pos + (1 - s) / 2 * neg)


#: tanh width of the sliding direction in a simulated bushing element [m/s] (assumed: a
#: fixed-step integrator needs a smooth switch; 3 % of the bench's peak sliding speed)
BUSHING_SMOOTHING_M_S = 1e-4

#: coefficients of eq. (5.13) per cable, Table 5.3's order
BUSHING_COEFFS = ("a1", "a2", "b11", "b12", "b21", "b22", "c1", "c2")

#: readings of eq. (5.13) in a bushing element: ``"table"`` (F_a as printed, with Table
#: 5.3's coefficients it supplies energy) and ``"passive"`` (its magnitude, opposing the
#: sliding: :func:`passive_bushing_force`)
BUSHING_LAWS = ("table", "passive")

LAWS = ("exact", "karnopp", "tanh")


def screw_nut_friction(n: int, *, ratio, mean_diameter, friction_angle, lead_angle,
                       gear_ratio, law: str = "exact", band: float = 1e-2,
                       name: str = "friction") -> Component:
    """Screw-nut friction as an R-component on the motor shaft (eq. (2.22)).

    2.22 is the *total* cable load of the screw: it already contains the ideal
    lead torque -(d/2N_g) tan(alpha) dF ~= -N_t dF that the actuator carries as its
    transmission term. The component returns the rest, tau_f = tau_2.22 + N_t dF, so
    that the motor feels exactly 2.22. At rest (exact sign) tau_f = N_t dF holds the
    load: the drive is not back-drivable.

    Parameters
    ----------
    law : str
        ``"exact"``: 2.22 with sign(omega) (0 at rest). ``"karnopp"``: 2.22 for
        |omega| >= band; inside the band the drive sticks -- the friction cancels the
        motor's drive torque up to the breakaway torques of eq. (2.22) (the set-valued law at
        rest, made single-valued by Karnopp's band). ``"tanh"``: sign replaced by
        tanh(omega / band). Exact and Karnopp agree outside the band; stiff integrators
        cope with Karnopp's law but not with the chattering sliding mode of the exact one
        at rest.
    band : float
        Karnopp velocity band or tanh width [rad/s at the motor].

    Port ``"motor"`` (flow_in: receives -omega_m, returns tau_f [N m]); signal inputs
    ``F1``, ``F2`` (cable tensions [N]) and, for Karnopp, ``drive`` (motor torque minus
    viscous torque k_m i - c_m omega [N m]); signals ``torque`` (tau_f) and ``load``
    (the 2.22 torque the motor feels).
    """
    if law not in LAWS:
        raise InputError(f"screw-nut friction law must be one of {LAWS}, got {law!r}")
    w_in = ca.SX.sym(f"{name}_w", n)
    omega = -w_in
    F1, F2 = ca.SX.sym(f"{name}_F1", n), ca.SX.sym(f"{name}_F2", n)
    geom = dict(mean_diameter=_dm(mean_diameter, n),
                friction_angle=np.broadcast_to(friction_angle, (n,)),
                lead_angle=np.broadcast_to(lead_angle, (n,)), gear_ratio=_dm(gear_ratio, n))
    inputs = [("F1", F1), ("F2", F2)]
    if law == "karnopp":
        drive = ca.SX.sym(f"{name}_drive", n)
        inputs.append(("drive", drive))
        slip = screw_nut_torque(omega, F1, F2, **geom)
        brake_fwd = -screw_nut_torque(ca.DM.ones(n), F1, F2, **geom)   # A >= 0
        brake_bwd = screw_nut_torque(-ca.DM.ones(n), F1, F2, **geom)   # B >= 0
        stick = ca.fmin(ca.fmax(-drive, -brake_fwd), brake_bwd)
        load = ca.if_else(ca.fabs(omega) < band, stick, slip)
    else:
        load = screw_nut_torque(omega, F1, F2, smoothing=band if law == "tanh" else None,
                                **geom)
    tau = load + _dm(ratio, n) * (F1 - F2)
    return component(
        name, ports=[Port("motor", "flow_in", w_in, tau, "N m", "rad/s")],
        dissipation=ca.dot(tau, w_in), signal_inputs=inputs,
        signals=[("torque", tau), ("load", load)],
        description=f"{n} screw-nut friction elements (eq. (2.22), {law})")


def harmonic_friction(n: int, *, alpha, beta, name: str = "friction") -> Component:
    """Harmonic-drive friction as an R-component on the motor shaft (eq. (5.1)).

    Port ``"motor"`` (flow_in: receives -omega_m, returns tau_f [N m]).
    """
    w_in = ca.SX.sym(f"{name}_w", n)
    tau = harmonic_drive_torque(-w_in, alpha=_dm(alpha, n), beta=_dm(beta, n))
    return component(
        name, ports=[Port("motor", "flow_in", w_in, tau, "N m", "rad/s")],
        dissipation=ca.dot(tau, w_in), signals=[("torque", tau)],
        description=f"{n} harmonic-drive friction elements eq. (5.1)")


def bushing_friction(n: int, *, params, smoothing: float | None = None, law: str = "table",
                     name: str = "bushing") -> Component:
    """Sliding-cable friction eq. (5.13) between the cable pairs and the chain.

    The force reaching the joint from cable k is its tension minus its bushing friction
    F_ak, so the chain receives dF - (F_a1 - F_a2). The sliding velocity of cable 1 is
    the anchor velocity v_j, that of cable 2 is -v_j; the bend is the joint's own angle
    q_j (one bushing per cable, at the joint it drives, as on the bench of Fig. 5.4).
    ``params`` is a :class:`~cdhr_design.params.BushingFriction` (same coefficients for
    every joint); ``law`` one of :data:`BUSHING_LAWS`.

    Ports ``"cable"`` (effort_in: dF of the cable pair) and ``"joint"`` (flow_in);
    signal inputs ``q`` (joint angle [rad]), ``F1``, ``F2`` [N]; signals ``Fa1``,
    ``Fa2`` [N].
    """
    dF = ca.SX.sym(f"{name}_dF", n)
    vj_in = ca.SX.sym(f"{name}_vj", n)   # received at the joint side: -v_j
    vj = -vj_in
    q = ca.SX.sym(f"{name}_q", n)
    F1, F2 = ca.SX.sym(f"{name}_F1", n), ca.SX.sym(f"{name}_F2", n)
    if law not in BUSHING_LAWS:
        raise InputError(f"bushing law must be one of {BUSHING_LAWS}, got {law!r}")
    force = bushing_force if law == "table" else passive_bushing_force
    co = {k: np.asarray(getattr(params, k), float) for k in BUSHING_COEFFS}
    fa1 = ca.vertcat(*[force(F1[i], q[i], vj[i], smoothing=smoothing,
                             **{k: float(v[0]) for k, v in co.items()}) for i in range(n)])
    fa2 = ca.vertcat(*[force(F2[i], q[i], -vj[i], smoothing=smoothing,
                             **{k: float(v[1]) for k, v in co.items()}) for i in range(n)])
    out = dF - (fa1 - fa2)
    return component(
        name, ports=[Port("cable", "effort_in", dF, vj, "N", "m/s"),
                     Port("joint", "flow_in", vj_in, out, "N", "m/s")],
        dissipation=ca.dot(fa1 - fa2, vj),
        signal_inputs=[("q", q), ("F1", F1), ("F2", F2)],
        signals=[("Fa1", fa1), ("Fa2", fa2)],
        description=f"{n} sliding-cable bushing friction elements eq. (5.13), {law} reading")
