"""A bond graph: elements joined by power bonds, built in Python or loaded from TOML
(:mod:`.textformat`).

A :class:`Bond` points its half-arrow from ``tail`` to ``head``: the power ``e f`` is
positive when it flows that way. Build a graph with :meth:`BondGraph.add` and
:meth:`BondGraph.connect`, then ask for its causality (:mod:`.causality`) and its
state equations as a :class:`~cdhr_design.models.system.System` (:mod:`.equations`)::

    g = BondGraph("msd")
    g.add(Se("F"), One("v"), I("m", 2.0), C("k", 1e-3), R("b", 5.0))
    for a, b in (("F", "v"), ("v", "m"), ("v", "k"), ("v", "b")):
        g.connect(a, b)
    sys = g.system()          # states m.p [N s], k.q [m]; input F [N]
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ...errors import InputError, ModelError
from ..system import System
from .causality import Causality, assign_causality
from .elements import Element
from .equations import state_equations

__all__ = ["Bond", "BondGraph"]


@dataclass(frozen=True)
class Bond:
    """A power bond, power positive from ``tail`` to ``head`` (element names); a
    multi-bond of ``size`` n carries n efforts and n flows (power e . f)."""

    name: str
    tail: str
    head: str
    size: int = 1

    def other(self, element: str) -> str:
        """The element at the other end from ``element``."""
        return self.head if element == self.tail else self.tail

    def sign(self, element: str) -> int:
        """+1 if the half-arrow points into ``element``, -1 if out of it."""
        return 1 if element == self.head else -1


class BondGraph:
    """Elements and bonds; see the module docstring.

    Parameters
    ----------
    name : str
        The graph's name (the System's name).
    """

    def __init__(self, name: str = "bondgraph"):
        self.name = name
        self.elements: dict[str, Element] = {}
        self.bonds: list[Bond] = []
        #: optional drawing positions, element name -> (x, y)
        self.positions: dict[str, tuple[float, float]] = {}

    def __repr__(self) -> str:
        return (f"BondGraph({self.name!r}, {len(self.elements)} elements, "
                f"{len(self.bonds)} bonds)")

    # -- building ----------------------------------------------------------------------
    def add(self, *elements: Element) -> BondGraph:
        """Add elements (names unique); returns the graph."""
        for el in elements:
            if not isinstance(el, Element):
                raise InputError(f"graph {self.name!r}: {el!r} is not a bond-graph element")
            if el.name in self.elements:
                raise InputError(f"graph {self.name!r}: element name {el.name!r} repeated")
            self.elements[el.name] = el
        return self

    def connect(self, tail: str, head: str, name: str | None = None, *,
                size: int = 1) -> Bond:
        """Bond ``tail`` -> ``head`` (power positive that way) of ``size`` components (a
        multi-bond if > 1); ``name`` defaults to ``"b<k>"``. Returns the bond."""
        if isinstance(size, bool) or not isinstance(size, int) or size < 1:
            raise InputError(f"graph {self.name!r}: bond {tail} -> {head}: size must be "
                             f"an integer >= 1, got {size!r}")
        for end in (tail, head):
            if end not in self.elements:
                raise InputError(f"graph {self.name!r}: bond {tail} -> {head}: unknown "
                                 f"element {end!r}")
        if tail == head:
            raise InputError(f"graph {self.name!r}: bond {tail} -> {head} joins an "
                             "element to itself")
        name = name or f"b{len(self.bonds) + 1}"
        if any(b.name == name for b in self.bonds) or "." in name:
            raise InputError(f"graph {self.name!r}: bond name {name!r} repeated or has '.'")
        bond = Bond(name, tail, head, size)
        self.bonds.append(bond)
        return bond

    # -- queries -----------------------------------------------------------------------
    def bonds_of(self, element: str) -> list[Bond]:
        """The bonds attached to ``element``, in the order they were made."""
        return [b for b in self.bonds if element in (b.tail, b.head)]

    def bond(self, name: str) -> Bond:
        """The bond called ``name``."""
        for b in self.bonds:
            if b.name == name:
                return b
        raise KeyError(f"graph {self.name!r} has no bond {name!r}")

    def check(self) -> None:
        """Raise :class:`ModelError` if an element has the wrong number of bonds."""
        if not self.bonds:
            raise ModelError(f"graph {self.name!r} has no bonds")
        for el in self.elements.values():
            n = len(self.bonds_of(el.name))
            if el.ports is None and n == 0:
                raise ModelError(f"graph {self.name!r}: {el.label} has no bond")
            if el.ports is not None and n != el.ports:
                raise ModelError(f"graph {self.name!r}: {el.label} has {n} bonds; it "
                                 f"takes exactly {el.ports}")
            sizes = {b.name: b.size for b in self.bonds_of(el.name)}
            if el.ports != 2 and len(set(sizes.values())) > 1:
                raise ModelError(f"graph {self.name!r}: {el.label} joins bonds of "
                                 f"different sizes {sizes}")
            want = el.size() if hasattr(el, "size") else None
            if want is not None and set(sizes.values()) != {want}:
                raise ModelError(f"graph {self.name!r}: {el.label} has {want} parameter "
                                 f"values but its bond sizes are {sizes}")

    def causality(self) -> Causality:
        """The causal strokes by sequential causality assignment (:mod:`.causality`)."""
        self.check()
        return assign_causality(self)

    def system(self) -> System:
        """The explicit state equations as a System (:mod:`.equations`)."""
        return state_equations(self, self.causality())

    # -- picture (text: :func:`.textformat.dumps` / :func:`.textformat.load`) ------
    def plot(self, path: str | Path | None = None, *, ax=None):
        """Draw the graph with half-arrows and causal strokes (matplotlib); returns the
        Figure, saved to ``path`` if given."""
        from ...plotting.bondgraph import plot_bond_graph

        return plot_bond_graph(self, self.causality(), path=path, ax=ax)
