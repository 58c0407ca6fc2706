"""Simulation of assembled Systems with controllers in the loop."""

from .simulate import METHODS, Controller, SimulationError, SimulationResult, simulate

__all__ = ["METHODS", "Controller", "SimulationError", "SimulationResult", "simulate"]
