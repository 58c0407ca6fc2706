"""Figure of the linearised closed loop along a path: the range of inner-gain scales
stable at each pose, against the synthesised gains (scale 1)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .save import save_figure

__all__ = ["plot_gain_margin"]


def plot_gain_margin(margin, path=None, *, title: str = ""):
    """The stable band (lower to upper scale) per pose of a
    :class:`~cdhr_design.validation.stability.GainMargin`, the design (scale 1) as a line,
    against the poses' times [s] when it has them (else their index); returns the Figure
    and saves it to ``path`` if given."""
    import matplotlib

    matplotlib.use("Agg")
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
