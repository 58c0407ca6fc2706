"""Failure diagnosis of the OCP: :class:`OcpError` (a :class:`~cdhr_design.errors.SolverError`)
carrying IPOPT's status and the constraints most violated, each named and in its own
units; the check of the fixed initial state before solving."""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

from ...errors import SolverError
from ...models.system import System
from .constraints import ConstraintGroup, margin_violation
from .statemap import depends

__all__ = ["OcpError", "check_initial_state", "diagnose_failure"]


class OcpError(SolverError):
    """The OCP could not be solved: IPOPT's status and the constraints most violated at
    its last iterate (or at the fixed initial state), each named and in its own units.

    Attributes
    ----------
    status : str
        IPOPT's return status (``"Infeasible_Problem_Detected"`` ...) or
        ``"initial_state_infeasible"`` when the fixed initial state already violates a
        constraint (the solver is then not run).
    violations : list of str
        The most violated constraints, worst first.
    """

    def __init__(self, message: str, status: str = "", violations: Sequence[str] = ()):
        super().__init__(message, status=status,
                         requirement=violations[0] if violations else None)
        self.violations = list(violations)


def check_initial_state(system: System, groups: list[ConstraintGroup], x0: np.ndarray) -> None:
    """Raise OcpError if the fixed initial state violates a state-only constraint."""
    bad = []
    for g in groups:
        if depends(g.expr, system.u):
            continue
        val = np.asarray(ca.Function("m", [system.x], [g.expr])(x0), float).ravel()
        viol = margin_violation(g, val)
        for j in np.flatnonzero(viol > 1e-9):
            bad.append((viol[j] / (g.scale[j] if g.squared is None else 1.0),
                        f"{g.labels[j]} violated by {viol[j]:.3g} {g.unit} at t = 0 "
                        "(the fixed initial state)"))
    if bad:
        bad.sort(key=lambda b: -b[0])
        names = [b[1] for b in bad[:5]]
        raise OcpError("OCP infeasible before solving: " + "; ".join(names),
                       status="initial_state_infeasible", violations=names)


def diagnose_failure(status, stats, value, path_terms, defect_exprs, system, h_ref, err_t,
             target_tolerance, vmax, us_var, ff_peak=None) -> OcpError:
    """OcpError naming the constraints most violated at IPOPT's last iterate, and the
    voltage limits that the inverse dynamics of the plan already exceeds.

    ``value`` evaluates an expression of the NLP at the last iterate; ``path_terms`` are
    (group, scaled margins, node shift) and ``defect_exprs`` (kind, defects, columns per
    interval) as the transcription made them; ``h_ref`` the interval length [s] (None
    for a free final time: grid points are named instead of times).
    """
    found = []   # (scaled violation, text)
    if ff_peak is not None:
        for i in np.flatnonzero(ff_peak > vmax):
            found.append(((ff_peak[i] - vmax[i]) / vmax[i],
                          f"voltage limit on joint {i + 1}: the plan's inverse dynamics "
                          f"needs {ff_peak[i]:.3g} V, the limit is {vmax[i]:.3g} V"))
    for g, val, shift in path_terms:
        v = np.asarray(value(val), float)          # scaled margins, (k, N)
        raw = v * g.scale[:, None]
        phys = margin_violation(g, raw if g.squared is None else raw)
        for j in range(v.shape[0]):
            k = int(np.argmax(phys[j]))
            if phys[j, k] > 1e-6 * (g.scale[j] if g.squared is None else 1.0):
                when = (f" at t = {(k + shift) * h_ref:.3g} s" if h_ref is not None
                        else f" at grid point {k + shift}")
                found.append((phys[j, k] / (g.scale[j] if g.squared is None else g.squared[j]),
                              f"{g.labels[j]}{when} violated by {phys[j, k]:.3g} {g.unit}"))
    if target_tolerance is not None:
        e = float(np.linalg.norm(np.asarray(value(err_t), float)))
        if e > target_tolerance * (1 + 1e-6):
            found.append(((e - target_tolerance) / target_tolerance,
                          f"target tolerance {target_tolerance:.3g} m missed by "
                          f"{e - target_tolerance:.3g} m"))
    for kind, expr, per in defect_exprs:
        d = np.abs(np.asarray(value(expr), float))
        if d.size == 0:
            continue
        idx = np.unravel_index(int(np.argmax(d)), d.shape)
        if d[idx] > 1e-6:
            state = system.state_names[idx[0]]
            interval = idx[1] // per
            found.append((float(d[idx]), f"dynamics ({kind}) of {state} on interval "
                          f"{interval} not met: defect {d[idx]:.3g} state scales"))
    us = np.abs(np.asarray(value(us_var), float)).reshape(len(vmax), -1)
    for i in range(len(vmax)):
        share = float(np.mean(us[i] > 1 - 1e-2))
        if share >= 0.25:
            found.append((0.0, f"voltage limit on joint {i + 1} ({vmax[i]:.3g} V) within 1 % "
                          f"of its bound on {100 * share:.0f} % of the intervals"))
    found.sort(key=lambda f: -f[0])
    names = [f[1] for f in found[:8]]
    it = int(stats.get("iter_count", 0))
    msg = (f"OCP not solved: IPOPT returned {status} after {it} iterations"
           + (": " + "; ".join(names) if names else ""))
    return OcpError(msg, status=status, violations=names)
