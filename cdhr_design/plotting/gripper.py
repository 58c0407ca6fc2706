"""The grasp-during-a-move figure (:class:`~cdhr_design.analysis.grasp.GraspRun`):
chamber pressure, jaw travel, contact force against its static value, joint angles."""

from __future__ import annotations

from pathlib import Path

from .save import save_figure

__all__ = ["plot_grasp"]


def plot_grasp(run, path: str | Path | None = None, *, title: str | None = None):
    """Four stacked axes against time [s]: pressure [MPa], jaw position [mm], contact
    force [N] (with the static balance and the valve/move instants) and the joint angles
    relative to the start [mrad]; returns the Figure, saved to ``path`` if given."""
    import matplotlib.pyplot as plt

    r = run.result
    t = r.t
    q = r.output("chain.q").reshape(len(t), -1)
    fig, axes = plt.subplots(4, 1, sharex=True, figsize=(8, 8.5))
    ax = axes[0]
    ax.plot(t, r.output("gripper.pressure") / 1e6, lw=1.2, label="chamber")
    ax.axhline(run.parameters.supply_pressure / 1e6, color="k", ls=":", lw=0.8,
               label="supply p_s")
    ax.set_ylabel("pressure [MPa]")
    ax.legend(fontsize=7, loc="lower right")
    axes[1].plot(t, r.output("gripper.jaw_position") * 1e3, lw=1.2)
    axes[1].axhline(run.parameters.contact_gap * 1e3, color="k", ls=":", lw=0.8,
                    label="object surface (gap)")
    axes[1].set_ylabel("jaw travel [mm]")
    axes[1].legend(fontsize=7, loc="lower right")
    ax = axes[2]
    ax.plot(t, r.output("gripper.contact_force"), lw=1.2, label="contact (pad spring + "
            "damper)")
    ax.axhline(run.static.force, color="r", ls="--", lw=0.8,
               label=f"static p A - spring = {run.static.force:.1f} N")
    ax.set_ylabel("grasp force [N]")
    ax.legend(fontsize=7, loc="lower right")
    ax = axes[3]
    for j in range(q.shape[1]):
        ax.plot(t, 1e3 * (q[:, j] - q[0, j]), lw=1.0, label=f"q{j + 1}")
    ax.set_ylabel("q - q(0) [mrad]")
    ax.legend(fontsize=7, ncol=min(6, q.shape[1]), loc="upper left")
    ax.set_xlabel("time [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
        a.axvline(run.t_valve, color="g", lw=0.7, alpha=0.7)
        for tm in run.move:
            a.axvline(tm, color="m", lw=0.7, alpha=0.7, ls="-.")
    axes[0].set_title(title or (f"{run.parameters.name} on {run.robot}: valve open at "
                                f"{run.t_valve:g} s (green), motors at {run.voltage:g} V "
                                "between the dash-dot lines"), fontsize=9)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=110)
    return fig

