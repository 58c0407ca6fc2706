"""Figures of the optimal-control plans: Fig. 1.3 (rigid vs elastic-aware plan), an OCP
plan's voltages and predicted deviation, a closed-loop replay's deviation."""

from __future__ import annotations

import numpy as np

from .save import save_figure


def _plane_axes(points: np.ndarray) -> tuple[int, int]:
    """The two world axes along which the points spread most (the plane of motion)."""
    spread = np.ptp(points.reshape(-1, 3), axis=0)
    a, b = np.argsort(spread)[::-1][:2]
    return (int(min(a, b)), int(max(a, b)))


def plot_elasticity_comparison(result, *, snapshots: int = 4, path=None, title=None):
    """Fig. 1.3: the desired configuration of the robot (black) and the configuration it
    reaches when the rigid-model plan (red) and the elastic-aware plan (blue) run open
    loop on the elastic model, at a few instants, with the end-effector paths; below, the
    end-effector deviation [mm] against time [s].

    Parameters
    ----------
    result : ElasticityComparison
    snapshots : int
        Number of instants at which the configurations are drawn (evenly spaced).
    path : str or Path, optional
        File to save the figure to (PNG, SVG, PDF).
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    from ..models.robots import chain_of
    from ..trajectory.geometry import frame_origins

    ref = result.reference
    chain = chain_of(ref.robot)
    base = np.asarray(ref.base, float)

    def points(q):
        return frame_origins(chain, q, base)

    runs = (("rigid-model plan", result.rigid, "tab:red"),
            ("elastic-aware plan (OCP)", result.elastic, "tab:blue"))
    t = result.rigid.t
    picks = np.linspace(0, len(t) - 1, snapshots).round().astype(int)
    q_des, _, _ = ref.joints_at(t[picks])
    all_pts = np.array([points(q) for q in q_des])
    ia, ib = _plane_axes(np.vstack([all_pts.reshape(-1, 3), result.rigid.ee_ref]))
    names = "xyz"
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 9), height_ratios=(2.2, 1))
    for ob in ref.obstacles:
        c = np.asarray(ob.centre, float)
        kind = getattr(ob, "kind", "repulsive")
        ax.add_patch(plt.Circle((c[ia], c[ib]), ob.radius, fc="0.85" if kind == "repulsive"
                                else "none", ec="0.5", lw=0.8))
    for pl in ref.planes:
        p0, nrm = np.asarray(pl.point, float), np.asarray(pl.normal, float)
        d = np.array([-nrm[ib], nrm[ia]])
        span = np.array([-10.0, 10.0])
        ax.plot(p0[ia] + span * d[0], p0[ib] + span * d[1], color="0.4", lw=1.0)
    ax.plot(result.rigid.ee_ref[:, ia], result.rigid.ee_ref[:, ib], "k--", lw=1.0,
            label="end-effector reference")
    for j, k in enumerate(picks):
        pts = all_pts[j]
        ax.plot(pts[:, ia], pts[:, ib], "-o", color="k", ms=3, lw=1.6,
                label="desired configuration" if j == 0 else None)
        for label, run, colour in runs:
            pr = points(run.q[k])
            ax.plot(pr[:, ia], pr[:, ib], "-o", color=colour, ms=2.5, lw=1.0, alpha=0.8,
                    label=f"{label}, executed" if j == 0 else None)
    for label, run, colour in runs:
        ax.plot(run.ee[:, ia], run.ee[:, ib], color=colour, lw=0.8, alpha=0.6)
        ax2.plot(run.t, 1e3 * run.deviation, color=colour,
                 label=f"{label}: RMS {1e3 * run.rms_deviation:.3g} mm, at target "
                       f"{1e3 * run.target_deviation:.3g} mm")
    lo = np.min(np.vstack([all_pts.reshape(-1, 3), result.rigid.ee]), axis=0)
    hi = np.max(np.vstack([all_pts.reshape(-1, 3), result.rigid.ee]), axis=0)
    pad = 0.1 * max(hi[ia] - lo[ia], hi[ib] - lo[ib])
    ax.set_xlim(lo[ia] - pad, hi[ia] + pad)
    ax.set_ylim(lo[ib] - pad, hi[ib] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel(f"{names[ia]} [m]")
    ax.set_ylabel(f"{names[ib]} [m]")
    ax.legend(fontsize=7, loc="best")
    ax.grid(True, alpha=0.3)
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("end-effector deviation [mm]")
    ax2.set_yscale("log")
    ax2.grid(True, alpha=0.3, which="both")
    ax2.legend(fontsize=7, loc="best")
    fig.suptitle(title or f"{ref.name}: plans executed open loop on the elastic robot "
                 f"(factor {result.factor_path:.3g} along the path, "
                 f"{result.factor_target:.3g} at the target)", fontsize=9)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=130)
    return fig


def plot_ocp_result(result, *, path=None, title=None):
    """An optimal plan: the voltages [V] against time [s] (as held between the grid
    points) and the predicted end-effector deviation [mm].

    Parameters
    ----------
    result : OcpResult
    path : str or Path, optional
        File to save the figure to.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    where = "post" if result.hold == "zero" else None
    for i, name in enumerate(result.input_names):
        if where:
            ax.step(result.t, result.u[:, i], where=where, lw=1.0, label=name)
        else:
            ax.plot(result.t, result.u[:, i], lw=1.0, label=name)
    ax.set_ylabel("voltage [V]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best", ncol=2)
    ax2.plot(result.t, 1e3 * result.deviation, color="tab:blue",
             label=f"predicted: RMS {1e3 * result.rms_deviation:.3g} mm")
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("end-effector deviation [mm]")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=7, loc="best")
    fig.suptitle(title or f"optimal plan: {result.method}", fontsize=9)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=130)
    return fig


def plot_closed_loop(replay, *, path=None, title=None):
    """A plan followed by the cascade: the end-effector deviation [mm] against time [s].

    Parameters
    ----------
    replay : ClosedLoopReplay
    path : str or Path, optional
        File to save the figure to.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(replay.t, 1e3 * replay.deviation, color="tab:blue",
            label=f"RMS {1e3 * replay.rms_deviation:.3g} mm along the path, "
                  f"{1e3 * replay.target_deviation:.3g} mm at the target")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("end-effector deviation [mm]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    fig.suptitle(title or f"closed loop: {replay.source}", fontsize=9)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=130)
    return fig
