"""Reading inspection scenarios from TOML (section 1.2.2): unit suffixes, the schema of
every section, the built-in scenarios shipped with the package.

A TOML key carries its unit as a suffix (``centre_m``, ``radius_mm``, ``speed_m_s``,
``q_min_deg`` ...). Every error is a :class:`ScenarioError` whose one-line message names
the file, the section and the key.
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ...params.io import ParameterError, read_toml
from .checks import OBSTACLE_KINDS, ScenarioError
from .model import Obstacle, Plane, Scenario
from .shapes import Box, Opening

__all__ = ["builtin_scenarios", "load_scenario", "scenario_from_dict"]

#: accepted unit suffixes -> factor to SI, per quantity
_UNITS: dict[str, dict[str, float]] = {
    "m": {"m": 1.0, "mm": 1e-3, "cm": 1e-2},
    "rad": {"rad": 1.0, "deg": math.pi / 180.0},
    "m_s": {"m_s": 1.0, "mm_s": 1e-3},
    "m_s2": {"m_s2": 1.0, "mm_s2": 1e-3},
    "rad_s": {"rad_s": 1.0, "deg_s": math.pi / 180.0},
    "1": {"": 1.0},
}

#: section -> {field: (quantity, shape, required)}; shape: scalar, vec3, joint
_SCHEMA: dict[str, dict[str, tuple[str, str, bool]]] = {
    "scenario": {"speed": ("m_s", "scalar", True), "accel": ("m_s2", "scalar", True)},
    "base": {"position": ("m", "vec3", False), "rpy": ("rad", "vec3", False)},
    "checkpoints": {"position": ("m", "vec3", True)},
    "target": {"position": ("m", "vec3", True)},
    "obstacles": {"centre": ("m", "vec3", True), "radius": ("m", "scalar", True),
                  "safety": ("m", "scalar", False)},
    "planes": {"point": ("m", "vec3", True), "normal": ("1", "vec3", True),
               "safety": ("m", "scalar", False)},
    "boxes": {"centre": ("m", "vec3", True), "half_size": ("m", "vec3", True),
              "rpy": ("rad", "vec3", False), "safety": ("m", "scalar", False)},
    "openings": {"centre": ("m", "vec3", True), "normal": ("1", "vec3", True),
                 "hole_radius": ("m", "scalar", True), "outer_radius": ("m", "scalar", True),
                 "thickness": ("m", "scalar", True), "safety": ("m", "scalar", False)},
    "joints": {"q_min": ("rad", "joint", True), "q_max": ("rad", "joint", True),
               "q0": ("rad", "joint", True), "qd_max": ("rad_s", "joint", True)},
}
_TEXT: dict[str, dict[str, bool]] = {
    "scenario": {"name": True, "robot": False, "description": False, "source": False,
                 "notes": False},
    "base": {}, "checkpoints": {"name": True}, "target": {"name": False},
    "obstacles": {"name": True, "kind": False}, "planes": {"name": True}, "joints": {},
    "boxes": {"name": True}, "openings": {"name": True},
}
_ARRAYS_OF_TABLES = ("checkpoints", "obstacles", "planes", "boxes", "openings")


def _keys(fld: str, quantity: str) -> list[str]:
    return [f"{fld}_{s}" if s else fld for s in _UNITS[quantity]]


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _parse_table(table: Any, section: str, origin: str) -> dict[str, Any]:
    """Fields of one table (SI) by the schema of its section."""
    kind = section.split(".")[0]

    def fail(key: str, what: str) -> None:
        raise ScenarioError(f"{origin}: [{section}] {key}: {what}"[:400])

    if not isinstance(table, dict):
        fail("", "expected a table")
    remaining = dict(table)
    out: dict[str, Any] = {}
    for fld, required in _TEXT[kind].items():
        if fld in remaining:
            value = remaining.pop(fld)
            if not isinstance(value, str):
                fail(fld, f"expected a string, got {value!r}")
            out[fld] = value
        elif required:
            fail(fld, "missing required key")
    for fld, (quantity, shape, required) in _SCHEMA[kind].items():
        found = [k for k in _keys(fld, quantity) if k in remaining]
        if len(found) > 1:
            fail(found[0], f"given twice (also as {found[1]})")
        if not found:
            if required:
                fail(_keys(fld, quantity)[0], "missing required key (accepted: "
                     f"{', '.join(_keys(fld, quantity))})")
            continue
        key = found[0]
        factor = _UNITS[quantity][key[len(fld) + 1:] if key != fld else ""]
        value = remaining.pop(key)
        if shape == "scalar":
            if not _is_number(value):
                fail(key, f"expected a number, got {value!r}")
            out[fld] = float(value) * factor
        elif shape == "vec3":
            if not (isinstance(value, list) and len(value) == 3 and all(map(_is_number, value))):
                fail(key, f"expected a list of 3 numbers, got {value!r}")
            out[fld] = np.array(value, dtype=float) * factor
        else:  # joint: a number (all joints) or a list
            if _is_number(value):
                out[fld] = np.array([float(value)]) * factor
            elif isinstance(value, list) and value and all(map(_is_number, value)):
                out[fld] = np.array(value, dtype=float) * factor
            else:
                fail(key, f"expected a number or a list of numbers (one per joint), got "
                     f"{value!r}")
        if not np.all(np.isfinite(out[fld])):
            fail(key, "expected finite numbers")
    if remaining:
        key = next(iter(remaining))
        known = list(_TEXT[kind]) + [k for f, (q, _s, _r) in _SCHEMA[kind].items()
                                     for k in _keys(f, q)]
        fail(key, f"unknown field (known: {', '.join(known)})")
    return out


def _rpy(rpy: np.ndarray) -> np.ndarray:
    """Rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` of roll-pitch-yaw angles (rad)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def scenario_from_dict(doc: dict[str, Any], origin: str = "<scenario>") -> Scenario:
    """Build and validate a scenario from a parsed TOML document.

    Parameters
    ----------
    doc : dict
        Sections ``[scenario]`` (name, robot, speed_m_s, accel_m_s2), ``[base]``
        (position_m, rpy_rad), ``[[checkpoints]]`` (name, position_m), ``[target]``
        (name, position_m), ``[[obstacles]]`` (name, kind, centre_m, radius_m, safety_m),
        ``[[planes]]`` (name, point_m, normal, safety_m), ``[[boxes]]`` (name, centre_m,
        half_size_m, rpy_rad, safety_m), ``[[openings]]`` (name, centre_m, normal,
        hole_radius_m, outer_radius_m, thickness_m, safety_m) and ``[joints]``
        (q_min_rad, q_max_rad, q0_rad, qd_max_rad_s); other unit suffixes are accepted
        (``_mm``, ``_deg`` ...).
    origin : str
        Name used in error messages.

    Returns
    -------
    Scenario
        Validated, SI units, world frame.

    Raises
    ------
    ScenarioError
        One line naming ``origin``, the section and the key of the first problem; also
        when a checkpoint lies inside an obstacle, a solid or a plane's forbidden side
        (within its safety distance: it can never be reached with clearance).
    """
    for section in doc:
        if section not in _SCHEMA:
            raise ScenarioError(f"{origin}: [{section}]: unknown section (expected one of "
                                f"{', '.join(_SCHEMA)})")
    for section in ("scenario", "checkpoints", "joints"):
        if section not in doc:
            raise ScenarioError(f"{origin}: [{section}]: missing required section")
    parsed: dict[str, Any] = {}
    for section in _SCHEMA:
        if section not in doc:
            continue
        value = doc[section]
        if section in _ARRAYS_OF_TABLES:
            if not isinstance(value, list):
                raise ScenarioError(f"{origin}: [{section}]: expected an array of tables "
                                    f"([[{section}]])")
            rows = []
            for i, table in enumerate(value):
                label = table.get("name", str(i + 1)) if isinstance(table, dict) else i + 1
                rows.append(_parse_table(table, f"{section}.{label}", origin))
            parsed[section] = rows
        else:
            parsed[section] = _parse_table(value, section, origin)
    head = parsed["scenario"]
    base = np.eye(4)
    if "base" in parsed:
        base[:3, :3] = _rpy(parsed["base"].get("rpy", np.zeros(3)))
        base[:3, 3] = parsed["base"].get("position", np.zeros(3))
    obstacles = []
    for ob in parsed.get("obstacles", []):
        kind = ob.get("kind", "repulsive")
        if kind not in OBSTACLE_KINDS:
            raise ScenarioError(f"{origin}: [obstacles.{ob['name']}] kind: expected one of "
                                f"{', '.join(OBSTACLE_KINDS)}, got {kind!r}")
        obstacles.append(Obstacle(name=ob["name"], centre=ob["centre"], radius=ob["radius"],
                                  safety=ob.get("safety", 0.0), kind=kind))
    planes = []
    for pl in parsed.get("planes", []):
        if np.linalg.norm(pl["normal"]) < 1e-12:
            raise ScenarioError(f"{origin}: [planes.{pl['name']}] normal: expected a non-zero "
                                f"vector, got {pl['normal'].tolist()}")
        planes.append(Plane(name=pl["name"], point=pl["point"], normal=pl["normal"],
                            safety=pl.get("safety", 0.0)))
    solids: list[Box | Opening] = []
    try:
        for bx in parsed.get("boxes", []):
            solids.append(Box(name=bx["name"], centre=bx["centre"], half_size=bx["half_size"],
                              rotation=_rpy(bx.get("rpy", np.zeros(3))),
                              safety=bx.get("safety", 0.0)))
        for op in parsed.get("openings", []):
            solids.append(Opening(name=op["name"], centre=op["centre"], normal=op["normal"],
                                  hole_radius=op["hole_radius"],
                                  outer_radius=op["outer_radius"],
                                  thickness=op["thickness"], safety=op.get("safety", 0.0)))
    except ScenarioError as exc:
        raise ScenarioError(f"{origin}: {exc}") from None
    cps = parsed["checkpoints"]
    if len(cps) < 2:
        raise ScenarioError(f"{origin}: [checkpoints] position_m: expected at least 2 "
                            f"checkpoints, got {len(cps)}")
    joints = parsed["joints"]
    target = parsed.get("target")
    sc = Scenario(
        name=head["name"], robot=head.get("robot", "planar6_ansaldo"), base=base,
        checkpoints=np.array([c["position"] for c in cps]),
        checkpoint_names=tuple(c["name"] for c in cps),
        target=None if target is None else target["position"],
        target_name=(target or {}).get("name", "F"),
        speed=head["speed"], accel=head["accel"], obstacles=tuple(obstacles),
        planes=tuple(planes), solids=tuple(solids), q_min=joints["q_min"],
        q_max=joints["q_max"], q0=joints["q0"], qd_max=joints["qd_max"],
        description=head.get("description", ""), source=head.get("source", ""),
        notes=head.get("notes", ""), origin=origin)
    _check_checkpoints_free(sc)
    return sc


def _check_checkpoints_free(sc: Scenario) -> None:
    """A checkpoint of a scenario file within the safety distance of a repulsive sphere, a
    solid or a plane can never be reached with clearance: refuse it (section 1.2.2,
    eq. (1.4)). Scenarios built in code are planned and report such a checkpoint as not
    reached instead."""
    keep_out = [(o, "obstacles") for o in sc.repulsive] + [
        (s, "boxes" if isinstance(s, Box) else "openings") for s in sc.solids] + [
        (p, "planes") for p in sc.planes]
    for name, c in zip(sc.checkpoint_names, sc.checkpoints, strict=True):
        for ob, section in keep_out:
            clear = float(ob.clearance(c))
            if clear < 0.0:
                raise ScenarioError(f"{sc.origin}: [checkpoints.{name}] position_m: inside "
                                    f"[{section}.{ob.name}] ({-clear:.4f} m within its "
                                    "safety distance)")


def builtin_scenarios() -> list[str]:
    """Names of the built-in scenarios shipped with the package (``manhole_inspection``)."""
    data = resources.files("cdhr_design.trajectory") / "data"
    return sorted(p.name[:-5] for p in data.iterdir() if p.name.endswith(".toml"))


def load_scenario(path_or_name: str | Path) -> Scenario:
    """Load and validate an inspection scenario.

    Parameters
    ----------
    path_or_name : str or Path
        A TOML file or the name of a built-in scenario (see :func:`builtin_scenarios`).

    Returns
    -------
    Scenario
        SI units, world frame. The joint count is checked against the robot parameter set
        named in ``[scenario] robot`` when that set can be loaded.

    Raises
    ------
    ScenarioError
        One line naming the file, the section and the key of the first problem.

    Examples
    --------
    >>> sc = load_scenario("manhole_inspection")
    >>> sc.checkpoint_names, sc.robot
    (('A', 'B', 'C', 'D', 'E'), 'planar6_ansaldo')
    """
    text = str(path_or_name)
    if text in builtin_scenarios():
        data = resources.files("cdhr_design.trajectory") / "data"
        path = Path(str(data / f"{text}.toml"))
    else:
        path = Path(text)
        if not path.exists():
            raise ScenarioError(f"{text}: no such scenario file and not a built-in scenario "
                                f"(built-in: {', '.join(builtin_scenarios())})")
    try:
        doc = read_toml(path)
    except ScenarioError:
        raise
    except ParameterError as exc:
        raise ScenarioError(str(exc)) from None
    sc = scenario_from_dict(doc, origin=str(path))
    _check_robot_size(sc)
    return sc


def _check_robot_size(sc: Scenario) -> None:
    """The joint arrays must have one entry per joint of the robot parameter set."""
    from ...params import load_robot

    try:
        robot = load_robot(sc.robot)
    except ParameterError as exc:
        raise ScenarioError(f"{sc.origin}: [scenario] robot: cannot load {sc.robot!r}: "
                            f"{exc}"[:400]) from None
    if robot.n_joints != sc.n_joints:
        raise ScenarioError(f"{sc.origin}: [joints] q0_rad: {sc.n_joints} angles but robot "
                            f"{robot.name} has {robot.n_joints} joints")
