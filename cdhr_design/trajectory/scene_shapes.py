"""Obstacles of a scene read by their shape, not their class: what the 3-D figures
(:mod:`cdhr_design.plotting.arm3d`) and the mesh exports (:mod:`cdhr_design.export`)
draw, so both keep working when the scenario model grows new kinds.

An object is taken as (every length in m, world frame):

* ``centre`` + ``radius`` + ``axis`` + a length (``half_length``, ``half_height``,
  ``length`` or ``height``): a cylinder about ``axis`` (a manhole as a cylinder);
* ``centre`` + ``radius``: a sphere, with its ``safety`` distance (0 if absent);
* ``centre`` + ``half_size`` or ``half_sizes`` (one value or three; optional 3x3
  ``rotation`` whose columns are the box axes in the world): a box;
* ``centre`` + ``normal`` + ``hole_radius`` + ``outer_radius`` + ``thickness``: a plate
  with a round hole (a manhole in a wall, :class:`~.scenario.shapes.Opening`);
* ``point`` + ``normal``: a plane;
* anything else: not known (None), for the caller to name as not drawn.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["SceneShape", "scene_shape"]

#: attribute giving a cylinder's extent along its axis -> factor to the half length
_LENGTH_KEYS = (("half_length", 1.0), ("half_height", 1.0), ("length", 0.5), ("height", 0.5))


@dataclass(frozen=True, eq=False)
class SceneShape:
    """One obstacle or plane as a shape.

    Attributes
    ----------
    kind : {"sphere", "box", "cylinder", "opening", "plane"}
        The shape.
    name : str
        The object's ``name`` (or ``obstacle <k>``).
    centre : numpy.ndarray
        (3,) centre, m (a point of the plane for a plane).
    radius : float
        Sphere or cylinder radius, outer radius of an opening's plate, m (0 otherwise).
    half : numpy.ndarray
        (3,) box half sizes along its own axes, m; the half length (half thickness) of a
        cylinder (an opening's plate) in entry 2.
    rotation : numpy.ndarray
        (3, 3) box frame (cylinder or opening frame, axis as third column) in the world.
    hole_radius : float
        Radius of an opening's hole, m (0 otherwise).
    normal : numpy.ndarray
        (3,) unit normal of a plane (zeros otherwise).
    safety : float
        Safety distance of a sphere, m (0 otherwise).
    free : bool
        The robot is meant to be inside (``kind`` other than ``"repulsive"``: an
        attractive sphere); drawn translucent green rather than grey.
    """

    kind: str
    name: str
    centre: np.ndarray
    radius: float = 0.0
    half: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    normal: np.ndarray = field(default_factory=lambda: np.zeros(3))
    hole_radius: float = 0.0
    safety: float = 0.0
    free: bool = False

    def extent(self) -> np.ndarray | None:
        """(2, 3) lower and upper corner of the shape, m (with a sphere's safety shell);
        None for an unbounded plane."""
        if self.kind == "sphere":
            r = self.radius + self.safety
            return np.array([self.centre - r, self.centre + r])
        if self.kind == "box":
            h = np.abs(self.rotation) @ self.half
            return np.array([self.centre - h, self.centre + h])
        if self.kind in ("cylinder", "opening"):
            a = self.rotation[:, 2]
            h = np.abs(a) * self.half[2] + self.radius * np.sqrt(np.clip(1 - a * a, 0, 1))
            return np.array([self.centre - h, self.centre + h])
        return None


def _vector(value: Any) -> np.ndarray | None:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    return arr if arr.shape == (3,) and np.all(np.isfinite(arr)) else None


def _frame(axis: np.ndarray) -> np.ndarray:
    """A rotation whose third column is the unit vector ``axis``."""
    ez = axis / np.linalg.norm(axis)
    ex = np.cross(ez, [1.0, 0.0, 0.0] if abs(ez[0]) < 0.9 else [0.0, 1.0, 0.0])
    ex /= np.linalg.norm(ex)
    return np.column_stack([ex, np.cross(ez, ex), ez])


def _positive(value: Any) -> float | None:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if np.isfinite(v) and v > 0 else None


def scene_shape(obj: Any, index: int = 0) -> SceneShape | None:
    """The shape of a duck-typed obstacle or plane (module docstring), None if unknown.

    Parameters
    ----------
    obj : object
        An obstacle, a plane or anything else; lengths in m.
    index : int
        Position in its list, for the default name.

    Returns
    -------
    SceneShape or None
        None for an object of no known shape, or one whose sizes are not positive and
        finite.
    """
    name = str(getattr(obj, "name", f"obstacle {index + 1}"))
    free = getattr(obj, "kind", "repulsive") not in (None, "repulsive")
    centre = _vector(getattr(obj, "centre", None))
    if centre is not None and all(getattr(obj, key, None) is not None for key in (
            "normal", "hole_radius", "outer_radius", "thickness")):
        axis = _vector(obj.normal)
        sizes = [_positive(getattr(obj, k)) for k in ("hole_radius", "outer_radius",
                                                       "thickness")]
        if axis is None or not np.linalg.norm(axis) > 0 or None in sizes \
                or not sizes[1] > sizes[0]:
            return None
        return SceneShape("opening", name, centre, sizes[1], np.array([0, 0, sizes[2] / 2]),
                          _frame(axis), hole_radius=sizes[0], free=free)
    if centre is None:
        point, normal = _vector(getattr(obj, "point", None)), _vector(getattr(obj, "normal",
                                                                               None))
        if point is None or normal is None or not np.linalg.norm(normal) > 0:
            return None
        return SceneShape("plane", name, point, normal=normal / np.linalg.norm(normal))
    if getattr(obj, "radius", None) is not None:
        radius = _positive(obj.radius)
        if radius is None:
            return None
        if getattr(obj, "axis", None) is not None:
            axis = _vector(obj.axis)
            for key, factor in _LENGTH_KEYS:
                if getattr(obj, key, None) is not None:
                    half = _positive(getattr(obj, key))
                    if axis is None or half is None or not np.linalg.norm(axis) > 0:
                        return None
                    return SceneShape("cylinder", name, centre, radius,
                                      np.array([0.0, 0.0, factor * half]), _frame(axis),
                                      free=free)
            return None
        safety = float(getattr(obj, "safety", 0.0) or 0.0)
        return SceneShape("sphere", name, centre, radius, safety=max(safety, 0.0), free=free)
    for key in ("half_size", "half_sizes"):
        if getattr(obj, key, None) is not None:
            try:
                half = np.broadcast_to(np.asarray(getattr(obj, key), dtype=float), (3,))
            except ValueError:
                return None
            if not (np.all(np.isfinite(half)) and np.all(half > 0)):
                return None
            rot = np.asarray(getattr(obj, "rotation", None) if getattr(obj, "rotation", None)
                             is not None else np.eye(3), dtype=float)
            if rot.shape != (3, 3):
                return None
            return SceneShape("box", name, centre, half=np.array(half), rotation=rot,
                              free=free)
    return None
