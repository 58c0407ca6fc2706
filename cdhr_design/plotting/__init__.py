"""Figures. Imported lazily by result objects' ``plot()``; matplotlib is loaded only here.

The functions draw what a result carries (they compute nothing of the model) and return
the matplotlib Figure; with ``path`` they also write it through :func:`save_figure`.
No module here chooses a matplotlib backend: a notebook or a script keeps its own, and a
process without a display falls back to Agg by itself.  The ``cdhr`` command, which
only writes files, selects Agg once in :func:`cdhr_design.cli.main` (unless
``MPLBACKEND`` names another).
"""

from .identification import plot_fit
from .pulley import (
    plot_constraints,
    plot_profiles,
    plot_radius_comparison,
    plot_torque,
    plot_verification,
)
from .report_figures import plot_energy_audit, plot_modes, plot_step_response
from .save import save_figure
from .simulation import plot_simulation

__all__ = ["plot_constraints", "plot_energy_audit", "plot_fit", "plot_modes",
           "plot_profiles", "plot_radius_comparison", "plot_simulation",
           "plot_step_response", "plot_torque", "plot_verification", "save_figure"]
