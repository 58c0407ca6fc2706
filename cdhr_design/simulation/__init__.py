"""Simulation of assembled Systems with controllers in the loop.

:func:`simulate` integrates a System (CVODES, IDAS, scipy BDF/Radau or fixed-step RODAS3)
with inputs held between samples and an optional Python controller;
:func:`simulate_sampled` runs plant and a CasADi controller as one evaluation.  The
results (:class:`SimulationResult`, :class:`SampledRun`) and the checks
(:func:`power_balance_check`, :func:`energy_audit`, :func:`modal_analysis`) speak the
result protocol of :mod:`cdhr_design.results`.
"""

from .energy import EnergyAudit, PowerBalanceCheck, energy_audit, power_balance_check
from .errors import SimulationError, SimulationInputError
from .modes import ModalAnalysis, Mode, modal_analysis
from .sampled import SampledRun, simulate_sampled
from .simulate import METHODS, Controller, SimulationResult, simulate

__all__ = ["METHODS", "Controller", "EnergyAudit", "ModalAnalysis", "Mode",
           "PowerBalanceCheck", "SampledRun", "SimulationError", "SimulationInputError",
           "SimulationResult", "energy_audit", "modal_analysis", "power_balance_check",
           "simulate", "simulate_sampled"]
