"""Design specifications of non-circular pulley torque generators (section 4.4).

A :class:`PulleySpec` holds everything one design needs: the desired torque over the
range of motion, how a bidirectional torque is split between two antagonistic pulleys
(Tables 4.1, 4.3), the spring, the insertion length and the discretisation. Specs are
data: they are read from TOML (:func:`load_spec`), with the built-in examples of the
dissertation available by name (``pendulum``: 4.4.1, Table 4.1; ``generic``: 4.4.2,
Table 4.3). Every value inside is SI; a TOML key carries its unit as a suffix
(``stiffness_N_m``, ``theta_i_deg`` ...).

Sign convention: ``tau_d(theta)`` is the torque the mechanism must apply **to the joint**
(positive turns the link towards increasing theta). For gravity compensation it equals the
gravity torque ``g(q)`` of the robot model (the torque a joint supplies to hold the link).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w
from scipy.interpolate import CubicSpline

from .antagonistic import split_problem
from .errors import PulleySpecError
from .examples import BUILTIN_SPECS

__all__ = [
    "DesiredTorque",
    "PulleySpec",
    "PulleySpecError",
    "STANDARD_GRAVITY",
    "builtin_spec_names",
    "dumps_spec",
    "load_spec",
    "spec_from_dict",
]

#: standard gravity [m/s^2] used for the pendulum torque tau_max = M g l (Table 4.1)
STANDARD_GRAVITY = 9.80665

_TORQUE_KINDS = ("pendulum", "generic", "samples")


#: size limits of a design, refused before anything is allocated
MAX_GRID = 5001
MAX_PROFILE = 200_001


@dataclass(frozen=True)
class DesiredTorque:
    """Desired joint torque ``tau_d(theta)`` [N m] over the range of motion.

    Parameters
    ----------
    kind : {"pendulum", "generic", "samples"}
        ``pendulum``: ``tau_max cos(theta)`` eq. (4.37); ``generic``:
        ``a (cos(theta) - sin(theta)) + c`` eq. (4.43); ``samples``: a cubic spline through
        ``(theta, values)``.
    tau_max : float
        Peak torque of the pendulum law, N m (Table 4.1: 147.1 N m).
    a : float
        Amplitude of the generic law, N m (Table 4.3: 147.1 N m).
    c : float
        Offset of the generic law, N m (Table 4.3: 84.4 N m).
    theta : tuple of float
        Sample angles for ``samples``, rad, strictly increasing.
    values : tuple of float
        Sample torques for ``samples``, N m.
    """

    kind: str
    tau_max: float = 0.0
    a: float = 0.0
    c: float = 0.0
    theta: tuple[float, ...] = ()
    values: tuple[float, ...] = ()

    @cached_property
    def _spline(self) -> CubicSpline:
        return CubicSpline(np.asarray(self.theta), np.asarray(self.values))

    @cached_property
    def _spline_primitive(self):
        return self._spline.antiderivative()

    def __call__(self, theta: Any, der: int = 0) -> np.ndarray:
        """Torque or its derivative at ``theta``.

        Parameters
        ----------
        theta : array_like
            Joint angle, rad.
        der : {0, 1, 2}
            Derivative order.

        Returns
        -------
        numpy.ndarray
            ``d^der tau_d / d theta^der``, N m / rad^der.
        """
        th = np.asarray(theta, dtype=float)
        if self.kind == "pendulum":
            return self.tau_max * (np.cos, lambda x: -np.sin(x), lambda x: -np.cos(x))[der](th)
        if self.kind == "generic":
            c, s = np.cos(th), np.sin(th)
            return (self.a * (c - s) + self.c, self.a * (-s - c), self.a * (s - c))[der]
        return self._spline(th, der)

    def antiderivative(self, theta: Any) -> np.ndarray:
        """A primitive ``F`` with ``F' = tau_d``, N m rad (only differences are meaningful).

        Parameters
        ----------
        theta : array_like
            Joint angle, rad.

        Returns
        -------
        numpy.ndarray
            Primitive of the torque, J.
        """
        th = np.asarray(theta, dtype=float)
        if self.kind == "pendulum":
            return self.tau_max * np.sin(th)
        if self.kind == "generic":
            return self.a * (np.sin(th) + np.cos(th)) + self.c * th
        return self._spline_primitive(th)


@dataclass(frozen=True)
class PulleySpec:
    """One pulley design task (Tables 4.1 and 4.3).

    Parameters
    ----------
    name : str
        Name of the design.
    torque : DesiredTorque
        Desired torque on the joint, N m.
    theta_i, theta_f : float
        Range of motion [theta_i, theta_f] of the joint, rad.
    stiffness : float
        Spring stiffness ``k``, N/m.
    initial_elongation : float
        Spring elongation ``u0`` at the start of each pulley's range, m.
    insertion_length : float
        Distance ``L`` of the spring insertion point R from the joint axis, m.
    antagonistic : bool
        Split the torque between two antagonistic pulleys (needed when it changes sign).
    split_lambda : float
        Splitting torque coefficient ``lambda`` in (0, 1).
    d_off : float or None
        Torque offset of the split, N m; ``None`` applies the rule of
        :func:`cdhr_design.pulley.antagonistic.offset_rule`.
    d_off_margin : float
        Relative margin of that rule (0.25 reproduces Tables 4.1 and 4.3).
    order : int
        Polynomial order ``m`` of the convex moment arm eq. (4.7).
    n_grid : int
        Number of design angles, endpoints included; ``d_alpha = (theta_f - theta_i) /
        (n_grid - 1)`` (251 gives the 8.378e-3 rad of the tables).
    n_profile : int
        Number of profile points per designed arc (the outline that is manufactured).
    min_moment_arm : float
        Lower bound of the moment arm (eq. (4.12) with a margin), m; ``None`` = 1e-3 L.
    max_error : float or None
        Optional bound on the design-formula torque error of each pulley, N m (adds the
        constraint family ``torque_tolerance`` to the convex program).
    min_curvature_radius : float
        Least radius of curvature of the refined profile, m.
    report_angles : tuple of float
        Angles at which errors are tabulated (Tables 4.2, 4.4), rad.
    source : str
        Where the numbers come from.
    notes : str
        Free text.
    origin : str
        File or built-in name the spec was loaded from (used in error messages).
    """

    name: str
    torque: DesiredTorque
    theta_i: float
    theta_f: float
    stiffness: float
    initial_elongation: float
    insertion_length: float
    antagonistic: bool = True
    split_lambda: float = 0.5
    d_off: float | None = None
    d_off_margin: float = 0.25
    order: int = 5
    n_grid: int = 251
    n_profile: int = 2001
    min_moment_arm: float | None = None
    max_error: float | None = None
    min_curvature_radius: float = 1e-3
    report_angles: tuple[float, ...] = ()
    source: str = ""
    notes: str = ""
    origin: str = field(default="<spec>", compare=False)

    def grid(self) -> np.ndarray:
        """The design angles theta_0 .. theta_{n-1}, rad (endpoints included)."""
        return np.linspace(self.theta_i, self.theta_f, self.n_grid)

    @property
    def d_alpha(self) -> float:
        """Angle increment of the design grid, rad."""
        return (self.theta_f - self.theta_i) / (self.n_grid - 1)

    @property
    def moment_arm_floor(self) -> float:
        """The effective lower bound of the moment arm, m."""
        if self.min_moment_arm is None:
            return 1e-3 * self.insertion_length
        return self.min_moment_arm

    def tabulated_angles(self) -> np.ndarray:
        """Angles of the error table, rad (nine equally spaced angles by default)."""
        if self.report_angles:
            return np.asarray(self.report_angles, dtype=float)
        return np.linspace(self.theta_i, self.theta_f, 9)

    def with_(self, **changes: Any) -> PulleySpec:
        """A copy with some fields changed, validated again."""
        new = replace(self, **changes)
        _validate(new)
        return new


# --------------------------------------------------------------------------- loading

#: accepted unit suffixes -> factor to SI, per quantity
_UNITS: dict[str, dict[str, float]] = {
    "rad": {"rad": 1.0, "deg": math.pi / 180.0},
    "m": {"m": 1.0, "mm": 1e-3, "cm": 1e-2},
    "N_m": {"N_m": 1.0, "N_mm": 1e3, "kN_m": 1e3},
    "Nm": {"Nm": 1.0, "mNm": 1e-3},
    "kg": {"kg": 1.0, "g": 1e-3},
    "1": {"": 1.0},
}

#: section -> {field: (quantity, required)}
_SCHEMA: dict[str, dict[str, tuple[str, bool]]] = {
    "motion": {"theta_i": ("rad", True), "theta_f": ("rad", True)},
    "spring": {"stiffness": ("N_m", True), "initial_elongation": ("m", True)},
    "pulley": {"insertion_length": ("m", True), "order": ("int", False),
               "n_grid": ("int", False), "n_profile": ("int", False),
               "min_moment_arm": ("m", False), "max_error": ("Nm", False),
               "min_curvature_radius": ("m", False)},
    "split": {"antagonistic": ("bool", False), "lambda": ("1", False),
              "d_off": ("Nm", False), "d_off_margin": ("1", False)},
    "report": {"angles": ("rad_list", False)},
}
_TORQUE_FIELDS: dict[str, dict[str, tuple[str, bool]]] = {
    "pendulum": {"tau_max": ("Nm", False), "mass": ("kg", False), "length": ("m", False)},
    "generic": {"a": ("Nm", True), "c": ("Nm", True)},
    "samples": {"theta": ("rad_list", True), "torque": ("Nm_list", True)},
}
_TOP_KEYS = {"name": str, "source": str, "notes": str}


def builtin_spec_names() -> tuple[str, ...]:
    """Names of the built-in example specs (``pendulum``: Table 4.1, ``generic``: 4.3)."""
    return tuple(sorted(BUILTIN_SPECS))


def load_spec(path_or_name: str | Path) -> PulleySpec:
    """Load and validate a pulley design spec.

    Parameters
    ----------
    path_or_name : str or Path
        A TOML file or the name of a built-in example (``pendulum``, ``generic``).

    Returns
    -------
    PulleySpec
        The validated spec, SI units.

    Raises
    ------
    PulleySpecError
        One line naming the file, section and key of the first problem found.

    Examples
    --------
    >>> spec = load_spec("pendulum")
    >>> round(spec.torque.tau_max, 1), spec.stiffness
    (147.1, 30000.0)
    """
    text = str(path_or_name)
    if text in BUILTIN_SPECS:
        return spec_from_dict(tomllib.loads(BUILTIN_SPECS[text]), origin=f"<builtin {text}>")
    path = Path(text)
    if not path.exists():
        raise PulleySpecError(f"{text}: no such spec file and not a built-in example "
                              f"(built-in: {', '.join(builtin_spec_names())})")
    from ..params.io import read_toml

    return spec_from_dict(read_toml(path, PulleySpecError), origin=str(path))


def spec_from_dict(doc: dict[str, Any], origin: str = "<spec>") -> PulleySpec:
    """Build and validate a spec from a parsed TOML document.

    Parameters
    ----------
    doc : dict
        Sections ``torque``, ``motion``, ``spring``, ``pulley`` (required), ``split``,
        ``report`` (optional) and top-level ``name``, ``source``, ``notes``.
    origin : str
        Name used in error messages.

    Returns
    -------
    PulleySpec
    """
    known = set(_SCHEMA) | {"torque"} | set(_TOP_KEYS)
    for key in doc:
        if key not in known:
            raise PulleySpecError(f"{origin}: [{key}]: unknown section or key (expected one "
                                  f"of {', '.join(sorted(known))})")
    for key, typ in _TOP_KEYS.items():
        if key in doc and not isinstance(doc[key], typ):
            raise PulleySpecError(f"{origin}: {key}: expected a string")
    for section in ("torque", "motion", "spring", "pulley"):
        if section not in doc:
            raise PulleySpecError(f"{origin}: [{section}]: missing required section")
    values: dict[str, Any] = {}
    for section, schema in _SCHEMA.items():
        values.update({f"{section}.{k}": v for k, v in
                       _read_section(doc.get(section, {}), schema, origin, section).items()})
    torque = _read_torque(doc["torque"], origin)
    spec = PulleySpec(
        name=doc.get("name", Path(origin).stem),
        torque=torque,
        theta_i=values["motion.theta_i"],
        theta_f=values["motion.theta_f"],
        stiffness=values["spring.stiffness"],
        initial_elongation=values["spring.initial_elongation"],
        insertion_length=values["pulley.insertion_length"],
        antagonistic=values.get("split.antagonistic", True),
        split_lambda=values.get("split.lambda", 0.5),
        d_off=values.get("split.d_off"),
        d_off_margin=values.get("split.d_off_margin", 0.25),
        order=values.get("pulley.order", 5),
        n_grid=values.get("pulley.n_grid", 251),
        n_profile=values.get("pulley.n_profile", 2001),
        min_moment_arm=values.get("pulley.min_moment_arm"),
        max_error=values.get("pulley.max_error"),
        min_curvature_radius=values.get("pulley.min_curvature_radius", 1e-3),
        report_angles=tuple(values.get("report.angles", ())),
        source=doc.get("source", ""),
        notes=doc.get("notes", ""),
        origin=origin,
    )
    _validate(spec)
    return spec


def dumps_spec(spec: PulleySpec) -> str:
    """The spec as TOML text with SI keys (``load_spec`` of it gives an equal spec).

    Parameters
    ----------
    spec : PulleySpec

    Returns
    -------
    str
        TOML document.
    """
    t = spec.torque
    if t.kind == "pendulum":
        torque: dict[str, Any] = {"kind": "pendulum", "tau_max_Nm": t.tau_max}
    elif t.kind == "generic":
        torque = {"kind": "generic", "a_Nm": t.a, "c_Nm": t.c}
    else:
        torque = {"kind": "samples", "theta_rad": list(t.theta), "torque_Nm": list(t.values)}
    pulley: dict[str, Any] = {"insertion_length_m": spec.insertion_length,
                              "order": spec.order, "n_grid": spec.n_grid,
                              "n_profile": spec.n_profile,
                              "min_curvature_radius_m": spec.min_curvature_radius}
    if spec.min_moment_arm is not None:
        pulley["min_moment_arm_m"] = spec.min_moment_arm
    if spec.max_error is not None:
        pulley["max_error_Nm"] = spec.max_error
    split: dict[str, Any] = {"antagonistic": spec.antagonistic, "lambda": spec.split_lambda,
                             "d_off_margin": spec.d_off_margin}
    if spec.d_off is not None:
        split["d_off_Nm"] = spec.d_off
    doc: dict[str, Any] = {
        "name": spec.name, "source": spec.source, "notes": spec.notes, "torque": torque,
        "motion": {"theta_i_rad": spec.theta_i, "theta_f_rad": spec.theta_f},
        "split": split,
        "spring": {"stiffness_N_m": spec.stiffness,
                   "initial_elongation_m": spec.initial_elongation},
        "pulley": pulley,
    }
    if spec.report_angles:
        doc["report"] = {"angles_rad": list(spec.report_angles)}
    return tomli_w.dumps(doc)


def _read_section(raw: Any, schema: dict[str, tuple[str, bool]], origin: str,
                  section: str) -> dict[str, Any]:
    if not isinstance(raw, dict):
        raise PulleySpecError(f"{origin}: [{section}]: expected a table")
    out: dict[str, Any] = {}
    for key, value in raw.items():
        name, quantity, factor = _match(key, schema)
        if name is None:
            expected = ", ".join(_accepted(f, q) for f, (q, _) in schema.items())
            raise PulleySpecError(f"{origin}: [{section}] {key}: unknown field (expected one "
                                  f"of {expected})")
        if name in out:
            raise PulleySpecError(f"{origin}: [{section}] {key}: {name} given twice")
        out[name] = _convert(value, quantity, factor, origin, section, key)
    for name, (quantity, required) in schema.items():
        if required and name not in out:
            raise PulleySpecError(f"{origin}: [{section}] {_accepted(name, quantity)}: "
                                  "missing required key")
    return out


def _base_quantity(quantity: str) -> str:
    return quantity.removesuffix("_list")


def _accepted(name: str, quantity: str) -> str:
    base = _base_quantity(quantity)
    if base in ("int", "bool", "1"):
        return name
    return f"{name}_{next(iter(_UNITS[base]))}"


def _match(key: str, schema: dict[str, tuple[str, bool]]) -> tuple[str | None, str, float]:
    for name, (quantity, _) in schema.items():
        base = _base_quantity(quantity)
        if base in ("int", "bool", "1"):
            if key == name:
                return name, quantity, 1.0
            continue
        for suffix, factor in _UNITS[base].items():
            if key == f"{name}_{suffix}":
                return name, quantity, factor
    return None, "", 1.0


def _convert(value: Any, quantity: str, factor: float, origin: str, section: str,
             key: str) -> Any:
    where = f"{origin}: [{section}] {key}"
    if quantity == "bool":
        if not isinstance(value, bool):
            raise PulleySpecError(f"{where}: expected true or false, got {value!r}")
        return value
    if quantity == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise PulleySpecError(f"{where}: expected an integer, got {value!r}")
        return value
    if quantity.endswith("_list"):
        if not isinstance(value, list) or not value:
            raise PulleySpecError(f"{where}: expected a non-empty list of numbers")
        return tuple(_number(v, f"{where}[{i}]", factor) for i, v in enumerate(value))
    return _number(value, where, factor)


def _number(value: Any, where: str, factor: float = 1.0) -> float:
    """``value * factor`` (the SI value), refused unless finite and, when not zero, of a
    magnitude a physical quantity can have (as in a parameter file,
    :func:`cdhr_design.params.io.check_magnitude`)."""
    from ..params.io import check_magnitude

    if isinstance(value, bool) or not isinstance(value, int | float):
        raise PulleySpecError(f"{where}: expected a number, got {value!r}")
    if not math.isfinite(value):
        raise PulleySpecError(f"{where}: expected a finite number, got {value!r}")
    with np.errstate(over="ignore", under="ignore"):
        si = float(np.float64(value) * factor)
    check_magnitude(si, where, error=PulleySpecError)
    return si


def _read_torque(raw: Any, origin: str) -> DesiredTorque:
    if not isinstance(raw, dict):
        raise PulleySpecError(f"{origin}: [torque]: expected a table")
    kind = raw.get("kind")
    if kind not in _TORQUE_KINDS:
        raise PulleySpecError(f"{origin}: [torque] kind: expected one of "
                              f"{', '.join(_TORQUE_KINDS)}, got {kind!r}")
    body = {k: v for k, v in raw.items() if k != "kind"}
    vals = _read_section(body, _TORQUE_FIELDS[kind], origin, "torque")
    where = f"{origin}: [torque]"
    if kind == "pendulum":
        if "tau_max" in vals:
            if "mass" in vals or "length" in vals:
                raise PulleySpecError(f"{where} tau_max_Nm: give either tau_max or mass and "
                                      "length, not both")
            return DesiredTorque("pendulum", tau_max=vals["tau_max"])
        if "mass" not in vals or "length" not in vals:
            raise PulleySpecError(f"{where} tau_max_Nm: missing (or give mass_kg and "
                                  "length_m, tau_max = M g l)")
        for name in ("mass", "length"):
            if vals[name] <= 0:
                raise PulleySpecError(f"{where} {_accepted(name, _TORQUE_FIELDS[kind][name][0])}"
                                      f": must be positive, got {vals[name]:g}")
        return DesiredTorque("pendulum",
                             tau_max=vals["mass"] * STANDARD_GRAVITY * vals["length"])
    if kind == "generic":
        return DesiredTorque("generic", a=vals["a"], c=vals["c"])
    th, tq = vals["theta"], vals["torque"]
    if len(th) != len(tq):
        raise PulleySpecError(f"{where} torque_Nm: {len(tq)} values for {len(th)} angles")
    if len(th) < 4:
        raise PulleySpecError(f"{where} theta_rad: at least 4 samples needed, got {len(th)}")
    if np.any(np.diff(th) <= 0):
        raise PulleySpecError(f"{where} theta_rad: angles must be strictly increasing")
    return DesiredTorque("samples", theta=tuple(th), values=tuple(tq))


def _validate(spec: PulleySpec) -> None:
    """Consistency checks; raises a one-line PulleySpecError naming the field."""
    o = spec.origin

    def fail(where: str, msg: str) -> None:
        raise PulleySpecError(f"{o}: {where}: {msg}")

    if not spec.theta_f > spec.theta_i:
        fail("[motion] theta_f_rad", f"must exceed theta_i_rad ({spec.theta_f:g} <= "
             f"{spec.theta_i:g} rad)")
    if spec.theta_f - spec.theta_i >= 2 * math.pi:
        fail("[motion] theta_f_rad", "the range of motion must be shorter than a full turn")
    if not spec.insertion_length > 0:
        fail("[pulley] insertion_length_m", f"must be positive, got {spec.insertion_length:g}")
    if not spec.stiffness > 0:
        fail("[spring] stiffness_N_m", f"must be positive, got {spec.stiffness:g}")
    if not spec.initial_elongation > 0:
        fail("[spring] initial_elongation_m",
             f"must be positive, got {spec.initial_elongation:g}")
    if not 0 < spec.split_lambda < 1:
        fail("[split] lambda", f"must lie in (0, 1), got {spec.split_lambda:g}")
    if spec.d_off_margin < 0:
        fail("[split] d_off_margin", f"must be >= 0, got {spec.d_off_margin:g}")
    if spec.order < 1:
        fail("[pulley] order", f"must be >= 1, got {spec.order}")
    if spec.n_grid < spec.order + 3:
        fail("[pulley] n_grid", f"must be at least order + 3 = {spec.order + 3}, got "
             f"{spec.n_grid}")
    if spec.n_grid > MAX_GRID:
        fail("[pulley] n_grid", f"at most {MAX_GRID} grid points (a convex program of that "
             f"size takes minutes; 251 reproduces the tables), got {spec.n_grid}")
    if spec.n_profile < 16:
        fail("[pulley] n_profile", f"must be at least 16, got {spec.n_profile}")
    if spec.n_profile > MAX_PROFILE:
        fail("[pulley] n_profile", f"at most {MAX_PROFILE} profile points (an STL of "
             f"that many is already finer than any printer), got {spec.n_profile}")
    if spec.min_moment_arm is not None and not 0 < spec.min_moment_arm < spec.insertion_length:
        fail("[pulley] min_moment_arm_m", "must lie in (0, insertion_length_m)")
    if spec.max_error is not None and not spec.max_error > 0:
        fail("[pulley] max_error_Nm", f"must be positive, got {spec.max_error:g}")
    if spec.min_curvature_radius < 0:
        fail("[pulley] min_curvature_radius_m", "must be >= 0")
    if spec.torque.kind == "samples":
        lo, hi = spec.torque.theta[0], spec.torque.theta[-1]
        if spec.theta_i < lo - 1e-12 or spec.theta_f > hi + 1e-12:
            fail("[torque] theta_rad", f"samples cover [{lo:g}, {hi:g}] rad, not the range "
                 f"of motion [{spec.theta_i:g}, {spec.theta_f:g}] rad")
    for a in spec.report_angles:
        if not spec.theta_i - 1e-12 <= a <= spec.theta_f + 1e-12:
            fail("[report] angles_rad", f"{a:g} rad lies outside the range of motion")
    # torque-dependent checks (sign change, split offset, spring strength)
    problem = split_problem(spec)
    if problem is not None:
        where, msg = problem
        fail(where, msg)
