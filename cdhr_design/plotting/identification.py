"""Figures of identification fits: data, fit, 95 % confidence band, residuals.

The functions draw what a :class:`~cdhr_design.identification.result.FitResult` carries
(its ``data``: measurements, fitted values, model curves and bands computed by the fit);
they compute nothing of the model."""

from __future__ import annotations

import numpy as np

from .save import save_figure

__all__ = ["plot_fit"]


def plot_fit(result, path=None):
    """Draw a FitResult (the layout depends on what was identified, ``result.kind``).

    Parameters
    ----------
    result : FitResult
    path : str or Path, optional
        File to save the figure to (PNG, SVG, PDF); the figure is then closed.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    if result.kind == "harmonic":
        fig = _harmonic(plt, result)
    elif result.kind == "bushing":
        fig = _bushing(plt, result)
    elif result.kind in ("cable_damping", "cable_flory"):
        fig = _loops(plt, result)
    else:
        fig = _cable(plt, result)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=110)
        plt.close(fig)
    return fig


def _harmonic(plt, result):
    d = result.data
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True,
                           gridspec_kw={"height_ratios": [3, 1]})
    curve = d["curve"]
    w, y, half = curve["speed"], curve["torque"], curve["half_width"]
    ax[0].errorbar(d["speed"], 1e3 * d["torque"], yerr=1e3 * d["torque_std"], fmt="o",
                   ms=4, capsize=2, label="plateau mean +- std")
    ax[0].plot(w, 1e3 * y, label="fit c_m w + alpha atan(beta w)")
    ax[0].fill_between(w, 1e3 * (y - half), 1e3 * (y + half), alpha=0.3,
                       label="95 % confidence band")
    ax[0].set_ylabel("motor torque [mN m]")
    ax[0].legend(fontsize=8)
    ax[1].plot(d["speed"], result.residuals, "o", ms=4)
    ax[1].axhline(0, color="k", lw=0.8)
    ax[1].set_ylabel("weighted residual")
    ax[1].set_xlabel("motor speed [rad/s]")
    a, b = result.value("alpha"), result.value("beta")
    ax[0].set_title(f"Harmonic-drive friction (cf. Fig. 5.6): alpha = {1e3 * a:.2f} mN m, "
                    f"beta = {1e3 * b:.2f}e-3 s/rad")
    for x in ax:
        x.grid(True, alpha=0.3)
    return fig


def _bushing(plt, result):
    d = result.data
    fig, ax = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True,
                           gridspec_kw={"height_ratios": [3, 1]})
    for k, cable in enumerate((1, 2)):
        c = d[f"cable{cable}"]
        order = np.argsort(c["q"])
        for sign, colour in ((1, "tab:blue"), (-1, "tab:red")):
            m = c["direction"][order] == sign
            qs = c["q"][order][m]
            ax[0, k].plot(qs, c["force"][order][m], ".", ms=2, color=colour, alpha=0.4,
                          label=f"data, {'v > 0' if sign > 0 else 'v < 0'}")
            ax[0, k].plot(qs, c["fitted"][order][m], "-", color=colour, lw=1.5)
            lo, hi = c["band"]
            ax[0, k].fill_between(qs, lo[order][m], hi[order][m], color=colour, alpha=0.2)
            ax[1, k].plot(qs, (c["force"] - c["fitted"])[order][m], ".", ms=2, color=colour)
        ax[0, k].set_title(f"cable {cable} (cf. Fig. 5.7)")
        ax[0, k].set_ylabel("force - mean [N]")
        ax[1, k].set_ylabel("residual [N]")
        ax[1, k].set_xlabel("joint angle [rad]")
        ax[0, k].legend(fontsize=8)
    for x in ax.ravel():
        x.grid(True, alpha=0.3)
    return fig


def _cable(plt, result):
    d = result.data
    fig, ax = plt.subplots(2, 2, figsize=(11, 6.5), gridspec_kw={"height_ratios": [3, 1]})
    for k, s in enumerate(d["stiffness_runs"]):
        line, = ax[0, 0].plot(s["strain"], s["force"], ".", ms=2, alpha=0.5,
                              label=f"experiment {k + 1}")
        ax[0, 0].plot(s["strain"], s["fitted"], "-", color=line.get_color(), lw=1)
        ax[1, 0].plot(s["strain"], s["force"] - s["fitted"], ".", ms=2,
                      color=line.get_color())
    ax[0, 0].set_ylabel("force [N]")
    ax[0, 0].set_title("step 1: K1 by linear regression on the ramp")
    ax[0, 0].legend(fontsize=7)
    ax[1, 0].set_xlabel("strain [-]")
    ax[1, 0].set_ylabel("residual [N]")
    for s in d["relaxation_runs"]:
        line, = ax[0, 1].plot(s["t"], s["force"], ".", ms=1, alpha=0.4)
        ax[0, 1].plot(s["t"], s["fitted"], "-", color=line.get_color(), lw=1)
        ax[1, 1].plot(s["t"], s["force"] - s["fitted"], ".", ms=1, color=line.get_color())
    ax[0, 1].set_ylabel("force [N]")
    ax[0, 1].set_title("step 2: response of eq. (2.23) fitted (c2, K3, c3)")
    ax[1, 1].set_xlabel("time [s]")
    ax[1, 1].set_ylabel("residual [N]")
    for x in ax.ravel():
        x.grid(True, alpha=0.3)
    lo, hi = result.ci95[0]
    fig.suptitle(f"Cable identification: K1 = {result.values[0]:.4g} N "
                 f"(95 %: {lo:.4g} .. {hi:.4g}) over {len(d['stiffness_runs'])} experiments")
    return fig


def _loops(plt, result):
    """Force against strain of every log with the fit (the hysteresis loops), and the
    residuals over time."""
    runs = result.data["runs"]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    for k, run in enumerate(runs):
        line = ax[0].plot(1e3 * run["strain"], run["force"], lw=0.6, alpha=0.6,
                          label=f"log {k + 1}" if k < 8 else None)[0]
        fitted = run["fitted"]
        ax[0].plot(1e3 * run["strain"], fitted, "--", lw=0.8, color=line.get_color())
        ax[1].plot(run["t"], run["force"] - fitted, lw=0.5, color=line.get_color())
    ax[0].set_xlabel("strain [1e-3]")
    ax[0].set_ylabel("tension [N]")
    ax[0].set_title(result.title, fontsize=9)
    ax[0].legend(fontsize=7)
    ax[1].set_xlabel("time [s]")
    ax[1].set_ylabel("force residual [N]")
    ax[1].set_title("residuals (dashed: fit)", fontsize=9)
    for x in ax:
        x.grid(True, alpha=0.3)
    return fig
