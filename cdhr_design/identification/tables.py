"""Printed tables of fit results, with the columns of Tables 5.2, 5.3 and A.2."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:                      # the result imports this module, not the reverse
    from .result import FitResult

__all__ = ["format_table"]


def _half(result: FitResult, i: int) -> float:
    lo, hi = result.ci95[i]
    return 0.5 * (hi - lo)


def format_table(result: FitResult) -> str:
    """Table of ``result`` in the layout of the dissertation table it reproduces."""
    if result.kind == "bushing":
        return _bushing(result)
    if result.kind == "cable":
        return _cable(result)
    rows = [f"{result.title}", f"{'Coefficient':12s} {'Value':>12s} {'Uncertainty':>14s} "
            f"{'Unit':>6s}"]
    for i, name in enumerate(result.names):
        factor, unit = result.display.get(name, (1.0, result.units[i]))
        rows.append(f"{name:12s} {factor * result.values[i]:12.4g} "
                    f"{'+- ' + format(factor * _half(result, i), '.2g'):>14s} {unit:>6s}")
    rows.append(f"(uncertainty: 95 % confidence half-width; {result.dof} degrees of freedom,"
                f" R^2 = {result.r_squared:.5f})")
    if result.kind == "cable_damping":
        rows.append("loss factors of the logs (eta = lost / (2 pi x peak elastic energy)):")
        rows.append(f"  {'amplitude [-]':>14s} {'frequency [Hz]':>15s} {'eta viscous':>12s} "
                    f"{'eta hysteretic':>15s} {'zeta equiv.':>12s}")
        for lf in result.data.get("loss", []):
            rows.append(f"  {lf['amplitude']:14.3g} {lf['frequency_Hz']:15.3g} "
                        f"{lf['eta_viscous']:12.3g} {lf['eta_hysteretic']:15.3g} "
                        f"{lf['zeta']:12.3g}")
    return "\n".join(rows)


def _bushing(result: FitResult) -> str:
    rows = [result.title,
            f"{'Coefficient':12s} {'Cable 1':>12s} {'Uncertainty':>12s} {'Cable 2':>12s} "
            f"{'Uncertainty':>12s} {'Unit':>5s}"]
    for coef in ("a1", "a2", "b11", "b12", "b21", "b22", "c1", "c2"):
        cells = []
        unit = ""
        for cable in (1, 2):
            name = f"cable{cable}.{coef}"
            if name in result.names:
                i = result.names.index(name)
                half = "+-" + format(_half(result, i), ".1g")
                cells += [f"{result.values[i]:12.4g}", f"{half:>12s}"]
                unit = result.units[i]
            else:
                cells += [f"{'-':>12s}", f"{'-':>12s}"]
        rows.append(f"{coef:12s} {' '.join(cells)} {unit or '-':>5s}")
    rows.append("(uncertainty: 95 % confidence half-width)")
    return "\n".join(rows)


def _cable(result: FitResult) -> str:
    rows = [result.title, f"{'':4s} {'Value':>12s} {'Uncertainty':>14s} {'e%':>6s}"]
    for i, name in enumerate(result.names):
        unit = result.units[i]
        half = _half(result, i)
        e = 100 * half / abs(result.values[i]) if result.values[i] else np.nan
        rows.append(f"{name:4s} {result.values[i]:10.4g} {unit:<2s} {half:10.3g} {unit:<3s} "
                    f"{e:6.1f}")
    rows.append("(uncertainty: 95 % confidence half-width over the experiments)")
    return "\n".join(rows)
