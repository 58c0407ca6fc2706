"""The data of an inspection scenario (section 1.2.2, Fig. 1.2): obstacles, planes and the
:class:`Scenario` with its end-effector reference path.

The end-effector reference (:meth:`Scenario.path`) is the cubic spline of the text
("interpolating all the checkpoints through a third-order spline"): a ``CubicSpline``
through the checkpoints in chord-length parameter, re-parameterised by its arc length
``s`` and traversed with a trapezoidal speed profile ``s(t)`` (constant acceleration
``accel`` up to ``speed``, cruise, constant deceleration to rest at the last checkpoint).

Every value inside is SI and in the world frame. The constructors validate
(:func:`~.checks.validate_scenario`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

from ...errors import InputError
from .checks import ScenarioError, frozen_array, validate_scenario
from .shapes import Box, Opening

__all__ = ["Obstacle", "Plane", "Scenario"]


@dataclass(frozen=True, eq=False)
class Obstacle:
    """A spherical obstacle (section 1.2.2, eq. (1.4)).

    Parameters
    ----------
    name : str
        Label (``O1``, ``manhole_upper`` ...).
    centre : numpy.ndarray
        (3,) centre ``p_c`` in the world frame, m.
    radius : float
        Radius ``r_o``, m (> 0).
    safety : float
        Distance the robot must keep from the sphere surface, m (>= 0): outside it for a
        repulsive obstacle, inside it for an attractive one.
    kind : {"repulsive", "attractive"}
        Repulsive: the robot stays outside and is pushed away from the centre when it
        comes closer than the activation distance. Attractive: a link that has entered
        the sphere stays inside and is pulled towards the centre near the surface.
    """

    name: str
    centre: np.ndarray
    radius: float
    safety: float = 0.0
    kind: str = "repulsive"

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", frozen_array(self.centre, (3,)))
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "safety", float(self.safety))

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """Signed clearance of points from the allowed region, m.

        Parameters
        ----------
        points : array_like
            (..., 3) points in the world frame, m.

        Returns
        -------
        numpy.ndarray
            (...,) ``|p - p_c| - r_o - safety`` for a repulsive obstacle,
            ``r_o - safety - |p - p_c|`` for an attractive one; negative = violation.
        """
        d = np.linalg.norm(np.asarray(points, dtype=float) - self.centre, axis=-1)
        if self.kind == "repulsive":
            return d - self.radius - self.safety
        return self.radius - self.safety - d


@dataclass(frozen=True, eq=False)
class Plane:
    """A plane the robot must stay on one side of (ground, ceiling).

    Parameters
    ----------
    name : str
        Label.
    point : numpy.ndarray
        (3,) a point of the plane in the world frame, m.
    normal : numpy.ndarray
        (3,) unit normal pointing into the free side (dimensionless).
    safety : float
        Distance the robot must keep from the plane, m (>= 0).
    """

    name: str
    point: np.ndarray
    normal: np.ndarray
    safety: float = 0.0

    def __post_init__(self) -> None:
        n = np.array(self.normal, dtype=float)
        norm = float(np.linalg.norm(n)) if n.shape == (3,) else 0.0
        if n.shape != (3,) or norm < 1e-12:
            raise ScenarioError(f"plane {self.name}: normal: expected a non-zero 3-vector, "
                                f"got {n.tolist()}")
        object.__setattr__(self, "point", frozen_array(self.point, (3,)))
        object.__setattr__(self, "normal", frozen_array(n / norm))
        object.__setattr__(self, "safety", float(self.safety))

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance minus the safety distance, m (negative = violation).

        Parameters
        ----------
        points : array_like
            (..., 3) points in the world frame, m.

        Returns
        -------
        numpy.ndarray
            (...,) ``n . (p - point) - safety``.
        """
        return (np.asarray(points, dtype=float) - self.point) @ self.normal - self.safety


@dataclass(frozen=True, eq=False)
class Scenario:
    """An inspection task for one robot (section 1.2.2, Fig. 1.2).

    Build with :func:`load_scenario`, or directly; the constructor validates (so does
    :meth:`with_`), and the messages name the TOML key of the offending field.

    Parameters
    ----------
    name : str
        Scenario name.
    robot : str
        Name (or file) of the robot parameter set it is written for.
    base : numpy.ndarray
        4x4 pose of the robot base frame in the world frame (translation in m).
    checkpoints : numpy.ndarray
        (k, 3) checkpoints in the world frame, m, in the order they are passed (k >= 2).
    checkpoint_names : tuple of str
        k labels (``A`` ... ``E``).
    target : numpy.ndarray or None
        (3,) point the end effector looks at (``F``), world frame, m.
    speed : float
        Cruise speed along the path, m/s (> 0).
    accel : float
        Acceleration and deceleration of the trapezoidal speed profile, m/s^2 (> 0).
    obstacles : tuple of Obstacle
        Spherical obstacles.
    planes : tuple of Plane
        Planes (ground, ceiling).
    solids : tuple of Box or Opening
        Repulsive solids in space besides the spheres (:mod:`.shapes`): boxes and plates
        with a round opening (a manhole in a wall), TOML ``[[boxes]]`` and
        ``[[openings]]``.
    q_min, q_max : numpy.ndarray
        (n,) joint limits, rad (``q_min < q_max``; eq. (1.2) uses ``|q_i| <= q_i,max``).
    q0 : numpy.ndarray
        (n,) initial configuration, rad, within the limits; its end effector must be at the
        first checkpoint (checked by the planner, which knows the kinematics).
    qd_max : numpy.ndarray
        (n,) joint speed limits, rad/s (> 0).
    target_name : str
        Label of the target (``F``).
    description, source, notes : str
        Free text.
    origin : str
        File or built-in name the scenario was loaded from (used in error messages).
    """

    name: str
    robot: str = "planar6_ansaldo"
    base: np.ndarray = field(default_factory=lambda: np.eye(4))
    checkpoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    checkpoint_names: tuple[str, ...] = ()
    target: np.ndarray | None = None
    speed: float = 0.1
    accel: float = 0.1
    obstacles: tuple[Obstacle, ...] = ()
    planes: tuple[Plane, ...] = ()
    solids: tuple[Box | Opening, ...] = ()
    q_min: np.ndarray = field(default_factory=lambda: np.zeros(0))
    q_max: np.ndarray = field(default_factory=lambda: np.zeros(0))
    q0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    qd_max: np.ndarray = field(default_factory=lambda: np.zeros(0))
    target_name: str = "F"
    description: str = ""
    source: str = ""
    notes: str = ""
    origin: str = "<scenario>"

    def __post_init__(self) -> None:
        validate_scenario(self)

    # ------------------------------------------------------------------ basics
    @property
    def n_joints(self) -> int:
        """Number of joints ``n`` of the limits and the initial configuration."""
        return int(self.q0.shape[0])

    @property
    def repulsive(self) -> tuple[Obstacle, ...]:
        """The repulsive obstacles."""
        return tuple(o for o in self.obstacles if o.kind == "repulsive")

    @property
    def attractive(self) -> tuple[Obstacle, ...]:
        """The attractive obstacles."""
        return tuple(o for o in self.obstacles if o.kind == "attractive")

    @property
    def keep_out(self) -> tuple[Obstacle | Box | Opening, ...]:
        """Everything the robot must keep ``safety`` outside of: the repulsive spheres and
        the solids (each with ``name``, ``safety`` and ``clearance(points)`` in m)."""
        return self.repulsive + tuple(self.solids)

    def with_(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Field values, SI units (e.g. ``checkpoints=...`` in m).

        Returns
        -------
        Scenario
        """
        return replace(self, **changes)

    def to_world(self, points_base: np.ndarray) -> np.ndarray:
        """Map points from the robot base frame to the world frame.

        Parameters
        ----------
        points_base : array_like
            (..., 3) points in the base frame, m.

        Returns
        -------
        numpy.ndarray
            (..., 3) points in the world frame, m.
        """
        p = np.asarray(points_base, dtype=float)
        return p @ self.base[:3, :3].T + self.base[:3, 3]

    def to_base(self, points_world: np.ndarray) -> np.ndarray:
        """Map points from the world frame to the robot base frame.

        Parameters
        ----------
        points_world : array_like
            (..., 3) points in the world frame, m.

        Returns
        -------
        numpy.ndarray
            (..., 3) points in the base frame, m.
        """
        p = np.asarray(points_world, dtype=float) - self.base[:3, 3]
        return p @ self.base[:3, :3]

    # ------------------------------------------------------------------ the path
    @cached_property
    def _geometry(self) -> dict[str, Any]:
        """Chord-parameter spline, its arc length and the map s -> u (built once)."""
        pts = self.checkpoints
        chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        u_knots = np.concatenate([[0.0], np.cumsum(chords)])
        spline = CubicSpline(u_knots, pts, axis=0)
        dspline = spline.derivative()
        # arc length by 5-point Gauss-Legendre on 200 sub-intervals per knot interval
        # (the knots are grid points, so s(u_k) is the arc length at each checkpoint)
        sub = 200
        grid = np.concatenate([np.linspace(u_knots[i], u_knots[i + 1], sub + 1)[:-1]
                               for i in range(len(chords))] + [[u_knots[-1]]])
        xg, wg = np.polynomial.legendre.leggauss(5)
        lo, hi = grid[:-1], grid[1:]
        half = 0.5 * (hi - lo)
        nodes = (0.5 * (hi + lo))[:, None] + half[:, None] * xg[None, :]
        speed = np.linalg.norm(dspline(nodes.ravel()), axis=1).reshape(nodes.shape)
        pieces = half * (speed @ wg)
        s_grid = np.concatenate([[0.0], np.cumsum(pieces)])
        s_knots = s_grid[np.searchsorted(grid, u_knots)]
        return {"spline": spline, "d1": dspline, "d2": spline.derivative(2),
                "u_of_s": PchipInterpolator(s_grid, grid), "s_knots": s_knots,
                "length": float(s_grid[-1])}

    @property
    def length(self) -> float:
        """Arc length of the path from the first to the last checkpoint, m."""
        return self._geometry["length"]

    @property
    def _profile(self) -> tuple[float, float, float]:
        """(peak speed m/s, acceleration time s, cruise time s) of the speed profile."""
        length, v, a = self.length, self.speed, self.accel
        if v * v / a >= length:  # triangular: never reaches the cruise speed
            v = math.sqrt(a * length)
        t_acc = v / a
        t_cruise = (length - v * t_acc) / v
        return v, t_acc, max(t_cruise, 0.0)

    @property
    def duration(self) -> float:
        """Time to traverse the whole path with the speed profile, s."""
        _v, t_acc, t_cruise = self._profile
        return 2.0 * t_acc + t_cruise

    @property
    def checkpoint_arclengths(self) -> np.ndarray:
        """(k,) arc length of the path at each checkpoint, m."""
        return self._geometry["s_knots"].copy()

    @property
    def checkpoint_times(self) -> np.ndarray:
        """(k,) time at which the reference passes each checkpoint, s."""
        return self.time_of_arclength(self.checkpoint_arclengths)

    def arclength(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Trapezoidal speed profile in arc length.

        Parameters
        ----------
        t : array_like
            Times, s (clipped to ``[0, duration]``: at rest at both ends).

        Returns
        -------
        s, sd, sdd : numpy.ndarray
            Arc length (m), path speed (m/s) and path acceleration (m/s^2), shape of ``t``.
        """
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        v, t_acc, t_cruise = self._profile
        a, t1, t2 = self.accel, t_acc, t_acc + t_cruise
        s_end = self.length
        s = np.where(t < t1, 0.5 * a * t * t,
                     np.where(t < t2, 0.5 * a * t1 * t1 + v * (t - t1),
                              s_end - 0.5 * a * (self.duration - t) ** 2))
        sd = np.where(t < t1, a * t, np.where(t < t2, v, a * (self.duration - t)))
        sdd = np.where(t < t1, a, np.where(t < t2, 0.0, -a))
        at_end = t >= self.duration
        return (np.where(at_end, s_end, np.minimum(s, s_end)), np.where(at_end, 0.0, sd),
                np.where(at_end, 0.0, sdd))

    def time_of_arclength(self, s: Any) -> np.ndarray:
        """Inverse of the speed profile: the time at which the reference is at ``s``.

        Parameters
        ----------
        s : array_like
            Arc length, m, in ``[0, length]``.

        Returns
        -------
        numpy.ndarray
            Time, s.
        """
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        v, t_acc, t_cruise = self._profile
        a = self.accel
        s1 = 0.5 * a * t_acc * t_acc
        s2 = s1 + v * t_cruise
        return np.where(s < s1, np.sqrt(2.0 * s / a),
                        np.where(s < s2, t_acc + (s - s1) / v,
                                 self.duration - np.sqrt(np.maximum(
                                     2.0 * (self.length - s) / a, 0.0))))

    def curve(self, s: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The geometric path in arc length.

        Parameters
        ----------
        s : array_like
            Arc length, m (clipped to ``[0, length]``).

        Returns
        -------
        p, dp_ds, d2p_ds2 : numpy.ndarray
            Position (m), unit tangent and curvature vector (1/m), shape ``s.shape + (3,)``.
        """
        g = self._geometry
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        u = g["u_of_s"](s)
        p = g["spline"](u)
        pu = g["d1"](u)
        puu = g["d2"](u)
        norm = np.linalg.norm(pu, axis=-1, keepdims=True)
        tangent = pu / norm
        normal_part = puu - np.sum(puu * tangent, axis=-1, keepdims=True) * tangent
        return p, tangent, normal_part / norm**2

    def path(self, t: Any) -> tuple[np.ndarray, np.ndarray]:
        """End-effector reference position and velocity.

        Parameters
        ----------
        t : float or array_like
            Time, s (clipped to ``[0, duration]``: at rest at the first checkpoint before
            the start and at the last one after the end).

        Returns
        -------
        p, v : numpy.ndarray
            Position (m) and velocity (m/s) in the world frame, shape ``t.shape + (3,)``:
            ``(3,)`` for a scalar ``t``, ``(m, 3)`` for ``m`` times.

        Examples
        --------
        >>> from cdhr_design.trajectory import load_scenario
        >>> sc = load_scenario("manhole_inspection")
        >>> p, v = sc.path([0.0, sc.duration])
        >>> bool(np.allclose(p, sc.checkpoints[[0, -1]])), bool(np.allclose(v, 0.0))
        (True, True)
        """
        s, sd, _sdd = self.arclength(t)
        p, tangent, _k = self.curve(s)
        return p, sd[..., None] * tangent

    def path_acceleration(self, t: Any) -> np.ndarray:
        """End-effector reference acceleration ``sdd T + sd^2 kappa``, m/s^2.

        Parameters
        ----------
        t : float or array_like
            Time, s.

        Returns
        -------
        numpy.ndarray
            Shape ``t.shape + (3,)``, world frame, m/s^2.
        """
        s, sd, sdd = self.arclength(t)
        _p, tangent, kappa = self.curve(s)
        return sdd[..., None] * tangent + (sd**2)[..., None] * kappa

    def sample(self, n_points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The reference at ``n_points`` equally spaced times from 0 to ``duration``.

        Parameters
        ----------
        n_points : int
            Number of samples (>= 2).

        Returns
        -------
        t, p, v : numpy.ndarray
            Times (m,) in s, positions (m, 3) in m and velocities (m, 3) in m/s.
        """
        if int(n_points) < 2:
            raise InputError(f"n_points must be >= 2, got {n_points}")
        t = np.linspace(0.0, self.duration, int(n_points))
        p, v = self.path(t)
        return t, p, v
