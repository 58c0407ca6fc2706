"""Time-history figures of simulation results."""

from __future__ import annotations

from collections.abc import Sequence

from .save import save_figure


def plot_simulation(result, outputs: Sequence[str] | None = None, *, labels=None,
                    title: str | None = None, path=None):
    """One axis per output against time [s]; returns the matplotlib Figure.

    Parameters
    ----------
    result : SimulationResult
    outputs : output names to draw (default: every recorded output, at most 6)
    labels : optional y-axis labels (with units), one per output
    title : figure title
    path : optional file to save the figure to (PNG, SVG, PDF)
    """
    import matplotlib.pyplot as plt

    names = list(outputs) if outputs is not None else list(result.outputs)[:6]
    fig, axes = plt.subplots(len(names), 1, sharex=True, figsize=(8, 2.2 * len(names)),
                             squeeze=False)
    for i, (ax, name) in enumerate(zip(axes[:, 0], names, strict=True)):
        y = result.outputs[name]
        for j in range(y.shape[1]):
            ax.plot(result.t, y[:, j], lw=1.2, label=f"[{j}]" if y.shape[1] > 1 else None)
        ax.set_ylabel(labels[i] if labels else name)
        ax.grid(True, alpha=0.3)
        if y.shape[1] > 1:
            ax.legend(fontsize=7, ncol=min(6, y.shape[1]), loc="best")
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=110)
    return fig
