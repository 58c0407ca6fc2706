"""Sequential causality assignment (SCAP) of a bond graph.

The causal stroke of a bond sits at the end that **receives the effort** (and imposes
the flow). Steps, each followed by propagation through the junctions and two-ports:

1. sources: an Se imposes its effort, an Sf its flow; a source whose variable is already
   imposed by another (two Se on one 0-junction, two Sf on one 1-junction) is a causal
   conflict, a :class:`ModelError` naming both sources and bonds;
2. storage in integral causality: a C receives its flow, an I its effort; a linear
   storage element that propagation already forced into derivative causality (two
   inertias rigidly joined on a 1-junction) is kept in derivative causality and reported
   in :attr:`Causality.derivative` (element, bond, what forced it); the equations then
   lump it into the integral states (:mod:`.equations`). A nonlinear one is a
   :class:`ModelError` naming the element, the bond and the element that forced it;
3. resistors in their preferred form (resistance: receive the flow), a nonlinear R only
   in the form its law is written in; a modulated resistor (MR) only in its ``form``
   (a valve in conductance form receives the effort, the pressure drop, and returns the
   flow; one in resistance form receives the flow), and forced into the other form it is
   a :class:`ModelError` naming it, the bond and the cause;
4. bonds still free (between junctions, closing a resistive loop) in an arbitrary
   causality; the equations then solve the algebraic loop (:mod:`.equations`).

Propagation rules: a 0-junction receives the effort on exactly one bond, a 1-junction
the flow on exactly one bond (its effort on all others), a TF/MTF receives the effort on
exactly one of its two bonds, a GY/MGY on both or on none.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ...errors import ModelError
from .elements import GY, MGY, MR, MTF, TF, C, I, One, R, Se, Sf, Zero

if TYPE_CHECKING:
    from .graph import Bond, BondGraph

__all__ = ["Causality", "assign_causality"]


@dataclass(frozen=True)
class Causality:
    """The causal strokes of a graph.

    Attributes
    ----------
    effort_to : dict
        Bond name -> the element that receives the effort on it (the stroke end).
    origin : dict
        Bond name -> the choice that fixed it (``"Se 'F' (bond 'b1')"``,
        ``"I 'm' (integral, bond 'b2')"``, ``"free bond 'b4'"``), for messages.
    derivative : tuple
        The storage elements in derivative causality, as (element name, bond name,
        what forced it), e.g. ``("m2", "b3", "I 'm1' (integral, bond 'b2') through
        1-junction 'v'")``; empty when every storage element is integral.
    """

    effort_to: dict[str, str]
    origin: dict[str, str]
    derivative: tuple[tuple[str, str, str], ...] = ()

    def receives_effort(self, bond: str, element: str) -> bool:
        """True if ``element`` receives the effort on ``bond``."""
        return self.effort_to[bond] == element


class _Assigner:
    def __init__(self, graph: BondGraph):
        self.g = graph
        self.effort_to: dict[str, str] = {}
        self.origin: dict[str, str] = {}
        self.via: dict[str, str] = {}

    def why(self, b: Bond) -> str:
        via = self.via.get(b.name)
        return self.origin[b.name] + (f" through {via}" if via else "")

    def fix(self, b: Bond, receiver: str, origin: str, via: str = "") -> None:
        """Set an unassigned bond and propagate from its ends."""
        self.effort_to[b.name] = receiver
        self.origin[b.name] = origin
        if via:
            self.via[b.name] = via
        queue = [b.tail, b.head]
        while queue:
            name = queue.pop()
            for nb in self._propagate(name, origin):
                queue += [nb.tail, nb.head]

    def _propagate(self, name: str, origin: str) -> list[Bond]:
        el = self.g.elements[name]
        if not isinstance(el, Zero | One | TF | MTF):
            return []
        bonds = self.g.bonds_of(name)
        free = [b for b in bonds if b.name not in self.effort_to]
        if not free:
            return []
        if isinstance(el, GY | MGY):
            done = [b for b in bonds if b.name in self.effort_to]
            if not done:
                return []
            at = self.effort_to[done[0].name] == name
            self._set(free[0], name if at else free[0].other(name), origin, el.label)
            return free
        # 0-junction and TF: exactly one bond with the stroke at the element;
        # 1-junction: exactly one bond with the stroke away from it
        want_at = not isinstance(el, One)
        special = [b for b in bonds if b.name in self.effort_to
                   and (self.effort_to[b.name] == name) == want_at]
        if len(special) > 1:
            what = "effort" if want_at else "flow"
            raise ModelError(
                f"graph {self.g.name!r}: causal conflict at {el.label}: the {what} is "
                f"imposed on it by more than one bond: " + ", ".join(
                    f"{b.name!r} ({self.why(b)})" for b in special))
        if len(special) == 1:
            for b in free:
                self._set(b, b.other(name) if want_at else name, origin, el.label)
            return free
        if len(free) == 1:
            b = free[0]
            self._set(b, name if want_at else b.other(name), origin, el.label)
            return free
        return []

    def _set(self, b: Bond, receiver: str, origin: str, via: str) -> None:
        self.effort_to[b.name] = receiver
        self.origin[b.name] = origin
        self.via[b.name] = via


def assign_causality(graph: BondGraph) -> Causality:
    """Assign the causal strokes of ``graph`` (see the module docstring).

    Raises
    ------
    ModelError
        On a causal conflict (naming the elements and bonds), a nonlinear storage
        element in derivative causality (naming it and what forced it), or a nonlinear
        resistor
        forced into the form its law is not written in.
    """
    a = _Assigner(graph)
    els = graph.elements.values()
    # 1. sources
    for el in els:
        if isinstance(el, Se | Sf):
            b = graph.bonds_of(el.name)[0]
            receiver = b.other(el.name) if isinstance(el, Se) else el.name
            if b.name in a.effort_to:
                if a.effort_to[b.name] != receiver:
                    what = "effort" if isinstance(el, Se) else "flow"
                    raise ModelError(
                        f"graph {graph.name!r}: causal conflict: {el.label} cannot impose "
                        f"the {what} on bond {b.name!r}, it is already imposed by "
                        f"{a.why(b)}")
                continue
            a.fix(b, receiver, f"{el.label} (bond {b.name!r})")
    # 2. storage in integral causality (derivative where already forced)
    derivative: list[tuple[str, str, str]] = []
    for el in els:
        if isinstance(el, C | I):
            b = graph.bonds_of(el.name)[0]
            receiver = b.other(el.name) if isinstance(el, C) else el.name
            if b.name in a.effort_to:
                if a.effort_to[b.name] != receiver:
                    if not el.linear:
                        raise ModelError(
                            f"graph {graph.name!r}: {el.label} is forced into derivative "
                            f"causality on bond {b.name!r} by {a.why(b)}; derivative "
                            "causality is supported for a linear storage element only "
                            "(give it a constant parameter, or put a compliance between "
                            "the rigidly joined elements)")
                    derivative.append((el.name, b.name, a.why(b)))
                continue
            a.fix(b, receiver, f"{el.label} (integral, bond {b.name!r})")
    # 3. resistors
    for el in els:
        if isinstance(el, R | MR):
            b = graph.bonds_of(el.name)[0]
            forms = el.causalities()
            if b.name in a.effort_to:
                form = "conductance" if a.effort_to[b.name] == el.name else "resistance"
                if form not in forms:
                    raise ModelError(
                        f"graph {graph.name!r}: {el.label} is forced into {form} causality "
                        f"on bond {b.name!r} by {a.why(b)}, but its law is written in "
                        f"{forms[0]} form" + (" (a modulated resistor accepts only its "
                                              "form)" if isinstance(el, MR) else ""))
                continue
            receiver = b.other(el.name) if forms[0] == "resistance" else el.name
            a.fix(b, receiver, f"{el.label} ({forms[0]}, bond {b.name!r})")
    # 4. free bonds
    for b in graph.bonds:
        if b.name not in a.effort_to:
            a.fix(b, b.head, f"free bond {b.name!r}")
    _verify(graph, a)
    return Causality(effort_to=dict(a.effort_to), origin=dict(a.origin),
                     derivative=tuple(derivative))


def _verify(graph: BondGraph, a: _Assigner) -> None:
    for el in graph.elements.values():
        bonds = graph.bonds_of(el.name)
        at = [a.effort_to[b.name] == el.name for b in bonds]
        if isinstance(el, GY | MGY):
            ok = at[0] == at[1]
        elif isinstance(el, Zero | TF | MTF):
            ok = sum(at) == 1
        elif isinstance(el, One):
            ok = sum(not x for x in at) == 1
        else:
            continue
        if not ok:
            raise ModelError(f"graph {graph.name!r}: no consistent causality at "
                             f"{el.label} (bonds " + ", ".join(
                                 f"{b.name!r} ({a.why(b)})" for b in bonds) + ")")
