"""Figures of the linearised models: the range of inner-gain scales stable at each pose of
a path against the synthesised gains (scale 1), the closed loop's eigenvalues at one
pose, and the damping of the cable-link modes under each cable damping model."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .save import save_figure

__all__ = ["plot_cable_mode_damping", "plot_gain_margin", "plot_modes"]


def plot_gain_margin(margin, path=None, *, title: str = ""):
    """The stable band (lower to upper scale) per pose of a
    :class:`~cdhr_design.validation.stability.GainMargin`, the design (scale 1) as a line,
    against the poses' times [s] when it has them (else their index); returns the Figure
    and saves it to ``path`` if given."""
    import matplotlib.pyplot as plt

    k = len(margin.poses)
    x = np.asarray(margin.times, float) if margin.times is not None else np.arange(1, k + 1)
    lo = np.where(np.isfinite(margin.lower), margin.lower, np.nan)
    hi = np.where(np.isfinite(margin.upper), margin.upper, np.nan)
    fig, ax = plt.subplots(figsize=(8, 3.2))
    ax.fill_between(x, np.maximum(lo, 1e-3), hi, color="#cfe8cf", step=None,
                    label="stable inner-gain scales")
    ax.plot(x, hi, "o-", color="#2f7d2f", ms=3, lw=1)
    ax.axhline(1.0, color="#b22222", lw=1.2, label="as synthesised (scale 1)")
    ax.set_yscale("log")
    ax.set_ylim(max(1e-2, 0.5 * np.nanmin(np.maximum(lo, 1e-2))),
                2 * max(1.0, np.nanmax(hi)))
    ax.set_xlabel("time along the path [s]" if margin.times is not None else "pose")
    ax.set_ylabel("inner-gain scale [-]")
    ax.set_title(title or ("stable as designed" if margin.stable_as_designed
                           else "unstable as designed"), fontsize=9)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        save_figure(fig, path, dpi=110)
        plt.close(fig)
    return fig


def plot_modes(modes, path=None, *, title: str = ""):
    """The eigenvalues of a :class:`~cdhr_design.validation.stability.ClosedLoopModes`
    (the period map at one pose) in the z-plane [-] with the unit circle, the least
    stable modes labelled by frequency [Hz] and damping [-]; returns the Figure and saves
    it to ``path`` if given."""
    import matplotlib.pyplot as plt

    lam = np.asarray(modes.eigenvalues)
    fig, ax = plt.subplots(figsize=(5.2, 5.2))
    phi = np.linspace(0.0, 2 * np.pi, 361)
    ax.plot(np.cos(phi), np.sin(phi), color="#888", lw=0.8, label="unit circle")
    outside = np.abs(lam) > 1.0
    ax.plot(lam[~outside].real, lam[~outside].imag, "x", color="#2f7d2f", ms=5,
            label="inside")
    if outside.any():
        ax.plot(lam[outside].real, lam[outside].imag, "x", color="#b22222", ms=7,
                label="outside (growing)")
    for m in modes.modes:
        s = (m.growth_rate + 2j * np.pi * m.frequency_hz) * modes.sample_time
        z = np.exp(s)
        ax.annotate(f"{m.frequency_hz:.3g} Hz, {m.damping:+.3f}", (z.real, z.imag),
                    fontsize=7, xytext=(4, 4), textcoords="offset points")
    ax.set_aspect("equal")
    ax.set_xlabel("Re lambda [-]")
    ax.set_ylabel("Im lambda [-]")
    ax.set_title(title or (f"spectral radius {modes.spectral_radius:.6f}: "
                           f"{'stable' if modes.stable else 'UNSTABLE'}"), fontsize=9)
    ax.legend(fontsize=8, loc="lower left")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=110)
        plt.close(fig)
    return fig


def plot_cable_mode_damping(table, path=None, *, title: str = ""):
    """Damping ratio [-] against frequency [Hz] of the cable-link modes of a
    :class:`~cdhr_design.validation.damping.CableModeDamping`, one series per damping
    model (log axes); returns the Figure and saves it to ``path`` if given."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for m in table.models:
        if len(m.frequencies_hz):
            ax.plot(m.frequencies_hz, np.maximum(m.damping, 1e-9), "o-", ms=4, lw=0.8,
                    label=f"{m.model} (tau_d {m.tau_d:.3g} s)")
    if not table.models:
        ax.text(0.5, 0.5, table.note[:120], ha="center", va="center", fontsize=8,
                transform=ax.transAxes, wrap=True)
    else:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.legend(fontsize=7)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("damping ratio [-]")
    ax.set_title(title or f"{table.robot}: cable-link modes", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=110)
        plt.close(fig)
    return fig
