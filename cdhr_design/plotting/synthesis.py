"""Figures of an inner-loop design: frequency-domain performance (Figs. 3.9f, B.2) and
the closed-loop step response on the real plant (Fig. 3.9a)."""

from __future__ import annotations

from pathlib import Path

import control
import numpy as np

from .save import save_figure


def plot_inner_loop(design, out_dir, reference=None, reference_label: str = "reference"
                    ) -> list[Path]:
    """Write ``inner_J{joint}_frequency.png`` and ``inner_J{joint}_step.png``; a
    ``reference`` controller (e.g. the paper's B.11) is drawn as a dashed line in the step
    response."""
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fig_f, fig_s = inner_loop_figures(design, reference, reference_label)
    paths = [out / f"inner_J{design.joint}_frequency.png",
             out / f"inner_J{design.joint}_step.png"]
    for fig, path in zip((fig_f, fig_s), paths, strict=True):
        save_figure(fig, path, dpi=110)
        plt.close(fig)
    return paths


def inner_loop_figures(design, reference=None, reference_label: str = "reference"):
    """The two figures of an inner-loop design (:class:`~cdhr_design.synthesis.inner.
    InnerLoopDesign`): |S| and |T| on the real plant against 1/|W1|, 1/|W3|, 1/|W_u|
    (frequency in rad/s; cf. Fig. B.2), and the closed-loop step response dF / dF_ref over
    3 s with the full and the reduced controller (cf. Fig. 3.9a), a ``reference``
    controller dashed.  Returns ``(frequency figure, step figure)``; nothing is written."""
    import matplotlib.pyplot as plt

    w = np.logspace(-4, 5, 600)
    loop = control.series(control.ss(design.full), control.ss(design.plants.loop))
    s_cl = control.feedback(control.ss([], [], [], [[1.0]]), loop)
    t_cl = control.feedback(loop, 1)

    def mag(sys_):
        return np.abs(control.frequency_response(sys_, w).complex).ravel()

    fig, ax = plt.subplots(figsize=(8, 5))
    ax.loglog(w, mag(s_cl), label="|S| (real plant)")
    ax.loglog(w, mag(t_cl), label="|T| (real plant)")
    ax.loglog(w, 1 / mag(design.weights.W1), "--", label="1/|W1|")
    ax.loglog(w, 1 / mag(design.W3), "--", label="1/|W3|")
    ax.loglog(w, 1 / design.uncertainty.magnitude(w), ":", label="1/|W_u|")
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("magnitude [-]")
    ax.set_ylim(1e-6, 1e2)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Joint {design.joint}: inner-loop performance (cf. Fig. B.2), "
                 f"gamma = {design.synthesis.gamma_achieved:.3g}")
    fig.tight_layout()
    fig_f = fig
    fig, ax = plt.subplots(figsize=(8, 4))
    t = np.linspace(0, 3, 3001)
    lines = [(design.full, f"full ({design.full.nstates} states)", "-"),
             (design.reduced, f"reduced ({design.reduced.nstates} states)", "-")]
    if reference is not None:
        lines.append((reference, reference_label, "--"))
    for ctrl, label, style in lines:
        cl = control.feedback(control.series(control.ss(ctrl),
                                             control.ss(design.plants.loop)), 1)
        y = control.step_response(cl, T=t).outputs
        ax.plot(t, np.ravel(y), style, label=label)
    ax.axhline(1.15, color="r", lw=0.8, ls="--", label="15 % overshoot")
    ax.axhline(1.02, color="0.5", lw=0.8, ls=":")
    ax.axhline(0.98, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("dF / dF_ref [-]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Joint {design.joint}: step response on the real plant (cf. Fig. 3.9a)")
    fig.tight_layout()
    return fig_f, fig
