"""Figures of the non-circular pulley designs (Figs. 4.4-4.9). Matplotlib is imported lazily.

The functions draw what the design results carry (profiles, outlines, verified torques,
test functions); they compute nothing of the design."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .save import save_figure

__all__ = ["plot_constraints", "plot_profiles", "plot_radius_comparison", "plot_torque",
           "plot_verification"]

_COLORS = {"analytic": "tab:red", "convex": "tab:blue", "refined": "tab:green"}


def _plt():
    import matplotlib.pyplot as plt

    return plt


def _results(obj) -> list:
    return list(obj.results) if hasattr(obj, "results") else list(obj)


def _finish(fig, path):
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=130)
    return fig


def plot_profiles(report: Any, path: str | Path | None = None, *,
                  shaft_radius: float = 0.004) -> Any:
    """Pulley profiles of each method, one panel per pulley (like Figs. 4.4 and 4.7).

    Solid: designed arc; dashed: the convex closure of feasible designs; crosses: the
    failures found by the geometric check; yellow: the joint shaft.

    Parameters
    ----------
    report : PulleyDesignReport or sequence of MethodResult
    path : str or Path, optional
        File to save the figure to.
    shaft_radius : float
        Radius of the drawn shaft, m.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    results = _results(report)
    n = max(len(r.pulleys) for r in results)
    fig, axes = plt.subplots(1, n, figsize=(5.2 * n, 5.0), squeeze=False)
    for j in range(n):
        ax = axes[0, j]
        box = []
        for res in results:
            if j >= len(res.pulleys):
                continue
            pr = res.pulleys[j]
            col = _COLORS.get(res.method, "k")
            arc = np.where(np.isfinite(pr.arc), pr.arc, np.nan) * 1e3
            ax.plot(arc[:, 0], arc[:, 1], color=col, lw=1.8, label=f"{res.method}")
            if res.feasible:
                out = pr.outline[pr.geometry.arc_stop - 1:] * 1e3
                out = np.vstack([out, pr.outline[:1] * 1e3])
                ax.plot(out[:, 0], out[:, 1], color=col, lw=1.0, ls="--")
                box.append(pr.outline * 1e3)
            for f in res.failures:
                if f.pulley == pr.index:
                    ax.plot(f.x_m * 1e3, f.y_m * 1e3, "x", color=col, ms=9, mew=2)
        ax.add_patch(plt.Circle((0, 0), shaft_radius * 1e3, color="gold", zorder=3))
        if box:
            pts = np.vstack(box)
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            pad = 0.35 * float(np.max(hi - lo))
            ax.set_xlim(lo[0] - pad, hi[0] + pad)
            ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_aspect("equal")
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        ax.set_title(f"pulley {j + 1}")
        ax.legend(fontsize=8, loc="best")
    return _finish(fig, path)


def plot_torque(report: Any, path: str | Path | None = None) -> Any:
    """Desired and verified torque, and the verified error (like Figs. 4.5 and 4.8).

    Parameters
    ----------
    report : PulleyDesignReport or sequence of MethodResult
    path : str or Path, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    results = _results(report)
    fig, (ax_t, ax_e) = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True)
    ver = results[0].verification
    ax_t.plot(ver.theta, ver.desired, "k", lw=2.5, alpha=0.5, label="desired")
    for res in results:
        if not res.feasible:
            continue
        col = _COLORS.get(res.method, None)
        v = res.verification
        ax_t.plot(v.theta, v.net, color=col, lw=1.2, label=res.method)
        ax_e.plot(v.theta, v.error, color=col, lw=1.2,
                  label=f"{res.method} (max {res.max_abs_error:.2f} N m)")
    for a in results[0].spec.tabulated_angles():
        ax_e.axvline(a, color="0.8", lw=0.6, zorder=0)
    ax_t.set_ylabel("torque [N m]")
    ax_e.set_ylabel("error tau_d - tau [N m]")
    ax_e.set_xlabel("joint angle theta [rad]")
    for ax in (ax_t, ax_e):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    return _finish(fig, path)


def plot_verification(verification: Any, path: str | Path | None = None) -> Any:
    """Desired torque, the torque of each pulley and the net torque recomputed from the
    outlines, and the verified error (one verification; cf. Figs. 4.5 and 4.8).

    Parameters
    ----------
    verification : TorqueVerification
    path : str or Path, optional
        File to save the figure to.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    v = verification
    fig, (ax_t, ax_e) = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True)
    ax_t.plot(v.theta, v.desired, "k", lw=2.5, alpha=0.5, label="desired")
    if v.torque.shape[0] > 1:
        for k, tau in enumerate(v.torque):
            ax_t.plot(v.theta, tau, lw=0.8, ls="--", label=f"pulley {k + 1}")
    ax_t.plot(v.theta, v.net, color="tab:blue", lw=1.2, label="verified (net)")
    ax_e.plot(v.theta, v.error, color="tab:blue", lw=1.2)
    for f in v.failures:
        if np.isfinite(f.angle_rad):
            ax_t.axvline(f.angle_rad, color="tab:red", lw=0.8, ls=":")
    ax_t.set_title("verified torque" + (f" (max |error| {v.max_abs_error:.3g} N m)"
                                         if v.feasible else ": infeasible"))
    ax_t.set_ylabel("torque [N m]")
    ax_e.set_ylabel("error tau_d - tau [N m]")
    ax_e.set_xlabel("joint angle theta [rad]")
    for ax in (ax_t, ax_e):
        ax.grid(True, alpha=0.3)
    ax_t.legend(fontsize=8)
    return _finish(fig, path)


def plot_constraints(report: Any, path: str | Path | None = None) -> Any:
    """Test functions of each pulley (like Fig. 4.9): curvature ``1 + phi'`` eq. (4.6) and the
    regularity functions N (eq. (4.30), exact) and ``r'' + r/4`` (eq. (4.35), sufficient).

    Parameters
    ----------
    report : PulleyDesignReport or sequence of MethodResult
    path : str or Path, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    results = _results(report)
    n = max(len(r.pulleys) for r in results)
    fig, axes = plt.subplots(2, n, figsize=(5.2 * n, 6.5), squeeze=False, sharex=True)
    for res in results:
        col = _COLORS.get(res.method, None)
        for j, pr in enumerate(res.pulleys):
            th = pr.theta_design
            axes[0, j].plot(th, pr.curvature, color=col, label=res.method)
            axes[1, j].plot(th, 1e3 * pr.regularity, color=col, label=f"{res.method}: N eq. (4.30)")
            axes[1, j].plot(th, 1e3 * pr.sufficient, color=col, ls=":",
                            label=f"{res.method}: r'' + r/4 eq. (4.35)")
    for j in range(n):
        axes[0, j].set_title(f"pulley {j + 1}: curvature 1 + phi'")
        axes[1, j].set_title(f"pulley {j + 1}: regularity [mm/rad^2]")
        axes[0, j].set_ylim(-1.0, 3.0)
        axes[1, j].set_ylim(-60.0, 120.0)
        axes[1, j].set_xlabel("design-frame angle [rad]")
        for ax in axes[:, j]:
            ax.axhline(0.0, color="k", lw=0.8)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7)
    return _finish(fig, path)


def plot_radius_comparison(designs: Sequence[tuple[str, Any, float]],
                           path: str | Path | None = None, *, pulley: int = 1) -> Any:
    """Outlines designed for different spring stiffnesses with their desired radii
    (like Fig. 4.6).

    Parameters
    ----------
    designs : sequence of (label, MethodResult, desired radius [m])
    path : str or Path, optional
    pulley : int
        Pulley drawn.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 6))
    for (label, res, radius), col in zip(designs, ("tab:blue", "tab:orange", "tab:green"),
                                         strict=False):
        pr = res.pulleys[pulley - 1]
        out = np.vstack([pr.outline, pr.outline[:1]]) * 1e3
        ax.plot(out[:, 0], out[:, 1], color=col, label=label)
        ax.add_patch(plt.Circle((0, 0), radius * 1e3, fill=False, ls="--", color=col))
    ax.add_patch(plt.Circle((0, 0), 4.0, color="gold"))
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.legend(fontsize=8)
    return _finish(fig, path)
