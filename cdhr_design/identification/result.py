"""The result of a parameter identification: values, covariance, 95 % intervals.

This module imports nothing of the rest of :mod:`cdhr_design.identification`: the fits
(:mod:`.fit`, :mod:`.harmonic`, ...) build a :class:`FitResult`; the table
(:mod:`.tables`), the parameter export (:mod:`.export`) and the figure
(:mod:`cdhr_design.plotting.identification`) read one, and :class:`FitResult` reaches
them through its methods, imported when called.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..results import Result, Status

__all__ = ["FitResult"]


@dataclass(frozen=True, eq=False)
class FitResult(Result):
    """Identified parameters with their uncertainty, residuals and the data used.

    Attributes
    ----------
    title : str
        What was identified (with the equation number).
    names : tuple of str
        Parameter symbols as in the spec (``alpha``, ``cable1.a1``, ...).
    units : tuple of str
        SI unit of each parameter.
    values, std : numpy.ndarray
        (p,) estimates and standard errors, SI.
    ci95 : numpy.ndarray
        (p, 2) 95 % confidence intervals, SI.
    covariance, correlation : numpy.ndarray
        (p, p) covariance (SI squared) and correlation (-).
    residuals : numpy.ndarray
        Weighted residuals at the optimum (-).
    rss : float
        Weighted residual sum of squares (-).
    dof : int
        Degrees of freedom (data points minus parameters).
    r_squared : float
        Coefficient of determination of the unweighted fit (-).
    data : dict
        What the fit used and what ``plot()`` needs (arrays by name, SI; the harmonic
        fit's model curve and its 95 % band under ``"curve"``).
    message : str
        How the estimate was obtained (the solver's message, or e.g. ``"linear least
        squares"``).
    sources : tuple of str
        The log files.
    kind : str
        ``harmonic``, ``bushing``, ``cable``, ``cable_damping`` or ``cable_flory``: the
        table layout and the parameter export.
    display : dict
        name -> (factor, unit) for the printed table (``alpha``: 1e3, ``mNm``).
    status : Status
        ``solved`` (a fit that fails raises instead of returning).
    """

    title: str
    names: tuple[str, ...]
    units: tuple[str, ...]
    values: np.ndarray
    std: np.ndarray
    ci95: np.ndarray
    covariance: np.ndarray
    correlation: np.ndarray
    residuals: np.ndarray
    rss: float
    dof: int
    r_squared: float
    data: dict = field(default_factory=dict)
    message: str = ""
    sources: tuple[str, ...] = ()
    kind: str = ""
    display: dict = field(default_factory=dict)
    status: Status = Status.SOLVED

    def value(self, name: str) -> float:
        """Estimate of parameter ``name`` (SI)."""
        return float(self.values[self.names.index(name)])

    def interval(self, name: str) -> tuple[float, float]:
        """95 % confidence interval of ``name`` (SI)."""
        lo, hi = self.ci95[self.names.index(name)]
        return float(lo), float(hi)

    def half_width(self, name: str) -> float:
        """Half-width of the 95 % confidence interval of ``name`` (SI)."""
        lo, hi = self.interval(name)
        return 0.5 * (hi - lo)

    def to_dict(self) -> dict[str, Any]:
        """``{"title", "parameters": {name: {value, std, ci95, unit}}, "rss", "dof",
        "r_squared", "correlation", "status", "message", "sources"}``, SI (the JSON of
        ``cdhr identify --json``)."""
        return {
            "title": self.title,
            "parameters": {n: {"value": float(v), "std": float(s),
                               "ci95": [float(a), float(b)], "unit": u}
                           for n, v, s, (a, b), u in zip(self.names, self.values, self.std,
                                                          self.ci95, self.units, strict=True)},
            "rss": float(self.rss), "dof": int(self.dof), "r_squared": float(self.r_squared),
            "correlation": np.asarray(self.correlation).tolist(),
            "status": Status(self.status).value, "message": self.message,
            "sources": list(self.sources),
        }

    def table(self) -> str:
        """The printed table (columns of the corresponding dissertation table, see
        :func:`cdhr_design.identification.tables.format_table`)."""
        from .tables import format_table

        return format_table(self)

    def to_params(self, base=None):
        """The parameter set ``base`` with the identified values (see
        :func:`cdhr_design.identification.export.to_params`)."""
        from .export import to_params

        return to_params(self, base)

    def plot(self, path=None):
        """Data, fit, 95 % confidence band and residuals (see
        :func:`cdhr_design.plotting.identification.plot_fit`)."""
        from ..plotting.identification import plot_fit

        return plot_fit(self, path=path)
