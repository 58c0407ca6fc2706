"""Figure of a Monte-Carlo robustness sweep: one histogram per metric, the samples that
passed and those that did not stacked in two colours, the requirement as a vertical line
and the worst sample marked."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import InputError
from .save import save_figure

PASS_COLOUR = "tab:green"
FAIL_COLOUR = "tab:red"


def plot_robustness(result, path: str | Path | None = None, *, bins: int = 30,
                    columns: int = 3):
    """Histograms of every metric of a
    :class:`~cdhr_design.validation.montecarlo.RobustnessResult`.

    Parameters
    ----------
    result : the sweep's result
    path : file to write (PNG, PDF, ... by extension); the figure is closed then
    bins : histogram bins per metric
    columns : subplots per row

    Returns
    -------
    matplotlib Figure

    Infinite values (an unstable or unsettled loop) cannot be binned: their count is
    written in the panel; NaN (a failed sample) is left out.
    """
    import matplotlib.pyplot as plt

    names = list(result.metrics)
    if not names:
        raise InputError("result has no metrics to plot (every sample failed?)")
    cols = min(columns, len(names))
    rows = math.ceil(len(names) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    worst = result.worst
    for ax, name in zip(axes.ravel(), names, strict=False):
        vals = result.metrics[name]
        finite = np.isfinite(vals)
        lim = result.limits.get(name)
        edges_src = vals[finite]
        if lim is not None and edges_src.size:
            edges_src = np.append(edges_src, lim)
        if edges_src.size == 0:
            ax.text(0.5, 0.5, "no finite values", ha="center", va="center",
                    transform=ax.transAxes)
        else:
            lo, hi = float(edges_src.min()), float(edges_src.max())
            if hi <= lo:
                lo, hi = lo - 0.5 * (abs(lo) or 1.0), hi + 0.5 * (abs(hi) or 1.0)
            edges = np.linspace(lo, hi, bins + 1)
            ok = finite & result.sample_passed
            bad = finite & ~result.sample_passed
            # the stacked histogram as two filled step areas (two patches, not 2 x bins)
            n_ok = np.histogram(vals[ok], bins=edges)[0]
            n_all = n_ok + np.histogram(vals[bad], bins=edges)[0]
            ax.stairs(n_ok, edges, fill=True, color=PASS_COLOUR,
                      label=f"passed ({int(ok.sum())})")
            ax.stairs(n_all, edges, baseline=n_ok, fill=True, color=FAIL_COLOUR,
                      label=f"not passed ({int(bad.sum())})")
        if lim is not None:
            ax.axvline(lim, color="k", ls="--", lw=1.2, label=f"requirement {lim:.4g}")
        w = worst.get(name)
        if w is not None and math.isfinite(w.value):
            ax.axvline(w.value, color=FAIL_COLOUR, ls=":", lw=1.0,
                       label=f"worst {w.value:.4g} (#{w.index})")
        n_inf = int(np.sum(np.isinf(vals)))
        if n_inf:
            ax.text(0.98, 0.95, f"{n_inf} infinite", ha="right", va="top",
                    transform=ax.transAxes, color=FAIL_COLOUR)
        ax.set_xlabel(name)
        ax.set_ylabel("samples")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    for ax in axes.ravel()[len(names):]:
        ax.set_visible(False)
    title = (f"{result.n} samples: pass rate {100 * result.pass_rate:.1f} %, "
             f"{result.n_failed} failed evaluation(s)")
    fig.suptitle(title + (f"\n{result.source}" if result.source else ""), fontsize=10)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=110)
        plt.close(fig)
    return fig
