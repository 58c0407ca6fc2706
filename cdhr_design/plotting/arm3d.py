"""3-D figures of the arm along a plan: the link polyline (joint origins from the forward
kinematics) at several configurations, the end-effector path and the obstacles, drawn
with matplotlib's ``mplot3d`` from a few fixed viewpoints with equal axis scaling.

Obstacles are taken by their shape, not their class
(:func:`cdhr_design.trajectory.scene_shapes.scene_shape`: spheres, boxes, cylinders,
plates with a round opening, planes), so the scenario model can grow new kinds without
this module changing; an object of no known shape is not drawn, and a note under the
figure names it. A sphere's safety distance is a wireframe shell; planes are square
patches across the scene, a wall with a manhole its two faces and the hole's rim.
Repulsive obstacles are grey, regions the robot is meant to stay in (``kind`` other than
``"repulsive"``: attractive spheres) translucent green. Matplotlib is imported lazily;
no backend is chosen.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..fileio import FIGURE_SUFFIXES, check_output
from ..trajectory.arm_points import as_robot, joint_points
from ..trajectory.scene_shapes import SceneShape, scene_shape
from .save import save_figure

__all__ = ["plot_arm_3d", "plot_plan_3d"]

#: default viewpoints (elevation, azimuth) in degrees: oblique, top, front
DEFAULT_VIEWS = ((30.0, -60.0), (90.0, -90.0), (0.0, 0.0))

_GREY, _GREEN = "0.55", "tab:green"


def _points(value: Any, label: str) -> np.ndarray | None:
    """A finite (m, 3) array of points [m], or a one-line InputError naming ``label``."""
    if value is None:
        return None
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = np.zeros((0,))
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 1 or not np.isfinite(arr).all():
        raise InputError(f"{label}: expected a finite (m, 3) array of points in m, got "
                         f"shape {np.shape(value)}")
    return arr


def _draw_sphere(ax, sh: SceneShape, colour: str, alpha: float) -> None:
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 25), np.linspace(0, np.pi, 13))
    unit = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)])
    c = sh.centre[:, None, None]
    ax.plot_surface(*(c + sh.radius * unit), color=colour, alpha=alpha, linewidth=0,
                    shade=True, gid=f"sphere:{sh.name}")
    if sh.safety > 0:
        ax.plot_wireframe(*(c + (sh.radius + sh.safety) * unit), color=colour, lw=0.3,
                          alpha=0.5, rstride=2, cstride=2, gid=f"safety:{sh.name}")


def _box_faces(sh: SceneShape) -> list[np.ndarray]:
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    corners = sh.centre + (signs * sh.half) @ sh.rotation.T
    quads = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4),
             (1, 3, 7, 5)]
    return [corners[list(f)] for f in quads]


def _draw_box(ax, sh: SceneShape, colour: str, alpha: float) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    ax.add_collection3d(Poly3DCollection(_box_faces(sh), facecolor=colour, alpha=alpha,
                                         edgecolor="0.3", linewidths=0.5,
                                         gid=f"box:{sh.name}"))


def _draw_cylinder(ax, sh: SceneShape, colour: str, alpha: float) -> None:
    e1, e2, a = sh.rotation.T
    phi, s = np.meshgrid(np.linspace(0, 2 * np.pi, 33), np.array([-1.0, 1.0]) * sh.half[2])
    pts = (sh.centre[:, None, None] + sh.radius * (np.cos(phi) * e1[:, None, None]
           + np.sin(phi) * e2[:, None, None]) + s * a[:, None, None])
    ax.plot_surface(*pts, color=colour, alpha=alpha, linewidth=0, gid=f"cylinder:{sh.name}")
    for k in (0, 1):
        ax.plot(*pts[:, k, :], color="0.3", lw=0.5)


def _draw_opening(ax, sh: SceneShape, colour: str, alpha: float) -> None:
    """The two faces of the plate (annuli) and the rim of the hole."""
    e1, e2, a = sh.rotation.T
    rho, phi = np.meshgrid(np.array([sh.hole_radius, sh.radius]),
                           np.linspace(0, 2 * np.pi, 49))
    ring = (np.cos(phi) * e1[:, None, None] + np.sin(phi) * e2[:, None, None]) * rho
    for side in (-1.0, 1.0):
        pts = sh.centre[:, None, None] + ring + side * sh.half[2] * a[:, None, None]
        ax.plot_surface(*pts, color=colour, alpha=alpha, linewidth=0,
                        gid=f"opening:{sh.name}" if side > 0 else None)
        ax.plot(*pts[:, :, 0], color="0.25", lw=0.8)


def _draw_plane(ax, sh: SceneShape, centre: np.ndarray, half: float) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    n = sh.normal
    e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    foot = centre - ((centre - sh.centre) @ n) * n
    quad = np.array([foot + half * (s1 * e1 + s2 * e2)
                     for s1, s2 in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
    ax.add_collection3d(Poly3DCollection([quad], facecolor="0.8", alpha=0.3, edgecolor="0.5",
                                         linewidths=0.5, gid=f"plane:{sh.name}"))


def _checked_views(views: Any) -> tuple[tuple[float, float], ...]:
    try:
        out = tuple((float(e), float(a)) for e, a in views)
    except (TypeError, ValueError):
        raise InputError("views: expected a sequence of (elevation, azimuth) pairs in "
                         f"degrees, got {views!r}") from None
    if not out or not all(np.isfinite(v).all() for v in out):
        raise InputError(f"views: expected at least one finite (elevation, azimuth) pair in "
                         f"degrees, got {views!r}")
    return out


def _view_title(elev: float, azim: float) -> str:
    facing = _facing_axis(elev, azim)
    if facing == 2:
        return f"{'top' if elev > 0 else 'bottom'} view (x-y)"
    if facing is not None:
        sign = "-" if azim % 360.0 in (0.0, 90.0) else "+"
        return f"view along {sign}{'xy'[facing]} ({('y-z', 'x-z')[facing]})"
    return f"elevation {elev:g} deg, azimuth {azim:g} deg"


def _facing_axis(elev: float, azim: float) -> int | None:
    """World axis (0, 1, 2) a view looks along, None for an oblique view."""
    a = azim % 360.0
    if abs(elev) == 90.0:
        return 2
    if elev == 0.0 and a in (0.0, 180.0):
        return 0
    if elev == 0.0 and a in (90.0, 270.0):
        return 1
    return None


def _plane_view(normal: Any) -> tuple[float, float] | None:
    """The axis-aligned view facing a plane of motion with world normal ``normal``."""
    if normal is None:
        return None
    n = np.asarray(normal, dtype=float).reshape(-1)
    if n.shape != (3,) or not np.isfinite(n).all() or not np.linalg.norm(n) > 0:
        return None
    k = int(np.argmax(np.abs(n)))
    return ((0.0, 0.0), (0.0, -90.0), (90.0, -90.0))[k]


def plot_arm_3d(robot: Any, q_samples: Any, obstacles: Iterable[Any] = (),
                path: Any = None, views: Sequence[tuple[float, float]] = DEFAULT_VIEWS,
                out: str | Path | None = None, *, base: Any = None,
                checkpoints: Any = None, title: str | None = None) -> Any:
    """The arm at several configurations with the obstacles, one 3-D subplot per view.

    Each configuration is the polyline through the joint origins (base origin first, end
    effector last; :func:`cdhr_design.trajectory.arm_points.joint_points`), light for the
    first configuration and dark for the last. The end-effector path is orange, the base
    a black square. All subplots share cubic axis limits with ``set_box_aspect((1, 1, 1))``
    so lengths are to scale in every direction. A planar robot is drawn in 3-D as well.

    Parameters
    ----------
    robot : Robot or str
        Parameter set (or its name).
    q_samples : array_like
        (k, n_q) configurations along the plan, rad (one (n_q,) configuration accepted).
    obstacles : iterable
        Obstacles and planes, taken by their shape (spheres, boxes, cylinders, planes;
        :func:`~cdhr_design.trajectory.scene_shapes.scene_shape`); lengths in m.
    path : array_like, optional
        (m, 3) end-effector path in the world frame, m.
    views : sequence of (float, float)
        (elevation, azimuth) of each subplot, degrees.
    out : str or Path, optional
        PNG (or SVG, PDF) file the figure is written to, atomically.
    base : array_like, optional
        4x4 pose of the robot base in the world (translation in m); default identity.
    checkpoints : array_like, optional
        (c, 3) checkpoints drawn as blue dots, m.
    title : str, optional
        Figure title (default: the robot's name and the number of configurations).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        ``q_samples``, ``path``, ``checkpoints``, ``views`` or ``out`` not as expected
        (one line naming the argument; nothing is drawn or written).

    Examples
    --------
    >>> import numpy as np
    >>> fig = plot_arm_3d("planar6_ansaldo", np.linspace(0, 0.3, 4)[:, None] * np.ones(6))
    >>> len(fig.axes)
    3
    """
    import matplotlib.pyplot as plt

    rob = as_robot(robot)
    pts = joint_points(rob, q_samples, base)
    views = _checked_views(views)
    ee_path, cps = _points(path, "path"), _points(checkpoints, "checkpoints")
    if out is not None:
        out = check_output(out, "out", suffixes=FIGURE_SUFFIXES)

    shapes, skipped = [], []
    try:
        items = list(obstacles or ())
    except TypeError:
        raise InputError("obstacles: expected an iterable of obstacles, got "
                         f"{type(obstacles).__name__}") from None
    for k, ob in enumerate(items):
        sh = scene_shape(ob, k)
        if sh is None:
            skipped.append(f"{getattr(ob, 'name', f'obstacle {k + 1}')} "
                           f"({type(ob).__name__})")
        else:
            shapes.append(sh)
    cloud = [pts.reshape(-1, 3)] + [a for a in (ee_path, cps) if a is not None]
    cloud += [e for sh in shapes if (e := sh.extent()) is not None]
    cloud = np.vstack(cloud)
    lo, hi = cloud.min(axis=0), cloud.max(axis=0)
    centre = 0.5 * (lo + hi)
    half = 0.55 * max(float(np.max(hi - lo)), 1e-3)

    n_cfg = pts.shape[0]
    cmap = plt.get_cmap("Blues")
    fig = plt.figure(figsize=(4.6 * len(views), 5.0))
    for i, (elev, azim) in enumerate(views):
        ax = fig.add_subplot(1, len(views), i + 1, projection="3d")
        for sh in shapes:
            colour, alpha = (_GREEN, 0.15) if sh.free else (_GREY, 0.35)
            if sh.kind == "sphere":
                _draw_sphere(ax, sh, colour, alpha)
            elif sh.kind == "box":
                _draw_box(ax, sh, colour, alpha)
            elif sh.kind == "cylinder":
                _draw_cylinder(ax, sh, colour, alpha)
            elif sh.kind == "opening":
                _draw_opening(ax, sh, _GREY, 0.2)
            else:
                _draw_plane(ax, sh, centre, half)
        for j in range(n_cfg):
            frac = j / max(n_cfg - 1, 1)
            (line,) = ax.plot(*pts[j].T, "-o", color=cmap(0.35 + 0.65 * frac), lw=2.0,
                              ms=3.0, alpha=0.45 + 0.55 * frac,
                              label="arm (light: first, dark: last)" if j == n_cfg - 1
                              else None)
            line.set_gid(f"arm:{j}")
        if ee_path is not None:
            (line,) = ax.plot(*ee_path.T, color="tab:orange", lw=1.2,
                              label="end-effector path")
            line.set_gid("ee_path")
        if cps is not None:
            ax.plot(*cps.T, "o", color="tab:blue", ms=4, label="checkpoints")
        ax.plot(*pts[0, :1].T, "s", color="k", ms=6, label="base")
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
        ax.set_box_aspect((1.0, 1.0, 1.0))
        ax.view_init(elev=elev, azim=azim)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        ax.tick_params(labelsize=7)
        facing = _facing_axis(elev, azim)
        if facing is not None:                  # an axis-aligned view: to scale, no depth
            ax.set_proj_type("ortho")
            axis = (ax.xaxis, ax.yaxis, ax.zaxis)[facing]
            axis.set_ticklabels([])
            axis.label.set_visible(False)
        ax.set_title(_view_title(elev, azim), fontsize=9)
    fig.axes[0].legend(fontsize=7, loc="upper left")
    fig.suptitle(title or f"{rob.name}: {n_cfg} configuration{'s' * (n_cfg != 1)}",
                 fontsize=10)
    if skipped:
        fig.text(0.01, 0.01, "not drawn (unknown shape): " + ", ".join(skipped), fontsize=7,
                 color="tab:red", gid="skipped")
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.06, top=0.88, wspace=0.1)
    if out is not None:
        save_figure(fig, out, dpi=120)
    return fig


def plot_plan_3d(plan: Any, out: str | Path | None = None, *, n_poses: int = 8,
                 views: Sequence[tuple[float, float]] | None = None,
                 title: str | None = None) -> Any:
    """:func:`plot_arm_3d` of a plan: ``n_poses`` configurations evenly spaced in time,
    the scenario's obstacles, planes, checkpoints and base pose, and the end-effector path.

    Parameters
    ----------
    plan : KinematicPlan or similar
        Anything with ``robot``, ``q`` ((m, n_q) rad), ``ee`` ((m, 3) m) and ``scenario``
        (with ``base``, ``obstacles``, ``solids`` (boxes, openings), ``planes``,
        ``checkpoints``).
    out : str or Path, optional
        PNG (or SVG, PDF) file.
    n_poses : int
        Number of configurations drawn (first and last included).
    views : sequence of (float, float), optional
        (elevation, azimuth) per subplot, degrees. Default: :data:`DEFAULT_VIEWS`, the last
        replaced by the view facing the plane of motion when the plan has a
        ``plane_normal`` (a planar robot) not along z.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if views is None:
        facing = _plane_view(getattr(plan, "plane_normal", None))
        views = DEFAULT_VIEWS if facing in (None, DEFAULT_VIEWS[1]) else (
            *DEFAULT_VIEWS[:2], facing)
    if int(n_poses) < 1:
        raise InputError(f"n_poses: expected >= 1, got {n_poses}")
    q = np.asarray(plan.q, dtype=float)
    idx = np.unique(np.linspace(0, len(q) - 1, int(n_poses)).round().astype(int))
    sc = plan.scenario
    things = [*getattr(sc, "obstacles", ()), *getattr(sc, "solids", ()),
              *getattr(sc, "planes", ())]
    return plot_arm_3d(plan.robot, q[idx], things, path=getattr(plan, "ee", None),
                       views=views, out=out, base=getattr(sc, "base", None),
                       checkpoints=getattr(sc, "checkpoints", None),
                       title=title or f"{sc.name}: {plan.robot.name}, {len(idx)} poses")
