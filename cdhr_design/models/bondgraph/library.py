"""Ready-made bond graphs: textbook examples and the dissertation's subsystems.

- :func:`mass_spring_damper`: Se -> 1-junction with I, C, R;
- :func:`dc_motor`: the motor of the linear actuator, eq. (2.17) (Fig. 2.4): voltage
  source, winding R and L on a 1-junction, the GY k_m, rotor inertia and damping on a
  1-junction, the TF N_t to the nut loaded by the force dF;
- :func:`four_element_cable`: one cable of eq. (2.23): the spring K_1, the creep
  damper c_2 and the Kelvin element (K_3 || c_3) in series, driven by the elongation
  velocity.
"""

from __future__ import annotations

from .elements import GY, TF, C, I, One, R, Se, Sf, Zero
from .graph import BondGraph

__all__ = ["dc_motor", "four_element_cable", "mass_spring_damper"]


def mass_spring_damper(mass: float, stiffness: float, damping: float,
                       name: str = "msd") -> BondGraph:
    """Force F [N] on a mass [kg] held by a spring [N/m] and a damper [N s/m].

    States ``m.p`` (momentum [N s]) and ``k.q`` (spring elongation [m]); input ``F``.
    """
    g = BondGraph(name)
    g.add(Se("F"), One("v"), I("m", mass), C("k", 1.0 / stiffness), R("b", damping))
    for a, b in (("F", "v"), ("v", "m"), ("v", "k"), ("v", "b")):
        g.connect(a, b)
    g.positions.update({"F": (0.0, 0.0), "v": (1.0, 0.0), "m": (1.0, 1.0),
                        "k": (2.0, 0.0), "b": (1.0, -1.0)})
    return g


def dc_motor(*, resistance: float, inductance: float, torque_constant: float,
             inertia: float, damping: float, ratio: float,
             name: str = "dc_motor") -> BondGraph:
    """The DC motor and screw-nut of eq. (2.17) as a bond graph.

    Parameters: R_m [ohm], L_m [H], k_m [N m/A], J_m [kg m^2], c_m [N m s/rad], N_t
    [m/rad]. States ``L_m.p`` (flux linkage p_e [V s]) and ``J_m.p`` (momentum p_m
    [N m s]); inputs ``V`` [V] and ``dF`` [N], the cable force difference loading the
    nut. The nut velocity is the flow of bond ``nut`` (v_a = N_t omega_m, the sign
    convention of :mod:`cdhr_design.models.actuator`).
    """
    g = BondGraph(name)
    g.add(Se("V"), One("i"), R("R_m", resistance), I("L_m", inductance),
          GY("k_m", torque_constant), One("omega"), I("J_m", inertia), R("c_m", damping),
          TF("N_t", ratio), Se("load", input="dF"))
    g.connect("V", "i", "supply")
    g.connect("i", "R_m", "winding")
    g.connect("i", "L_m", "inductance")
    g.connect("i", "k_m", "electric")
    g.connect("k_m", "omega", "shaft")
    g.connect("omega", "J_m", "rotor")
    g.connect("omega", "c_m", "bearing")
    g.connect("omega", "N_t", "screw")
    g.connect("N_t", "load", "nut")
    g.positions.update({"V": (0, 0), "i": (1, 0), "R_m": (1, 1), "L_m": (1, -1),
                        "k_m": (2, 0), "omega": (3, 0), "J_m": (3, 1), "c_m": (3, -1),
                        "N_t": (4, 0), "load": (5, 0)})
    return g


def four_element_cable(*, length: float, K1: float, c2: float, K3: float, c3: float,
                       name: str = "cable") -> BondGraph:
    """One four-element cable of eq. (2.23) as a bond graph, in displacements.

    K_1, K_3 [N] and c_2, c_3 [N s] are normalised to the length l_c [m] (Table A.2), so
    the elements are C(l_c / K_1), R(c_2 / l_c), C(l_c / K_3), R(c_3 / l_c). States
    ``K1.q`` = l_c q_c1 and ``K3.q`` = l_c q_c2 [m]; input ``v`` [m/s], the elongation
    velocity (v_a - v_j); the cable force (above the preload) is the effort of bond
    ``drive``.
    """
    g = BondGraph(name)
    g.add(Sf("elongation", input="v"), Zero("series"), C("K1", length / K1),
          R("c2", c2 / length), One("kelvin"), C("K3", length / K3), R("c3", c3 / length))
    g.connect("elongation", "series", "drive")
    g.connect("series", "K1", "spring")
    g.connect("series", "c2", "creep")
    g.connect("series", "kelvin", "kelvin_in")
    g.connect("kelvin", "K3", "kelvin_spring")
    g.connect("kelvin", "c3", "kelvin_damper")
    g.positions.update({"elongation": (0, 0), "series": (1, 0), "K1": (1, 1),
                        "c2": (1, -1), "kelvin": (2, 0), "K3": (2, 1), "c3": (2, -1)})
    return g
