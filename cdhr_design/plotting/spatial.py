"""Figures of the spatial-robot analysis (:mod:`cdhr_design.analysis.spatial`): the
joint tracking errors of the cascade runs, the gravity torque of each joint against its
own angle with the best one-joint fit, and what a fixed pulley leaves."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .save import save_figure

__all__ = ["plot_bushing_feedforward", "plot_gravity_dependence", "plot_pulley_residual",
           "plot_spatial_runs"]


def _finish(fig, path):
    import matplotlib.pyplot as plt

    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        save_figure(fig, path, dpi=110)
        plt.close(fig)
    return fig


def _error_panel(ax, rep, title: str) -> None:
    """q_ref - q [mrad] of every joint of a validator report against time [s]."""
    if rep.t.size:
        for k, nm in enumerate(rep.joint_names):
            ax.plot(rep.t, 1e3 * (rep.q_ref[:, k] - rep.q[:, k]), lw=0.8, label=nm)
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("time [s]")
    ax.grid(True, alpha=0.3)


def plot_spatial_runs(study, path=None):
    """Joint position error [mrad] of every joint, one panel per cascade run of a
    :class:`~cdhr_design.analysis.spatial.SpatialStudy`; returns the Figure."""
    import matplotlib.pyplot as plt

    runs = study.runs
    fig, axes = plt.subplots(1, len(runs), figsize=(5 * len(runs), 3.6), squeeze=False,
                             sharey=True)
    for ax, r in zip(axes[0], runs, strict=True):
        _error_panel(ax, r.report, f"{r.label}: {'PASSED' if r.report.passed else 'FAILED'}")
    axes[0, 0].set_ylabel("e_q = q_ref - q [mrad]")
    axes[0, 0].legend(fontsize=7)
    return _finish(fig, path)


def plot_bushing_feedforward(study, path=None):
    """Joint position error [mrad] per joint on the plant without sliding friction, and
    with it without and with the eq. (5.13) feed-forward, one panel per run
    (:class:`~cdhr_design.analysis.spatial_feedforward.BushingFeedforwardStudy`); returns
    the Figure."""
    import matplotlib.pyplot as plt

    runs = (study.frictionless, study.without, study.with_ff)
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.6), sharey=True)
    for ax, r in zip(axes, runs, strict=True):
        _error_panel(ax, r.report, f"{r.label}: RMS {1e3 * r.tracking_rms_all:.3g} mrad")
    axes[0].set_ylabel("e_q = q_ref - q [mrad]")
    axes[0].legend(fontsize=7)
    return _finish(fig, path)


def plot_gravity_dependence(dep, path=None):
    """tau_g,i against q_i over the sampled configurations with the one-joint fit, one
    panel per joint (:class:`~cdhr_design.analysis.spatial_gravity.GravityDependence`);
    returns the Figure."""
    import matplotlib.pyplot as plt

    n = dep.n
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.2), squeeze=False)
    for i, ax in enumerate(axes[0]):
        qi = dep.q[:, i]
        ax.plot(np.degrees(qi), dep.tau[:, i], ".", ms=2, alpha=0.4, label="samples")
        th = np.linspace(dep.q_min[i], dep.q_max[i], 200)
        ax.plot(np.degrees(th), dep.fit(i, th), "k-", lw=1.2, label="best f(q_i)")
        ax.set_title(f"J{i + 1}: own share {100 * dep.own_share[i]:.0f} %", fontsize=9)
        ax.set_xlabel(f"q{i + 1} [deg]")
        ax.grid(True, alpha=0.3)
    axes[0, 0].set_ylabel("gravity torque [N m]")
    axes[0, 0].legend(fontsize=7)
    return _finish(fig, path)


def plot_pulley_residual(comp, path=None):
    """Gravity torque and the pulley pair's torque against q_J, and the residual the
    motor carries (:class:`~cdhr_design.analysis.spatial_gravity.PulleyCompensation`);
    returns the Figure."""
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.4))
    deg = np.degrees(comp.q)
    a.plot(deg, comp.tau, ".", ms=2, alpha=0.4, label="g_J over the samples")
    a.plot(np.degrees(comp.theta), comp.net, "k-", lw=1.2, label="pulley pair")
    a.set_ylabel("torque [N m]")
    a.set_title(f"J{comp.joint}: gravity and pulley torque", fontsize=9)
    b.plot(deg, comp.residual, ".", ms=2, alpha=0.4)
    b.set_ylabel("g_J - pulley [N m]")
    b.set_title(f"residual: RMS {comp.rms:.3g} N m, max {comp.max:.3g} N m", fontsize=9)
    for ax in (a, b):
        ax.set_xlabel(f"q{comp.joint} [deg]")
        ax.grid(True, alpha=0.3)
    a.legend(fontsize=7)
    return _finish(fig, path)
