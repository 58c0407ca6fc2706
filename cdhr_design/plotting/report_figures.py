"""Figures of the main report: the open-loop step, the energy audit, the elastic modes.

Each function draws a result (a step run, an
:class:`~cdhr_design.simulation.energy.EnergyAudit`, a
:class:`~cdhr_design.simulation.modes.ModalAnalysis`) and returns the Figure; with
``path`` it is written and closed."""

from __future__ import annotations

import numpy as np

from .save import save_figure

__all__ = ["plot_energy_audit", "plot_modes", "plot_step_response"]


def _plt():
    import matplotlib.pyplot as plt

    return plt


def plot_step_response(step, path=None):
    """Joint angles, cable forces, current and speed of the voltage-step run."""
    plt = _plt()
    r = step.result
    j = step.joint
    fig, ax = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    q = r.outputs["chain.q"]
    q = q - q[0]
    ax[0, 0].plot(r.t, 1e3 * q)
    ax[0, 0].set_ylabel("joint angle - rest [mrad]")
    ax[0, 0].legend([f"J{i + 1}" for i in range(q.shape[1])], fontsize=7, ncol=3)
    df = r.outputs["cables.dF"]
    ax[0, 1].plot(r.t, df)
    ax[0, 1].set_ylabel("cable force difference dF [N]")
    ax[1, 0].plot(r.t, r.outputs["actuator.current"][:, j], label="current [A]")
    ax[1, 0].plot(r.t, r.outputs["actuator.voltage"][:, j] / 10, "--",
                  label="voltage / 10 [V]")
    ax[1, 0].set_ylabel(f"actuator J{j + 1}")
    ax[1, 0].legend(fontsize=8)
    ax[1, 1].plot(r.t, r.outputs["actuator.speed"][:, j])
    ax[1, 1].set_ylabel(f"motor speed J{j + 1} [rad/s]")
    for a in ax[1]:
        a.set_xlabel("time [s]")
    for a in ax.ravel():
        a.grid(True, alpha=0.3)
        a.axvspan(step.t_on, step.t_off, color="0.9", zorder=0)
    fig.suptitle(f"Open-loop response: {step.voltage:g} V on actuator J{j + 1} "
                 f"during [{step.t_on:g}, {step.t_off:g}] s (shaded)")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=110)
        plt.close(fig)
    return fig


def plot_energy_audit(audit, path=None):
    """Stored energy change vs supplied minus dissipated energy along the run [J], and
    the residual [J] (an :class:`~cdhr_design.simulation.energy.EnergyAudit`)."""
    plt = _plt()
    fig, ax = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    ax[0].plot(audit.t, audit.supplied, label="supplied")
    ax[0].plot(audit.t, audit.dissipated, label="dissipated")
    ax[0].plot(audit.t, audit.stored, label="stored H(t) - H(0)")
    ax[0].set_ylabel("energy [J]")
    ax[0].legend(fontsize=8)
    ax[1].plot(audit.t, audit.residual)
    ax[1].set_ylabel("residual [J]")
    ax[1].set_xlabel("time [s]")
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.suptitle(f"Power balance along the run (max relative residual "
                 f"{audit.relative_error:.2e})")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=110)
        plt.close(fig)
    return fig


def plot_modes(modes, path=None):
    """Natural frequency [Hz] vs damping ratio [-] of the oscillatory modes (a
    :class:`~cdhr_design.simulation.modes.ModalAnalysis`)."""
    plt = _plt()
    osc = modes.oscillatory_modes
    fig, ax = plt.subplots(figsize=(7, 4))
    f = np.array([m.frequency_hz for m in osc])
    z = np.array([max(m.damping, 1e-8) for m in osc])
    ax.semilogy(f, z, "o")
    for m in osc:
        ax.annotate(m.dominant_states[0], (m.frequency_hz, max(m.damping, 1e-8)),
                    fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("natural frequency [Hz]")
    ax.set_ylabel("damping ratio [-]")
    ax.grid(True, which="both", alpha=0.3)
    ax.set_title("Elastic modes at the rest pose (actuators holding)")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=110)
        plt.close(fig)
    return fig
