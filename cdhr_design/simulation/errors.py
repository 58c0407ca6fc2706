"""Errors of the simulation: bad arguments, and an integrator that failed."""

from __future__ import annotations

from ..errors import InputError, SolverError

__all__ = ["SimulationError", "SimulationInputError"]


class SimulationError(SolverError):
    """The integrator failed; the message says when and with which status."""


class SimulationInputError(InputError):
    """A simulation was asked with bad arguments (method, duration, rate, step count, a
    state or input vector of the wrong size, an unknown measurement); the message names
    it."""
