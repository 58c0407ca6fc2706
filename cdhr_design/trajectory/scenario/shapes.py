"""Solid obstacles in space besides the spheres of eq. (1.4): boxes and a plate with a
round opening (a manhole in a wall), each with its signed distance, its outward normal
and the closest point of a link segment.

Both are repulsive: the robot keeps ``safety`` outside the solid. The clearance of a
point is ``signed_distance - safety`` (negative = violation), as for the spheres of
eq. (1.4) (``|p - p_c| - r_o - safety``).

* :class:`Box` -- a box of half-sizes ``h`` centred at ``c``, optionally rotated by
  ``R`` (columns: the box axes in the world frame). The signed distance is exact: in box
  coordinates ``u = R^T (p - c)``, ``e = |u| - h``, ``d = |max(e, 0)| + min(max_i e_i, 0)``
  (outside: the Euclidean distance to the box; inside: minus the distance to the nearest
  face).
* :class:`Opening` -- a flat plate (an annulus) of thickness ``t``, hole radius ``r_h``
  and outer radius ``r_out``, centred at ``c`` with unit normal ``n``: the solid
  ``{r_h <= rho <= r_out, |z| <= t / 2}`` in cylinder coordinates about the axis through
  ``c`` along ``n`` (``z = n . (p - c)``, ``rho`` the distance from the axis). The solid is
  axially symmetric, so the closest point of it to ``p`` lies in the meridian half-plane
  of ``p``, and the signed distance is exactly the 2-D signed distance of ``(rho, z)``
  from the rectangle ``[r_h, r_out] x [-t/2, t/2]``. A wall with a manhole is an opening
  whose ``r_out`` is the wall's extent; the arm passes through the hole.

:meth:`Box.closest_on_segments` (and the same of :class:`Opening`) finds, per link
segment, the point of least clearance by a three-level grid search in the segment
parameter (17 samples, then 17 in the bracket of the best one, twice): the error in the
parameter is below ``(2/16)^3 = 0.2 %`` of the link length (0.7 mm on a 0.35 m link).
It steers the IK's obstacle rows; the clearance a plan is judged by is the independent
dense sampling of :func:`cdhr_design.trajectory.clearance.link_clearance`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .checks import ScenarioError, frozen_array

__all__ = ["SOLID_SECTIONS", "Box", "Opening", "closest_on_segments"]

#: TOML section of each solid type
SOLID_SECTIONS: dict[str, str] = {"Box": "boxes", "Opening": "openings"}

_GRID = 17
_LEVELS = 3


def _box_distance(u: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Signed distance (m) of points ``u`` (..., k) from the box ``|u_i| <= half_i``."""
    e = np.abs(u) - half
    return (np.sqrt(np.sum(np.maximum(e, 0.0) ** 2, axis=-1))
            + np.minimum(np.max(e, axis=-1), 0.0))


def _box_sdf(u: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance (m) of points ``u`` (..., k) from the box ``|u_i| <= half_i``
    centred at the origin, and its gradient (unit, ..., k), in the same coordinates."""
    e = np.abs(u) - half
    outside = np.maximum(e, 0.0)
    out_norm = np.linalg.norm(outside, axis=-1)
    inner = np.minimum(np.max(e, axis=-1), 0.0)
    dist = out_norm + inner
    sign = np.where(u >= 0.0, 1.0, -1.0)
    face = np.argmax(e, axis=-1)
    grad_in = (np.arange(u.shape[-1]) == face[..., None]).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        grad_out = outside / out_norm[..., None]
    grad = np.where((out_norm > 0.0)[..., None], grad_out, grad_in) * sign
    return dist, grad


@dataclass(frozen=True, eq=False)
class Box:
    """A repulsive box obstacle (rotated or axis-aligned).

    Parameters
    ----------
    name : str
        Label.
    centre : numpy.ndarray
        (3,) centre in the world frame, m.
    half_size : numpy.ndarray
        (3,) half edge lengths along the box axes, m (each > 0).
    rotation : numpy.ndarray
        3x3 rotation whose columns are the box axes in the world frame (default: the
        identity, an axis-aligned box).
    safety : float
        Distance the robot keeps from the box surface, m (>= 0).
    """

    name: str
    centre: np.ndarray
    half_size: np.ndarray
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    safety: float = 0.0
    kind: str = "repulsive"

    def __post_init__(self) -> None:
        sec = f"[boxes.{self.name}]"
        half = np.array(self.half_size, dtype=float)
        if half.shape != (3,) or not np.all(np.isfinite(half)):
            raise ScenarioError(f"{sec} half_size_m: expected 3 finite numbers, got "
                                f"{half.tolist()}")
        if np.any(half <= 0.0):
            raise ScenarioError(f"{sec} half_size_m: every half-size must be positive, got "
                                f"{half.tolist()} m")
        centre = np.array(self.centre, dtype=float)
        if centre.shape != (3,) or not np.all(np.isfinite(centre)):
            raise ScenarioError(f"{sec} centre_m: expected 3 finite numbers")
        rot = np.array(self.rotation, dtype=float)
        if (rot.shape != (3, 3) or not np.allclose(rot.T @ rot, np.eye(3), atol=1e-9)
                or np.linalg.det(rot) <= 0.0):
            raise ScenarioError(f"{sec} rpy_rad: not a rotation")
        if not (math.isfinite(float(self.safety)) and float(self.safety) >= 0.0):
            raise ScenarioError(f"{sec} safety_m: expected a non-negative distance, got "
                                f"{self.safety}")
        object.__setattr__(self, "centre", frozen_array(centre))
        object.__setattr__(self, "half_size", frozen_array(half))
        object.__setattr__(self, "rotation", frozen_array(rot))
        object.__setattr__(self, "safety", float(self.safety))

    def signed_distance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exact signed distance from the box surface and its outward unit gradient.

        Parameters
        ----------
        points : array_like
            (..., 3) points in the world frame, m.

        Returns
        -------
        distance : numpy.ndarray
            (...,) m; negative inside the box.
        normal : numpy.ndarray
            (..., 3) unit gradient of the distance, world frame (dimensionless).
        """
        u = (np.asarray(points, dtype=float) - self.centre) @ self.rotation
        dist, grad = _box_sdf(u, self.half_size)
        return dist, grad @ self.rotation.T

    def distance(self, points: np.ndarray) -> np.ndarray:
        """The signed distance of :meth:`signed_distance` alone, (...,) m, of (..., 3)
        points in m."""
        u = (np.asarray(points, dtype=float) - self.centre) @ self.rotation
        return _box_distance(u, self.half_size)

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """``signed_distance - safety``, m (..., negative = violation) of (..., 3) points
        in m."""
        return self.distance(points) - self.safety


@dataclass(frozen=True, eq=False)
class Opening:
    """A repulsive plate with a round hole (a manhole in a wall), see the module text.

    Parameters
    ----------
    name : str
        Label.
    centre : numpy.ndarray
        (3,) centre of the hole on the mid-plane of the plate, world frame, m.
    normal : numpy.ndarray
        (3,) axis of the hole (normal of the plate), normalised on construction.
    hole_radius : float
        Radius of the hole, m (> 0).
    outer_radius : float
        Outer radius of the plate (the wall's extent), m (> hole_radius).
    thickness : float
        Plate thickness, m (> 0).
    safety : float
        Distance the robot keeps from the plate, m (>= 0).
    """

    name: str
    centre: np.ndarray
    normal: np.ndarray
    hole_radius: float
    outer_radius: float
    thickness: float
    safety: float = 0.0
    kind: str = "repulsive"

    def __post_init__(self) -> None:
        sec = f"[openings.{self.name}]"
        n = np.array(self.normal, dtype=float)
        norm = float(np.linalg.norm(n)) if n.shape == (3,) else 0.0
        if not (math.isfinite(norm) and norm > 1e-12):
            raise ScenarioError(f"{sec} normal: expected a non-zero 3-vector, got "
                                f"{n.tolist()}")
        centre = np.array(self.centre, dtype=float)
        if centre.shape != (3,) or not np.all(np.isfinite(centre)):
            raise ScenarioError(f"{sec} centre_m: expected 3 finite numbers")
        for key, value in (("hole_radius_m", self.hole_radius),
                           ("thickness_m", self.thickness)):
            if not (math.isfinite(float(value)) and float(value) > 0.0):
                raise ScenarioError(f"{sec} {key}: expected a positive size, got {value} m")
        if not float(self.outer_radius) > float(self.hole_radius):
            raise ScenarioError(f"{sec} outer_radius_m: must exceed hole_radius_m "
                                f"({self.outer_radius} <= {self.hole_radius} m)")
        if not (math.isfinite(float(self.safety)) and float(self.safety) >= 0.0):
            raise ScenarioError(f"{sec} safety_m: expected a non-negative distance, got "
                                f"{self.safety}")
        # a fixed perpendicular for points on the axis (where the radial direction is free)
        helper = np.eye(3)[int(np.argmin(np.abs(n / norm)))]
        perp = np.cross(n / norm, helper)
        object.__setattr__(self, "_perp", perp / np.linalg.norm(perp))
        object.__setattr__(self, "centre", frozen_array(centre))
        object.__setattr__(self, "normal", frozen_array(n / norm))
        for name in ("hole_radius", "outer_radius", "thickness", "safety"):
            object.__setattr__(self, name, float(getattr(self, name)))

    def signed_distance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exact signed distance from the plate and its outward unit gradient.

        Parameters
        ----------
        points : array_like
            (..., 3) points in the world frame, m.

        Returns
        -------
        distance : numpy.ndarray
            (...,) m; negative inside the plate material.
        normal : numpy.ndarray
            (..., 3) unit gradient of the distance, world frame (on the axis the radial
            part takes a fixed perpendicular direction).
        """
        rel = np.asarray(points, dtype=float) - self.centre
        z = rel @ self.normal
        radial = rel - z[..., None] * self.normal
        rho = np.linalg.norm(radial, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            e_rho = radial / rho[..., None]
        e_rho = np.where((rho > 1e-12)[..., None], e_rho, self._perp)
        mid = 0.5 * (self.hole_radius + self.outer_radius)
        half = np.array([0.5 * (self.outer_radius - self.hole_radius), 0.5 * self.thickness])
        dist, grad = _box_sdf(np.stack([rho - mid, z], axis=-1), half)
        return dist, grad[..., :1] * e_rho + grad[..., 1:] * self.normal

    def distance(self, points: np.ndarray) -> np.ndarray:
        """The signed distance of :meth:`signed_distance` alone, (...,) m, of (..., 3)
        points in m."""
        rel = np.asarray(points, dtype=float) - self.centre
        z = rel @ self.normal
        rho = np.sqrt(np.maximum(np.sum(rel * rel, axis=-1) - z * z, 0.0))
        mid = 0.5 * (self.hole_radius + self.outer_radius)
        half = np.array([0.5 * (self.outer_radius - self.hole_radius), 0.5 * self.thickness])
        return _box_distance(np.stack([rho - mid, z], axis=-1), half)

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """``signed_distance - safety``, m (..., negative = violation) of (..., 3) points
        in m."""
        return self.distance(points) - self.safety


def closest_on_segments(solid: Box | Opening, a: np.ndarray, b: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Point of least clearance of each segment ``a_i``-``b_i`` from a solid.

    Three-level grid search in the segment parameter (see the module text).

    Parameters
    ----------
    solid : Box or Opening
    a, b : numpy.ndarray
        (m, 3) segment end points, world frame, m.

    Returns
    -------
    s : numpy.ndarray
        (m,) segment parameter in [0, 1] of the point.
    point : numpy.ndarray
        (m, 3) the point, m.
    distance : numpy.ndarray
        (m,) its signed distance from the solid, m.
    normal : numpy.ndarray
        (m, 3) outward unit gradient there.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    m = a.shape[0]
    lo, hi = np.zeros(m), np.ones(m)
    grid = np.linspace(0.0, 1.0, _GRID)
    for _level in range(_LEVELS):
        s = lo[:, None] + (hi - lo)[:, None] * grid[None, :]
        pts = a[:, None, :] + s[..., None] * (b - a)[:, None, :]
        k = np.argmin(solid.distance(pts), axis=1)
        step = (hi - lo) / (_GRID - 1)
        centre = s[np.arange(m), k]
        lo, hi = np.maximum(centre - step, 0.0), np.minimum(centre + step, 1.0)
    s_best = centre
    point = a + s_best[:, None] * (b - a)
    dist, normal = solid.signed_distance(point)
    return s_best, point, dist, normal
