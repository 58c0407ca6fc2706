"""Figures of the gear-joint bench (Figs. 5.7, 5.8) and of the sliding-cable friction
feed-forward: they draw what :class:`~cdhr_design.analysis.gear_joint.BenchComparison` and
:class:`~cdhr_design.analysis.gear_joint_feedforward.FeedforwardComparison` carry and
compute nothing of the model."""

from __future__ import annotations

import numpy as np

from .save import save_figure

__all__ = ["plot_bench", "plot_bench_fit", "plot_feedforward"]


def _step(n: int, decimate: int | None) -> int:
    return max(1, int(decimate) if decimate else n // 3000)


def _finish(plt, fig, path):
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=110)
        plt.close(fig)
    return fig


def plot_bench(result, path=None, *, decimate: int | None = None):
    """Fig. 5.8: (a, b) the two cable tensions [N], simulation with its 95 % band against
    the log, (c) joint velocity [rad/s] and (d) angle [rad], simulated against the log
    (velocity: the logged angle differentiated, as the text does).

    Parameters
    ----------
    result : BenchComparison
    path : file to save to (the figure is then closed)
    decimate : plot every n-th sample (default: about 3000 points)

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    k = slice(None, None, _step(result.t.size, decimate))
    t = result.t[k]
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for c in (0, 1):
        a = ax[0, c]
        a.plot(t, result.F_log[k, c], lw=0.5, color="0.6", label="log (simulated bench)")
        f, h = result.F_sim[k, c], result.F_half[k, c]
        a.plot(t, f, lw=1.0, color="C0", label="identified model")
        a.fill_between(t, f - h, f + h, color="C0", alpha=0.3, label="95 % band")
        for te in result.events_log:
            a.axvline(te, color="k", lw=0.4, ls=":")
        a.set_ylabel(f"tension cable {c + 1} [N]")
        a.set_title(f"({'ab'[c]}) cable {c + 1}: force RMS error "
                    f"{result.rms_error[c]:.2g} N", fontsize=9)
        a.legend(fontsize=7)
    ax[1, 0].plot(t, result.qd_log[k], lw=0.8, color="0.5", label="log (d/dt of the angle)")
    ax[1, 0].plot(t, result.qd_sim[k], lw=0.8, color="C1", ls="--", label="simulation")
    ax[1, 0].set_ylabel("joint velocity [rad/s]")
    ax[1, 0].set_title("(c) joint velocity", fontsize=9)
    ax[1, 1].plot(t, result.q_log[k], lw=0.8, color="0.5", label="log")
    ax[1, 1].plot(t, result.q_sim[k], lw=0.8, color="C1", ls="--", label="simulation")
    ax[1, 1].set_ylabel("joint angle [rad]")
    ax[1, 1].set_title("(d) joint angle", fontsize=9)
    for a in ax[1]:
        a.set_xlabel("time [s]")
        a.legend(fontsize=7)
    for a in ax.ravel():
        a.grid(True, alpha=0.3)
    return _finish(plt, fig, path)


def plot_bench_fit(result, path=None):
    """Fig. 5.7: the filtered, mean-removed tension of each cable against the joint angle
    with the eq. (5.13) fit and its 95 % band, per sliding direction (the identification's
    data, ``result.pipeline.bushing``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    data = result.pipeline.bushing.data
    fig, ax = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for c in (0, 1):
        d = data[f"cable{c + 1}"]
        for direction, color in ((1, "C0"), (-1, "C3")):
            m = d["direction"] == direction
            order = np.argsort(d["q"][m])
            q = d["q"][m][order]
            ax[c].plot(q, d["force"][m][order], ".", ms=2, color=color, alpha=0.4,
                       label=f"log, v_s {'>' if direction > 0 else '<'} 0")
            ax[c].plot(q, d["fitted"][m][order], color=color, lw=1.0,
                       label="eq. (5.13) fit")
            lo, hi = d["band"][0][m][order], d["band"][1][m][order]
            ax[c].fill_between(q, lo, hi, color=color, alpha=0.3)
        ax[c].set_xlabel("joint angle [rad]")
        ax[c].set_title(f"cable {c + 1}", fontsize=9)
        ax[c].grid(True, alpha=0.3)
        ax[c].legend(fontsize=7)
    ax[0].set_ylabel("tension minus mean [N]")
    return _finish(plt, fig, path)


def plot_feedforward(result, path=None, *, decimate: int | None = None):
    """The cascade on the bench with and without the eq. (5.13) feed-forward: the joint
    force error [N], the tracking error [mrad] and the feed-forward force [N] over time.

    Parameters
    ----------
    result : FeedforwardComparison
    path : file to save to (the figure is then closed)
    decimate : plot every n-th sample (default: about 3000 points)

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    k = slice(None, None, _step(result.without.t.size or result.with_ff.t.size, decimate))
    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for run, color, label in ((result.without, "C3", "without 5.13 feed-forward"),
                              (result.with_ff, "C0", "with 5.13 feed-forward")):
        if not run.t.size:
            continue
        m = run.metrics()
        ax[0].plot(run.t[k], run.e_joint[k], lw=0.7, color=color,
                   label=f"{label} (RMS {m['e_joint_rms']:.3g} N)")
        ax[1].plot(run.t[k], 1e3 * run.e_q[k], lw=0.7, color=color,
                   label=f"{label} (RMS {1e3 * m['e_q_rms']:.3g} mrad)")
        if run.feedforward:
            ax[2].plot(run.t[k], run.dF_ff[k], lw=0.8, color=color, label="dF_ff (reference)")
            ax[2].plot(run.t[k], run.Fa[k, 0] - run.Fa[k, 1], lw=0.8, color="k", ls="--",
                       label="F_a1 - F_a2 (plant)")
    ax[0].set_ylabel("joint force error e_J [N]")
    ax[1].set_ylabel("tracking error q_d - q [mrad]")
    ax[2].set_ylabel("sliding-cable force [N]")
    ax[2].set_xlabel("time [s]")
    ax[0].set_title(f"bench cascade, {result.law!r} reading of eq. (5.13): e_J RMS ratio "
                    f"{result.ratio:.3g}", fontsize=9)
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    return _finish(plt, fig, path)
