"""Explicit state equations of a causal bond graph, as a :class:`System`.

Each bond b carries a symbol for its effort e_b and its flow f_b; the causality says
which end defines which, so every bond variable gets exactly one defining expression:

- Se: e = u; Sf: f = s u (u the flow out of the source);
- C (state q): e = phi(q), dq/dt = s f;  I (state p): f = s psi(p), dp/dt = e;
- R: e = phi_R(s f) (resistance causality) or f = s psi_R(e) (conductance);
- MR (modulated resistor): f = s G(signals) e (conductance form) or e = R(signals) s f
  (resistance form), the modulus an expression of the states, the inputs and the
  elements' external signals; a modulating input it names (a valve opening) is an input
  of the System that supplies no power;
- TF (e1 = n e2, f2 = n f1) and GY (e1 = r f2, e2 = r f1), port flows counted into
  port 1 and out of port 2;
- 0-junction: the efforts equal the one imposed, the flow of that bond closes
  sum s_i f_i = 0; 1-junction: the dual.

Here s = +1 if the bond's half-arrow points into the element, -1 otherwise (the
element's own flow is s f_b). The definitions are substituted into one another; what
is left is an algebraic loop (through resistors or free junction bonds), solved
symbolically when it is linear in the loop variables and refused otherwise.

A linear storage element in derivative causality (:attr:`.Causality.derivative`) has
no state: its co-energy variable g (the flow v = s f of an I, the effort e of a C) is set
by the junction structure as g(x) of the integral states, and its own law (I: e = m dv/dt;
C: s f = c de/dt) makes its other variable depend on xdot through dg/dt = (dg/dx) xdot;
a symbol for xdot is substituted and the resulting linear system solved for xdot
symbolically (the rigidly joined inertias lumped into one). Its energy (m v^2/2,
c e^2/2, as a function of x) is part of H, so the power balance holds. A g that depends
on an input (a flow source driving an inertia) is refused, naming the element and input.

The System has the states ``"elem.q"`` / ``"elem.p"`` (one per storage element in
integral causality, in the graph's order), the inputs named by the sources, the outputs
``"bond.effort"`` and ``"bond.flow"`` for every bond, the stored energy H, the dissipated
power (sum of e f over the resistors, modulated ones included) and the supplied power
(out of the sources). The inputs are the sources' inputs, then the modulating inputs of
the MR elements (in the graph's order).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ...errors import ModelError
from ..system import System
from .elements import GY, MGY, MR, MTF, TF, C, I, One, R, Se, Sf, Zero

if TYPE_CHECKING:
    from .causality import Causality
    from .graph import BondGraph

__all__ = ["state_equations"]


def state_equations(graph: BondGraph, causality: Causality) -> System:
    """The System of ``graph`` under ``causality`` (see the module docstring).

    Raises
    ------
    ModelError
        If an algebraic loop is nonlinear in its variables (naming the bonds), a
        modulation depends on something other than the states and inputs, or a storage
        element in derivative causality has its co-energy variable depend on an input
        (naming both) or makes the state equations nonlinear in xdot.
    """
    rx = causality.effort_to
    bonds = graph.bonds
    e = {b.name: ca.SX.sym(f"{b.name}.e", b.size) for b in bonds}
    f = {b.name: ca.SX.sym(f"{b.name}.f", b.size) for b in bonds}
    defs: dict[str, ca.SX] = {}     # bond symbol name -> expression

    def define(sym: ca.SX, expr) -> None:
        expr = ca.SX(expr)
        if expr.shape != sym.shape:
            raise ModelError(f"graph {graph.name!r}: bond variable {_key(sym)!r} has size "
                             f"{sym.numel()} but is given a {expr.shape} expression (a "
                             "parameter or law of the wrong size)")
        defs[_key(sym)] = expr

    def size(el) -> int:
        return graph.bonds_of(el.name)[0].size

    forced = {d[0]: d for d in causality.derivative}
    storage = [el for el in graph.elements.values()
               if isinstance(el, C | I) and el.name not in forced]
    rates: dict[str, tuple[ca.SX, ca.SX]] = {}   # derivative element -> (dg/dt sym, g)
    x_syms = {el.name: ca.SX.sym(f"{el.name}.{el.state_var}", size(el)) for el in storage}
    u_syms: dict[str, ca.SX] = {}
    for el in graph.elements.values():
        if isinstance(el, Se | Sf):
            if el.input in u_syms and u_syms[el.input].numel() != size(el):
                raise ModelError(f"graph {graph.name!r}: input {el.input!r} drives sources "
                                 "on bonds of different sizes")
            u_syms.setdefault(el.input, ca.SX.sym(el.input, size(el)))
    signals = {f"{k}.{graph.elements[k].state_var}": v for k, v in x_syms.items()}
    _modulating(graph, signals, u_syms, size)
    input_names = list(u_syms)
    signals.update(u_syms)
    _add_external(graph, signals)
    xdot: dict[str, ca.SX] = {}
    supplied, dissipated = ca.SX(0), ca.SX(0)

    for el in graph.elements.values():
        bl = graph.bonds_of(el.name)
        n = el.name
        if isinstance(el, Se | Sf):
            b = bl[0]
            s = b.sign(n)
            if isinstance(el, Se):
                define(e[b.name], u_syms[el.input])
            else:
                define(f[b.name], -s * u_syms[el.input])
            supplied += -s * ca.dot(e[b.name], f[b.name])
        elif isinstance(el, C | I) and n in forced:
            b = bl[0]
            rate = ca.SX.sym(f"{n}.rate", b.size)
            if isinstance(el, C):     # s f = c de/dt, g = e
                define(f[b.name], b.sign(n) * el.coefficient() * rate)
                rates[n] = (rate, e[b.name])
            else:                     # e = m dv/dt, g = v = s f
                define(e[b.name], el.coefficient() * rate)
                rates[n] = (rate, b.sign(n) * f[b.name])
        elif isinstance(el, C):
            b = bl[0]
            define(e[b.name], el.law(x_syms[n]))
            xdot[n] = b.sign(n) * f[b.name]
        elif isinstance(el, I):
            b = bl[0]
            define(f[b.name], b.sign(n) * el.law(x_syms[n]))
            xdot[n] = e[b.name]
        elif isinstance(el, R):
            b = bl[0]
            s = b.sign(n)
            if rx[b.name] == n:       # R receives the effort: conductance
                define(f[b.name], s * el.flow(e[b.name]))
            else:
                define(e[b.name], el.effort(s * f[b.name]))
            dissipated += s * ca.dot(e[b.name], f[b.name])
        elif isinstance(el, MR):
            b = bl[0]
            s = b.sign(n)
            g = el.modulus(signals)
            _check_modulus(graph, el, g, signals)
            if rx[b.name] == n:       # conductance: f = G e
                define(f[b.name], s * g * e[b.name])
            else:                     # resistance: e = R f
                define(e[b.name], g * s * f[b.name])
            dissipated += s * ca.dot(e[b.name], f[b.name])
        elif isinstance(el, TF | MTF):
            _two_port(graph, el, bl, rx, e, f, signals, define)
        elif isinstance(el, Zero):
            k = next(b for b in bl if rx[b.name] == n)
            others = [b for b in bl if b is not k]
            for b in others:
                define(e[b.name], e[k.name])
            define(f[k.name], -k.sign(n) * sum((b.sign(n) * f[b.name] for b in others),
                                               ca.SX.zeros(k.size)))
        elif isinstance(el, One):
            k = next(b for b in bl if rx[b.name] != n)
            others = [b for b in bl if b is not k]
            for b in others:
                define(f[b.name], f[k.name])
            define(e[k.name], -k.sign(n) * sum((b.sign(n) * e[b.name] for b in others),
                                               ca.SX.zeros(k.size)))

    syms = [v for b in bonds for v in (e[b.name], f[b.name])]
    missing = [_key(s) for s in syms if _key(s) not in defs]
    if missing:   # cannot happen for a causality from assign_causality
        raise ModelError(f"graph {graph.name!r}: bond variables {missing} are not defined "
                         "by the causality")
    sym = ca.vertcat(*syms)
    val = _resolve(graph.name, sym, ca.vertcat(*[defs[_key(s)] for s in syms]))
    offsets, k = {}, 0
    for b in bonds:
        offsets[b.name] = k
        k += 2 * b.size

    def close(expr):
        return ca.substitute(ca.SX(expr), sym, val)

    x = ca.vertcat(*[x_syms[el.name] for el in storage]) if storage else ca.SX(0, 1)
    u = ca.vertcat(*[u_syms[k] for k in input_names]) if input_names else ca.SX(0, 1)
    xd = close(ca.vertcat(*[xdot[el.name] for el in storage])) if storage \
        else ca.SX(0, 1)
    energy = sum((el.energy(x_syms[el.name]) for el in storage), ca.SX(0))
    if rates:
        xd, energy, val, closed = _derivative(graph, forced, rates, x, u_syms, xd,
                                              energy, val, close)
        supplied, dissipated = closed(supplied), closed(dissipated)
    else:
        supplied, dissipated = close(supplied), close(dissipated)
    outputs: dict[str, ca.SX] = {}
    for b in bonds:
        o = offsets[b.name]
        outputs[f"{b.name}.effort"] = val[o:o + b.size]
        outputs[f"{b.name}.flow"] = val[o + b.size:o + 2 * b.size]
    slices, start = {}, 0
    for el in storage:
        slices[el.name] = slice(start, start + size(el))
        start += size(el)
    return System(
        name=graph.name, x=x, u=u,
        state_names=tuple(nm for el in storage
                          for nm in _names(f"{el.name}.{el.state_var}", size(el))),
        input_names=tuple(nm for k in input_names
                          for nm in _names(k, int(u_syms[k].numel()))),
        xdot=xd, energy=energy, dissipation=dissipated, supplied=supplied,
        outputs=outputs, component_states=slices,
        components=tuple(el.name for el in storage))


def _derivative(graph, forced, rates, x, u_syms, xd, energy, val, close):
    """Lump the storage elements in derivative causality into the integral states:
    their co-energy g(x), dg/dt = (dg/dx) xdot substituted, the linear system solved
    for xdot. Returns xdot, H (their energy added), the bond values and a closing map."""
    names = list(rates)
    a = ca.vertcat(*[rates[n][0] for n in names])
    g = {n: close(rates[n][1]) for n in names}
    for n in names:
        el = graph.elements[n]
        what = "effort" if isinstance(el, C) else "flow"
        ins = [k for k, v in u_syms.items() if ca.depends_on(g[n], v)]
        if ins:
            raise ModelError(
                f"graph {graph.name!r}: {el.label} is in derivative causality on bond "
                f"{forced[n][1]!r} (forced by {forced[n][2]}) and its {what} depends on "
                f"the input(s) {ins}; not supported (the state equations would need the "
                "input's derivative: put a compliance or resistor between them)")
        if ca.depends_on(g[n], a):
            raise ModelError(
                f"graph {graph.name!r}: the {what} of {el.label} (derivative causality on "
                f"bond {forced[n][1]!r}) depends on another derivative-causal element's "
                "rate; not supported")
    gv = ca.vertcat(*[g[n] for n in names])
    nx = int(x.numel())
    xs = ca.SX.sym("xdot", nx)
    a_of_xs = ca.mtimes(ca.jacobian(gv, x), xs) if nx else ca.SX.zeros(a.shape)
    res = xs - ca.substitute(xd, a, a_of_xs)
    jac = ca.jacobian(res, xs)
    if ca.depends_on(jac, xs):
        raise ModelError(
            f"graph {graph.name!r}: the storage elements in derivative causality "
            f"{[graph.elements[n].label for n in names]} make the state equations "
            "nonlinear in the state derivatives; not supported")
    xd_sol = ca.solve(jac, -ca.substitute(res, xs, ca.SX.zeros(nx))) if nx \
        else ca.SX(0, 1)
    a_sol = ca.substitute(a_of_xs, xs, xd_sol)

    def closed(expr):
        return ca.substitute(close(expr), a, a_sol)

    for n in names:
        el = graph.elements[n]
        energy += ca.sum1(el.coefficient() * g[n]**2) / 2
    return xd_sol, energy, ca.substitute(val, a, a_sol), closed


def _key(sym: ca.SX) -> str:
    """The name of a (vector) symbol's first entry, unique per bond variable."""
    return sym[0].name()


def _names(base: str, n: int) -> list[str]:
    return [base] if n == 1 else [f"{base}[{i}]" for i in range(n)]


def _two_port(graph, el, bl, rx, e, f, signals, define) -> None:
    """TF/MTF: e1 = M^T e2, f2 = M f1; GY/MGY: e1 = M^T f2, e2 = M f1 (M 1x1 or
    n2 x n1; flows counted into port 1 and out of port 2)."""
    n = el.name
    b1, b2 = bl
    s1, s2 = b1.sign(n), b2.sign(n)
    m = el.modulus(signals)
    _check_modulus(graph, el, m, signals)
    n1, n2 = b1.size, b2.size
    if m.numel() != 1 and m.shape != (n2, n1):
        raise ModelError(f"graph {graph.name!r}: the ratio of {el.label} is {m.shape}, "
                         f"its bonds {b1.name!r}, {b2.name!r} need ({n2}, {n1})")
    if m.numel() == 1 and n1 != n2:
        raise ModelError(f"graph {graph.name!r}: {el.label} joins bonds of sizes {n1} and "
                         f"{n2}; give a ({n2}, {n1}) matrix ratio")
    scalar = m.numel() == 1

    def mul(v, transpose=False):
        return m * v if scalar else ca.mtimes(m.T if transpose else m, v)

    def div(v, transpose=False):
        if scalar:
            return v / m
        if n1 != n2:
            raise ModelError(f"graph {graph.name!r}: {el.label} has a non-square ratio "
                             f"({n2}, {n1}) and its causality needs the inverse")
        return ca.solve(m.T if transpose else m, v)

    f1_in, f2_out = s1 * f[b1.name], -s2 * f[b2.name]
    if isinstance(el, GY | MGY):
        if rx[b1.name] == n:          # receives both efforts
            define(f[b2.name], -s2 * div(e[b1.name], True))
            define(f[b1.name], s1 * div(e[b2.name]))
        else:                         # receives both flows
            define(e[b1.name], mul(f2_out, True))
            define(e[b2.name], mul(f1_in))
    elif rx[b2.name] == n:            # receives e2 and f1
        define(e[b1.name], mul(e[b2.name], True))
        define(f[b2.name], -s2 * mul(f1_in))
    else:                             # receives e1 and f2
        define(e[b2.name], div(e[b1.name], True))
        define(f[b1.name], s1 * div(f2_out))


def _modulating(graph: BondGraph, states: dict, u_syms: dict, size) -> None:
    """Add the MR elements' modulating inputs (a signal that is no state, no source input
    and no element's external signal) to ``u_syms``, sized like the element's bond."""
    external = {k for el in graph.elements.values() for k, _ in getattr(el, "external", ())}
    for el in graph.elements.values():
        if not isinstance(el, MR):
            continue
        for k in el.signal_names():
            if k in states or k in external:
                continue
            if k in u_syms:
                if u_syms[k].numel() not in (1, size(el)):
                    raise ModelError(f"graph {graph.name!r}: {el.label} reads the input "
                                     f"{k!r} of size {u_syms[k].numel()} on a bond of size "
                                     f"{size(el)}")
                continue
            u_syms[k] = ca.SX.sym(k, size(el))


def _add_external(graph: BondGraph, signals: dict) -> None:
    """The elements' external signals (MTF/MGY/MR ``external``) joined to ``signals``."""
    for el in graph.elements.values():
        for k, sym in getattr(el, "external", ()):
            have = signals.get(k)
            if have is None:
                signals[k] = sym
            elif not ca.is_equal(have, sym):
                raise ModelError(f"graph {graph.name!r}: {el.label}: external signal "
                                 f"{k!r} is already a state, an input or another "
                                 "element's external signal")


def _check_modulus(graph: BondGraph, el, m: ca.SX, signals: dict) -> None:
    allowed = {v[i].name() for v in signals.values() for i in range(v.numel())}
    extra = {s.name() for s in ca.symvar(m)} - allowed
    if extra:
        raise ModelError(f"graph {graph.name!r}: the ratio of {el.label} depends on "
                         f"{sorted(extra)}, not on the graph's states or inputs "
                         f"({', '.join(sorted(signals)) or 'none'})")


def _resolve(name: str, sym: ca.SX, val: ca.SX) -> ca.SX:
    """Substitute the definitions in dependency order; solve each algebraic loop (a
    strongly connected set of definitions) as a linear system, or refuse it.

    The dependencies come from one Jacobian sparsity; the definitions are closed level by
    level (a level: the components whose dependencies are all in earlier levels), one
    substitution per level, so the cost grows with the graph's depth, not its size."""
    n = int(sym.numel())
    sym_k, val_k = ca.vertsplit(sym), ca.vertsplit(val)
    rows, cols = ca.jacobian_sparsity(val, sym).get_triplet()
    deps: list[list[int]] = [[] for _ in range(n)]
    for r, c in zip(rows, cols, strict=True):
        deps[r].append(c)
    done: dict[int, ca.SX] = {}

    def closed(expr: ca.SX, used) -> ca.SX:
        used = sorted({j for j in used if j in done})
        if not used:
            return expr
        return ca.substitute(expr, ca.vertcat(*[sym_k[j] for j in used]),
                             ca.vertcat(*[done[j] for j in used]))

    comps, level = _levels(deps)
    for lev in range(int(level.max(initial=-1)) + 1):
        here = [comps[k] for k in np.flatnonzero(level == lev)]
        plain = [c[0] for c in here if len(c) == 1 and c[0] not in deps[c[0]]]
        if plain:
            out = closed(ca.vertcat(*[val_k[i] for i in plain]),
                         [j for i in plain for j in deps[i]])
            done.update(zip(plain, ca.vertsplit(out), strict=True))
        for comp in here:
            if len(comp) == 1 and comp[0] not in deps[comp[0]]:
                continue
            v_l = ca.vertcat(*[sym_k[i] for i in comp])
            g = closed(ca.vertcat(*[val_k[i] for i in comp]),
                       [j for i in comp for j in deps[i]])
            names = sorted({sym_k[i].name().rsplit(".", 1)[0] for i in comp})
            jac = ca.jacobian(v_l - g, v_l)
            if ca.depends_on(jac, v_l):
                raise ModelError(f"graph {name!r}: nonlinear algebraic loop through bonds "
                                 f"{names}; not supported (write a resistor law in the "
                                 "other form, or add a storage element)")
            sol = ca.solve(jac, ca.substitute(g, v_l, ca.SX.zeros(len(comp))))
            done.update(zip(comp, ca.vertsplit(sol), strict=True))
    return ca.vertcat(*[done[i] for i in range(n)])


def _levels(deps: list[list[int]]) -> tuple[list[list[int]], np.ndarray]:
    """Strongly connected components of the dependency graph (``deps[i]``: what
    definition i uses; scipy's strong components) and the level of each: 0 with no
    dependency outside itself, else 1 + the highest level it uses (the longest path in
    the condensation, an acyclic graph, by relaxation: at most its depth + 1 sweeps)."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    n = len(deps)
    if n == 0:
        return [], np.zeros(0, dtype=int)
    rows = np.repeat(np.arange(n), [len(d) for d in deps])
    cols = np.fromiter((j for d in deps for j in d), dtype=int, count=len(rows))
    graph = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    count, label = connected_components(graph, directed=True, connection="strong")
    src, dst = label[rows], label[cols]
    keep = src != dst
    src, dst = src[keep], dst[keep]
    level = np.zeros(count, dtype=int)
    for _ in range(count + 1):
        new = np.zeros(count, dtype=int)
        np.maximum.at(new, src, level[dst] + 1)
        if np.array_equal(new, level):
            break
        level = new
    comps: list[list[int]] = [[] for _ in range(count)]
    for i, c in enumerate(label):
        comps[c].append(i)
    return comps, level
