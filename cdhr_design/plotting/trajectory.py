"""Figures of inspection scenarios and kinematic plans (Figs. 1.2, 1.3 style).

Matplotlib is imported lazily (Agg backend unless an interactive one is already set).
Everything is drawn in the plane of motion of the robot: for a planar robot its plane
(world axes when the plane is normal to one of them, e.g. x-z for the built-in
``manhole_inspection``), otherwise the world x-z plane (a side view).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .save import save_figure

__all__ = ["plot_errors", "plot_frames", "plot_joints", "plot_scenario", "scene_axes"]

_AXIS_NAMES = "xyz"


def _plt():
    import matplotlib.pyplot as plt

    return plt


def _finish(fig, path):
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=130)
    return fig


def _split(obj: Any) -> tuple[Any, Any]:
    """(scenario, plan or None) of a Scenario or a KinematicPlan."""
    if hasattr(obj, "scenario") and hasattr(obj, "points"):
        return obj.scenario, obj
    return obj, None


def scene_axes(scenario: Any, plane_normal: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[str, str]]:
    """The drawing plane: its origin, two in-plane unit axes and their labels.

    Parameters
    ----------
    scenario : Scenario
        The scenario (its base origin lies in the drawing plane).
    plane_normal : array_like, optional
        (3,) world normal of the plane of motion; None draws the world x-z plane.

    Returns
    -------
    origin : numpy.ndarray
        (3,) a point of the plane, m.
    e1, e2 : numpy.ndarray
        (3,) orthonormal in-plane axes (world frame).
    labels : tuple of str
        Axis labels with units.
    """
    origin = np.asarray(scenario.base[:3, 3], dtype=float)
    n = np.array([0.0, 1.0, 0.0]) if plane_normal is None else np.asarray(plane_normal)
    n = n / np.linalg.norm(n)
    k = int(np.argmax(np.abs(n)))
    if abs(n[k]) > 0.99:  # aligned with a world axis: draw the other two in order
        i, j = [a for a in range(3) if a != k]
        e1, e2 = np.eye(3)[i], np.eye(3)[j]
        e1 = e1 - (e1 @ n) * n
        e2 = e2 - (e2 @ n) * n
        return (origin, e1 / np.linalg.norm(e1), e2 / np.linalg.norm(e2),
                (f"{_AXIS_NAMES[i]} [m]", f"{_AXIS_NAMES[j]} [m]"))
    e1 = np.cross(n, [0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.cross(n, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    return origin, e1, e2, ("in-plane u [m]", "in-plane v [m]")


def _project(points: np.ndarray, frame) -> np.ndarray:
    origin, e1, e2, _labels = frame
    p = np.asarray(points, dtype=float) - origin
    return np.stack([p @ e1, p @ e2], axis=-1) + np.array([origin @ e1, origin @ e2])


def _draw_scene(ax, scenario, frame, *, labels: bool = True, path_ref: bool = True
                ) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Obstacles, safety rings, checkpoints, target and the reference path.

    Returns the planes as (point, unit normal, safety) in drawing coordinates; they are
    drawn by :func:`_draw_planes` once the axis limits are final.
    """
    plt = _plt()
    origin, e1, e2, names = frame
    normal = np.cross(e1, e2)
    for ob in scenario.obstacles:
        h = float((ob.centre - origin) @ normal)
        if abs(h) >= ob.radius + ob.safety:
            continue
        c = _project(ob.centre, frame)
        r = np.sqrt(max(ob.radius**2 - h * h, 0.0))
        rs = np.sqrt(max((ob.radius + ob.safety) ** 2 - h * h, 0.0))
        color = "0.45" if ob.kind == "repulsive" else "tab:green"
        ax.add_patch(plt.Circle(c, r, color=color, alpha=0.6 if ob.kind == "repulsive"
                                else 0.15, zorder=1))
        ax.add_patch(plt.Circle(c, rs, fill=False, ls="--", lw=0.8, color=color, zorder=1))
        if ob.kind == "attractive" and ob.safety > 0:
            ax.add_patch(plt.Circle(c, max(r - ob.safety, 0.0), fill=False, ls=":", lw=0.8,
                                    color=color, zorder=1))
        if labels:
            ax.annotate(ob.name, c, ha="center", va="center", fontsize=7, color="w"
                        if ob.kind == "repulsive" else "k", zorder=5)
    planes = []
    for pl in scenario.planes:
        n2 = np.array([pl.normal @ e1, pl.normal @ e2])
        if np.linalg.norm(n2) < 1e-9:
            continue
        p0 = _project(pl.point - ((pl.point - origin) @ normal) * normal, frame)
        planes.append((p0, n2 / np.linalg.norm(n2), pl.safety))
    if path_ref:
        s = np.linspace(0.0, scenario.length, 400)
        ref = _project(scenario.curve(s)[0], frame)
        ax.plot(ref[:, 0], ref[:, 1], color="tab:blue", lw=1.6, label="reference path",
                zorder=3)
    cps = _project(scenario.checkpoints, frame)
    ax.plot(cps[:, 0], cps[:, 1], "o", color="tab:blue", ms=5, zorder=6)
    if labels:
        for name, p in zip(scenario.checkpoint_names, cps, strict=True):
            ax.annotate(name, p, xytext=(4, 5), textcoords="offset points", fontsize=9,
                        color="tab:blue", zorder=6)
    if scenario.target is not None:
        f = _project(scenario.target, frame)
        ax.plot(*f, "*", color="tab:red", ms=12, zorder=6)
        if labels:
            ax.annotate(scenario.target_name, f, xytext=(5, 5), textcoords="offset points",
                        fontsize=9, color="tab:red")
    base = _project(scenario.base[:3, 3], frame)
    ax.plot(*base, "s", color="k", ms=7, zorder=6)
    return planes


def _draw_planes(ax, planes: list[tuple[np.ndarray, np.ndarray, float]]) -> None:
    """Planes as lines with the blocked side shaded, over the final axis limits."""
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    big = 10.0 * max(x1 - x0, y1 - y0)
    for p0, n2, safety in planes:
        d = np.array([-n2[1], n2[0]])
        a, b = p0 - big * d, p0 + big * d
        ax.plot([a[0], b[0]], [a[1], b[1]], color="k", lw=1.5, zorder=2)
        sa, sb = a + safety * n2, b + safety * n2
        ax.plot([sa[0], sb[0]], [sa[1], sb[1]], color="k", lw=0.6, ls="--", zorder=2)
        poly = np.array([a, b, b - big * n2, a - big * n2])
        ax.fill(poly[:, 0], poly[:, 1], color="0.85", hatch="//", ec="0.6", lw=0,
                zorder=0)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)


def _limits(ax, scenario, plan, frame, pad: float = 0.15) -> None:
    pts = [_project(scenario.checkpoints, frame), _project(scenario.base[:3, 3][None], frame)]
    if scenario.target is not None:
        pts.append(_project(scenario.target[None], frame))
    for ob in scenario.obstacles:
        c = _project(ob.centre, frame)
        r = ob.radius + ob.safety
        pts.append(np.array([c - r, c + r]))
    if plan is not None:
        pts.append(_project(plan.points.reshape(-1, 3), frame))
    for pl in scenario.planes:
        pts.append(_project(pl.point[None], frame))
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0) - pad, allp.max(axis=0) + pad
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])


def _pose_indices(plan, n_poses: int) -> np.ndarray:
    """Samples nearest the checkpoint passages plus evenly spaced ones."""
    idx = [int(np.argmin(np.abs(plan.t - c.time))) for c in plan.checkpoints]
    idx += list(np.linspace(0, len(plan.t) - 1, max(n_poses, 2)).round().astype(int))
    return np.unique(idx)


def _draw_robot(ax, points_2d: np.ndarray, color: str, alpha: float, lw: float = 2.0,
                label: str | None = None) -> None:
    ax.plot(points_2d[:, 0], points_2d[:, 1], "-", color=color, lw=lw, alpha=alpha,
            solid_capstyle="round", zorder=4, label=label)
    ax.plot(points_2d[1:-1, 0], points_2d[1:-1, 1], "o", color=color, ms=3, alpha=alpha,
            zorder=4)


def plot_scenario(obj: Any, path: str | Path | None = None, *, n_poses: int = 6,
                  ax: Any = None, title: str | None = None) -> Any:
    """Fig. 1.2-style scene: obstacles, planes, checkpoints, target, robot poses.

    Repulsive obstacles are grey discs with their safety ring dashed, attractive ones green;
    planes are black lines with the blocked side hatched and the safety distance dashed;
    the reference spline is blue (as in Fig. 1.2), the end-effector path of a plan orange;
    stick figures show the robot at the checkpoint passages and at evenly spaced times
    (darker = later), and a red dotted line the line of sight to the target at the end.

    Parameters
    ----------
    obj : Scenario or KinematicPlan
        A scenario (scene only) or a plan (scene, poses and the actual path).
    path : str or Path, optional
        File to save the figure to.
    n_poses : int
        Number of evenly spaced poses drawn besides the checkpoint passages.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (a new figure otherwise).
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    scenario, plan = _split(obj)
    frame = scene_axes(scenario, None if plan is None else plan.plane_normal)
    if ax is None:
        fig, ax = plt.subplots(figsize=(10.5, 5.4))
    else:
        fig = ax.figure
    planes = _draw_scene(ax, scenario, frame)
    if plan is not None:
        idx = _pose_indices(plan, n_poses)
        for j, k in enumerate(idx):
            shade = 0.25 + 0.75 * j / max(len(idx) - 1, 1)
            _draw_robot(ax, _project(plan.points[k], frame), "k", shade,
                        label="robot poses" if j == len(idx) - 1 else None)
        ee = _project(plan.ee, frame)
        ax.plot(ee[:, 0], ee[:, 1], color="tab:orange", lw=1.0, ls="--",
                label="end effector", zorder=5)
        if scenario.target is not None:
            f = _project(scenario.target, frame)
            ax.plot([ee[-1, 0], f[0]], [ee[-1, 1], f[1]], ":", color="tab:red", lw=1.0,
                    label=f"line of sight to {scenario.target_name}")
    _limits(ax, scenario, plan, frame)
    ax.set_aspect("equal")
    _draw_planes(ax, planes)
    ax.set_xlabel(frame[3][0])
    ax.set_ylabel(frame[3][1])
    ax.grid(True, alpha=0.25)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title(title or f"{scenario.name}" + ("" if plan is None else
                                                f" ({plan.method}, {plan.robot.name})"))
    return _finish(fig, path)


def plot_joints(plan: Any, path: str | Path | None = None) -> Any:
    """Joint angles and velocities against time, with the limits.

    Parameters
    ----------
    plan : KinematicPlan
    path : str or Path, optional
        File to save the figure to.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    sc = plan.scenario
    fig, (ax_q, ax_v) = plt.subplots(2, 1, figsize=(8.5, 6.5), sharex=True)
    n = plan.q.shape[1]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i in range(n):
        col = colors[i % len(colors)]
        ax_q.plot(plan.t, np.degrees(plan.q[:, i]), color=col, lw=1.2, label=f"q{i + 1}")
        ax_v.plot(plan.t, np.degrees(plan.qd[:, i]), color=col, lw=1.0, label=f"qd{i + 1}")
    for lim in np.unique(np.concatenate([sc.q_min, sc.q_max])):
        ax_q.axhline(np.degrees(lim), color="k", lw=0.8, ls="--")
    for lim in np.unique(sc.qd_max):
        ax_v.axhline(np.degrees(lim), color="k", lw=0.8, ls="--")
        ax_v.axhline(-np.degrees(lim), color="k", lw=0.8, ls="--")
    for c in plan.checkpoints:
        for ax in (ax_q, ax_v):
            ax.axvline(c.reference_time, color="0.8", lw=0.7, zorder=0)
        ax_q.annotate(c.name, (c.reference_time, 1.0), xycoords=("data", "axes fraction"),
                      xytext=(2, -10), textcoords="offset points", fontsize=8, color="0.4")
    ax_q.set_ylabel("joint angle [deg]")
    ax_v.set_ylabel("joint velocity [deg/s]")
    ax_v.set_xlabel("time [s]")
    for ax in (ax_q, ax_v):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=min(n, 6), loc="lower left")
    ax_q.set_title(f"{sc.name}: joint trajectories (limits dashed)")
    return _finish(fig, path)


def plot_errors(plan: Any, path: str | Path | None = None) -> Any:
    """Tracking error and clearances against time.

    Parameters
    ----------
    plan : KinematicPlan
    path : str or Path, optional
        File to save the figure to.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    fig, (ax_e, ax_c) = plt.subplots(2, 1, figsize=(8.5, 6.0), sharex=True)
    ax_e.plot(plan.t, 1e3 * plan.tracking_error, color="tab:blue", lw=1.2)
    ax_e.set_ylabel("tracking error [mm]")
    ax_e.set_title(f"max {1e3 * plan.tracking_max:.2f} mm, RMS {1e3 * plan.tracking_rms:.2f} mm")
    for name, arr in plan.clearance.items():
        ax_c.plot(plan.t, 1e3 * arr, lw=1.1, label=name)
    ax_c.axhline(0.0, color="k", lw=1.0)
    ax_c.axhline(1e3 * plan.gains.activation_margin, color="k", lw=0.7, ls="--",
                 label="activation margin")
    ax_c.set_ylabel("clearance beyond safety [mm]")
    ax_c.set_xlabel("time [s]")
    finite = [a[np.isfinite(a)] for a in plan.clearance.values()]
    top = max([float(np.max(f)) for f in finite if f.size] + [0.1])
    ax_c.set_ylim(-10.0, min(1e3 * top, 600.0))
    for c in plan.checkpoints:
        for ax in (ax_e, ax_c):
            ax.axvline(c.reference_time, color="0.8", lw=0.7, zorder=0)
    for ax in (ax_e, ax_c):
        ax.grid(True, alpha=0.3)
    ax_c.legend(fontsize=7, ncol=3)
    return _finish(fig, path)


def plot_frames(plan: Any, path: str | Path | None = None, *, n_frames: int = 6,
                times: Any = None) -> Any:
    """A strip of animation frames: the scene and the robot at successive times.

    Parameters
    ----------
    plan : KinematicPlan
    path : str or Path, optional
        File to save the figure to.
    n_frames : int
        Number of panels (evenly spaced over the plan) when ``times`` is not given.
    times : array_like, optional
        Times of the panels, s.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    sc = plan.scenario
    frame = scene_axes(sc, plan.plane_normal)
    if times is None:
        times = np.linspace(0.0, plan.t[-1], max(int(n_frames), 1))
    times = np.atleast_1d(np.asarray(times, dtype=float))
    probe = plt.figure()
    _limits(probe.gca(), sc, plan, frame, pad=0.05)
    (x0, x1), (y0, y1) = probe.gca().get_xlim(), probe.gca().get_ylim()
    plt.close(probe)
    width = 2.8
    height = width * (y1 - y0) / (x1 - x0) + 0.45
    fig, axes = plt.subplots(1, len(times), figsize=(width * len(times), height),
                             squeeze=False)
    ee = _project(plan.ee, frame)
    for ax, tk in zip(axes[0], times, strict=True):
        k = int(np.argmin(np.abs(plan.t - tk)))
        planes = _draw_scene(ax, sc, frame, labels=False)
        ax.plot(ee[: k + 1, 0], ee[: k + 1, 1], color="tab:orange", lw=1.0)
        _draw_robot(ax, _project(plan.points[k], frame), "k", 1.0, lw=1.6)
        _limits(ax, sc, plan, frame, pad=0.05)
        ax.set_aspect("equal")
        _draw_planes(ax, planes)
        ax.set_title(f"t = {plan.t[k]:.1f} s", fontsize=9)
        ax.tick_params(labelsize=7)
        ax.set_xticks([])
        ax.set_yticks([])
    return _finish(fig, path)
