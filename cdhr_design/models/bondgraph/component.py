"""A bond graph as one :class:`~cdhr_design.models.ports.Component` among the
hand-written ones: chosen sources become its power ports.

A source standing for an external bond turns into a port of the same causality: an
Se whose effort comes from outside is an ``"effort_in"`` port (it receives the effort,
returns the flow into the graph), an Sf an ``"flow_in"`` port. The port's power
(positive into the component) is the power that source supplied, so the component keeps
``dH/dt = port power + supplied - dissipated`` and :func:`~cdhr_design.models.ports.
assemble` joins it to the others (e.g. the motor graph to the cable pair and the
chain).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import casadi as ca

from ...errors import InputError
from ..ports import Component, Port, component
from .elements import Se, Sf

if TYPE_CHECKING:
    from .graph import BondGraph

__all__ = ["as_component"]


def as_component(graph: BondGraph, ports: Mapping[str, str], *, name: str | None = None,
                 units: Mapping[str, tuple[str, str]] | None = None,
                 signal_inputs: Sequence[tuple[str, ca.SX]] = ()) -> Component:
    """The graph as a Component whose ``ports`` are some of its sources.

    Parameters
    ----------
    graph : BondGraph
    ports : mapping
        Port name -> name of the Se or Sf element that stands for the external bond.
    name : str, optional
        Component name (default: the graph's name).
    units : mapping, optional
        Port name -> (effort unit, flow unit), e.g. ``{"cable": ("N", "m/s")}``.
    signal_inputs : sequence, optional
        (name, symbol) pairs: free symbols a modulated element's law reads (e.g. the cable
        tensions in the screw-nut friction R), linked to other components' signals by
        :func:`~cdhr_design.models.ports.assemble`.

    Returns
    -------
    Component
        States, energy, dissipation of the graph; the inputs of the other sources; the
        ports; as signals every bond's ``"<bond>.effort"`` and ``"<bond>.flow"``.

    Raises
    ------
    InputError
        If a port names no source, or a port's input also drives another source.
    """
    system = graph.system()
    units = dict(units or {})
    port_list: list[Port] = []
    port_inputs: set[int] = set()
    port_supplied = ca.SX(0)
    for port_name, el_name in ports.items():
        el = graph.elements.get(el_name)
        if not isinstance(el, Se | Sf):
            raise InputError(f"graph {graph.name!r}: port {port_name!r} must name an Se or "
                             f"Sf element, got {el_name!r}")
        sharing = [o.name for o in graph.elements.values() if isinstance(o, Se | Sf)
                   and o.input == el.input and o.name != el.name]
        if sharing:
            raise InputError(f"graph {graph.name!r}: port {port_name!r}: the input "
                             f"{el.input!r} of {el.label} also drives {sharing}")
        b = graph.bonds_of(el.name)[0]
        s = b.sign(el.name)
        e, f = system.outputs[f"{b.name}.effort"], system.outputs[f"{b.name}.flow"]
        idx = [i for i, nm in enumerate(system.input_names)
               if nm == el.input or nm.startswith(f"{el.input}[")]
        port_inputs.update(idx)
        received = system.u[idx]
        if isinstance(el, Se):        # receives the effort, returns the flow into it
            port = Port(port_name, "effort_in", received, -s * f, *units.get(port_name,
                                                                             ("", "")))
        else:                         # receives the flow, returns the effort
            port = Port(port_name, "flow_in", received, e, *units.get(port_name, ("", "")))
        port_list.append(port)
        port_supplied += -s * ca.dot(e, f)      # a multi-bond: e . f
    keep = [i for i in range(system.nu) if i not in port_inputs]
    inputs = ca.vertcat(*[system.u[i] for i in keep]) if keep else ca.SX(0, 1)
    return component(
        name or graph.name, states=system.x, state_names=system.state_names,
        state_derivative=system.xdot, energy=system.energy,
        dissipation=system.dissipation, ports=port_list, inputs=inputs,
        input_names=[system.input_names[i] for i in keep],
        supplied=system.supplied - port_supplied, signal_inputs=signal_inputs,
        signals=list(system.outputs.items()),
        description=f"bond graph {graph.name!r} ({len(graph.elements)} elements)")
