"""Validation of an inspection scenario: every problem one line naming the file, the
section and the TOML key (:class:`ScenarioError`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...params.io import ParameterError

__all__ = ["OBSTACLE_KINDS", "ScenarioError", "frozen_array", "validate_scenario"]

#: accepted obstacle kinds (section 1.2.2)
OBSTACLE_KINDS: tuple[str, ...] = ("repulsive", "attractive")


class ScenarioError(ParameterError):
    """A scenario is inconsistent or cannot be planned; the one-line message names the
    file, the section and the key (an :class:`~cdhr_design.errors.InputError`, so also a
    :class:`ValueError`)."""


def frozen_array(value: Any, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """``value`` as a read-only float array, checked against ``shape`` if given.

    Raises
    ------
    ScenarioError
        If the shape differs.
    """
    arr = np.array(value, dtype=float)
    if shape is not None and arr.shape != shape:
        raise ScenarioError(f"expected shape {shape}, got {arr.shape}")
    arr.setflags(write=False)
    return arr


def validate_scenario(sc: Any) -> None:
    """Check a :class:`~.model.Scenario` in place (arrays frozen, names filled in).

    Raises
    ------
    ScenarioError
        One line naming ``sc.origin``, the section and the key of the first problem.
    """
    where = sc.origin

    def fail(section: str, key: str, what: str) -> None:
        raise ScenarioError(f"{where}: [{section}] {key}: {what}")

    base = np.array(sc.base, dtype=float)
    if base.shape != (4, 4) or not np.all(np.isfinite(base)):
        fail("base", "pose", f"expected a finite 4x4 transform, got shape {base.shape}")
    rot = base[:3, :3]
    if (not np.allclose(base[3], (0, 0, 0, 1)) or not np.allclose(rot.T @ rot, np.eye(3),
                                                                     atol=1e-9)
            or np.linalg.det(rot) <= 0):
        fail("base", "rpy_rad", "the base pose is not a rigid transform")
    object.__setattr__(sc, "base", frozen_array(base))

    pts = np.array(sc.checkpoints, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3:
        fail("checkpoints", "position_m", f"expected k lists of 3 numbers, got shape "
             f"{pts.shape}")
    if pts.shape[0] < 2:
        fail("checkpoints", "position_m", f"expected at least 2 checkpoints, got "
             f"{pts.shape[0]}")
    if not np.all(np.isfinite(pts)):
        fail("checkpoints", "position_m", "expected finite numbers")
    names = tuple(sc.checkpoint_names) or tuple(chr(ord("A") + i) if i < 26 else f"P{i}"
                                                for i in range(pts.shape[0]))
    if len(names) != pts.shape[0]:
        fail("checkpoints", "name", f"{len(names)} names for {pts.shape[0]} checkpoints")
    if len(set(names)) != len(names):
        fail("checkpoints", "name", f"names must be unique, got {list(names)}")
    chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    if np.any(chords < 1e-6):
        i = int(np.argmin(chords))
        fail(f"checkpoints.{names[i + 1]}", "position_m",
             f"coincides with the previous checkpoint {names[i]}")
    object.__setattr__(sc, "checkpoints", frozen_array(pts))
    object.__setattr__(sc, "checkpoint_names", names)

    if sc.target is not None:
        tgt = np.array(sc.target, dtype=float)
        if tgt.shape != (3,) or not np.all(np.isfinite(tgt)):
            fail("target", "position_m", f"expected a list of 3 numbers, got {tgt.tolist()}")
        object.__setattr__(sc, "target", frozen_array(tgt))

    for key, value in (("speed_m_s", sc.speed), ("accel_m_s2", sc.accel)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            fail("scenario", key, f"expected a positive number, got {value!r}")
    object.__setattr__(sc, "speed", float(sc.speed))
    object.__setattr__(sc, "accel", float(sc.accel))

    seen: set[str] = set()
    for ob in sc.obstacles:
        sec = f"obstacles.{ob.name}"
        if ob.name in seen:
            fail(sec, "name", "obstacle names must be unique")
        seen.add(ob.name)
        if ob.kind not in OBSTACLE_KINDS:
            fail(sec, "kind", f"expected one of {', '.join(OBSTACLE_KINDS)}, got {ob.kind!r}")
        if not np.all(np.isfinite(ob.centre)):
            fail(sec, "centre_m", "expected finite numbers")
        if not (math.isfinite(ob.radius) and ob.radius > 0):
            fail(sec, "radius_m", f"expected a positive radius, got {ob.radius}")
        if not (math.isfinite(ob.safety) and ob.safety >= 0):
            fail(sec, "safety_m", f"expected a non-negative distance, got {ob.safety}")
        if ob.kind == "attractive" and ob.safety >= ob.radius:
            fail(sec, "safety_m", f"an attractive obstacle needs safety < radius "
                 f"({ob.safety} >= {ob.radius})")
    for pl in sc.planes:
        sec = f"planes.{pl.name}"
        if pl.name in seen:
            fail(sec, "name", "obstacle and plane names must be unique")
        seen.add(pl.name)
        if not (np.all(np.isfinite(pl.point)) and np.all(np.isfinite(pl.normal))):
            fail(sec, "point_m", "expected finite numbers")
        if not (math.isfinite(pl.safety) and pl.safety >= 0):
            fail(sec, "safety_m", f"expected a non-negative distance, got {pl.safety}")
    for solid in sc.solids:
        section = {"Box": "boxes", "Opening": "openings"}.get(type(solid).__name__)
        if section is None:
            fail("scenario", "solids", f"expected boxes or openings, got "
                 f"{type(solid).__name__}")
        if solid.name in seen:
            fail(f"{section}.{solid.name}", "name", "obstacle, plane and solid names must be "
                 "unique")
        seen.add(solid.name)
    object.__setattr__(sc, "obstacles", tuple(sc.obstacles))
    object.__setattr__(sc, "planes", tuple(sc.planes))
    object.__setattr__(sc, "solids", tuple(sc.solids))

    q0 = np.array(sc.q0, dtype=float).reshape(-1)
    n = q0.shape[0]
    if n == 0:
        fail("joints", "q0_rad", "missing initial configuration (one angle per joint)")
    arrays = {}
    for key, value in (("q_min_rad", sc.q_min), ("q_max_rad", sc.q_max),
                       ("qd_max_rad_s", sc.qd_max)):
        arr = np.array(value, dtype=float).reshape(-1)
        if arr.shape == (1,):
            arr = np.full(n, arr[0])
        if arr.shape != (n,):
            fail("joints", key, f"expected {n} values (one per joint of q0_rad), got "
                 f"{arr.shape[0]}")
        if not np.all(np.isfinite(arr)):
            fail("joints", key, "expected finite numbers")
        arrays[key] = arr
    if not np.all(np.isfinite(q0)):
        fail("joints", "q0_rad", "expected finite numbers")
    q_min, q_max, qd_max = arrays["q_min_rad"], arrays["q_max_rad"], arrays["qd_max_rad_s"]
    bad = np.flatnonzero(q_min >= q_max)
    if bad.size:
        i = int(bad[0])
        fail("joints", "q_min_rad", f"joint {i + 1}: q_min {q_min[i]:.4g} rad must be below "
             f"q_max {q_max[i]:.4g} rad")
    bad = np.flatnonzero((q0 < q_min) | (q0 > q_max))
    if bad.size:
        i = int(bad[0])
        fail("joints", "q0_rad", f"joint {i + 1}: {q0[i]:.4g} rad outside the limits "
             f"[{q_min[i]:.4g}, {q_max[i]:.4g}] rad")
    bad = np.flatnonzero(qd_max <= 0)
    if bad.size:
        fail("joints", "qd_max_rad_s", f"joint {int(bad[0]) + 1}: expected a positive speed")
    for name, arr in (("q0", q0), ("q_min", q_min), ("q_max", q_max), ("qd_max", qd_max)):
        object.__setattr__(sc, name, frozen_array(arr))
