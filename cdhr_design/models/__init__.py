"""CasADi models composed through power ports (chapter 2 of the dissertation)."""

from .bondgraph import BondGraph as BondGraph
from .multibody import Chain
from .ports import AssemblyError, Component, Port, assemble, component
from .robots import ACTUATOR_MODELS, CABLE_MODELS, ModelOptions, build, chain_of, state_at
from .system import EquilibriumError, System

__all__ = [
    "ACTUATOR_MODELS", "AssemblyError", "CABLE_MODELS", "Chain", "Component",
    "EquilibriumError", "ModelOptions", "Port", "System", "assemble", "build", "chain_of",
    "component", "state_at",
]
