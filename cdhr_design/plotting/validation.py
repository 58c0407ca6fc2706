"""Figures of a validation run (cf. Fig. 3.11): joint tracking, force tracking and the
actuator effort per joint, with the trajectory phases shaded."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .save import save_figure

_PHASE_COLOURS = {"acceleration": "#f3d9d9", "constant velocity": "#d9e8f3", "rest": "#e3f3d9"}


def _shade(ax, t, phases):
    for name, colour in _PHASE_COLOURS.items():
        m = phases.get(name)
        if m is None or not m.any():
            continue
        edges = np.flatnonzero(np.diff(np.r_[0, m.astype(int), 0]))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            ax.axvspan(t[a], t[min(b, len(t) - 1)], color=colour, lw=0, zorder=0)


def plot_validation(report, path=None):
    """Position error, force error and current per joint; returns the Figure (and saves
    it to ``path`` if given)."""
    import matplotlib.pyplot as plt

    n = len(report.joint_names)
    if report.t.size == 0:                       # diverged run: nothing to draw but why
        fig, ax = plt.subplots(figsize=(8, 2))
        ax.axis("off")
        ax.text(0.01, 0.5, "FAILED: " + "; ".join(report.notes)[:300], fontsize=8,
                wrap=True, va="center")
        if path is not None:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            save_figure(fig, path, dpi=110)
            plt.close(fig)
        return fig
    fig, axes = plt.subplots(3, n, figsize=(5 * n, 8), sharex=True, squeeze=False)
    t = report.t
    for i, nm in enumerate(report.joint_names):
        ax = axes[0, i]
        _shade(ax, t, report.phases)
        ax.plot(t, 1e3 * (report.q_ref[:, i] - report.q[:, i]), lw=0.8)
        ax.set_ylabel("e_q [mrad]")
        ax.set_title(f"{nm}: position error")
        ax = axes[1, i]
        _shade(ax, t, report.phases)
        ax.plot(t, report.dF_ref[:, i] - report.dF[:, i], lw=0.8)
        ax.set_ylabel("e_dF [N]")
        ax.set_title(f"{nm}: force error (reference - cable)")
        ax = axes[2, i]
        _shade(ax, t, report.phases)
        ax.plot(t, report.current[:, i], lw=0.8)
        ax.set_ylabel("current [A]")
        ax.set_xlabel("time [s]")
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
    fig.suptitle(("PASSED" if report.passed else "FAILED: " + ", ".join(
        m.name for m in report.failing))[:160], fontsize=9)
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        save_figure(fig, path, dpi=110)
        plt.close(fig)
    return fig
