"""Sources (Se, Sf of the bond graph) for closing ports of benches and tests."""

from __future__ import annotations

import casadi as ca

from .ports import Component, Port, component


def effort_source(n: int, *, name: str = "effort_source", unit: str = "") -> Component:
    """Impose an effort (an external input) on a port: Se.

    Port ``"port"`` is flow_in: it receives the flow and returns the input effort. The
    supplied power is the power leaving the source, -(effort . received flow).
    """
    u = ca.SX.sym(f"{name}_e", n)
    f = ca.SX.sym(f"{name}_f", n)
    return component(name, ports=[Port("port", "flow_in", f, u, unit, "")], inputs=u,
                     input_names=[f"e[{i}]" for i in range(n)], supplied=-ca.dot(u, f),
                     signals=[("flow", -f)], description=f"{n} effort sources")


def flow_source(n: int, *, name: str = "flow_source", unit: str = "") -> Component:
    """Impose a flow (an external input) on a port: Sf.

    Port ``"port"`` is effort_in: it receives the effort and returns the input flow.
    """
    u = ca.SX.sym(f"{name}_f", n)
    e = ca.SX.sym(f"{name}_e", n)
    return component(name, ports=[Port("port", "effort_in", e, u, "", unit)], inputs=u,
                     input_names=[f"f[{i}]" for i in range(n)], supplied=-ca.dot(e, u),
                     signals=[("effort", e)], description=f"{n} flow sources")


def free_end(n: int, *, name: str = "free_end") -> Component:
    """A port left free: zero effort whatever the flow (an unloaded shaft or nut)."""
    f = ca.SX.sym(f"{name}_f", n)
    return component(name, ports=[Port("port", "flow_in", f, ca.SX.zeros(n))],
                     signals=[("flow", -f)], description=f"{n} free ends")


def fixed_end(n: int, *, name: str = "fixed_end") -> Component:
    """A port held still: zero flow whatever the effort (a clamped anchor)."""
    e = ca.SX.sym(f"{name}_e", n)
    return component(name, ports=[Port("port", "effort_in", e, ca.SX.zeros(n))],
                     signals=[("effort", e)], description=f"{n} fixed ends")
