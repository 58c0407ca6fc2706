"""Load, validate and dump parameter sets (TOML).

A file names every number with its unit in the key (``inductance_mH = 0.690``); the
loader converts to SI, checks type, sign, shape and required keys, and refuses unknown
keys. Every error is a :class:`ParameterError` whose one-line message names the file,
the section and the key.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import fields
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from ..errors import InputError
from ..fileio import atomic_write_text, read_text
from .schema import (
    BushingFriction,
    CableMaterial,
    Cables,
    Driver,
    ForceSensors,
    HarmonicFriction,
    Kinematics,
    Links,
    Motor,
    Robot,
    Routing,
    ScrewNut,
    numeric_fields,
)
from .units import accepted_keys, key_for, match_key


class ParameterError(InputError):
    """A parameter file is missing a key, has a bad value or an unknown field."""


#: robot file sections -> (dataclass, required)
_SECTIONS: dict[str, tuple[type, bool]] = {
    "kinematics": (Kinematics, True),
    "links": (Links, True),
    "motor": (Motor, True),
    "driver": (Driver, True),
    "screw": (ScrewNut, True),
    "cables": (Cables, True),
    "routing": (Routing, True),
    "harmonic_friction": (HarmonicFriction, False),
    "bushing_friction": (BushingFriction, False),
    "force_sensors": (ForceSensors, False),
}
_ROBOT_KEYS = {"name": str, "description": str, "source": str, "actuator_friction": str,
               "joint_names": list, "notes": str, "cable_material": (str, dict)}
_FRICTION_CHOICES = ("screw_nut", "harmonic", "none")


def builtin_names() -> list[str]:
    """Names of the built-in parameter sets shipped with the package."""
    data = resources.files("cdhr_design.params") / "data"
    return sorted(p.name[:-5] for p in data.iterdir() if p.name.endswith(".toml"))


def _builtin_path(name: str) -> Path:
    data = resources.files("cdhr_design.params") / "data"
    return Path(str(data / f"{name}.toml"))


def resolve(name_or_path: str | Path) -> Path:
    """Path of a built-in set given its name, or the given path of a user file."""
    text = str(name_or_path)
    if text in builtin_names():
        return _builtin_path(text)
    path = Path(text)
    if not path.exists():
        raise ParameterError(
            f"{text}: no such parameter file and not a built-in set "
            f"(built-in: {', '.join(builtin_names())})")
    return path


def read_toml(path: Path, error: type[ParameterError] | None = None) -> dict[str, Any]:
    """Parse a TOML file (UTF-8, at most :data:`MAX_TOML_BYTES`, nested at most
    :data:`MAX_DEPTH` deep), turning every problem into a one-line ``error`` (a
    :class:`ParameterError` subclass; ParameterError itself by default) naming the file."""
    error = error or ParameterError
    try:
        size = Path(path).stat().st_size
    except OSError:
        size = 0                                    # read_text names the problem
    if size > MAX_TOML_BYTES:
        raise error(f"{path}: {size / 1e6:.1f} MB is too large for a parameter file (at "
                    f"most {MAX_TOML_BYTES / 1e6:g} MB)")
    text = read_text(path, error, "TOML")
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise error(f"{path}: not a parameter file: nested deeper than the parser can "
                    "follow") from None
    depth = _depth(doc)
    if depth > MAX_DEPTH:
        raise error(f"{path}: tables or arrays nested more than {MAX_DEPTH} deep (not a "
                    "parameter file)")
    return doc


#: limits of a parameter file: its size and how deep tables and arrays may nest (the
#: deepest built-in use is [robot.cable_material] holding a 2-D array: 4 levels)
MAX_TOML_BYTES = 10_000_000
MAX_DEPTH = 8


def _depth(obj: Any, level: int = 0) -> int:
    if level > MAX_DEPTH:
        return level
    if isinstance(obj, dict):
        return max([_depth(v, level + 1) for v in obj.values()], default=level + 1)
    if isinstance(obj, list):
        return max([_depth(v, level + 1) for v in obj], default=level + 1)
    return level


def load(name_or_path: str | Path) -> Robot | CableMaterial:
    """Load a robot or cable-material parameter set by built-in name or file path.

    Parameters
    ----------
    name_or_path : str or Path
        A built-in name (see :func:`builtin_names`) or a TOML file.

    Returns
    -------
    Robot or CableMaterial
        Frozen dataclass with every value in SI units.

    Examples
    --------
    >>> robot = load("planar6_ansaldo")
    >>> robot.n_joints
    6
    """
    path = resolve(name_or_path)
    doc = read_toml(path)
    if "material" in doc and "robot" not in doc:
        extra = set(doc) - {"material"}
        if extra:
            raise ParameterError(f"{path}: [{sorted(extra)[0]}]: unknown section")
        return _check_material(_parse_dataclass(CableMaterial, doc["material"], path,
                                                "material", {}), path, "material")
    return _parse_robot(doc, path)


def _load_material(name: str, robot_path: Path) -> CableMaterial:
    """The cable-material set a robot file names (a built-in name or a file). Only a
    material file is read: a name that resolves to a robot file (the robot file itself,
    say) is refused instead of followed, so no chain of references can recurse."""
    where = f"{robot_path}: [robot] cable_material: {name!r}"
    try:
        mpath = resolve(name)
    except ParameterError as exc:
        raise ParameterError(f"{where}: {exc}") from None
    if mpath.resolve() == Path(robot_path).resolve():
        raise ParameterError(f"{where}: names this robot file itself; expected a cable "
                             "material set")
    doc = read_toml(mpath)
    if "material" not in doc or "robot" in doc:
        raise ParameterError(f"{where}: is not a cable material set (a [material] table)")
    extra = set(doc) - {"material"}
    if extra:
        raise ParameterError(f"{mpath}: [{sorted(extra)[0]}]: unknown section")
    return _check_material(_parse_dataclass(CableMaterial, doc["material"], mpath,
                                            "material", {}), mpath, "material")


def _check_material(mat: CableMaterial, path: Path, section: str) -> CableMaterial:
    """Refuse a damping interval that does not hold the nominal tau_d, or one without it."""
    given = [mat.damping_time_min is not None, mat.damping_time_max is not None]
    if any(given) and mat.damping_time is None:
        raise ParameterError(f"{path}: [{section}] damping_time_s: missing (the set gives an "
                             "interval of tau_d but no nominal value)")
    lo, hi = mat.damping_interval
    if mat.damping_time is not None and not lo <= mat.damping_time <= hi:
        raise ParameterError(f"{path}: [{section}] damping_time_s: the nominal "
                             f"{mat.damping_time:g} s is outside its interval "
                             f"damping_time_min_s..damping_time_max_s = {lo:g}..{hi:g} s")
    return mat


def load_robot(name_or_path: str | Path) -> Robot:
    """Load a parameter set that must describe a robot (see :func:`load`)."""
    obj = load(name_or_path)
    if not isinstance(obj, Robot):
        raise ParameterError(f"{name_or_path}: is a cable material set, not a robot")
    return obj


def _parse_robot(doc: dict, path: Path) -> Robot:
    for section in doc:
        if section != "robot" and section not in _SECTIONS:
            raise ParameterError(f"{path}: [{section}]: unknown section (expected one of "
                                 f"robot, {', '.join(_SECTIONS)})")
    head = doc.get("robot")
    if not isinstance(head, dict):
        raise ParameterError(f"{path}: [robot]: missing section")
    for key, value in head.items():
        if key not in _ROBOT_KEYS:
            raise ParameterError(f"{path}: [robot] {key}: unknown field (expected one of "
                                 f"{', '.join(_ROBOT_KEYS)})")
        if not isinstance(value, _ROBOT_KEYS[key]):
            raise ParameterError(f"{path}: [robot] {key}: wrong type "
                                 f"{type(value).__name__}")
    for key in ("name", "cable_material"):
        if key not in head:
            raise ParameterError(f"{path}: [robot] {key}: missing required key")
    for name, (_cls, required) in _SECTIONS.items():
        if required and name not in doc:
            raise ParameterError(f"{path}: [{name}]: missing required section")
    # sizes first: rows from kinematics.a, joints from cables.length
    sizes = {"row": _count(doc["kinematics"], "a", "m", path, "kinematics"),
             "joint": _count(doc["cables"], "length", "m", path, "cables")}
    parsed = {name: _parse_dataclass(cls, doc[name], path, name, sizes)
              for name, (cls, _req) in _SECTIONS.items() if name in doc}
    material = head["cable_material"]
    if isinstance(material, str):
        mat = _load_material(material, path)
    else:
        mat = _check_material(_parse_dataclass(CableMaterial, material, path,
                                               "robot.cable_material", {}), path,
                              "robot.cable_material")
    friction = head.get("actuator_friction", "screw_nut")
    if friction not in _FRICTION_CHOICES:
        raise ParameterError(f"{path}: [robot] actuator_friction: expected one of "
                             f"{', '.join(_FRICTION_CHOICES)}, got {friction!r}")
    robot = Robot(
        name=head["name"], description=head.get("description", ""),
        source=head.get("source", ""), cable_material=mat, actuator_friction=friction,
        joint_names=tuple(head.get("joint_names", ())), notes=head.get("notes", ""),
        kinematics=parsed["kinematics"], links=parsed["links"], motor=parsed["motor"],
        driver=parsed["driver"], screw=parsed["screw"], cables=parsed["cables"],
        routing=parsed["routing"], harmonic_friction=parsed.get("harmonic_friction"),
        bushing_friction=parsed.get("bushing_friction"),
        force_sensors=parsed.get("force_sensors"))
    _check_robot(robot, path)
    return robot


def _check_robot(robot: Robot, path: Path) -> None:
    """Cross-section consistency checks."""
    kin, n = robot.kinematics, robot.n_joints
    pre = robot.cables.prestretch
    if pre is not None and np.any(pre < robot.cables.preload):
        k = int(np.argmax(pre < robot.cables.preload))
        raise ParameterError(f"{path}: [cables] prestretch_N: joint {k + 1} {pre[k]:g} N is "
                             f"below its preload {robot.cables.preload[k]:g} N (the largest "
                             "tension a cable carried before is at least its preload)")
    jm = kin.joint_map
    if jm is None and robot.n_rows != n:
        raise ParameterError(
            f"{path}: [kinematics] joint_map: {robot.n_rows} DH rows but {n} joints "
            "(cables.length); give a rows x joints joint_map")
    if jm is not None and jm.shape != (robot.n_rows, n):
        raise ParameterError(f"{path}: [kinematics] joint_map: expected shape "
                             f"({robot.n_rows}, {n}), got {jm.shape}")
    r = robot.routing
    if r.kind == "diagonal" and r.radius is None:
        raise ParameterError(f"{path}: [routing] radius_m: required for kind = 'diagonal'")
    if r.kind == "coupled":
        if r.coupling is None:
            raise ParameterError(f"{path}: [routing] coupling_m: required for kind = "
                                 "'coupled'")
        if r.coupling.shape != (n, n):
            raise ParameterError(f"{path}: [routing] coupling_m: expected shape ({n}, {n}),"
                                 f" got {r.coupling.shape}")
    if robot.actuator_friction == "harmonic" and robot.harmonic_friction is None:
        raise ParameterError(f"{path}: [harmonic_friction]: required by "
                             "actuator_friction = 'harmonic'")
    if robot.actuator_friction == "screw_nut":
        s = robot.screw
        for fld, value in (("mean_diameter", s.mean_diameter),
                           ("friction_angle", s.friction_angle),
                           ("lead_angle", s.lead_angle)):
            if value is None:
                raise ParameterError(f"{path}: [screw] {key_for(fld, 'm' if fld == 'mean_diameter' else 'rad')}:"  # noqa: E501
                                     " required by actuator_friction = 'screw_nut'")
    if robot.force_sensors is not None:
        for f in numeric_fields(ForceSensors):
            arr = getattr(robot.force_sensors, f.name)
            if arr.shape != (n, 2):
                raise ParameterError(f"{path}: [force_sensors] {key_for(f.name, f.metadata['quantity'])}:"  # noqa: E501
                                     f" expected {n} rows of (cable 1, cable 2)")


def _count(table: Any, field: str, quantity: str, path: Path, section: str) -> int:
    if not isinstance(table, dict):
        raise ParameterError(f"{path}: [{section}]: expected a table")
    for key in accepted_keys(field, quantity):
        if key in table and isinstance(table[key], list):
            return len(table[key])
    raise ParameterError(f"{path}: [{section}] {key_for(field, quantity)}: missing required "
                         "key (a list, one entry per " + ("DH row" if section == "kinematics"
                                                          else "joint") + ")")


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _convert(value: Any, shape: str, sizes: dict, where: str) -> np.ndarray | float:
    def fail(expected: str) -> None:
        raise ParameterError(f"{where}: expected {expected}, got {value!r}"[:300])

    if shape == "scalar":
        if not _is_number(value):
            fail("a number")
        return float(value)
    if shape in ("joint", "row"):
        n = sizes[shape]
        if _is_number(value):
            return np.full(n, float(value))
        if not (isinstance(value, list) and len(value) == n and all(map(_is_number, value))):
            fail(f"a number or a list of {n} numbers (one per {shape})")
        return np.array(value, dtype=float)
    fixed = {"pair": 2, "vec3": 3, "vec4": 4}
    if shape in fixed:
        n = fixed[shape]
        if not (isinstance(value, list) and len(value) == n and all(map(_is_number, value))):
            fail(f"a list of {n} numbers")
        return np.array(value, dtype=float)
    if shape in ("row_vec3", "row_inertia", "matrix"):
        width = {"row_vec3": 3, "row_inertia": 6}.get(shape)
        rows = sizes["row"] if shape != "matrix" else None
        ok = (isinstance(value, list) and value and all(isinstance(r, list) for r in value)
              and all(all(map(_is_number, r)) for r in value)
              and len({len(r) for r in value}) == 1)
        if ok and rows is not None:
            ok = len(value) == rows and len(value[0]) == width
        if not ok:
            fail("a rectangular list of lists of numbers" if rows is None else
                 f"{rows} lists of {width} numbers (one per DH row)")
        arr = np.array(value, dtype=float)
        if shape == "row_inertia":
            out = np.empty((arr.shape[0], 3, 3))
            for i, (ixx, iyy, izz, ixy, ixz, iyz) in enumerate(arr):
                out[i] = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]
            return out
        return arr
    raise AssertionError(f"unknown shape {shape}")


def _parse_dataclass(cls: type, table: Any, path: Path, section: str, sizes: dict):
    if not isinstance(table, dict):
        raise ParameterError(f"{path}: [{section}]: expected a table")
    remaining = dict(table)
    values: dict[str, Any] = {}
    for f in fields(cls):
        meta = f.metadata
        quantity = meta.get("quantity")
        if quantity is None:  # text field
            if f.name in remaining:
                value = remaining.pop(f.name)
                if not isinstance(value, str):
                    raise ParameterError(f"{path}: [{section}] {f.name}: expected a string")
                if meta.get("choices") and value not in meta["choices"]:
                    raise ParameterError(f"{path}: [{section}] {f.name}: expected one of "
                                         f"{', '.join(meta['choices'])}, got {value!r}")
                values[f.name] = value
            elif meta.get("required"):
                raise ParameterError(f"{path}: [{section}] {f.name}: missing required key")
            continue
        found = [(k, match_key(k, f.name, quantity)) for k in list(remaining)]
        found = [(k, fac) for k, fac in found if fac is not None]
        if len(found) > 1:
            raise ParameterError(f"{path}: [{section}] {found[0][0]}: given twice "
                                 f"(also as {found[1][0]})")
        if not found:
            if meta.get("required"):
                raise ParameterError(
                    f"{path}: [{section}] {key_for(f.name, quantity)}: missing required key "
                    f"({meta['doc']}; accepted: {', '.join(accepted_keys(f.name, quantity))})")
            continue
        key, factor = found[0]
        where = f"{path}: [{section}] {key}"
        value = _convert(remaining.pop(key), meta["shape"], sizes, where)
        arr = np.asarray(value, dtype=float)
        if not np.all(np.isfinite(arr)):
            raise ParameterError(f"{where}: expected finite numbers")
        sign = meta["sign"]
        if sign == "positive" and np.any(arr <= 0):
            raise ParameterError(f"{where}: expected a positive value, got "
                                 f"{_first_bad(arr, arr <= 0)}")
        if sign == "nonnegative" and np.any(arr < 0):
            raise ParameterError(f"{where}: expected a non-negative value, got "
                                 f"{_first_bad(arr, arr < 0)}")
        with np.errstate(over="ignore", under="ignore"):     # judged just below
            if isinstance(value, np.ndarray):
                value = value * factor
                value.setflags(write=False)
            else:
                value = value * factor
        check_magnitude(value, where, quantity)
        values[f.name] = value
    if remaining:
        key = next(iter(remaining))
        known = [k for f in fields(cls) for k in
                 (accepted_keys(f.name, f.metadata["quantity"]) if f.metadata.get("quantity")
                  else [f.name])][:40]
        raise ParameterError(f"{path}: [{section}] {key}: unknown field (known: "
                             f"{', '.join(known)})"[:400])
    return cls(**values)


#: magnitudes a physical parameter can have in SI units: a non-zero value outside
#: [MIN, MAX] is a typo or an overflow (1e306 becomes inf after a unit conversion; 1e-300
#: makes a model's time constants absurd). The built-in sets span 1.2e-6 kg m^2 (a gearbox
#: inertia) to 2.7e11 Pa (Zylon's Young modulus).
MAGNITUDE_MIN, MAGNITUDE_MAX = 1e-15, 1e15


def check_magnitude(arr, where: str, quantity: str = "",
                    error: type[ParameterError] = ParameterError) -> None:
    """Refuse a non-finite value, or a non-zero one outside the physical range
    [:data:`MAGNITUDE_MIN`, :data:`MAGNITUDE_MAX`], after the unit conversion (so
    ``ki_V_mAs = 1e306`` is caught although it is finite as given).

    Parameters
    ----------
    arr : array_like
        The value(s) in SI units.
    where : str
        ``"file: [section] key"`` for the message.
    quantity : str
        The SI quantity (``"kg"``), for the message; empty if not known.
    error : type
        The :class:`ParameterError` subclass to raise.
    """
    arr = np.asarray(arr, dtype=float)
    unit = f" {quantity}" if quantity else ""
    if not np.all(np.isfinite(arr)):
        raise error(f"{where}: {_first_bad(arr, ~np.isfinite(arr)):g} after conversion "
                    f"to SI{unit}: expected a finite number")
    mag = np.abs(arr)
    bad = (mag > MAGNITUDE_MAX) | ((mag > 0) & (mag < MAGNITUDE_MIN))
    if np.any(bad):
        raise error(f"{where}: {_first_bad(arr, bad):g}{unit} is outside the range a "
                    f"physical parameter can have (|value| between {MAGNITUDE_MIN:g} and "
                    f"{MAGNITUDE_MAX:g} in SI units, or 0)")


def _first_bad(arr: np.ndarray, mask: np.ndarray) -> float:
    return float(np.atleast_1d(arr)[np.atleast_1d(mask)][0])


# ---------------------------------------------------------------------------------------
# dumping
# ---------------------------------------------------------------------------------------

def _table_of(obj) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in fields(obj):
        value = getattr(obj, f.name)
        quantity = f.metadata.get("quantity")
        if value is None or (quantity is None and value == "" and
                             not f.metadata.get("required")):
            continue
        if quantity is None:
            out[f.name] = value
            continue
        if f.metadata["shape"] == "row_inertia":
            value = [[float(m[0, 0]), float(m[1, 1]), float(m[2, 2]), float(m[0, 1]),
                      float(m[0, 2]), float(m[1, 2])] for m in value]
        elif isinstance(value, np.ndarray):
            value = value.tolist()
        else:
            value = float(value)
        out[key_for(f.name, quantity)] = value
    return out


def to_dict(obj: Robot | CableMaterial) -> dict[str, Any]:
    """The TOML document (as a dict, SI keys) of a parameter set."""
    if isinstance(obj, CableMaterial):
        return {"material": _table_of(obj)}
    head: dict[str, Any] = {"name": obj.name, "description": obj.description,
                            "source": obj.source, "actuator_friction": obj.actuator_friction,
                            "cable_material": _table_of(obj.cable_material)}
    if obj.joint_names:
        head["joint_names"] = list(obj.joint_names)
    if obj.notes:
        head["notes"] = obj.notes
    doc: dict[str, Any] = {"robot": head}
    for name in _SECTIONS:
        section = getattr(obj, name)
        if section is not None:
            doc[name] = _table_of(section)
    return doc


def dumps(obj: Robot | CableMaterial) -> str:
    """Serialise a parameter set to TOML text (SI units, unit suffix on every key).

    ``load`` of the written text gives back an equal parameter set.
    """
    header = ("# cdhr_design parameter set. Units: the suffix of each key (SI).\n"
              f"# source: {getattr(obj, 'source', '') or 'user'}\n")
    return header + tomli_w.dumps(to_dict(obj))


def dump(obj: Robot | CableMaterial, path: str | Path) -> None:
    """Write a parameter set to ``path`` (atomically: no half-written file on error)."""
    atomic_write_text(path, dumps(obj))


def equal(a: Any, b: Any, rtol: float = 1e-12) -> bool:
    """Structural equality of two parameter sets (arrays compared to ``rtol``)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray | float | int):
        return bool(np.allclose(a, b, rtol=rtol, atol=0.0))
    if hasattr(a, "__dataclass_fields__"):
        return all(equal(getattr(a, f.name), getattr(b, f.name), rtol) for f in fields(a))
    if isinstance(a, tuple):
        return len(a) == len(b) and all(equal(x, y, rtol) for x, y in zip(a, b, strict=True))
    if a is None or isinstance(a, str):
        return a == b
    return bool(a == b) if not isinstance(a, float) else math.isclose(a, b, rel_tol=rtol)
