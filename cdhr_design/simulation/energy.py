"""Power-balance checks: pointwise (dH/dt = supplied - dissipated) and along a run."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..models.system import System
from .simulate import SimulationResult


@dataclass(frozen=True, eq=False)
class PowerBalanceCheck:
    """Pointwise power balance at sampled states and inputs."""

    system_name: str
    samples: int
    max_relative_error: float     #: max |dH/dt - (P_s - P_d)| / scale
    max_abs_power: float          #: largest power term seen [W]

    def passed(self, tol: float = 1e-9) -> bool:
        """True if the balance holds to ``tol`` relative."""
        return self.max_relative_error <= tol


def power_balance_check(system: System, x_samples, u_samples) -> PowerBalanceCheck:
    """Evaluate dH/dt - (supplied - dissipated) at each (x, u) sample.

    The error is relative to the largest power flowing in the model at that sample
    (the supplied, dissipated and every component-port power, |dH/dt| included).
    """
    xs = np.atleast_2d(np.asarray(x_samples, dtype=float))
    us = np.atleast_2d(np.asarray(u_samples, dtype=float)).reshape(len(xs), system.nu)
    scale_terms = [ca.fabs(ca.dot(system.outputs[k], system.outputs[k[:-7] + ".flow"]))
                   for k in system.outputs if k.endswith(".effort")]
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
                             max_abs_power=float(sc.max()))


@dataclass(frozen=True, eq=False)
class EnergyAudit:
    """Energy book-keeping along a simulation: H(t) - H(0) vs the integrated power."""

    t: np.ndarray
    stored: np.ndarray        #: H(t) - H(0) [J]
    supplied: np.ndarray      #: integral of the supplied power [J]
    dissipated: np.ndarray    #: integral of the dissipated power [J]

    @property
    def residual(self) -> np.ndarray:
        """Stored - (supplied - dissipated) [J]."""
        return self.stored - (self.supplied - self.dissipated)

    @property
    def relative_error(self) -> float:
        """max |residual| / max(|supplied|, |dissipated|, |stored|)."""
        scale = max(np.abs(self.supplied).max(), np.abs(self.dissipated).max(),
                    np.abs(self.stored).max(), 1e-300)
        return float(np.abs(self.residual).max() / scale)


def energy_audit(result: SimulationResult) -> EnergyAudit:
    """Energy book-keeping of a run: stored energy change against the supplied and
    dissipated energy integrated with the states (to the integrator's tolerance)."""
    return EnergyAudit(t=result.t, stored=result.energy - result.energy[0],
                       supplied=result.supplied_energy, dissipated=result.dissipated_energy)
