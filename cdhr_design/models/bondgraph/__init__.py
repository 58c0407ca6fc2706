"""Bond graphs as a modelling language (chapter 2.2, Figs. 2.4, 2.7b, 2.9): elements,
sequential causality assignment, explicit state equations as a
:class:`~cdhr_design.models.system.System`, a TOML text format and a drawing.

Modules: :mod:`.elements` (Se, Sf, C, I, R, MR, TF, GY, MTF, MGY, 0, 1), :mod:`.graph`
(:class:`BondGraph`, :class:`Bond`), :mod:`.causality` (SCAP), :mod:`.equations`
(state equations), :mod:`.textformat` (TOML load/dump), :mod:`.component` (a graph as
a port component for :func:`~cdhr_design.models.ports.assemble`), :mod:`.library`
(textbook graphs and the dissertation's subsystems), :mod:`.gripper` (a
hydraulic gripper at the end effector, section 6.2), :mod:`.robot` (the robot model
eq. (2.40) from multi-bond actuator and cable graphs and the hand-written chain).
"""

from .causality import Causality, assign_causality
from .component import as_component
from .elements import ELEMENT_KINDS, GY, MGY, MR, MTF, TF, C, Element, I, One, R, Se, Sf, Zero
from .equations import state_equations
from .graph import Bond, BondGraph
from .textformat import dumps, load, loads

__all__ = ["C", "ELEMENT_KINDS", "GY", "MGY", "MR", "MTF", "TF", "Bond", "BondGraph",
           "Causality", "Element", "I", "One", "R", "Se", "Sf", "Zero", "as_component",
           "assign_causality", "dumps", "load", "loads", "state_equations"]
