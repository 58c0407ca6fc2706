"""Figures of the coupled closed loop: a whole-arm design against the per-joint design it
started from, and one design's verification -- per design model (poses x cable damping)
the least damping ratio and the stable band of the common inner-gain scale, with the
acceptance lines."""

from __future__ import annotations

import numpy as np

from .save import save_figure

__all__ = ["plot_arm_design", "plot_coupled_verification"]


def plot_arm_design(result, path=None):
    """Two panels for an :class:`~cdhr_design.validation.arm.ArmDesignResult`: least
    damping [-] and stable inner-gain scales [-] per model, arm design and per-joint
    start; returns the Figure and saves it to ``path`` if given."""
    import matplotlib.pyplot as plt

    k = np.arange(1, len(result.labels) + 1)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 5.6), sharex=True)
    ax1.plot(k, result.coupled_per_joint.damping, "s", color="#b22222", ms=4,
             label="per-joint design (chapter 3)")
    ax1.plot(k, result.coupled.damping, "o", color="#2f7d2f", ms=4, label="arm design")
    ax1.axhline(result.damping_required, color="k", lw=0.8, ls="--",
                label=f"required {result.damping_required:g}")
    ax1.axhline(0.0, color="#888", lw=0.6)
    ax1.set_yscale("symlog", linthresh=1e-2)
    ax1.set_ylabel("least damping ratio [-]")
    ax1.legend(fontsize=8, loc="upper left")
    ax1.grid(True, alpha=0.3)
    for margin, color, label in ((result.margin_per_joint, "#b22222", "per-joint"),
                                 (result.margin, "#2f7d2f", "arm design")):
        lo = np.where(np.isfinite(margin.lower), margin.lower, np.nan)
        hi = np.where(np.isfinite(margin.upper), margin.upper, np.nan)
        ax2.vlines(k + (0.15 if color == "#2f7d2f" else -0.15), lo, hi, color=color, lw=3,
                   label=f"{label}: stable scales")
    ax2.axhline(1.0, color="k", lw=0.8, label="as designed")
    ax2.axhline(result.scale_required, color="k", lw=0.8, ls="--",
                label=f"required up to {result.scale_required:g}")
    ax2.set_yscale("log")
    ax2.set_ylabel("inner-gain scale [-]")
    n_pose = len(result.poses)
    for j in range(1, len(result.labels) // max(n_pose, 1)):
        for ax in (ax1, ax2):
            ax.axvline(j * n_pose + 0.5, color="#555", lw=0.8)
    lo, hi = result.damping_range
    taus = (lo,) if lo == hi else (lo, hi)
    ax2.set_xlabel(f"design model: poses 1-{n_pose} at tau_d = "
                   f"{', then '.join(f'{t:g}' for t in taus)} s")
    ax2.legend(fontsize=8, loc="lower right", ncol=2)
    ax2.grid(True, which="both", alpha=0.3)
    fig.suptitle(f"{result.design.robot.name}: coupled closed loop, "
                 f"{'PASSED' if result.passed else 'not met'}", fontsize=10)
    fig.tight_layout()
    if path is not None:                       # save_figure creates the folder
        save_figure(fig, path, dpi=110)
        plt.close(fig)
    return fig


def plot_coupled_verification(verification, path=None, *, title: str = ""):
    """Two panels for a :class:`~cdhr_design.validation.arm.CoupledVerification`: least
    damping ratio [-] per model with the acceptance line, and (when computed) the stable
    band of the common inner-gain scale [-]; returns the Figure and saves it to ``path``
    if given."""
    import matplotlib.pyplot as plt

    k = np.arange(1, len(verification.labels) + 1)
    margin = verification.margin
    fig, axes = plt.subplots(2 if margin is not None else 1, 1, sharex=True, squeeze=False,
                             figsize=(8, 5.2 if margin is not None else 3.0))
    ax1 = axes[0, 0]
    ax1.plot(k, verification.damping, "o", color="#2f7d2f", ms=4, label="least damping")
    ax1.axhline(verification.damping_required, color="k", lw=0.8, ls="--",
                label=f"required {verification.damping_required:g}")
    ax1.axhline(0.0, color="#888", lw=0.6)
    ax1.set_yscale("symlog", linthresh=1e-2)
    ax1.set_ylabel("least damping ratio [-]")
    ax1.legend(fontsize=8, loc="upper left")
    ax1.grid(True, alpha=0.3)
    if margin is not None:
        ax2 = axes[1, 0]
        lo = np.where(np.isfinite(margin.lower), margin.lower, np.nan)
        hi = np.where(np.isfinite(margin.upper), margin.upper, np.nan)
        ax2.vlines(k, lo, hi, color="#2f7d2f", lw=3, label="stable scales")
        ax2.axhline(1.0, color="k", lw=0.8, label="as designed")
        ax2.axhline(verification.scale_required, color="k", lw=0.8, ls="--",
                    label=f"required up to {verification.scale_required:g}")
        ax2.set_yscale("log")
        ax2.set_ylabel("inner-gain scale [-]")
        ax2.legend(fontsize=8, loc="lower right", ncol=3)
        ax2.grid(True, which="both", alpha=0.3)
    axes[-1, 0].set_xlabel("model")
    verdict = "PASSED" if verification.passed else "not met"
    fig.suptitle(title or f"coupled closed loop: {verdict}", fontsize=10)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=110)
        plt.close(fig)
    return fig
