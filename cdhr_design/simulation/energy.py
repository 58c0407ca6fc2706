"""Power-balance checks: pointwise (dH/dt = supplied - dissipated) and along a run."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from ..models.system import System
from ..results import Check, Result, Status, check_rows
from .simulate import SimulationResult

__all__ = ["EnergyAudit", "PowerBalanceCheck", "energy_audit", "power_balance_check"]

#: default tolerance of the pointwise power balance (relative, -): round-off of a model
#: whose energy and power expressions agree exactly
POWER_BALANCE_TOL = 1e-9
#: default tolerance of the energy audit along a run (relative, -): what an integration
#: at the default tolerances (rtol 1e-8) meets
ENERGY_AUDIT_TOL = 1e-5


@dataclass(frozen=True, eq=False)
class PowerBalanceCheck(Result):
    """Pointwise power balance dH/dt = P_supplied - P_dissipated of an assembled model at
    sampled states and inputs.

    Attributes
    ----------
    system_name : str
    samples : int
        Number of (x, u) samples.
    max_relative_error : float
        max |dH/dt - (P_s - P_d)| / scale over the samples (-), the scale being the largest
        power flowing at that sample.
    max_abs_power : float
        Largest power term seen, W.
    tolerance : float
        Relative error the balance must hold to (-); ``passed`` compares against it.
    """

    system_name: str
    samples: int
    max_relative_error: float
    max_abs_power: float
    tolerance: float = POWER_BALANCE_TOL

    @property
    def check(self) -> Check:
        """The requirement: ``max_relative_error <= tolerance``."""
        return Check("power balance (relative)", self.tolerance, self.max_relative_error)

    @property
    def status(self) -> Status:
        """``passed`` if the balance holds to ``tolerance``, else ``failed``."""
        return Status.PASSED if self.check.passed else Status.FAILED

    def table(self) -> str:
        """What was checked, at how many samples, and the outcome."""
        return "\n".join([f"power balance of {self.system_name} at {self.samples} samples "
                          f"(largest power {self.max_abs_power:.4g} W)",
                          *check_rows([self.check])])

    def to_dict(self) -> dict[str, Any]:
        """``{system, samples, max_relative_error, max_abs_power_W, tolerance, status,
        passed}``."""
        return {"system": self.system_name, "samples": self.samples,
                "max_relative_error": self.max_relative_error,
                "max_abs_power_W": self.max_abs_power, "tolerance": self.tolerance,
                "status": self.status.value, "passed": self.passed}


def power_balance_check(system: System, x_samples, u_samples, *,
                        tol: float = POWER_BALANCE_TOL) -> PowerBalanceCheck:
    """Evaluate dH/dt - (supplied - dissipated) at each (x, u) sample.

    The error is relative to the largest power flowing in the model at that sample
    (the supplied, dissipated and every component-port power, |dH/dt| included).

    Parameters
    ----------
    system : System
    x_samples : array_like
        (n, nx) states (SI).
    u_samples : array_like
        (n, nu) inputs (SI).
    tol : float
        Relative error the balance must hold to (-), stored in the result.

    Returns
    -------
    PowerBalanceCheck
    """
    xs = np.atleast_2d(np.asarray(x_samples, dtype=float))
    us = np.atleast_2d(np.asarray(u_samples, dtype=float)).reshape(len(xs), system.nu)
    # the power through each port, as a scale (a signal named only ".effort" -- a fixed
    # end's reaction force -- has no flow partner and is not a port)
    scale_terms = [ca.fabs(ca.dot(system.outputs[k], system.outputs[k[:-7] + ".flow"]))
                   for k in system.outputs
                   if k.endswith(".effort") and k[:-7] + ".flow" in system.outputs]
    dh = ca.dot(ca.gradient(system.energy, system.x), system.xdot)
    scale = ca.fmax(ca.fmax(ca.fabs(system.supplied), ca.fabs(system.dissipation)),
                    ca.fabs(dh))
    for term in scale_terms:
        scale = ca.fmax(scale, term)
    fun = ca.Function("pb", [system.x, system.u],
                      [dh - (system.supplied - system.dissipation), scale])
    res, sc = (np.asarray(v).ravel() for v in fun.map(len(xs))(xs.T, us.T))
    rel = np.abs(res) / np.maximum(sc, 1e-300)
    return PowerBalanceCheck(system_name=system.name, samples=len(xs),
                             max_relative_error=float(rel.max()),
                             max_abs_power=float(sc.max()), tolerance=float(tol))


@dataclass(frozen=True, eq=False)
class EnergyAudit(Result):
    """Energy book-keeping along a simulation: H(t) - H(0) against the integrated power.

    Attributes
    ----------
    t : numpy.ndarray
        (N+1,) sample instants, s.
    stored : numpy.ndarray
        H(t) - H(0), J.
    supplied, dissipated : numpy.ndarray
        Time integrals of the supplied and dissipated power from t = 0, J.
    tolerance : float
        Relative residual the audit must close to (-); ``passed`` compares against it.
    """

    t: np.ndarray
    stored: np.ndarray
    supplied: np.ndarray
    dissipated: np.ndarray
    tolerance: float = ENERGY_AUDIT_TOL

    @property
    def residual(self) -> np.ndarray:
        """Stored - (supplied - dissipated), J."""
        return self.stored - (self.supplied - self.dissipated)

    @property
    def relative_error(self) -> float:
        """max |residual| / max(|supplied|, |dissipated|, |stored|) (-)."""
        scale = max(np.abs(self.supplied).max(), np.abs(self.dissipated).max(),
                    np.abs(self.stored).max(), 1e-300)
        return float(np.abs(self.residual).max() / scale)

    @property
    def check(self) -> Check:
        """The requirement: ``relative_error <= tolerance``."""
        return Check("energy audit (relative)", self.tolerance, self.relative_error)

    @property
    def status(self) -> Status:
        """``passed`` if the audit closes to ``tolerance``, else ``failed``."""
        return Status.PASSED if self.check.passed else Status.FAILED

    def table(self) -> str:
        """Final energies and the audit's outcome."""
        return "\n".join([
            f"energy over {self.t[-1] - self.t[0]:.4g} s: supplied {self.supplied[-1]:.6g} J, "
            f"dissipated {self.dissipated[-1]:.6g} J, stored {self.stored[-1]:.6g} J",
            *check_rows([self.check])])

    def to_dict(self) -> dict[str, Any]:
        """``{t_s, stored_J, supplied_J, dissipated_J, residual_J, relative_error,
        tolerance, status, passed}``."""
        return {"t_s": self.t, "stored_J": self.stored, "supplied_J": self.supplied,
                "dissipated_J": self.dissipated, "residual_J": self.residual,
                "relative_error": self.relative_error, "tolerance": self.tolerance,
                "status": self.status.value, "passed": self.passed}

    def plot(self, path: str | Path | None = None) -> Any:
        """Energies and residual against time (see
        :func:`cdhr_design.plotting.report_figures.plot_energy_audit`)."""
        from ..plotting.report_figures import plot_energy_audit

        return plot_energy_audit(self, path=path)


def energy_audit(result: SimulationResult, *, tol: float = ENERGY_AUDIT_TOL) -> EnergyAudit:
    """Energy book-keeping of a run: stored energy change against the supplied and
    dissipated energy integrated with the states (to the integrator's tolerance).

    Parameters
    ----------
    result : SimulationResult
    tol : float
        Relative residual the audit must close to (-), stored in the result.

    Returns
    -------
    EnergyAudit
    """
    return EnergyAudit(t=result.t, stored=result.energy - result.energy[0],
                       supplied=result.supplied_energy, dissipated=result.dissipated_energy,
                       tolerance=float(tol))
