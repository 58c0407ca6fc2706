"""Power-port components and their checked assembly into a :class:`System`.

Conventions (the bond graph of Figs. 2.4, 2.7b, 2.9 in code):

- A :class:`Port` carries a pair (effort e, flow f) of equal size; the power
  ``e . f`` is counted **positive into** the component that owns the port.
- Causality: an ``"effort_in"`` port receives the effort and returns the flow (an
  inertia with integral causality); a ``"flow_in"`` port receives the flow and returns
  the effort (a compliance, a resistor).
- A bond joins one ``effort_in`` port with one ``flow_in`` port. Across a bond the
  effort is shared and the flows are opposite (``f_a = -f_b``), so the power leaving one
  component is the power entering the other: the bond is lossless by construction.
- Modulating *signals* (a joint angle read by a friction law, a cable force read by the
  screw-nut friction) are not power bonds: they are linked separately by name.
- External inputs (motor voltages, torque commands) enter through ``inputs``; the
  component states the power they supply.

Every component declares its stored energy H(x) and its dissipated power, so that
``dH/dt = sum(port powers) + supplied - dissipated`` holds identically; the assembled
System inherits the balance ``dH/dt = supplied - dissipated``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import casadi as ca

from ..errors import ModelError
from .system import System

CAUSALITIES = ("effort_in", "flow_in")


class AssemblyError(ModelError):
    """A bond or signal link is missing, doubled, or joins incompatible ports."""


@dataclass(frozen=True)
class Port:
    """A power port of a component.

    Attributes
    ----------
    name : str
        Port name, unique within its component.
    causality : str
        ``"effort_in"`` (receives effort, returns flow) or ``"flow_in"``.
    received : ca.SX
        Symbol (column, size n) of the variable the port receives.
    returned : ca.SX
        Expression (size n) of the conjugate variable the component returns.
    effort_unit, flow_unit : str
        SI units of effort and flow, e.g. ``"N"`` and ``"m/s"``.
    """

    name: str
    causality: str
    received: ca.SX
    returned: ca.SX
    effort_unit: str = ""
    flow_unit: str = ""

    @property
    def size(self) -> int:
        """Number of scalar bonds in the port."""
        return int(self.received.numel())

    @property
    def effort(self) -> ca.SX:
        """The effort at the port (received or returned)."""
        return self.received if self.causality == "effort_in" else self.returned

    @property
    def flow(self) -> ca.SX:
        """The flow at the port (received or returned)."""
        return self.returned if self.causality == "effort_in" else self.received

    @property
    def power(self) -> ca.SX:
        """Power into the component through this port [W]."""
        return ca.dot(self.effort, self.flow)


@dataclass(frozen=True)
class Component:
    """A subsystem: states, ports, external inputs, signals, energy and dissipation.

    Build components with :func:`component`, which checks the declaration.
    """

    name: str
    states: ca.SX
    state_names: tuple[str, ...]
    state_derivative: ca.SX
    energy: ca.SX
    dissipation: ca.SX
    ports: tuple[Port, ...] = ()
    inputs: ca.SX = field(default_factory=lambda: ca.SX(0, 1))
    input_names: tuple[str, ...] = ()
    supplied: ca.SX = field(default_factory=lambda: ca.SX(0))
    signal_inputs: tuple[tuple[str, ca.SX], ...] = ()
    signals: tuple[tuple[str, ca.SX], ...] = ()
    description: str = ""
    parameters: ca.SX = field(default_factory=lambda: ca.SX(0, 1))

    def port(self, name: str) -> Port:
        """The port called ``name``."""
        for p in self.ports:
            if p.name == name:
                return p
        raise AssemblyError(f"component {self.name!r} has no port {name!r} (ports: "
                            f"{', '.join(p.name for p in self.ports) or 'none'})")

    def signal(self, name: str) -> ca.SX:
        """The output signal called ``name``."""
        for n, expr in self.signals:
            if n == name:
                return expr
        raise AssemblyError(f"component {self.name!r} has no output signal {name!r} "
                            f"(signals: {', '.join(n for n, _ in self.signals) or 'none'})")

    def signal_input(self, name: str) -> ca.SX:
        """The symbol of the input signal called ``name``."""
        for n, sym in self.signal_inputs:
            if n == name:
                return sym
        raise AssemblyError(f"component {self.name!r} has no input signal {name!r} "
                            f"(inputs: {', '.join(n for n, _ in self.signal_inputs) or 'none'})")

    def symbols(self) -> list[ca.SX]:
        """All free symbols of the component, in a fixed order."""
        syms = [self.states, self.inputs]
        syms += [p.received for p in self.ports]
        syms += [s for _, s in self.signal_inputs]
        return syms

    def power_residual(self) -> ca.SX:
        """dH/dt - (port power + supplied - dissipated); identically zero if consistent."""
        dh = ca.dot(ca.gradient(self.energy, self.states), self.state_derivative) \
            if self.states.numel() else ca.SX(0)
        ports = sum((p.power for p in self.ports), ca.SX(0))
        return dh - (ports + self.supplied - self.dissipation)


def component(name: str, *, states: ca.SX | None = None, state_names: Sequence[str] = (),
              state_derivative: ca.SX | None = None, energy: ca.SX | float = 0.0,
              dissipation: ca.SX | float = 0.0, ports: Iterable[Port] = (),
              inputs: ca.SX | None = None, input_names: Sequence[str] = (),
              supplied: ca.SX | float = 0.0,
              signal_inputs: Iterable[tuple[str, ca.SX]] = (),
              signals: Iterable[tuple[str, ca.SX]] = (),
              description: str = "", parameters: ca.SX | None = None) -> Component:
    """Declare a component and check its consistency.

    ``parameters`` are symbols the expressions may depend on besides the component's own
    variables (model parameters left symbolic, e.g. a cable material to be sampled).

    Raises
    ------
    AssemblyError
        If sizes disagree, names repeat, or an expression depends on a symbol that is
        not one of the component's own states, inputs, received port variables or input
        signals.
    """
    states = ca.SX(0, 1) if states is None else states
    inputs = ca.SX(0, 1) if inputs is None else inputs
    xdot = ca.SX(0, 1) if state_derivative is None else state_derivative
    ports = tuple(ports)
    comp = Component(
        name=name, states=states, state_names=tuple(state_names), state_derivative=xdot,
        energy=ca.SX(energy), dissipation=ca.SX(dissipation), ports=ports, inputs=inputs,
        input_names=tuple(input_names), supplied=ca.SX(supplied),
        signal_inputs=tuple(signal_inputs), signals=tuple(signals),
        description=description,
        parameters=ca.SX(0, 1) if parameters is None else parameters)
    if "." in name or not name:
        raise AssemblyError(f"component name {name!r} must be non-empty without '.'")
    if len(comp.state_names) != states.numel() or xdot.numel() != states.numel():
        raise AssemblyError(f"component {name!r}: {states.numel()} states, "
                            f"{len(comp.state_names)} state names, {xdot.numel()} derivatives")
    if len(comp.input_names) != inputs.numel():
        raise AssemblyError(f"component {name!r}: {inputs.numel()} inputs but "
                            f"{len(comp.input_names)} input names")
    names = [p.name for p in ports]
    if len(set(names)) != len(names):
        raise AssemblyError(f"component {name!r}: repeated port names {names}")
    for p in ports:
        if p.causality not in CAUSALITIES:
            raise AssemblyError(f"component {name!r} port {p.name!r}: causality must be "
                                f"one of {CAUSALITIES}, got {p.causality!r}")
        if p.received.numel() != p.returned.numel() or not p.received.is_symbolic():
            raise AssemblyError(f"component {name!r} port {p.name!r}: the received "
                                "variable must be a symbol of the size of the returned one")
    free = ca.vertcat(*[ca.vec(s) for s in comp.symbols()])
    exprs = [xdot, comp.energy, comp.dissipation, comp.supplied]
    exprs += [p.returned for p in ports] + [s for _, s in comp.signals]
    allowed = set(_symbol_names(free)) | set(_symbol_names(ca.symvar(ca.vec(
        comp.parameters))) if comp.parameters.numel() else [])
    for e in exprs:
        extra = set(_symbol_names(ca.symvar(ca.vec(e)))) - allowed
        if extra:
            raise AssemblyError(f"component {name!r}: expression depends on foreign "
                                f"symbols {sorted(extra)}")
    return comp


def _symbol_names(syms) -> list[str]:
    if isinstance(syms, ca.SX):
        syms = [syms[i] for i in range(syms.numel())]
    return [s.name() for s in syms]


def _split(ref: str, what: str) -> tuple[str, str]:
    parts = ref.split(".")
    if len(parts) != 2 or not all(parts):
        raise AssemblyError(f"{what} {ref!r}: expected 'component.name'")
    return parts[0], parts[1]


def assemble(name: str, components: Sequence[Component],
             bonds: Iterable[tuple[str, str]],
             links: Iterable[tuple[str, str]] = ()) -> System:
    """Join components through power bonds and signal links into a :class:`System`.

    Parameters
    ----------
    name : str
        Name of the assembled system.
    components : sequence of Component
        The subsystems; their names must be unique.
    bonds : iterable of (str, str)
        Pairs ``("comp_a.port", "comp_b.port")``; one port must be ``effort_in`` and the
        other ``flow_in``, both of the same size. Every port must be in exactly one bond.
    links : iterable of (str, str)
        Signal links ``("source_comp.signal", "target_comp.signal_input")``. Every signal
        input must be linked exactly once.

    Returns
    -------
    System
        The state-space model with energy, supplied and dissipated power.

    Raises
    ------
    AssemblyError
        Naming the component and port (or signal) of an unconnected port, a port joined
        twice, an effort joined to a flow (equal causalities), a size mismatch, an unlinked
        signal input or an algebraic loop.
    """
    comps = {c.name: c for c in components}
    if len(comps) != len(components):
        raise AssemblyError(f"system {name!r}: repeated component names")
    used: dict[tuple[str, str], str] = {}
    subs_sym: list[ca.SX] = []
    subs_val: list[ca.SX] = []
    for a_ref, b_ref in bonds:
        a_c, a_p = _split(a_ref, "bond end")
        b_c, b_p = _split(b_ref, "bond end")
        for c, ref in ((a_c, a_ref), (b_c, b_ref)):
            if c not in comps:
                raise AssemblyError(f"bond {a_ref} -- {b_ref}: unknown component {c!r} in "
                                    f"{ref!r}")
        pa, pb = comps[a_c].port(a_p), comps[b_c].port(b_p)
        for key, ref in (((a_c, a_p), a_ref), ((b_c, b_p), b_ref)):
            if key in used:
                raise AssemblyError(f"port {ref} joined twice (with {used[key]} and "
                                    f"{b_ref if ref == a_ref else a_ref})")
        used[(a_c, a_p)] = b_ref
        used[(b_c, b_p)] = a_ref
        if pa.causality == pb.causality:
            gives = "flow" if pa.causality == "effort_in" else "effort"
            raise AssemblyError(
                f"bond {a_ref} -- {b_ref}: both ports are {pa.causality!r}: {a_ref} returns "
                f"a {gives} and {b_ref} expects an {'effort' if gives == 'flow' else 'flow'}"
                f" (a {gives} output cannot drive a{'n effort' if gives == 'flow' else ' flow'} "
                "input)")
        if pa.size != pb.size:
            raise AssemblyError(f"bond {a_ref} -- {b_ref}: sizes differ ({pa.size} vs "
                                f"{pb.size})")
        e_in, f_in = (pa, pb) if pa.causality == "effort_in" else (pb, pa)
        # shared effort, opposite flows
        subs_sym += [e_in.received, f_in.received]
        subs_val += [f_in.returned, -e_in.returned]
    for c in components:
        for p in c.ports:
            if (c.name, p.name) not in used:
                raise AssemblyError(f"system {name!r}: port {c.name}.{p.name} "
                                    f"({p.causality}) is not connected")
    linked: set[tuple[str, str]] = set()
    for src_ref, dst_ref in links:
        s_c, s_n = _split(src_ref, "signal source")
        d_c, d_n = _split(dst_ref, "signal target")
        for c in (s_c, d_c):
            if c not in comps:
                raise AssemblyError(f"link {src_ref} -> {dst_ref}: unknown component {c!r}")
        src = comps[s_c].signal(s_n)
        dst = comps[d_c].signal_input(d_n)
        if (d_c, d_n) in linked:
            raise AssemblyError(f"signal input {dst_ref} linked twice")
        if src.numel() != dst.numel():
            raise AssemblyError(f"link {src_ref} -> {dst_ref}: sizes differ "
                                f"({src.numel()} vs {dst.numel()})")
        linked.add((d_c, d_n))
        subs_sym.append(dst)
        subs_val.append(ca.reshape(src, dst.shape))
    for c in components:
        for n, _ in c.signal_inputs:
            if (c.name, n) not in linked:
                raise AssemblyError(f"system {name!r}: signal input {c.name}.{n} is not "
                                    "linked")
    sym = ca.vertcat(*[ca.vec(s) for s in subs_sym]) if subs_sym else ca.SX(0, 1)
    val = ca.vertcat(*[ca.vec(v) for v in subs_val]) if subs_val else ca.SX(0, 1)
    val = _resolve(sym, val, name)

    def close(expr: ca.SX) -> ca.SX:
        return ca.substitute(expr, sym, val) if sym.numel() else expr

    x = ca.vertcat(*[c.states for c in components])
    u = ca.vertcat(*[c.inputs for c in components])
    state_names = tuple(f"{c.name}.{s}" for c in components for s in c.state_names)
    input_names = tuple(f"{c.name}.{s}" for c in components for s in c.input_names)
    xdot = close(ca.vertcat(*[c.state_derivative for c in components]))
    energy = close(sum((c.energy for c in components), ca.SX(0)))
    dissipation = close(sum((c.dissipation for c in components), ca.SX(0)))
    supplied = close(sum((c.supplied for c in components), ca.SX(0)))
    outputs: dict[str, ca.SX] = {}
    for c in components:
        for n, expr in c.signals:
            outputs[f"{c.name}.{n}"] = close(expr)
        for p in c.ports:
            outputs[f"{c.name}.{p.name}.effort"] = close(p.effort)
            outputs[f"{c.name}.{p.name}.flow"] = close(p.flow)
    slices, start = {}, 0
    for c in components:
        n = int(c.states.numel())
        slices[c.name] = slice(start, start + n)
        start += n
    return System(name=name, x=x, u=u, state_names=state_names, input_names=input_names,
                  xdot=xdot, energy=energy, dissipation=dissipation, supplied=supplied,
                  outputs=outputs, component_states=slices,
                  components=tuple(c.name for c in components))


def _resolve(sym: ca.SX, val: ca.SX, name: str) -> ca.SX:
    """Substitute the received variables until none is left (or report a loop)."""
    if not sym.numel():
        return val
    for _ in range(int(sym.numel()) + 1):
        if not ca.depends_on(val, sym):
            return val
        val = ca.substitute(val, sym, val)
    left = [sym[i].name() for i in range(sym.numel()) if ca.depends_on(val, sym[i])]
    raise AssemblyError(f"system {name!r}: algebraic loop through {', '.join(left[:6])}")
