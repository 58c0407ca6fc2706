"""Frozen dataclasses describing a robot, its actuators, cables and friction.

Every numeric field carries metadata: its quantity (see :mod:`units`), its sign
constraint, its shape and a one-line description that cites the dissertation table
it comes from. The loader (:mod:`cdhr_design.params.io`) reads these declarations, so
a field is declared exactly once.

Shapes: ``"scalar"``; ``"joint"`` (one value per actuated joint; a scalar in the
file is broadcast); ``"row"`` (one per DH row / link body); ``"vec3"``;
``"row_vec3"`` (a 3-vector per DH row); ``"row_inertia"`` (6 numbers per row:
Ixx, Iyy, Izz, Ixy, Ixz, Iyz); ``"matrix"`` (a 2-D array of any size).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np


def p(quantity: str, doc: str, *, sign: str = "positive", shape: str = "joint",
      required: bool = True, default=None):
    """Declare a numeric parameter field (see module docstring)."""
    meta = {"quantity": quantity, "doc": doc, "sign": sign, "shape": shape,
            "required": required}
    if required:
        return field(metadata=meta)
    return field(default=default, metadata=meta)


def text(doc: str, *, choices: tuple[str, ...] | None = None, required: bool = True,
         default: str = ""):
    """Declare a string field, optionally restricted to ``choices``."""
    meta = {"quantity": None, "doc": doc, "choices": choices, "required": required}
    if required:
        return field(metadata=meta)
    return field(default=default, metadata=meta)


def numeric_fields(cls) -> list:
    """The dataclass fields of ``cls`` that hold numbers."""
    return [f for f in fields(cls) if f.metadata.get("quantity") is not None]


@dataclass(frozen=True, eq=False)
class Motor:
    """Geared DC motor of one linear actuator (eq. (2.17); Tables A.4, A.5)."""

    resistance: np.ndarray = p("ohm", "winding resistance R_m")
    inductance: np.ndarray = p("H", "winding inductance L_m")
    torque_constant: np.ndarray = p("Nm_A", "torque constant k_m")
    inertia: np.ndarray = p("kg_m2", "rotor (load) inertia J_m seen at the motor shaft")
    damping: np.ndarray = p("Nms_rad", "rotary viscous damping c_m", sign="nonnegative")
    nominal_speed: np.ndarray = p("rad_s", "nominal speed omega_n")
    nominal_current: np.ndarray = p("A", "nominal current i_n")
    gear_ratio: np.ndarray = p("1", "gearbox reduction N_g (motor turns per output turn)")
    gearbox_inertia: np.ndarray = p("kg_m2", "gearbox inertia J_g at the motor shaft",
                                    sign="nonnegative", required=False, default=None)


@dataclass(frozen=True, eq=False)
class Driver:
    """Motor driver current loop and limits (EPOS4 50/8; Tables A.4, A.5)."""

    kp: np.ndarray = p("V_A", "current-loop proportional gain K_p")
    ki: np.ndarray = p("V_As", "current-loop integral gain K_i")
    voltage_max: np.ndarray = p("V", "supply / maximum voltage V_max")
    current_max: np.ndarray = p("A", "maximum current i_max")


@dataclass(frozen=True, eq=False)
class ScrewNut:
    """Screw-nut (or ball-screw) drive of a linear actuator (eqs. (2.17), (2.22))."""

    pitch: np.ndarray = p("m_rev", "screw lead p per revolution")
    mean_diameter: np.ndarray = p("m", "mean thread diameter d", required=False,
                                  default=None)
    friction_angle: np.ndarray = p("rad", "friction angle phi = atan(mu)",
                                   sign="nonnegative", required=False, default=None)
    lead_angle: np.ndarray = p("rad", "helix (lead) angle alpha", sign="nonnegative",
                               required=False, default=None)


@dataclass(frozen=True, eq=False)
class HarmonicFriction:
    """Harmonic-drive viscous friction tau_f = alpha atan(beta omega_m) (eq. (5.1), Table 5.2)."""

    alpha: np.ndarray = p("Nm", "friction amplitude alpha")
    beta: np.ndarray = p("s_rad", "velocity shape factor beta")
    alpha_uncertainty: np.ndarray = p("Nm", "95 % half-width of alpha", sign="nonnegative",
                                      required=False, default=None)
    beta_uncertainty: np.ndarray = p("s_rad", "95 % half-width of beta", sign="nonnegative",
                                     required=False, default=None)


@dataclass(frozen=True, eq=False)
class BushingFriction:
    """Sliding-cable bushing friction, eq. (5.13), Table 5.3: one column per cable (1, 2)."""

    a1: np.ndarray = p("N", "static force a_1 (v_s > 0)", sign="any", shape="pair")
    a2: np.ndarray = p("N", "static force a_2 (v_s < 0)", sign="any", shape="pair")
    b11: np.ndarray = p("1", "coefficient b_11 (v_s > 0, q >= c_1)", sign="any", shape="pair")
    b12: np.ndarray = p("1", "coefficient b_12 (v_s > 0, q < c_1)", sign="any", shape="pair")
    b21: np.ndarray = p("1", "coefficient b_21 (v_s < 0, q >= c_2)", sign="any", shape="pair")
    b22: np.ndarray = p("1", "coefficient b_22 (v_s < 0, q < c_2)", sign="any", shape="pair")
    c1: np.ndarray = p("rad", "breakpoint c_1", sign="any", shape="pair")
    c2: np.ndarray = p("rad", "breakpoint c_2", sign="any", shape="pair")


@dataclass(frozen=True, eq=False)
class CableMaterial:
    """Synthetic-fibre cable: four-element model normalised to length (Tables A.1, A.2).

    K1 and K3 are forces per unit strain [N]; c2 and c3 are forces per unit strain rate
    [N s]; the stiffness of a cable of length l is K1 / l.
    """

    name: str = text("material name")
    K1: float = p("N", "spring K_1 of the four-element model", shape="scalar")
    c2: float = p("Ns", "damper c_2 (creep)", shape="scalar")
    K3: float = p("N", "retarded-elasticity spring K_3", shape="scalar")
    c3: float = p("Ns", "retarded-elasticity damper c_3", shape="scalar")
    K1_uncertainty: float = p("N", "uncertainty of K_1", shape="scalar", sign="nonnegative",
                              required=False, default=0.0)
    c2_uncertainty: float = p("Ns", "uncertainty of c_2", shape="scalar", sign="nonnegative",
                              required=False, default=0.0)
    K3_uncertainty: float = p("N", "uncertainty of K_3", shape="scalar", sign="nonnegative",
                              required=False, default=0.0)
    c3_uncertainty: float = p("Ns", "uncertainty of c_3", shape="scalar", sign="nonnegative",
                              required=False, default=0.0)
    diameter: float = p("m", "cable diameter d", shape="scalar", required=False,
                        default=None)
    mass_per_length: float = p("kg_m", "mass per unit length", shape="scalar",
                               required=False, default=None)
    young_modulus: float = p("Pa", "Young modulus E", shape="scalar", required=False,
                             default=None)
    tensile_strength: float = p("Pa", "tensile strength R_m", shape="scalar",
                                required=False, default=None)
    source: str = text("source tables", required=False)
    damping_time: float = p("s", "Kelvin-Voigt structural damping time tau_d of the "
                            "cable-link modes (dashpot tau_d K_1 / l_c per cable)",
                            shape="scalar", sign="nonnegative", required=False, default=None)
    damping_time_min: float = p("s", "lower end of the tau_d interval (95 % when identified)",
                                shape="scalar", sign="nonnegative", required=False,
                                default=None)
    damping_time_max: float = p("s", "upper end of the tau_d interval (95 % when identified)",
                                shape="scalar", sign="nonnegative", required=False,
                                default=None)
    damping_source: str = text("where tau_d and its interval come from (an identification, "
                               "or 'assumed')", required=False)
    Kp: float = p("N", "plastic spring K_p of Flory's elasto-plastic part (Fig. 2.7a)",
                  shape="scalar", required=False, default=None)
    cp: float = p("Ns", "ratchet R_p of Flory's model as a one-way damper c_p (c_p / K_p: "
                  "the time the plastic strain takes to follow a new maximum)",
                  shape="scalar", required=False, default=None)
    hysteresis_stiffness: float = p("N", "Bouc-Wen hysteresis element stiffness k_h (per "
                                    "unit strain)", shape="scalar", required=False,
                                    default=None)
    hysteresis_beta: float = p("1", "Bouc-Wen beta (per unit strain, >= |gamma|)",
                               shape="scalar", required=False, default=None)
    hysteresis_gamma: float = p("1", "Bouc-Wen gamma (per unit strain)", shape="scalar",
                                sign="any", required=False, default=None)
    Kp_uncertainty: float = p("N", "95 % half-width of K_p (when identified)",
                              shape="scalar", sign="nonnegative", required=False,
                              default=None)
    hysteresis_stiffness_uncertainty: float = p("N", "95 % half-width of k_h (when "
                                                "identified)", shape="scalar",
                                                sign="nonnegative", required=False,
                                                default=None)
    hysteresis_beta_uncertainty: float = p("1", "95 % half-width of beta (when identified)",
                                           shape="scalar", sign="nonnegative",
                                           required=False, default=None)

    @property
    def damping_interval(self) -> tuple[float, float]:
        """(low, high) structural damping time tau_d [s]: the set's interval, or the
        nominal value at both ends, or (0, 0) when the set carries no damping."""
        nominal = 0.0 if self.damping_time is None else float(self.damping_time)
        lo = nominal if self.damping_time_min is None else float(self.damping_time_min)
        hi = nominal if self.damping_time_max is None else float(self.damping_time_max)
        return lo, hi

    def damping_note(self) -> str:
        """One line: the damping model, value, interval and source."""
        if self.damping_time is None:
            return f"{self.name}: no structural cable damping (published four-element model)"
        lo, hi = self.damping_interval
        src = f" ({self.damping_source})" if self.damping_source else ""
        extra = ""
        if self.hysteresis_stiffness is not None and self.hysteresis_beta is not None:
            extra += (f"; Bouc-Wen element k_h = {self.hysteresis_stiffness:.4g} N, beta = "
                      f"{self.hysteresis_beta:.4g}")
        if self.Kp is not None:
            extra += f"; Flory K_p = {self.Kp:.4g} N"
        return (f"{self.name}: Kelvin-Voigt cable damping tau_d = {self.damping_time:.3g} s, "
                f"interval {lo:.3g}-{hi:.3g} s{src}{extra}")


@dataclass(frozen=True, eq=False)
class Kinematics:
    """Denavit-Hartenberg description of the chain (Tables 1.1, 5.1)."""

    convention: str = text("DH convention", choices=("standard", "modified"))
    a: np.ndarray = p("m", "link length a (a_{i-1} on row i for modified DH)", sign="any",
                      shape="row")
    alpha: np.ndarray = p("rad", "link twist alpha", sign="any", shape="row")
    d: np.ndarray = p("m", "link offset d", sign="any", shape="row")
    theta_offset: np.ndarray = p("rad", "joint angle offset", sign="any", shape="row")
    gravity: np.ndarray = p("m_s2", "gravity vector in the base frame", sign="any",
                            shape="vec3")
    tool: np.ndarray = p("1", "fixed tool row (a [m], alpha [rad], d [m], theta [rad]) "
                         "after the last link", sign="any", shape="vec4", required=False,
                         default=None)
    joint_map: np.ndarray = p("1", "rows x joints map: row angle = offset + joint_map q",
                              sign="any", shape="matrix", required=False, default=None)


@dataclass(frozen=True, eq=False)
class Links:
    """Rigid bodies of the chain, one per DH row, in the row's own DH frame (Table A.4)."""

    mass: np.ndarray = p("kg", "link mass", sign="nonnegative", shape="row")
    com: np.ndarray = p("m", "centre of mass in the link frame", sign="any",
                        shape="row_vec3")
    inertia: np.ndarray = p("kg_m2", "inertia about the COM in the link frame "
                            "(Ixx, Iyy, Izz, Ixy, Ixz, Iyz)", sign="any",
                            shape="row_inertia")


@dataclass(frozen=True, eq=False)
class Cables:
    """The cable pair of each joint (Table A.4): length, preload, pulley radius."""

    length: np.ndarray = p("m", "cable length l_c")
    preload: np.ndarray = p("N", "cable preload T_p", sign="nonnegative")
    prestretch: np.ndarray = p("N", "largest tension each cable carried before (its "
                               "pre-stretch, >= T_p; Flory's model: plastic strain grows only "
                               "above it)", required=False, default=None)


@dataclass(frozen=True, eq=False)
class Routing:
    """Cable routing J_l: diagonal pulley radii (planar prototype) or coupled
    (eqs. (5.7), (5.8))."""

    kind: str = text("routing type", choices=("diagonal", "coupled"))
    radius: np.ndarray = p("m", "pulley radius r of each joint (diagonal routing)",
                           required=False, default=None)
    coupling: np.ndarray = p("m", "r_ji at [i, j]: distance of cable i from line k_j, "
                             "lower triangular cables x joints (coupled routing, eq. (5.7))",
                             sign="any", shape="matrix", required=False, default=None)

    def jacobian(self, q: np.ndarray | None = None) -> np.ndarray:
        """J_l(q) [m/rad]: cable-anchor velocities per joint velocity, numeric (numpy).

        The one implementation of J_l: diagonal routing (section 1.2.1, cables on the
        neutral axis over pulleys of radius r_i) ``J_l = diag(r)`` for every q; coupled
        routing (eq. (5.8)) ``J_l[i, j] = r_ji cos(q_j)`` for j <= i, the derivative of
        the anchor displacement of eq. (5.7).  :mod:`cdhr_design.models.routing` calls it
        for numeric q and writes the same expression for symbolic q.

        Parameters
        ----------
        q : array_like, optional
            (n,) joint angles [rad] (coupled routing only; default zero).

        Returns
        -------
        numpy.ndarray
            (n, n) J_l [m/rad].
        """
        if self.kind == "diagonal":
            return np.diag(np.asarray(self.radius, dtype=float))
        c = np.tril(np.asarray(self.coupling, dtype=float))
        q = np.zeros(c.shape[1]) if q is None else np.asarray(q, dtype=float).reshape(-1)
        return c * np.cos(q)[None, :]


@dataclass(frozen=True, eq=False)
class ForceSensors:
    """Cable force sensors (Table A.3); columns are (cable 1, cable 2) per joint."""

    gain: np.ndarray = p("N_V", "sensor gain", shape="matrix")
    offset: np.ndarray = p("N", "sensor offset", sign="any", shape="matrix")
    force_max: np.ndarray = p("N", "maximum measurable force", shape="matrix")


@dataclass(frozen=True, eq=False)
class Robot:
    """A complete robot parameter set: chain, actuators, cables, routing, friction."""

    name: str
    description: str
    source: str
    kinematics: Kinematics
    links: Links
    motor: Motor
    driver: Driver
    screw: ScrewNut
    cables: Cables
    cable_material: CableMaterial
    routing: Routing
    actuator_friction: str = "screw_nut"
    harmonic_friction: HarmonicFriction | None = None
    bushing_friction: BushingFriction | None = None
    force_sensors: ForceSensors | None = None
    joint_names: tuple[str, ...] = ()
    notes: str = ""

    @property
    def n_joints(self) -> int:
        """Number of actuated joints (generalised coordinates)."""
        return len(self.cables.length)

    @property
    def n_rows(self) -> int:
        """Number of DH rows (rigid bodies)."""
        return len(self.kinematics.a)

    @property
    def transmission_ratio(self) -> np.ndarray:
        """Total ratio N_t = p / (2 pi N_g) in m/rad: nut speed per motor speed.

        The text's N_s = 2 pi p is read as its inverse, p / (2 pi) [m/rad], the only
        reading that makes eq. (2.17) dimensionally right (v_a [m/s] = N_t omega_m).
        """
        return self.screw.pitch / (2.0 * np.pi * self.motor.gear_ratio)

    @property
    def motor_inertia(self) -> np.ndarray:
        """Total inertia at the motor shaft J_m + J_g [kg m^2]."""
        jg = self.motor.gearbox_inertia
        return self.motor.inertia + (0.0 if jg is None else jg)

    def cable_jacobian_matrix(self, q: np.ndarray | None = None) -> np.ndarray:
        """J_l(q) [m/rad] at joint angles ``q`` [rad] (default zero): anchor-point
        velocities per joint velocity, eq. (5.8) (:meth:`Routing.jacobian`)."""
        return self.routing.jacobian(q)


def fingerprint(obj, skip: tuple[str, ...] = (), _prefix: str = "") -> bytes:
    """Exact byte key of a parameter set (or one of its groups): every field's name,
    shape and value bits, recursively; fields named in ``skip`` as ``"group.field"`` are
    left out.  Two sets with the same fingerprint build the same model (used to share
    models between robustness samples)."""
    parts = []
    for f in fields(obj):
        name = f"{_prefix}{f.name}"
        if name in skip:
            continue
        value = getattr(obj, f.name)
        if hasattr(value, "__dataclass_fields__"):
            parts.append(name.encode() + b"{" + fingerprint(value, skip, name + ".") + b"}")
        elif value is None or isinstance(value, str | tuple):
            parts.append(f"{name}={value!r}".encode())
        else:
            arr = np.asarray(value, dtype=float)
            parts.append(f"{name}{arr.shape}=".encode() + arr.tobytes())
    return b"|".join(parts)
