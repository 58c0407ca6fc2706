"""Bond-graph elements: sources, storage, resistors, two-ports and junctions.

Every element has a ``name`` (unique in its graph, no ``'.'``) and a ``kind``. The
element's own variables are the effort ``e`` and the flow ``f`` with the power ``e f``
counted positive **into** the element (the bond's half-arrow pointing at it); a bond
drawn the other way flips the sign of the flow (see :mod:`.equations`).

Units are those of the domain the user draws in (SI): e.g. N and m/s, N m and rad/s,
V and A, Pa and m^3/s. The parameters below are stated for the mechanical translation
domain; the other domains follow by analogy.

Storage elements declare their energy (:meth:`C.energy`, :meth:`I.energy`), resistors
their dissipation ``e f``; the state of a C is its displacement q (integral of the
flow), of an I its momentum p (integral of the effort).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import ClassVar

import casadi as ca
import numpy as np

from ...errors import InputError

__all__ = ["C", "ELEMENT_KINDS", "GY", "I", "MGY", "MR", "MTF", "R", "TF", "Element", "One",
           "Se", "Sf", "Zero"]

#: a modulation law: named signals (the graph's states ``"elem.q"``/``"elem.p"``, its
#: inputs and the elements' external signals) -> the ratio as a CasADi expression
Modulation = Callable[[Mapping[str, ca.SX]], ca.SX]


def _external(label: str, pairs) -> tuple[tuple[str, ca.SX], ...]:
    """``(name, symbol)`` pairs of external modulating signals, checked."""
    out = []
    for item in pairs:
        try:
            name, sym = item
        except (TypeError, ValueError):
            raise InputError(f"{label}: external signals must be (name, CasADi symbol) "
                             f"pairs, got {item!r}") from None
        if not isinstance(name, str) or not name or not isinstance(sym, ca.SX) \
                or not sym.is_symbolic():
            raise InputError(f"{label}: external signal {name!r} must be a name and a "
                             "purely symbolic ca.SX")
        out.append((name, sym))
    return tuple(out)


def _positive(kind: str, name: str, what: str, value) -> float | tuple[float, ...]:
    """A positive finite number, or a tuple of them (one per component of a multi-bond)."""
    many = isinstance(value, list | tuple | np.ndarray)
    items = list(np.asarray(value).ravel()) if many else [value]
    out = []
    for v in items:
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise InputError(f"{kind} {name!r}: {what} must be a number or a list of "
                             f"numbers, got {value!r}") from None
        if not v > 0 or v == float("inf"):
            raise InputError(f"{kind} {name!r}: {what} must be finite and > 0, got "
                             f"{value!r}")
        out.append(v)
    if many and not out:
        raise InputError(f"{kind} {name!r}: {what} is an empty list")
    return tuple(out) if many else out[0]


def _dm(value) -> ca.DM:
    return ca.DM(list(value)) if isinstance(value, tuple) else ca.DM(value)


def _ratio(label: str, value) -> float | tuple:
    """A non-zero finite number, a list (a diagonal) or a list of rows (a matrix)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{label}: ratio must be a number, a list or a list of rows, got "
                         f"{value!r}") from None
    if arr.ndim > 2 or arr.size == 0 or not np.all(np.isfinite(arr)):
        raise InputError(f"{label}: ratio must be finite, a number, a list or a list of "
                         f"rows, got {value!r}")
    if arr.ndim == 0:
        if arr == 0:
            raise InputError(f"{label}: ratio must be non-zero, got {float(arr)}")
        return float(arr)
    if arr.ndim == 1:
        return tuple(float(v) for v in arr)
    return tuple(tuple(float(v) for v in row) for row in arr)


@dataclass(frozen=True)
class Element:
    """Base of all elements. ``ports`` is the number of bonds the element takes (None:
    any number >= 1, the junctions)."""

    name: str
    kind: ClassVar[str] = ""
    ports: ClassVar[int | None] = 1

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name or "." in self.name:
            raise InputError(f"element name {self.name!r} must be a non-empty string "
                             "without '.'")

    @property
    def label(self) -> str:
        """``"kind 'name'"``, as error messages name the element."""
        return f"{self.kind} {self.name!r}"

    def parameters(self) -> dict:
        """The element's numeric parameters (what the TOML format writes)."""
        return {}


# -- sources -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Se(Element):
    """Effort source driven by the input ``input`` (effort, e.g. N or V)."""

    input: str = ""
    kind: ClassVar[str] = "Se"

    def __post_init__(self):
        super().__post_init__()
        if not self.input:
            object.__setattr__(self, "input", self.name)

    def parameters(self) -> dict:
        return {"input": self.input}


@dataclass(frozen=True)
class Sf(Element):
    """Flow source driven by the input ``input`` (flow out of the source, e.g. m/s)."""

    input: str = ""
    kind: ClassVar[str] = "Sf"

    def __post_init__(self):
        super().__post_init__()
        if not self.input:
            object.__setattr__(self, "input", self.name)

    def parameters(self) -> dict:
        return {"input": self.input}


# -- storage -----------------------------------------------------------------------------
@dataclass(frozen=True)
class _Storage(Element):
    """A storage element: linear (``value``) or nonlinear (``energy_law``: state ->
    stored energy, the constitutive law being its gradient)."""

    value: float | tuple[float, ...] | None = None
    energy_law: Callable[[ca.SX], ca.SX] | None = field(default=None, compare=False)
    state_var: ClassVar[str] = ""
    what: ClassVar[str] = ""

    def __post_init__(self):
        super().__post_init__()
        if (self.value is None) == (self.energy_law is None):
            raise InputError(f"{self.label}: give either the {self.what} or an energy law")
        if self.value is not None:
            object.__setattr__(self, "value", _positive(self.kind, self.name, self.what,
                                                        self.value))

    @property
    def linear(self) -> bool:
        """True for a linear element (a number, not a law)."""
        return self.energy_law is None

    def coefficient(self) -> ca.DM:
        """The constant parameter of a linear element (compliance or inertance; a
        column on a multi-bond with a list value)."""
        if self.value is None:
            raise InputError(f"{self.label}: a nonlinear element has no constant "
                             f"{self.what}")
        return _dm(self.value)

    def energy(self, state: ca.SX) -> ca.SX:
        """Stored energy [J] as a function of the state (q or p)."""
        if self.energy_law is not None:
            return ca.SX(self.energy_law(state))
        return ca.sum1(state**2 / (2 * _dm(self.value)))

    def law(self, state: ca.SX) -> ca.SX:
        """The co-energy variable (e of a C, f of an I): dH/d(state)."""
        if self.energy_law is None:
            return state / _dm(self.value)
        return ca.gradient(self.energy(state), state)

    def size(self) -> int | None:
        """Components the parameter fixes (None: any, a scalar parameter or a law)."""
        return len(self.value) if isinstance(self.value, tuple) else None

    def parameters(self) -> dict:
        return {} if self.value is None else {self.what: self.value}


@dataclass(frozen=True)
class C(_Storage):
    """Capacitance (a spring): state q [m], e = q / compliance; ``value`` is the
    compliance [m/N]. Nonlinear: ``energy_law(q)`` [J], e = dH/dq."""

    kind: ClassVar[str] = "C"
    state_var: ClassVar[str] = "q"
    what: ClassVar[str] = "compliance"


@dataclass(frozen=True)
class I(_Storage):  # noqa: E742 - the element's standard name
    """Inertance (a mass): state p [N s], f = p / inertance; ``value`` is the inertance
    [kg]. Nonlinear: ``energy_law(p)`` [J], f = dH/dp."""

    kind: ClassVar[str] = "I"
    state_var: ClassVar[str] = "p"
    what: ClassVar[str] = "inertance"


# -- resistor ----------------------------------------------------------------------------
@dataclass(frozen=True)
class R(Element):
    """Resistor: linear e = value f (``value`` the resistance [N s/m]; either causality),
    or nonlinear with ``law``: e = law(f) if ``form="resistance"``, f = law(e) if
    ``form="conductance"`` (then the element only accepts that causality). Dissipated
    power e f [W]."""

    value: float | tuple[float, ...] | None = None
    law: Callable[[ca.SX], ca.SX] | None = field(default=None, compare=False)
    form: str = "resistance"
    kind: ClassVar[str] = "R"

    def __post_init__(self):
        super().__post_init__()
        if self.form not in ("resistance", "conductance"):
            raise InputError(f"{self.label}: form must be 'resistance' or 'conductance', "
                             f"got {self.form!r}")
        if (self.value is None) == (self.law is None):
            raise InputError(f"{self.label}: give either the resistance or a law")
        if self.value is not None:
            object.__setattr__(self, "value", _positive("R", self.name, "resistance",
                                                        self.value))

    def causalities(self) -> tuple[str, ...]:
        """The causal forms the element accepts, preferred first."""
        return ("resistance", "conductance") if self.law is None else (self.form,)

    def effort(self, flow: ca.SX) -> ca.SX:
        """e(f), resistance causality."""
        return _dm(self.value) * flow if self.law is None else ca.SX(self.law(flow))

    def flow(self, effort: ca.SX) -> ca.SX:
        """f(e), conductance causality."""
        return effort / _dm(self.value) if self.law is None else ca.SX(self.law(effort))

    def size(self) -> int | None:
        """Components the parameter fixes (None: any)."""
        return len(self.value) if isinstance(self.value, tuple) else None

    def parameters(self) -> dict:
        return {} if self.value is None else {"resistance": self.value}


@dataclass(frozen=True)
class MR(Element):
    """Modulated resistor (a valve, a contact damper): the linear resistor eq. (2.5)
    with a conductance or a resistance set by the graph's signals, dissipating
    e f = G e^2 (or R f^2) [W].

    - ``form="conductance"`` (default): f = G e with G = ``value`` * signals[``signal``]
      (e.g. a laminar valve Q = G_v u dp, ``value`` G_v [m^3/(s Pa)] and ``signal`` the
      opening u in [0, 1]) or G = ``law(signals)``; the element only accepts conductance
      causality (it receives the effort): a closed valve (G = 0) cannot be inverted.
    - ``form="resistance"``: e = R f with R = ``value`` * signals[``signal``] or
      ``law(signals)``; only resistance causality (it receives the flow).

    The signals are those of :class:`MTF` (states ``"elem.q"``/``"elem.p"``, inputs,
    ``external`` pairs). A ``signal`` that names no state and no source input becomes an
    input of the graph (a modulating input: it carries no power); ``inputs`` names such
    inputs a ``law`` reads. The modulus (G or R, 1x1 or one per component of a
    multi-bond) must be >= 0 for the element to be passive; the System's dissipation
    counts e f whatever its sign, so the power balance holds either way.
    """

    value: float | tuple[float, ...] | None = None
    signal: str = ""
    law: Modulation | None = field(default=None, compare=False)
    form: str = "conductance"
    inputs: tuple[str, ...] = ()
    external: tuple = field(default=(), compare=False)
    kind: ClassVar[str] = "MR"

    def __post_init__(self):
        super().__post_init__()
        if self.form not in ("resistance", "conductance"):
            raise InputError(f"{self.label}: form must be 'resistance' or 'conductance', "
                             f"got {self.form!r}")
        if (self.value is None) == (self.law is None):
            raise InputError(f"{self.label}: give either a {self.form} and a signal, or a "
                             "law")
        if self.value is not None:
            if not isinstance(self.signal, str) or not self.signal:
                raise InputError(f"{self.label}: signal must name the modulating signal "
                                 f"(a state 'elem.q' or an input), got {self.signal!r}")
            object.__setattr__(self, "value", _positive("MR", self.name, self.form,
                                                        self.value))
        elif not callable(self.law):
            raise InputError(f"{self.label}: law must be a callable signals -> {self.form}")
        ins = (self.inputs,) if isinstance(self.inputs, str) else tuple(self.inputs)
        if not all(isinstance(k, str) and k for k in ins):
            raise InputError(f"{self.label}: inputs must be signal names, got "
                             f"{self.inputs!r}")
        object.__setattr__(self, "inputs", ins)
        object.__setattr__(self, "external", _external(self.label, self.external))

    def causalities(self) -> tuple[str, ...]:
        """The one causal form the element accepts (its ``form``)."""
        return (self.form,)

    def signal_names(self) -> tuple[str, ...]:
        """The signals the element may add as inputs: ``signal`` or ``inputs``."""
        return (self.signal,) if self.value is not None else self.inputs

    def modulus(self, signals: Mapping[str, ca.SX]) -> ca.SX:
        """G [flow/effort] (conductance form) or R [effort/flow] (resistance form) as an
        expression of the signals."""
        if self.law is not None:
            return ca.SX(self.law(signals))
        return _dm(self.value) * signals[self.signal]

    def size(self) -> int | None:
        """Components the parameter fixes (None: any)."""
        return len(self.value) if isinstance(self.value, tuple) else None

    def parameters(self) -> dict:
        return {} if self.value is None else {self.form: self.value, "signal": self.signal}


# -- two-ports ---------------------------------------------------------------------------
@dataclass(frozen=True)
class TF(Element):
    """Transformer, port 1 the first bond attached, port 2 the second:
    e1 = ratio e2, f2 = ratio f1 (flows counted into port 1 and out of port 2).

    On multi-bonds the ratio may be a list (a diagonal) or a matrix M (rows, size
    n2 x n1): e1 = M^T e2, f2 = M f1; the causality receiving e1 needs M invertible."""

    ratio: float | tuple = 1.0
    kind: ClassVar[str] = "TF"
    ports: ClassVar[int | None] = 2

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "ratio", _ratio(self.label, self.ratio))

    def modulus(self, signals: Mapping[str, ca.SX]) -> ca.SX:
        """The ratio as an expression (constant here): 1x1, or the n2 x n1 matrix."""
        r = self.ratio
        if isinstance(r, tuple) and not isinstance(r[0], tuple):
            return ca.SX(ca.diag(ca.DM(list(r))))
        return ca.SX(ca.DM([list(row) for row in r])) if isinstance(r, tuple) else ca.SX(r)

    def parameters(self) -> dict:
        return {"ratio": self.ratio}


@dataclass(frozen=True)
class GY(TF):
    """Gyrator: e1 = ratio f2, e2 = ratio f1 (e.g. a DC motor, ratio k_m [N m/A]); on
    multi-bonds e1 = M^T f2, e2 = M f1."""

    kind: ClassVar[str] = "GY"


@dataclass(frozen=True)
class MTF(Element):
    """Modulated transformer: like :class:`TF` with ``law(signals)`` as the ratio, a
    CasADi expression (1x1 or n2 x n1) of the graph's states and inputs (e.g. a lever
    arm J_l(q)).

    ``external``: (name, symbol) pairs of signals from outside the graph the law may
    read (e.g. the joint angles q of the chain the graph is attached to); they join the
    signals under their names, and the graph as a component must receive them as
    ``signal_inputs`` of :func:`~.component.as_component` (the same pairs)."""

    law: Modulation | None = field(default=None, compare=False)
    external: tuple = field(default=(), compare=False)
    kind: ClassVar[str] = "MTF"
    ports: ClassVar[int | None] = 2

    def __post_init__(self):
        super().__post_init__()
        if not callable(self.law):
            raise InputError(f"{self.label}: law must be a callable signals -> ratio")
        object.__setattr__(self, "external", _external(self.label, self.external))

    def modulus(self, signals: Mapping[str, ca.SX]) -> ca.SX:
        """The ratio as an expression of the signals."""
        return ca.SX(self.law(signals))


@dataclass(frozen=True)
class MGY(MTF):
    """Modulated gyrator: like :class:`GY` with ``law(signals)`` as the ratio."""

    kind: ClassVar[str] = "MGY"


# -- junctions ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Zero(Element):
    """0-junction: common effort, flows sum to zero (power-in positive)."""

    kind: ClassVar[str] = "0"
    ports: ClassVar[int | None] = None

    @property
    def label(self) -> str:
        return f"0-junction {self.name!r}"


@dataclass(frozen=True)
class One(Element):
    """1-junction: common flow, efforts sum to zero (power-in positive)."""

    kind: ClassVar[str] = "1"
    ports: ClassVar[int | None] = None

    @property
    def label(self) -> str:
        return f"1-junction {self.name!r}"


#: element kind -> class (the TOML ``kind`` key)
ELEMENT_KINDS: dict[str, type[Element]] = {
    cls.kind: cls for cls in (Se, Sf, C, I, R, MR, TF, GY, MTF, MGY, Zero, One)}
