"""A hydraulic gripper at the end effector as a bond graph (section 6.2, future work).

The dissertation proposes modelling "the dynamics of hydraulic or pneumatic grippers" in
pick-and-place with the same framework; this module draws one, it does not derive it::

    Se p_s --1-- MR valve (Q = G u dp, u the opening)          hydraulic side
            |
            0 chamber -- C oil (V / beta), R leak (to tank)
            |
            TF piston (1/A: p = F/A, v = Q/A)
            |
            1 stroke (v_rel) -- C spring, C contact, MR pad, R guide      jaw vs body
            |
            0 reaction (the internal force F between jaw and body)
           / \\
    1 v_jaw   1 v_body -- MTF tip (J_a(q)) -- Sf arm (qdot): the chain's torque port
      |
     I jaw

- supply: an ideal pressure source p_s (input ``p_supply`` [Pa]); valve: a modulated
  resistor (:class:`~.elements.MR`, conductance form) of opening ``valve`` in [0, 1];
- fluid: the compliance C = V / beta (eq. (2.7): p = q / C, q the compressed volume
  [m^3]); leakage: a linear R to tank;
- cylinder: a TF of ratio 1/A (eq. (2.13)) to the jaw's relative motion v_rel;
- jaw: the mass m in absolute momentum (eq. (2.8)), guide friction R, a linear return
  spring C, the contact C with the energy law of :func:`contact_energy` (zero force out
  of contact, it only pushes) and the contact damper (an MR in resistance form whose
  resistance fades out of contact);
- attached (``chain`` given): the gripper body is the last link; the jaw moves along the
  tool frame's x axis a(q); the body's velocity along it is v_body = J_a(q) qdot with
  J_a = a^T dp_tool/dq (1 x n), and the reaction F on the body reaches the chain's
  ``torque`` port as tau = J_a^T F through the MTF ``tip`` (power F v_body = tau . qdot).

**Simplifications** (also in :data:`SIMPLIFICATIONS`): the jaw is a point mass moving on
the tool axis whose kinetic energy counts only its axial velocity (J_a qdot + v_rel):
its transverse velocity, the Coriolis and centripetal forces of the rotating axis and its
weight are neglected (its transverse inertia belongs to the last link's mass, which is
not changed); the gripper body's mass and inertia are those of the last link's
parameter set; the object is massless, clamped between the jaw and a fixed finger of the
body, so the grasp force is internal and the arm feels the jaw's inertial force only;
the reaction acts at the tool point (the jaw's few millimetres of travel do not change
the lever arm); the chamber volume is constant in C; the valve is laminar; no stroke end
stops.

States ``gripper.oil.q`` (compressed volume [m^3]), ``gripper.jaw.p`` (jaw momentum
[N s]), ``gripper.spring.q`` (spring compression [m]), ``gripper.contact.q`` (pad
penetration [m], -gap when open).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path

import casadi as ca
import numpy as np

from ...errors import InputError, ModelError
from ..system import System
from .component import as_component
from .elements import MR, MTF, TF, C, I, One, R, Se, Sf, Zero
from .graph import BondGraph

__all__ = ["SIMPLIFICATIONS", "GripperParameters", "StaticGrasp", "contact_energy",
           "contact_force", "gripper_arm", "gripper_component", "gripper_graph",
           "gripper_state", "load_gripper", "static_grasp", "tool_axis_jacobian"]

#: what the attached gripper model leaves out (printed by the study and the report)
SIMPLIFICATIONS = (
    "jaw: a point mass on the tool x axis; only its axial velocity J_a(q) qdot + v_rel "
    "counts in its kinetic energy (transverse velocity, Coriolis and centripetal forces of "
    "the rotating axis, and its weight, are neglected)",
    "gripper body: its mass is the last link's of the parameter set (not changed)",
    "object: massless, clamped between the jaw and a fixed finger of the body (the grasp "
    "force is internal; the arm feels the jaw's inertial force only)",
    "reaction applied at the tool point (the jaw's travel does not change the lever arm)",
    "fluid: constant chamber volume in C = V / beta; laminar valve and leakage; ideal "
    "pressure supply; no stroke end stops",
)

#: quantity -> {key suffix: factor to SI}
_UNITS = {
    "Pa": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "bar": 1e5},
    "m3_sPa": {"m3_sPa": 1.0},
    "m3": {"m3": 1.0, "cm3": 1e-6},
    "m": {"m": 1.0, "mm": 1e-3},
    "kg": {"kg": 1.0, "g": 1e-3},
    "N_m": {"N_m": 1.0, "kN_m": 1e3},
    "Ns_m": {"Ns_m": 1.0},
    "N": {"N": 1.0},
}
#: section -> field -> (quantity, SI unit label, may be zero)
_SCHEMA = {
    "supply": {"pressure": ("Pa", "Pa", False)},
    "valve": {"conductance": ("m3_sPa", "m^3/(s Pa)", False)},
    "fluid": {"bulk_modulus": ("Pa", "Pa", False), "line_volume": ("m3", "m^3", False)},
    "leakage": {"conductance": ("m3_sPa", "m^3/(s Pa)", True)},
    "cylinder": {"bore": ("m", "m", False), "stroke": ("m", "m", False)},
    "jaw": {"mass": ("kg", "kg", False), "guide_damping": ("Ns_m", "N s/m", False)},
    "spring": {"stiffness": ("N_m", "N/m", False)},
    "contact": {"gap": ("m", "m", False), "stiffness": ("N_m", "N/m", False),
                "damping": ("Ns_m", "N s/m", False), "smoothing": ("m", "m", False)},
}


@dataclass(frozen=True)
class GripperParameters:
    """A hydraulic gripper's parameters, SI (loaded by :func:`load_gripper`).

    Attributes
    ----------
    supply_pressure : float
        p_s, gauge [Pa].
    valve_conductance : float
        G_v of the open valve, Q = G_v u dp [m^3/(s Pa)].
    bulk_modulus : float
        Effective beta of the fluid and line [Pa].
    line_volume : float
        V of the line and chamber [m^3].
    leakage_conductance : float
        Laminar leakage to tank [m^3/(s Pa)] (0: none).
    bore, stroke : float
        Piston diameter and stroke [m].
    jaw_mass : float
        Piston, rod and jaw [kg].
    guide_damping : float
        Viscous seal and guide friction [N s/m].
    spring_stiffness : float
        Return spring [N/m], relaxed at the open position (a preload would need an end
        stop there, which the model does not have).
    contact_gap : float
        Jaw travel from open to touching the object [m].
    contact_stiffness, contact_damping : float
        Pad stiffness [N/m] and damping in contact [N s/m].
    contact_smoothing : float
        Softplus width of the one-sided contact [m].
    name, source : str
        The set's name and where its values come from.
    sources : dict
        Section -> the stated assumption behind its values.
    """

    supply_pressure: float
    valve_conductance: float
    bulk_modulus: float
    line_volume: float
    leakage_conductance: float
    bore: float
    stroke: float
    jaw_mass: float
    guide_damping: float
    spring_stiffness: float
    contact_gap: float
    contact_stiffness: float
    contact_damping: float
    contact_smoothing: float
    name: str = "gripper"
    source: str = ""
    sources: dict = field(default_factory=dict, compare=False)

    @property
    def piston_area(self) -> float:
        """A = pi d^2 / 4 [m^2]."""
        return math.pi * self.bore**2 / 4.0

    @property
    def fluid_compliance(self) -> float:
        """C = V / beta [m^3/Pa]."""
        return self.line_volume / self.bulk_modulus

    def rows(self) -> list[tuple[str, str, float, str, str]]:
        """(section, parameter, SI value, unit, stated source) for a table."""
        out = []
        for section, fields_ in _SCHEMA.items():
            for name, (_q, unit, _z) in fields_.items():
                out.append((section, name, float(getattr(self, _attr(section, name))),
                            unit, self.sources.get(section, "")))
        out += [("derived", "piston_area", self.piston_area, "m^2", "pi bore^2 / 4"),
                ("derived", "fluid_compliance", self.fluid_compliance, "m^3/Pa",
                 "line_volume / bulk_modulus")]
        return out


def _attr(section: str, name: str) -> str:
    special = {("supply", "pressure"): "supply_pressure",
               ("valve", "conductance"): "valve_conductance",
               ("leakage", "conductance"): "leakage_conductance",
               ("fluid", "bulk_modulus"): "bulk_modulus",
               ("fluid", "line_volume"): "line_volume",
               ("cylinder", "bore"): "bore", ("cylinder", "stroke"): "stroke",
               ("jaw", "guide_damping"): "guide_damping"}
    return special.get((section, name), f"{section}_{name}")


def load_gripper(name_or_path: str | Path = "hydraulic_gripper") -> GripperParameters:
    """Load a gripper parameter set: a built-in name (``"hydraulic_gripper"``) or a TOML
    file; keys carry their unit (``pressure_MPa``), converted to SI.

    Raises
    ------
    InputError
        One line naming the file and the key: an unknown or missing key, a value that is
        not a number, negative or zero where it must be positive, outside the physical
        range of :func:`cdhr_design.params.io.check_magnitude`, or a contact gap not
        inside the stroke.

    Examples
    --------
    >>> par = load_gripper()
    >>> round(par.supply_pressure * par.piston_area)
    402
    """
    from ...params.io import ParameterError, check_magnitude, read_toml

    text = str(name_or_path)
    if text.endswith(".toml") or Path(text).exists():
        path = Path(text)
    else:
        path = Path(str(resources.files(__package__) / "data" / f"{text}.toml"))
        if not path.exists():
            raise InputError(f"{text}: no such gripper file and not a built-in set "
                             "(built-in: hydraulic_gripper)")
    doc = read_toml(path)
    for k in doc:
        if k not in (*_SCHEMA, "name", "description", "source"):
            raise ParameterError(f"{path}: {k}: unknown key (expected name, description, "
                                 f"source and the sections {', '.join(_SCHEMA)})")
    values: dict[str, float] = {}
    sources: dict[str, str] = {}
    for section, fields_ in _SCHEMA.items():
        table = doc.get(section)
        if not isinstance(table, dict):
            raise ParameterError(f"{path}: [{section}]: missing section")
        sources[section] = str(table.get("source", ""))
        seen = set()
        for key, raw in table.items():
            if key == "source":
                continue
            match = [(n, u, z, f) for n, (q, u, z) in fields_.items()
                     for s, f in _UNITS[q].items() if key == f"{n}_{s}"]
            if not match:
                keys = ", ".join(f"{n}_<{'|'.join(_UNITS[q])}>"
                                 for n, (q, _u, _z) in fields_.items())
                raise ParameterError(f"{path}: [{section}] {key}: unknown key (expected "
                                     f"{keys}, source)")
            name, unit, may_be_zero, factor = match[0]
            where = f"{path}: [{section}] {key}"
            if name in seen:
                raise ParameterError(f"{where}: {name} given twice")
            seen.add(name)
            if isinstance(raw, bool) or not isinstance(raw, int | float):
                raise ParameterError(f"{where}: expected a number, got {raw!r}")
            if raw < 0 or (raw == 0 and not may_be_zero):
                raise ParameterError(f"{where}: must be {'>= 0' if may_be_zero else '> 0'}"
                                     f", got {raw!r}")
            si = float(raw) * factor
            check_magnitude(si, where, unit)
            values[_attr(section, name)] = si
        for name in fields_:
            if _attr(section, name) not in values:
                raise ParameterError(f"{path}: [{section}] {name}: missing (give "
                                     f"{name}_<{'|'.join(_UNITS[fields_[name][0]])}>)")
    if values["contact_gap"] >= values["stroke"]:
        raise ParameterError(f"{path}: [contact] gap: {values['contact_gap']:g} m is not "
                             f"inside the stroke {values['stroke']:g} m")
    return GripperParameters(**values, name=str(doc.get("name", path.stem)),
                             source=str(doc.get("source", "")), sources=sources)


# -- constitutive laws -------------------------------------------------------------------
def _softplus(d, eps):
    """eps log(1 + exp(d / eps)) without overflow [m] (CasADi or numpy)."""
    if isinstance(d, ca.SX | ca.MX | ca.DM):
        return ca.fmax(d, 0) + eps * ca.log1p(ca.exp(-ca.fabs(d) / eps))
    d = np.asarray(d, float)
    return np.maximum(d, 0) + eps * np.log1p(np.exp(-np.abs(d) / eps))


def contact_energy(stiffness: float, smoothing: float):
    """The contact's energy law H(delta) = k s(delta)^2 / 2 [J] of the penetration delta
    [m], s the softplus of width ``smoothing`` [m]: zero (to exp(-gap/width)) out of
    contact, k delta^2 / 2 deep in it. Its force dH/d delta = k s(delta) sigma(delta /
    width) >= 0 for every delta: the contact only pushes (eq. (2.10) with a one-sided
    law). ``stiffness`` k [N/m]."""
    return lambda q: 0.5 * stiffness * _softplus(q, smoothing)**2


def contact_force(delta, par: GripperParameters) -> np.ndarray:
    """The pad's spring force k s(delta) sigma(delta / width) [N] at penetration delta [m]
    (numpy; the gradient of :func:`contact_energy`)."""
    d = np.asarray(delta, float)
    eps = par.contact_smoothing
    return par.contact_stiffness * _softplus(d, eps) * 0.5 * (1 + np.tanh(d / (2 * eps)))


# -- the graph ---------------------------------------------------------------------------
def gripper_graph(par: GripperParameters, *, arm: tuple[ca.SX, ca.SX] | None = None,
                  name: str = "gripper") -> BondGraph:
    """The gripper's bond graph (module docstring).

    Parameters
    ----------
    par : GripperParameters
    arm : (q, J_a), optional
        The joint-angle symbol q (n) [rad] and the 1 x n row J_a(q) [m/rad]: the body is
        carried by the arm and the Sf ``arm`` (bond size n) is the chain's port. Without
        it the body is fixed (the jaw's absolute and relative motions coincide).

    Returns
    -------
    BondGraph
        Inputs ``p_supply`` [Pa] and ``valve`` (opening, -); with ``arm`` also the Sf
        ``arm`` (input ``arm_flow``, joint rates [rad/s]) and the external signal ``q``.
    """
    area = par.piston_area
    eps = par.contact_smoothing
    c_pad = par.contact_damping
    g = BondGraph(name)
    g.add(Se("supply", input="p_supply"), One("valve_dp"),
          MR("valve", par.valve_conductance, signal="valve"), Zero("chamber"),
          C("oil", par.fluid_compliance), TF("piston", 1.0 / area), One("stroke"),
          C("spring", 1.0 / par.spring_stiffness),
          C("contact", energy_law=contact_energy(par.contact_stiffness, eps)),
          MR("pad", law=lambda s: c_pad * 0.5 * (1 + ca.tanh(s["contact.q"] / (2 * eps))),
             form="resistance"),
          R("guide", par.guide_damping), I("jaw", par.jaw_mass))
    bonds = [("supply", "valve_dp", "supply"), ("valve_dp", "valve", "orifice"),
             ("valve_dp", "chamber", "line"), ("chamber", "oil", "oil"),
             ("chamber", "piston", "cylinder"), ("piston", "stroke", "rod"),
             ("stroke", "spring", "return_spring"), ("stroke", "contact", "pad_spring"),
             ("stroke", "pad", "pad_damper"), ("stroke", "guide", "guide")]
    if par.leakage_conductance > 0:
        g.add(R("leak", 1.0 / par.leakage_conductance))
        bonds.append(("chamber", "leak", "leakage"))
    for tail, head, bond in bonds:
        g.connect(tail, head, bond)
    if arm is None:
        g.connect("stroke", "jaw", "jaw")
        return g
    q, jac = arm
    n = int(q.numel())
    if jac.shape != (1, n):
        raise ModelError(f"gripper_graph: J_a must be 1 x {n}, got {jac.shape}")
    g.add(One("v_jaw"), Zero("reaction"), One("v_body"),
          MTF("tip", law=lambda _s: jac, external=(("q", q),)), Sf("arm", input="arm_flow"))
    g.connect("v_jaw", "jaw", "jaw")
    g.connect("v_jaw", "reaction", "jaw_side")
    g.connect("reaction", "v_body", "body_side")
    g.connect("reaction", "stroke", "relative")
    g.connect("tip", "arm", "arm", size=n)        # port 1 of the MTF: the joint rates
    g.connect("v_body", "tip", "tool")
    return g


def tool_axis_jacobian(chain, q: ca.SX) -> ca.SX:
    """J_a(q) = a(q)^T dp/dq (1 x n) [m/rad]: the velocity of the tool point p along the
    tool frame's x axis a (the last frame of ``chain.fk``)."""
    frames = chain.fk(q)
    tool = frames if isinstance(frames, ca.SX) else list(frames)[-1]
    return ca.mtimes(tool[:3, 0].T, ca.jacobian(tool[:3, 3], q))


def gripper_component(par: GripperParameters, chain=None, *, name: str = "gripper"):
    """The gripper as a port component (:func:`~.component.as_component`).

    With ``chain`` (a :class:`~cdhr_design.models.multibody.Chain`) it has the port
    ``arm`` (flow_in: receives the joint rates [rad/s], returns the joint torques J_a^T F
    [N m]; join it to ``chain.torque``) and the signal input ``q`` (link ``chain.q``).
    Signals besides every bond's: ``pressure`` [Pa], ``contact_force`` (pad spring and
    damper) [N], ``jaw_position`` (travel from open) [m], ``valve_flow`` [m^3/s],
    ``reaction`` (force on the body along the tool axis) [N].
    """
    if chain is None:
        graph = gripper_graph(par, name=name)
        comp = as_component(graph, {})
    else:
        q = ca.SX.sym(f"{name}_q", chain.n_q)
        graph = gripper_graph(par, arm=(q, tool_axis_jacobian(chain, q)), name=name)
        comp = as_component(graph, {"arm": "arm"}, units={"arm": ("N m", "rad/s")},
                            signal_inputs=[("q", q)])
    sig = comp.signal
    extra = [("pressure", sig("oil.effort")),
             ("contact_force", sig("pad_spring.effort") + sig("pad_damper.effort")),
             ("jaw_position", comp.states[comp.state_names.index("contact.q")]
              + par.contact_gap),
             ("valve_flow", sig("orifice.flow"))]
    if chain is not None:
        extra.append(("reaction", sig("body_side.effort")))
    return replace(comp, signals=comp.signals + tuple(extra))


def gripper_arm(robot, par: GripperParameters | str = "hydraulic_gripper") -> System:
    """The robot model eq. (2.40) with the gripper on its last link.

    The arm is what :func:`~cdhr_design.models.robots.build` assembles with
    ``friction=False`` (DC motors eq. (2.17), four-element cable pairs eq. (2.25), the
    chain eqs. (2.33)-(2.35)) with the chain's ``torque`` port opened and joined to the
    gripper's ``arm`` port (``robots.build`` opens that port only for pulleys). Friction is
    left out so the run is smooth enough for an energy audit to 1e-9.

    Parameters
    ----------
    robot : Robot or str
    par : GripperParameters or str

    Returns
    -------
    System
        Components ``actuator``, ``cables``, ``chain``, ``gripper``; inputs
        ``actuator.V[i]`` [V], ``gripper.p_supply`` [Pa], ``gripper.valve`` [-];
        ``robot_model`` set (``robots.state_at`` works on it).
    """
    from ...params import load_robot
    from .. import actuator as act
    from .. import cable as cab
    from ..joint_chain import chain_component
    from ..ports import assemble
    from ..robots import ModelOptions, RobotModel, chain_of
    from ..routing import jacobian_for

    robot = load_robot(robot) if isinstance(robot, str) else robot
    par = load_gripper(par) if isinstance(par, str) else par
    n, m, mat = robot.n_joints, robot.motor, robot.cable_material
    a = act.actuator(n, resistance=m.resistance, inductance=m.inductance,
                     torque_constant=m.torque_constant, inertia=robot.motor_inertia,
                     damping=m.damping, ratio=robot.transmission_ratio, kind="dc_motor",
                     friction_port=False)
    c = cab.cable_pair(n, length=robot.cables.length, preload=robot.cables.preload,
                       K1=mat.K1, c2=mat.c2, K3=mat.K3, c3=mat.c3, kind="four_element")
    chain = chain_of(robot)
    ch = chain_component(chain, jacobian_for(robot), extra_torque=True)
    grip = gripper_component(par, chain)
    sys_ = assemble(f"{robot.name}_with_{par.name}", [a, c, ch, grip],
                    bonds=[("actuator.cable", "cables.actuator"),
                           ("cables.joint", "chain.cables"), ("gripper.arm", "chain.torque")],
                    links=[("chain.q", "gripper.q")])
    return replace(sys_, robot_model=RobotModel(robot=robot, options=ModelOptions(
        friction=False), chain=chain))


def gripper_state(system: System, par: GripperParameters, x=None) -> np.ndarray:
    """``x`` (default zero) with the gripper open and at rest relative to its body:
    spring relaxed, pad at -gap, no pressure, the jaw's momentum that of the body's
    velocity (zero for an arm at rest)."""
    x = system.zero_state() if x is None else np.array(x, dtype=float)
    x[system.state_index("gripper.spring.q")] = 0.0
    x[system.state_index("gripper.contact.q")] = -par.contact_gap
    x[system.state_index("gripper.oil.q")] = 0.0
    if "gripper.body_side.flow" in system.outputs:
        v = float(system.output("gripper.body_side.flow", x, None)[0])
        x[system.state_index("gripper.jaw.p")] = par.jaw_mass * v
    return x


# -- the static grasp --------------------------------------------------------------------
@dataclass(frozen=True)
class StaticGrasp:
    """The static balance of a closed grasp (valve open, nothing moving).

    Attributes
    ----------
    pressure : float
        p = p_s G u / (G u + G_leak), the chamber pressure with the leakage [Pa].
    force : float
        Grasp force F_c with F_c + F_spring = p A [N].
    penetration : float
        Pad penetration delta [m].
    spring_force : float
        F_spring = k_s (gap + delta) [N].
    simple_force : float
        p_s A - F_spring: the balance without the leakage [N].
    """

    pressure: float
    force: float
    penetration: float
    spring_force: float
    simple_force: float


def static_grasp(par: GripperParameters, opening: float = 1.0) -> StaticGrasp:
    """Solve the static grasp balance F_c(delta) + F_spring(delta) = p A (see
    :class:`StaticGrasp`); ``opening`` u in (0, 1].

    Raises
    ------
    ModelError
        If the pressure cannot close the jaw on the object, or the grasp needs more than
        the stroke.
    """
    from scipy.optimize import brentq

    gu = par.valve_conductance * float(opening)
    if not gu > 0:
        raise InputError(f"static_grasp: opening must be > 0, got {opening!r}")
    p = par.supply_pressure * gu / (gu + par.leakage_conductance)
    area = par.piston_area

    def spring(d):
        return par.spring_stiffness * (par.contact_gap + d)

    def residual(d):
        return float(contact_force(d, par)) + spring(d) - p * area

    lo, hi = -par.contact_gap, par.stroke - par.contact_gap
    if residual(lo) >= 0:
        raise ModelError(f"gripper {par.name!r}: p A = {p * area:.4g} N does not close the "
                         f"jaw against the spring ({spring(lo):.4g} N)")
    if residual(hi) < 0:
        raise ModelError(f"gripper {par.name!r}: the grasp needs more than the stroke "
                         f"{par.stroke:g} m")
    d = brentq(residual, lo, hi, xtol=1e-15, rtol=1e-14, maxiter=200)
    fs = spring(d)
    return StaticGrasp(pressure=p, force=p * area - fs, penetration=d, spring_force=fs,
                       simple_force=par.supply_pressure * area - fs)
