"""Ready assemblies: the full robot model eq. (2.40) for any parameter set.

``build(robot, cable=..., actuator=..., friction=...)`` joins, per Fig. 2.9,

    voltage -> actuator --(nut: dF, v_a)-- cable pairs --(anchors: dF, v_j)-- chain
                 |                            |  F1, F2 (signals)
                 +--(shaft: tau_f, w)-- friction

with an optional bushing-friction element between the cables and the chain eq. (5.13).
The same robot can be built with any cable model and actuator model; the rigid cable
lumps the motor inertia into the chain (J_l^T J_m / N_t^2 J_l) since an inertia on each
side of an inextensible link would be in derivative causality.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from ..errors import InputError, ModelError
from ..params import Robot, load_robot
from ..params.schema import fingerprint
from . import actuator as act
from . import cable as cab
from . import friction as fri
from .joint_chain import chain_component
from .multibody import Chain
from .ports import assemble
from .routing import jacobian_for
from .system import System

CABLE_MODELS = (*cab.KINDS, "flory", "hysteretic")
ACTUATOR_MODELS = ("dc_motor", "dc_motor_reduced", "torque_mode", "force_source")


@dataclass(frozen=True)
class ModelOptions:
    """Which variant of each subsystem to assemble.

    Attributes
    ----------
    cable : str
        One of :data:`CABLE_MODELS` (default the reduced four-element pair, 2.25);
        ``"flory"``: Flory's model per cable (four-element part in series with the
        elasto-plastic K_p || R_p, Fig. 2.7a; with the material's Bouc-Wen element when it
        has one), ``"hysteretic"``: the per-cable four-element model with the material's
        Bouc-Wen element (:mod:`~cdhr_design.models.flory`).
    actuator : str
        One of :data:`ACTUATOR_MODELS` (default the full DC motor, 2.17).
    friction : bool
        Include the actuator friction of the parameter set (screw-nut eq. (2.22) or harmonic
        drive eq. (5.1)).
    bushing : bool
        Include sliding-cable bushing friction eq. (5.13), if the set has its parameters.
    friction_law : str
        Screw-nut friction law: ``"exact"`` (eq. (2.22) with sign(), the default of the
        model), ``"karnopp"`` (eq. (2.22) outside a velocity band, sticking inside: what the
        simulator uses, see :func:`for_simulation`) or ``"tanh"`` (smoothed sign).
    friction_band : float
        Karnopp band / tanh width [rad/s of the motor].
    bushing_law : str
        Reading of eq. (5.13) (:data:`~cdhr_design.models.friction.BUSHING_LAWS`):
        ``"table"`` as printed, ``"passive"`` its magnitude opposing the sliding.
    bushing_smoothing : float or None
        None: exact direction switch in 5.13; a number: tanh width [m/s].
    voltage_limit : bool
        ``actuator="torque_mode"`` only: clip the driver's output at the supply voltage
        V_max of the parameter set (with anti-windup).
    cable_damping_time : float
        tau_d [s] of the structural dashpot in parallel with each elastic cable
        (:func:`~cdhr_design.models.cable.cable_pair`); 0 (default) is the published model.
    pulleys : mapping or None
        Gravity-compensating pulley pairs: joint index (0-based) -> (theta [rad], torque
        [N m]) tables (:func:`~cdhr_design.models.pulleys.pulley_component`).
    symbolic_cable : bool
        Leave the cable material K1, c2, K3, c3 and the damping time tau_d as a CasADi
        symbol (``system.parameters``, names in ``system.parameter_names``): one model
        serves every sample of a Table A.2 sweep.  Such a System has free symbols; use it
        through tools that take the parameters as an input
        (:func:`~cdhr_design.simulation.sampled.simulate_sampled`).
    """

    cable: str = "four_element"
    actuator: str = "dc_motor"
    friction: bool = True
    bushing: bool = False
    friction_law: str = "exact"
    friction_band: float = 1e-2
    bushing_law: str = "table"
    bushing_smoothing: float | None = None
    voltage_limit: bool = False
    cable_damping_time: float = 0.0
    pulleys: dict | None = None
    symbolic_cable: bool = False


@dataclass(frozen=True, eq=False)
class RobotModel:
    """What a robot :class:`System` was built from (``system.robot_model``).

    Attributes
    ----------
    robot : Robot
        The parameter set (SI units).
    options : ModelOptions
        The subsystem variants chosen.
    chain : Chain
        The multibody chain of eqs. (2.33)-(2.35) (numeric M(q), g(q), kinematics).
    """

    robot: Robot
    options: ModelOptions
    chain: Chain

    @property
    def n_joints(self) -> int:
        """Number of joints."""
        return self.robot.n_joints


def robot_model_of(system: System) -> RobotModel:
    """``system.robot_model``, or an :class:`~cdhr_design.errors.InputError` naming the
    system when it was not built by :func:`build`."""
    if system.robot_model is None:
        raise InputError(f"system {system.name!r} is not a robot model (build it with "
                         "cdhr_design.models.robots.build)")
    return system.robot_model


def cable_model_of(robot: Robot) -> str:
    """The cable model the robot's material calls for: ``"flory"`` when it has Flory's
    part (K_p, c_p), ``"hysteretic"`` when it has a Bouc-Wen element, else the reduced
    four-element pair eq. (2.25)."""
    mat = robot.cable_material
    if mat.Kp is not None and mat.cp is not None:
        return "flory"
    if all(v is not None for v in (mat.hysteresis_stiffness, mat.hysteresis_beta,
                                   mat.hysteresis_gamma)):
        return "hysteretic"
    return "four_element"


def _hysteretic_cables(robot: Robot, kind: str, material, tau_d):
    """The cable pairs of ``cable="flory"`` or ``"hysteretic"`` from the material's
    Flory (K_p, c_p, the cables' pre-stretch) and Bouc-Wen parameters."""
    from .flory import hysteretic_pair

    mat, cables = robot.cable_material, robot.cables
    hyst = (mat.hysteresis_stiffness, mat.hysteresis_beta, mat.hysteresis_gamma)
    have_h = all(v is not None for v in hyst)
    plastic = None
    if kind == "flory":
        if mat.Kp is None or mat.cp is None:
            raise ModelError(f"cable='flory': the material {mat.name!r} of {robot.name} has no "
                             "Flory parameters ([material] Kp_N and cp_Ns); identify them "
                             "(cdhr identify cable-damping) or set them")
        fmax = cables.preload if cables.prestretch is None else cables.prestretch
        plastic = (mat.Kp, mat.cp, fmax)
    elif not have_h:
        raise ModelError(f"cable='hysteretic': the material {mat.name!r} of {robot.name} has "
                         "no Bouc-Wen element ([material] hysteresis_stiffness_N, "
                         "hysteresis_beta, hysteresis_gamma)")
    return hysteretic_pair(robot.n_joints, length=cables.length, preload=cables.preload,
                           K1=material[0], c2=material[1], K3=material[2], c3=material[3],
                           plastic=plastic, hysteresis=hyst if have_h else None,
                           damping_time=tau_d)


_CHAINS: dict[bytes, Chain] = {}


def _chain_key(robot: Robot) -> bytes:
    return fingerprint(robot.kinematics) + b"#" + fingerprint(robot.links)


def chain_of(robot: Robot) -> Chain:
    """The rigid multibody chain of a parameter set (shared between parameter sets with
    the same kinematics and links: a robustness sweep that perturbs the cables builds it
    once)."""
    key = _chain_key(robot)
    hit = _CHAINS.get(key)
    if hit is None:
        if len(_CHAINS) > 32:
            _CHAINS.clear()
        hit = _CHAINS[key] = _build_chain(robot)
    return hit


def _build_chain(robot: Robot) -> Chain:
    k, lk = robot.kinematics, robot.links
    dh = np.column_stack([k.a, k.alpha, k.d, k.theta_offset])
    tool = None
    if k.tool is not None:
        tool = _dh_transform(k.convention, *k.tool)
    return Chain.from_dh(dh, k.convention, lk.mass, lk.com, lk.inertia, k.gravity,
                         tool=tool, joint_map=k.joint_map)


def _dh_transform(convention: str, a: float, alpha: float, d: float, theta: float):
    ca_, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    if convention == "modified":
        return np.array([[ct, -st, 0, a], [st * ca_, ct * ca_, -sa, -sa * d],
                         [st * sa, ct * sa, ca_, ca_ * d], [0, 0, 0, 1]])
    return np.array([[ct, -st * ca_, st * sa, a * ct], [st, ct * ca_, -ct * sa, a * st],
                     [0, sa, ca_, d], [0, 0, 0, 1]])


def build(robot: Robot | str, options: ModelOptions | None = None, **kw) -> System:
    """Assemble the model eq. (2.40) of ``robot`` with the chosen subsystem variants.

    Parameters
    ----------
    robot : Robot or str
        Parameter set or its name / file path.
    options : ModelOptions, optional
        Variants; keyword arguments override its fields (``cable="rigid"``).

    Returns
    -------
    System
        Components ``actuator``, ``cables``, ``chain`` and, when present, ``friction``
        and ``bushing``. ``system.robot_model`` holds the robot, the options and the
        chain; a symbolic cable puts its parameters in ``system.parameters``.

    Examples
    --------
    >>> sys_ = build("two_link_rig", cable="spring", friction=False)
    >>> sys_.nx
    10
    """
    robot = load_robot(robot) if isinstance(robot, str) else robot
    opts = options or ModelOptions()
    if kw:
        opts = ModelOptions(**{**opts.__dict__, **kw})
    if opts.cable not in CABLE_MODELS:
        raise InputError(f"cable model must be one of {CABLE_MODELS}, got {opts.cable!r}")
    if opts.actuator not in ACTUATOR_MODELS:
        raise InputError(f"actuator model must be one of {ACTUATOR_MODELS}, got "
                         f"{opts.actuator!r}")
    n = robot.n_joints
    rigid = opts.cable == "rigid"
    kind = opts.actuator
    if rigid and kind not in ("dc_motor", "force_source"):
        raise ModelError(f"actuator model {kind!r} cannot drive a rigid cable (its inertia "
                         "would be in derivative causality); use 'dc_motor' or "
                         "'force_source', or an elastic cable")
    if rigid and kind == "dc_motor":
        kind = "dc_motor_rigid"
    friction_kind = robot.actuator_friction if opts.friction else "none"
    if kind == "force_source":
        friction_kind = "none"
    if rigid and friction_kind == "screw_nut":
        raise ModelError("the screw-nut friction eq. (2.22) depends on the cable tensions, which a "
                         "rigid cable makes algebraic in the friction itself (an algebraic "
                         "loop); use an elastic cable model or friction=False")
    m = robot.motor
    nt = robot.transmission_ratio
    comps = []
    a = act.actuator(n, resistance=m.resistance, inductance=m.inductance,
                     torque_constant=m.torque_constant, inertia=robot.motor_inertia,
                     damping=m.damping, ratio=nt, kind=kind, kp=robot.driver.kp,
                     ki=robot.driver.ki, friction_port=friction_kind != "none",
                     voltage_limit=robot.driver.voltage_max
                     if opts.voltage_limit and kind == "torque_mode" else None)
    mat = robot.cable_material
    material = [mat.K1, mat.c2, mat.K3, mat.c3]
    params = None
    if opts.symbolic_cable:
        if not all(np.isfinite(v) for v in material):
            raise InputError(f"symbolic_cable: robot {robot.name!r} has a non-finite cable "
                             f"parameter (K1, c2, K3, c3 = {material}); the symbolic model "
                             "needs the four-element material")
        params = ca.SX.sym("cable_material", 5)
        material = [params[k] for k in range(4)]
    tau_d = opts.cable_damping_time if params is None else params[4]
    if opts.cable in ("flory", "hysteretic"):
        c = _hysteretic_cables(robot, opts.cable, material, tau_d)
    else:
        c = cab.cable_pair(n, length=robot.cables.length, preload=robot.cables.preload,
                           K1=material[0], c2=material[1], K3=material[2], c3=material[3],
                           kind=opts.cable, damping_time=tau_d)
    rotor = act.reflected_inertia(robot.motor_inertia, nt) if kind == "dc_motor_rigid" \
        else None
    chain = chain_of(robot)
    ch = chain_component(chain, jacobian_for(robot), rotor_inertia=rotor,
                         extra_torque=bool(opts.pulleys))
    comps += [a, c, ch]
    bonds = [("actuator.cable", "cables.actuator")]
    links = []
    if friction_kind == "screw_nut":
        s = robot.screw
        comps.append(fri.screw_nut_friction(
            n, ratio=nt, mean_diameter=s.mean_diameter, friction_angle=s.friction_angle,
            lead_angle=s.lead_angle, gear_ratio=m.gear_ratio, law=opts.friction_law,
            band=opts.friction_band))
        links += [("cables.F1", "friction.F1"), ("cables.F2", "friction.F2")]
        if opts.friction_law == "karnopp":
            links.append(("actuator.drive", "friction.drive"))
    elif friction_kind == "harmonic":
        h = robot.harmonic_friction
        comps.append(fri.harmonic_friction(n, alpha=h.alpha, beta=h.beta))
    if friction_kind != "none":
        bonds.append(("actuator.friction", "friction.motor"))
    if opts.pulleys:
        from .pulleys import pulley_component

        comps.append(pulley_component(n, opts.pulleys))
        bonds.append(("pulleys.chain", "chain.torque"))
    if opts.bushing:
        if robot.bushing_friction is None:
            raise ModelError(f"robot {robot.name!r} has no [bushing_friction] parameters")
        comps.append(fri.bushing_friction(n, params=robot.bushing_friction,
                                          smoothing=opts.bushing_smoothing,
                                          law=opts.bushing_law))
        bonds += [("cables.joint", "bushing.cable"), ("bushing.joint", "chain.cables")]
        links += [("chain.q", "bushing.q"), ("cables.F1", "bushing.F1"),
                  ("cables.F2", "bushing.F2")]
    else:
        bonds.append(("cables.joint", "chain.cables"))
    sys_ = assemble(robot.name, comps, bonds=bonds, links=links)
    names = () if params is None else tuple(
        f"cable_material.{k}" for k in ("K1", "c2", "K3", "c3", "damping_time"))
    return replace(sys_, parameters=params, parameter_names=names,
                   robot_model=RobotModel(robot=robot, options=opts, chain=chain))


def state_at(system: System, q=None, qdot=None) -> np.ndarray:
    """State vector of a robot System at joint angles ``q`` [rad] (momenta from qdot).

    Cable strains and motor states are zero: the cables carry only their preload. The
    momenta are M(q) qdot of the rigid chain (without a rigid cable's rotor inertia).
    """
    x = system.zero_state()
    model = robot_model_of(system)
    n = model.n_joints
    q = np.zeros(n) if q is None else np.asarray(q, dtype=float)
    sl = system.component_states["chain"]
    idx = np.arange(sl.start, sl.stop)
    x[idx[:n]] = q
    if "pulleys" in system.component_states:
        ps = system.component_states["pulleys"]
        x[ps.start:ps.stop] = q
    if qdot is not None:
        chain = model.chain
        x[idx[n:]] = chain.mass_matrix(q) @ np.asarray(qdot, dtype=float)
    return x
