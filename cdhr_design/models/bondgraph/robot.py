"""The robot model eq. (2.40) with its actuators and cables written as bond graphs.

Two multi-bond graphs (bond size n, one component per joint) replace the hand-written
:func:`~cdhr_design.models.actuator.actuator` and
:func:`~cdhr_design.models.cable.cable_pair`; the multibody chain stays the recursive
CasADi component :func:`~cdhr_design.models.joint_chain.chain_component`:

- :func:`actuator_graph`: n DC motors with their screw-nut TF to the nut, eq. (2.17)
  (the graph of :func:`.library.dc_motor` on multi-bonds), and optionally the screw-nut
  friction eq. (2.22) as a modulated R on the motor-shaft 1-junction;
- :func:`cable_pair_graph`: the n four-element cable pairs in the reduced form eq. (2.25)
  (the default ``cable="four_element"`` of :func:`~cdhr_design.models.robots.build`);
- :func:`robot_from_bond_graphs`: both as components (:func:`.as_component`) joined to
  the chain like :func:`~cdhr_design.models.robots.build` joins its components.

State correspondence with ``robots.build(robot)`` (same order, same values)::

    actuator.L_m.p[i] = actuator.p_e[i]   flux linkage [V s]
    actuator.J_m.p[i] = actuator.p_m[i]   motor momentum [N m s]
    cables.K1.q[i]    = cables.dq1[i]     strain difference of the springs K_1 [-]
    cables.K3.q[i]    = cables.dq2[i]     strain difference of the Kelvin elements [-]
    chain.q[i], chain.p[i]                the same component
"""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np

from ...errors import InputError, ModelError
from ...params import Robot, load_robot
from ..friction import harmonic_drive_torque, screw_nut_torque
from ..joint_chain import chain_component
from ..ports import Component, assemble
from ..robots import ModelOptions, RobotModel, chain_of
from ..routing import jacobian_for
from ..system import System
from .component import as_component
from .elements import GY, TF, C, I, One, R, Se, Sf, Zero
from .graph import BondGraph

__all__ = ["STATE_MAP", "actuator_graph", "cable_pair_graph", "robot_from_bond_graphs",
           "state_map"]

#: bond-graph state name -> the state name of ``robots.build`` (per joint ``[i]``)
STATE_MAP = {"actuator.L_m.p": "actuator.p_e", "actuator.J_m.p": "actuator.p_m",
             "cables.K1.q": "cables.dq1", "cables.K3.q": "cables.dq2",
             "chain.q": "chain.q", "chain.p": "chain.p"}


def state_map(options: ModelOptions | None = None, **kw) -> dict[str, str]:
    """:data:`STATE_MAP` for the variant ``options`` (keywords override its fields) of
    :func:`robot_from_bond_graphs`: the linear-spring pair's one state is
    ``cables.K1.q`` = ``cables.dq``; the reduced motor has no ``L_m.p``."""
    opts = options or ModelOptions()
    opts = ModelOptions(**{**opts.__dict__, **kw}) if kw else opts
    out = dict(STATE_MAP)
    if opts.cable == "spring":
        out["cables.K1.q"] = "cables.dq"
        del out["cables.K3.q"]
    if opts.actuator == "dc_motor_reduced":
        del out["actuator.L_m.p"]
    return out


def _vector(label: str, value, n: int) -> tuple[float, ...]:
    """``value`` broadcast to n finite positive numbers, or an InputError."""
    try:
        arr = np.broadcast_to(np.asarray(value, dtype=float), (n,))
    except (TypeError, ValueError):
        raise InputError(f"{label} must be a number or {n} numbers, got {value!r}") from None
    if not np.all(np.isfinite(arr)) or not np.all(arr > 0):
        raise InputError(f"{label} must be finite and > 0, got {value!r}")
    return tuple(float(v) for v in arr)


def _count(n) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise InputError(f"number of joints must be an integer >= 1, got {n!r}")
    return int(n)


def actuator_graph(n: int, *, resistance, inductance, torque_constant, inertia, damping,
                   ratio, friction: dict | None = None, kind: str = "dc_motor",
                   friction_smoothing: float | None = None, name: str = "actuator"
                   ) -> tuple[BondGraph, list[tuple[str, ca.SX]]]:
    """n linear actuators eq. (2.17) as one multi-bond graph (bond size n).

    Parameters (per joint, a number or n numbers): R_m [ohm], L_m [H], k_m [N m/A], J_m
    [kg m^2], c_m [N m s/rad], N_t [m/rad]. ``friction``: None, or the screw-nut geometry
    of eq. (2.22) as keywords of :func:`~cdhr_design.models.friction.screw_nut_torque`
    (``mean_diameter`` d [m], ``friction_angle`` phi, ``lead_angle`` alpha [rad],
    ``gear_ratio`` N_g [-]); it becomes the R ``friction`` on the shaft 1-junction,
    modulated by the cable tensions F1, F2 [N], with the exact sign law or, given
    ``friction_smoothing`` [rad/s], sign replaced by tanh(omega_m / smoothing).
    ``kind="dc_motor_reduced"`` leaves out the inductance: the winding R_m then takes
    conductance causality, i = (V - k_m omega_m) / R_m, as the hand-written variant.

    Returns the graph and its modulating signals (``[("F1", sym), ("F2", sym)]`` with
    friction, else empty). States ``L_m.p`` (p_e [V s], full motor only), ``J_m.p`` (p_m
    [N m s]); inputs ``V`` [V] and ``dF`` [N] (source ``load``, the nut's port); nut
    velocity v_a = N_t omega_m is the flow of bond ``nut``, the sign convention of
    :mod:`cdhr_design.models.actuator`.
    """
    n = _count(n)
    if kind not in ("dc_motor", "dc_motor_reduced"):
        raise ModelError(f"actuator kind {kind!r} has no bond-graph model (expected "
                         "'dc_motor' or 'dc_motor_reduced')")
    par = {k: _vector(f"actuator {k}", v, n) for k, v in dict(
        resistance=resistance, inductance=inductance, torque_constant=torque_constant,
        inertia=inertia, damping=damping, ratio=ratio).items()}
    g = BondGraph(name)
    g.add(Se("V"), One("i"), R("R_m", par["resistance"]))
    if kind == "dc_motor":
        g.add(I("L_m", par["inductance"]))
    g.add(GY("k_m", par["torque_constant"]), One("omega"), I("J_m", par["inertia"]),
          R("c_m", par["damping"]), TF("N_t", par["ratio"]), Se("load", input="dF"))
    bonds = [("V", "i", "supply"), ("i", "R_m", "winding"),
             ("i", "k_m", "electric"), ("k_m", "omega", "shaft"),
             ("omega", "J_m", "rotor"), ("omega", "c_m", "bearing"),
             ("omega", "N_t", "screw"), ("N_t", "load", "nut")]
    if kind == "dc_motor":
        bonds.insert(2, ("i", "L_m", "inductance"))
    signals: list[tuple[str, ca.SX]] = []
    if friction is not None:
        want = {"mean_diameter", "friction_angle", "lead_angle", "gear_ratio"}
        if set(friction) != want:
            raise InputError(f"actuator friction needs exactly the keys {sorted(want)}, "
                             f"got {sorted(friction)}")
        geom = {k: np.broadcast_to(np.asarray(v, float), (n,)) for k, v in friction.items()}
        geom = {**geom, "mean_diameter": ca.DM(geom["mean_diameter"]),
                "gear_ratio": ca.DM(geom["gear_ratio"])}
        f1, f2 = ca.SX.sym(f"{name}_F1", n), ca.SX.sym(f"{name}_F2", n)
        nt = ca.DM(par["ratio"])

        def law(omega):
            # the R receives omega_m and returns the effort it absorbs: minus the torque
            # tau_f = tau_2.22 + N_t dF the drive feels beyond its ideal lead (friction.py)
            return -(screw_nut_torque(omega, f1, f2, smoothing=friction_smoothing, **geom)
                     + nt * (f1 - f2))

        g.add(R("friction", law=law))
        bonds.append(("omega", "friction", "screw_friction"))
        signals = [("F1", f1), ("F2", f2)]
    for tail, head, bond in bonds:
        g.connect(tail, head, bond, size=n)
    return g, signals


def cable_pair_graph(n: int, *, length, K1, c2, K3, c3, damping_time: float = 0.0,
                     kind: str = "four_element", name: str = "cables") -> BondGraph:
    """n antagonistic four-element cable pairs in the reduced form eq. (2.25).

    K_1, K_3 [N] and c_2, c_3 [N s] are normalised to the length l_c [m] (Table A.2).
    Both cable ends are flow sources on the 0-junction ``series`` (common effort dF, the
    force difference [N]): ``actuator`` (input ``va``, the nut velocity v_a [m/s]) and
    ``joint`` (input ``vj``, minus the anchor velocity v_j [m/s]); the pair elongates at
    v_a - v_j. The TF ``strain`` (ratio 2 / l_c [1/m]) turns that into the rate of the
    strain difference q_c1 - q_c12, so the storage states are the reduced strains of
    eq. (2.25): ``K1.q`` = dq_1, ``K3.q`` = dq_2 [-]. Behind it the pair's elements, in
    strain units (effort l_c dF / 2 [N m]): C(2 / (l_c K_1)), R(l_c c_2 / 2) in series
    with C(2 / (l_c K_3)) || R(l_c c_3 / 2).

    ``kind="spring"``: the linear-spring pair (K_1 alone, state ``K1.q`` = dq [-]).
    ``damping_time`` tau_d [s] > 0 adds the structural dashpot of each cable
    (:func:`~cdhr_design.models.cable.cable_pair`): an R(l_c tau_d K_1 / 2) on the
    1-junction ``rate`` between the TF and the springs, so it carries the strain-rate
    difference and adds tau_d K_1 (2 de/dt) to dF, dissipating 2 tau_d K_1 l_c (de/dt)^2
    per pair [W].
    """
    n = _count(n)
    if kind not in ("four_element", "spring"):
        raise ModelError(f"cable kind {kind!r} has no bond-graph pair model (expected "
                         "'four_element' or 'spring')")
    tau_d = float(damping_time)
    if not np.isfinite(tau_d) or tau_d < 0:
        raise InputError(f"cable damping time must be finite and >= 0 s, got {damping_time!r}")
    lc = np.asarray(_vector("cable length", length, n))
    for label, v in (("K1", K1), ("c2", c2), ("K3", K3), ("c3", c3)):
        if isinstance(v, ca.SX | ca.MX):
            raise ModelError(f"cable_pair_graph: {label} must be a number (a symbolic "
                             "cable material is not supported by the bond-graph model)")
        _vector(f"cable {label}", v, 1)
    g = BondGraph(name)
    g.add(Sf("actuator", input="va"), Sf("joint", input="vj"), Zero("ends"),
          TF("strain", tuple(2.0 / lc)), Zero("series"), C("K1", tuple(2.0 / (lc * K1))))
    bonds = [("actuator", "ends", "drive"), ("joint", "ends", "anchor"),
             ("ends", "strain", "pair"), ("series", "K1", "spring")]
    if tau_d > 0:
        g.add(One("rate"), R("damping", tuple(lc * tau_d * K1 / 2.0)))
        bonds += [("strain", "rate", "strains"), ("rate", "series", "elastic"),
                  ("rate", "damping", "dashpot")]
    else:
        bonds.append(("strain", "series", "strains"))
    if kind == "four_element":
        g.add(R("c2", tuple(lc * c2 / 2.0)), One("kelvin"), C("K3", tuple(2.0 / (lc * K3))),
              R("c3", tuple(lc * c3 / 2.0)))
        bonds += [("series", "c2", "creep"), ("series", "kelvin", "kelvin_in"),
                  ("kelvin", "K3", "kelvin_spring"), ("kelvin", "c3", "kelvin_damper")]
    for tail, head, bond in bonds:
        g.connect(tail, head, bond, size=n)
    return g


def _indexed(comp: Component, n: int) -> Component:
    """A one-joint robot's graph names its states and inputs without an index (its bonds
    are scalar); the hand-written build says ``[0]``: the same names here."""
    if n != 1:
        return comp
    return replace(comp, state_names=tuple(f"{s}[0]" for s in comp.state_names),
                   input_names=tuple(f"{s}[0]" for s in comp.input_names))


def _with_signals(comp: Component, signals) -> Component:
    """``comp`` with extra signals (expressions of its own symbols)."""
    return replace(comp, signals=comp.signals + tuple(signals))


def robot_from_bond_graphs(robot: Robot | str, options: ModelOptions | None = None,
                           **kw) -> System:
    """The model eq. (2.40) of ``robot`` from the bond graphs of this module and the chain.

    Supports, of :class:`~cdhr_design.models.robots.ModelOptions`: ``cable`` =
    ``"four_element"`` (eq. (2.25)) or ``"spring"``, with any ``cable_damping_time`` tau_d
    [s]; ``actuator`` = ``"dc_motor"`` (eq. (2.17)) or ``"dc_motor_reduced"``; ``friction``
    False, or True with the parameter set's screw-nut eq. (2.22) (``friction_law`` =
    ``"exact"`` or ``"tanh"`` with ``friction_band``) or harmonic drive eq. (5.1). Other
    options (rigid cables, whose motor inertia the hand-written model lumps into the chain
    across the component boundary; Karnopp sticking; bushings; pulleys) raise a
    :class:`ModelError` naming them. Components ``actuator`` (graph), ``cables`` (graph),
    ``chain``; bonds actuator.cable -- cables.actuator and cables.joint -- chain.cables,
    the screw-nut friction modulated by the links cables.F1/F2 -> actuator.F1/F2. The
    state correspondence with :func:`~cdhr_design.models.robots.build` is
    :data:`STATE_MAP`.
    """
    robot = load_robot(robot) if isinstance(robot, str) else robot
    opts = options or ModelOptions()
    if kw:
        try:
            opts = ModelOptions(**{**opts.__dict__, **kw})
        except TypeError as exc:
            raise InputError(f"robot_from_bond_graphs: {exc}") from None
    unsupported = {k: getattr(opts, k) for k, default in (
        ("bushing", False), ("pulleys", None), ("symbolic_cable", False),
        ("voltage_limit", False)) if getattr(opts, k) != default}
    if opts.cable not in ("four_element", "spring"):
        unsupported["cable"] = opts.cable
    if opts.actuator not in ("dc_motor", "dc_motor_reduced"):
        unsupported["actuator"] = opts.actuator
    if opts.friction and opts.friction_law not in ("exact", "tanh"):
        unsupported["friction_law"] = opts.friction_law
    if unsupported:
        raise ModelError(f"robot_from_bond_graphs has no bond-graph model for the "
                         f"unsupported options {unsupported}")
    n = robot.n_joints
    friction = None
    smoothing = opts.friction_band if opts.friction_law == "tanh" else None
    kind = robot.actuator_friction if opts.friction else "none"
    if kind == "screw_nut":
        s = robot.screw
        friction = dict(mean_diameter=s.mean_diameter, friction_angle=s.friction_angle,
                        lead_angle=s.lead_angle, gear_ratio=robot.motor.gear_ratio)
    elif kind not in ("none", "harmonic"):
        raise ModelError(f"robot {robot.name!r}: actuator friction {kind!r} has no "
                         "bond-graph model (screw-nut eq. (2.22), harmonic drive eq. (5.1))")
    m = robot.motor
    a_graph, a_signals = actuator_graph(
        n, resistance=m.resistance, inductance=m.inductance,
        torque_constant=m.torque_constant, inertia=robot.motor_inertia, damping=m.damping,
        ratio=robot.transmission_ratio, friction=friction, kind=opts.actuator,
        friction_smoothing=smoothing)
    if kind == "harmonic":
        h = robot.harmonic_friction
        alpha, beta = (ca.DM(np.broadcast_to(np.asarray(v, float), (n,)))
                       for v in (h.alpha, h.beta))
        # the R on the shaft absorbs minus the friction torque eq. (5.1) the motor feels
        a_graph.add(R("friction", law=lambda omega: -harmonic_drive_torque(
            omega, alpha=alpha, beta=beta)))
        a_graph.connect("omega", "friction", "drive_friction", size=n)
    a_comp = _indexed(as_component(a_graph, {"cable": "load"},
                                   units={"cable": ("N", "m/s")}, signal_inputs=a_signals), n)
    mat = robot.cable_material
    c_graph = cable_pair_graph(n, length=robot.cables.length, K1=mat.K1, c2=mat.c2,
                               K3=mat.K3, c3=mat.c3, damping_time=opts.cable_damping_time,
                               kind=opts.cable)
    c_comp = _indexed(as_component(c_graph, {"actuator": "actuator", "joint": "joint"},
                                   units={"actuator": ("N", "m/s"), "joint": ("N", "m/s")}), n)
    d_force = c_comp.signal("drive.effort")      # dF [N], common effort of "ends"
    preload = ca.DM(np.broadcast_to(np.asarray(robot.cables.preload, float), (n,)))
    c_comp = _with_signals(c_comp, [("dF", d_force), ("F1", preload + d_force / 2),
                                ("F2", preload - d_force / 2)])
    chain = chain_of(robot)
    ch = chain_component(chain, jacobian_for(robot))
    links = [("cables.F1", "actuator.F1"), ("cables.F2", "actuator.F2")] if a_signals \
        else []
    sys_ = assemble(robot.name, [a_comp, c_comp, ch],
                    bonds=[("actuator.cable", "cables.actuator"),
                           ("cables.joint", "chain.cables")], links=links)
    return replace(sys_, robot_model=RobotModel(robot=robot, options=opts, chain=chain))
