"""Inner-loop plants from the models: cable pair G_p eq. (3.7) and actuator G_a eq. (3.9).

Both come from linearising the foundation's components for one joint -- never from
typed-in coefficients:

- G_p(s) = dF(s) / v_a(s) [N/(m/s)]: the reduced cable pair eq. (2.25) with the joint end
  held (the joint motion enters the inner loop as the disturbance d_a);
- G_a(s) = v_a(s) / u(s): the linear actuator 2.17 with its driver's PI current loop
  in torque mode (Table A.4 gains), output port free (the cable load is the
  disturbance d_f side of Fig. 3.5).

Conventions that reproduce Table B.1a (found by reading the tables against each other):

- cable normalisation: K1, c2, K3, c3 per unit length, strain rate 2 (v_a - v_j) / l_c
  for the pair eq. (2.25), l_c of Table A.4;
- N_t = p / (2 pi N_g) [m/rad] (pitch 3 mm/rev, N_g = 212.34);
- inertia at the motor: rotor plus gearbox, J_m + J_g (Table A.4);
- the driver's torque command u is in per mille of the motor's rated torque
  k_m i_n (the EPOS4 "target torque" unit): with it K_adc = N_t k_m i_n / (1000 c_m)
  = 9.31e-5 for both joints, as printed; in N m the gain would be 4000 times larger.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import control
import numpy as np

from ..errors import InputError, ModelError
from ..models import actuator as act
from ..models import cable as cab
from ..models.ports import assemble
from ..models.sources import flow_source, free_end
from ..params import Robot, load_robot

TORQUE_UNITS = ("permille", "Nm")


@dataclass(frozen=True, eq=False)
class Factored:
    """A SISO transfer function in the factored form of eqs. (B.1), (B.2):
    K_dc prod(1 + s/z_i) / prod(1 + s/p_i), zeros and poles as positive rates [rad/s]."""

    dc_gain: float
    zeros: tuple[float, ...]
    poles: tuple[float, ...]

    @classmethod
    def of(cls, tf: control.TransferFunction, tol: float = 1e-6) -> Factored:
        """Factor a stable minimum-phase real-root TF (tiny imaginary parts dropped)."""
        z = np.sort(-np.real(np.asarray(tf.zeros())))
        p = np.sort(-np.real(np.asarray(tf.poles())))
        return cls(float(np.real(tf.dcgain())), tuple(float(v) for v in z),
                   tuple(float(v) for v in p))


@dataclass(frozen=True, eq=False)
class JointPlants:
    """G_p and G_a of one joint, as python-control objects and in factored form."""

    joint: int
    cable: control.TransferFunction      # G_p [N / (m/s)]
    actuator: control.TransferFunction   # G_a [(m/s) / command unit]
    torque_unit: str
    command_scale: float                 # N m per command unit

    @property
    def cable_factored(self) -> Factored:
        """K_pdc, z_p, (p_p1, p_p2) of eq. (B.1)."""
        return Factored.of(self.cable)

    @property
    def actuator_factored(self) -> Factored:
        """K_adc, z_a, (p_a1, p_a2, p_a3) of eq. (B.2)."""
        return Factored.of(self.actuator)

    @property
    def loop(self) -> control.TransferFunction:
        """P = G_p G_a, eq. (3.11): command -> cable force difference [N / command unit]."""
        return self.cable * self.actuator


def cable_plant(robot: Robot, joint: int) -> control.TransferFunction:
    """G_p = dF / v_a of joint ``joint`` (1-based) from the cable pair of eq. (2.25)
    [N s/m]; the form of eq. (3.7)."""
    i = _index(robot, joint)
    mat = robot.cable_material
    lin = _cable_linearisation(float(robot.cables.length[i]), float(robot.cables.preload[i]))
    a, b, c, d = (np.asarray(m, dtype=float)
                  for m in lin(np.array([mat.K1, mat.c2, mat.K3, mat.c3], dtype=float)))
    # the nut source's flow points into the source: v_a = -(input 0)
    return -control.ss2tf(control.ss(a, b[:, :1], c, d[:, :1]))


@lru_cache(maxsize=16)
def _cable_linearisation(length: float, preload: float):
    """The linearised cable pair of :func:`cable_plant` (held joint end, output dF) with
    the material K1, c2, K3, c3 symbolic: assembled and differentiated once per cable
    geometry (at most 16 kept), evaluated per parameter set (the cable-parameter box of
    :mod:`.uncertainty` asks for 49 sets per joint).  Inputs are the nut's and the
    anchor's flows, in the order of the assembled system (input 0, the nut's, is the
    one :func:`cable_plant` reads, as ``System.linearize(...)[0, 0]`` does)."""
    import casadi as ca

    mat = ca.SX.sym("material", 4)
    pair = cab.cable_pair(1, length=length, preload=preload, K1=mat[0], c2=mat[1],
                          K3=mat[2], c3=mat[3], kind="four_element")
    sys_ = assemble("cable_pair", [pair, flow_source(1, name="nut"),
                                   flow_source(1, name="anchor")],
                    bonds=[("cables.actuator", "nut.port"), ("cables.joint", "anchor.port")])
    y = ca.vec(sys_.outputs["cables.dF"])
    jac = [ca.jacobian(sys_.xdot, sys_.x), ca.jacobian(sys_.xdot, sys_.u),
           ca.jacobian(y, sys_.x), ca.jacobian(y, sys_.u)]
    at_zero = ca.substitute(jac, [sys_.x, sys_.u],
                            [ca.DM.zeros(sys_.nx), ca.DM.zeros(sys_.nu)])
    return ca.Function("cable_pair_linear", [mat], at_zero)


def actuator_plant(robot: Robot, joint: int, torque_unit: str = "permille"
                   ) -> tuple[control.TransferFunction, float]:
    """G_a = v_a / u of joint ``joint`` under the driver's PI current loop, eq. (3.9).

    Returns the TF and the command scale [N m per command unit].
    """
    if torque_unit not in TORQUE_UNITS:
        raise InputError(f"torque_unit must be one of {TORQUE_UNITS}, got {torque_unit!r}")
    i = _index(robot, joint)
    m, d = robot.motor, robot.driver
    a = act.actuator(1, resistance=m.resistance[i], inductance=m.inductance[i],
                     torque_constant=m.torque_constant[i], inertia=robot.motor_inertia[i],
                     damping=m.damping[i], ratio=robot.transmission_ratio[i],
                     kind="torque_mode", kp=d.kp[i], ki=d.ki[i], friction_port=False)
    sys_ = assemble("actuator", [a, free_end(1, name="nut")],
                    bonds=[("actuator.cable", "nut.port")])
    lin = sys_.linearize(np.zeros(sys_.nx), outputs=["actuator.velocity"])
    scale = 1.0 if torque_unit == "Nm" else \
        float(m.torque_constant[i] * m.nominal_current[i]) / 1000.0
    return control.ss2tf(lin[0, 0]) * scale, scale


def joint_plants(robot: Robot | str, joint: int, torque_unit: str = "permille"
                 ) -> JointPlants:
    """G_p and G_a of one joint of ``robot`` (1-based joint number of the full robot;
    for ``two_link_rig`` joints 5 and 6 are its two joints)."""
    robot = load_robot(robot) if isinstance(robot, str) else robot
    g_a, scale = actuator_plant(robot, joint, torque_unit)
    return JointPlants(joint=joint, cable=cable_plant(robot, joint), actuator=g_a,
                       torque_unit=torque_unit, command_scale=scale)


@dataclass(frozen=True, eq=False)
class NominalPlants:
    """Nominal plants of eq. (B.4): G_pn = K_pn (1 + s/z_p) / (s (1 + s/p_p)),
    G_an = K_an / (1 + s/p_a)."""

    cable: control.TransferFunction
    actuator: control.TransferFunction
    K_pn: float
    z_p: float
    p_p: float
    K_an: float
    p_a: float

    @property
    def loop(self) -> control.TransferFunction:
        """P_n = G_pn G_an, eq. (3.12) [N / command unit]."""
        return self.cable * self.actuator


def nominal(plants: JointPlants, bandwidth: float = 100.0) -> NominalPlants:
    """Nominal plants by the rule of eq. (B.3), giving eq. (B.4): poles well below the band
    become integrators
    (1 + s/p ~ s/p), poles and zeros far above ``bandwidth`` [rad/s] are dropped.

    The cable's slowest pole p_p1 (~5e-5 rad/s, the creep of c_2) becomes the integrator:
    K_pn = K_pdc p_p1. The actuator keeps its mechanical pole p_a1 and drops the
    current-loop zero and poles (~3e3 rad/s).
    """
    c, a = plants.cable_factored, plants.actuator_factored
    p_slow, p_p = c.poles[0], c.poles[1]
    if p_slow > 1e-2 * bandwidth:
        raise ModelError(f"joint {plants.joint}: slowest cable pole {p_slow:.3g} rad/s is "
                         "not well below the band: no integrator approximation")
    k_pn = c.dc_gain * p_slow
    z_p = c.zeros[0]
    s = control.tf("s")
    g_pn = k_pn * (1 + s / z_p) / (s * (1 + s / p_p))
    slow = [p for p in a.poles if p < bandwidth]
    if len(slow) != 1 or any(z < bandwidth for z in a.zeros):
        raise ModelError(f"joint {plants.joint}: actuator has {len(slow)} poles below "
                         f"{bandwidth:g} rad/s; the first-order nominal form needs one")
    p_a = slow[0]
    g_an = a.dc_gain / (1 + s / p_a)
    return NominalPlants(cable=g_pn, actuator=g_an, K_pn=k_pn, z_p=z_p, p_p=p_p,
                         K_an=a.dc_gain, p_a=p_a)


def _index(robot: Robot, joint: int) -> int:
    names = list(robot.joint_names) or [f"J{k + 1}" for k in range(robot.n_joints)]
    label = f"J{joint}"
    if label in names:
        return names.index(label)
    if 1 <= joint <= robot.n_joints and not robot.joint_names:
        return joint - 1
    raise InputError(f"robot {robot.name!r} has no joint {joint} (joints: "
                     f"{', '.join(names)})")
