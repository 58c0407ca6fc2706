"""The TOML text format of a bond graph.

::

    name = "msd"                       # the graph (System) name

    [elements.F]                       # one table per element, keyed by its name
    kind = "Se"                        # Se Sf C I R MR TF GY 0 1
    input = "F"                        # Se, Sf: the input's name (default: the element's)

    [elements.v]
    kind = "1"

    [elements.m]
    kind = "I"
    inertance = 2.0                    # I [kg]; C: compliance [m/N]; R: resistance
                                       # [N s/m]; TF, GY: ratio
    pos = [1.0, 1.0]                   # optional drawing position

    [elements.valve]                   # a modulated resistor (MR): a laminar valve
    kind = "MR"
    conductance = 3e-12                # G [flow/effort, m^3/(s Pa)]: f = G signal e
    signal = "valve"                   # the opening u in [0, 1]: a new input of the
                                       # graph, or a state "elem.q" / a source input
    # resistance = R                   # instead: e = R signal f (resistance form)

    [[bonds]]                          # power positive from -> to
    from = "F"
    to = "v"
    name = "b1"                        # optional (default b<k>)
    size = 1                           # optional: a multi-bond of n components

Parameters of elements on multi-bonds may be lists (one value per component); a TF or
GY ratio a list (a diagonal) or a list of rows (a matrix).

An MR takes exactly one of ``conductance`` (it then accepts only conductance causality:
it receives the effort) and ``resistance`` (only resistance causality), and a ``signal``;
``dumps`` writes it back the same way. Nonlinear and modulated elements with a CasADi law
(R, C, I with a law; MTF, MGY; an MR with a law) are built in Python only. Errors are
one-line :class:`InputError` naming the file and the key (``msd.toml: elements.m.kind:
...``).
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from ...errors import InputError
from .elements import ELEMENT_KINDS, MR, Element, Se, Sf
from .graph import BondGraph

__all__ = ["dumps", "load", "loads"]

#: kind -> the parameter keys the text format accepts (all required but ``input``)
_KEYS = {"Se": ("input",), "Sf": ("input",), "C": ("compliance",), "I": ("inertance",),
         "R": ("resistance",), "MR": ("conductance", "resistance", "signal"),
         "TF": ("ratio",), "GY": ("ratio",), "0": (), "1": ()}
_ARG = {"compliance": "value", "inertance": "value", "resistance": "value",
        "ratio": "ratio", "input": "input"}


def load(path: str | Path) -> BondGraph:
    """Load a bond graph from the TOML file ``path`` (see the module docstring)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from None
    return loads(text, source=str(path))


def loads(text: str, *, source: str = "<string>") -> BondGraph:
    """Parse a bond graph from TOML text; ``source`` names it in messages."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{source}: not valid TOML ({exc})") from None

    def bad(key: str, msg: str) -> InputError:
        return InputError(f"{source}: {key}: {msg}")

    unknown = set(data) - {"name", "elements", "bonds"}
    if unknown:
        raise bad(sorted(unknown)[0], "unknown key (expected name, elements, bonds)")
    graph = BondGraph(str(data.get("name", Path(source).stem)))
    elements = data.get("elements", {})
    if not isinstance(elements, dict) or not elements:
        raise bad("elements", "expected a table of element tables")
    for name, spec in elements.items():
        key = f"elements.{name}"
        if not isinstance(spec, dict):
            raise bad(key, "expected a table")
        kind = spec.get("kind")
        if kind not in _KEYS:
            hint = " (built in Python only)" if kind in ELEMENT_KINDS else ""
            raise bad(f"{key}.kind", f"unknown element kind {kind!r}{hint} (expected one "
                      f"of {', '.join(_KEYS)})")
        allowed = set(_KEYS[kind]) | {"kind", "pos"}
        for k in spec:
            if k not in allowed:
                raise bad(f"{key}.{k}", f"unknown key for a {kind} element (expected "
                          f"{', '.join(sorted(allowed))})")
        if kind == "MR":
            graph.add(_modulated_resistor(name, spec, key, bad))
            _position(graph, name, spec, key, bad)
            continue
        args = {}
        for k in _KEYS[kind]:
            if k in spec:
                args[_ARG[k]] = spec[k]
            elif k != "input":
                raise bad(f"{key}.{k}", f"missing (a {kind} element needs it)")
        try:
            graph.add(ELEMENT_KINDS[kind](name, **args))
        except InputError as exc:
            raise bad(f"{key}.{_KEYS[kind][0] if _KEYS[kind] else 'kind'}",
                      str(exc)) from None
        _position(graph, name, spec, key, bad)
    bonds = data.get("bonds", [])
    if not isinstance(bonds, list):
        raise bad("bonds", "expected an array of tables [[bonds]]")
    for i, spec in enumerate(bonds):
        key = f"bonds[{i}]"
        if not isinstance(spec, dict):
            raise bad(key, "expected a table")
        for k in spec:
            if k not in ("from", "to", "name", "size"):
                raise bad(f"{key}.{k}", "unknown key (expected from, to, name, size)")
        for k in ("from", "to"):
            if k not in spec:
                raise bad(f"{key}.{k}", "missing")
            if spec[k] not in graph.elements:
                raise bad(f"{key}.{k}", f"unknown element {spec[k]!r}")
        try:
            graph.connect(spec["from"], spec["to"], spec.get("name"),
                          size=spec.get("size", 1))
        except InputError as exc:
            raise bad(key, str(exc)) from None
    return graph


def _position(graph: BondGraph, name: str, spec: dict, key: str, bad) -> None:
    if "pos" in spec:
        pos = spec["pos"]
        if not (isinstance(pos, list) and len(pos) == 2
                and all(isinstance(p, int | float) for p in pos)):
            raise bad(f"{key}.pos", f"expected [x, y], got {pos!r}")
        graph.positions[name] = (float(pos[0]), float(pos[1]))


def _modulated_resistor(name: str, spec: dict, key: str, bad) -> MR:
    """An MR from its table: exactly one of conductance / resistance, and a signal."""
    given = [k for k in ("conductance", "resistance") if k in spec]
    if not given:
        raise bad(f"{key}.conductance", "missing (an MR element needs conductance or "
                  "resistance)")
    if len(given) == 2:
        raise bad(f"{key}.resistance", "an MR element takes conductance or resistance, "
                  "not both")
    form = given[0]
    if "signal" not in spec:
        raise bad(f"{key}.signal", "missing (an MR element needs the name of its "
                  "modulating signal)")
    if not isinstance(spec["signal"], str) or not spec["signal"]:
        raise bad(f"{key}.signal", f"expected a signal name, got {spec['signal']!r}")
    try:
        return MR(name, spec[form], signal=spec["signal"], form=form)
    except InputError as exc:
        raise bad(f"{key}.{form}", str(exc)) from None


def _value(v) -> str:
    if isinstance(v, tuple | list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return repr(float(v))


def _quote_key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else _value(k)


def dumps(graph: BondGraph) -> str:
    """The graph as TOML text (linear elements only; see the module docstring)."""
    lines = [f"name = {_value(graph.name)}", ""]
    for el in graph.elements.values():
        _check_writable(graph, el)
        lines.append(f"[elements.{_quote_key(el.name)}]")
        lines.append(f"kind = {_value(el.kind)}")
        for k, v in el.parameters().items():
            lines.append(f"{k} = {_value(v)}")
        if el.name in graph.positions:
            x, y = graph.positions[el.name]
            lines.append(f"pos = [{float(x)!r}, {float(y)!r}]")
        lines.append("")
    for b in graph.bonds:
        lines += ["[[bonds]]", f"from = {_value(b.tail)}", f"to = {_value(b.head)}",
                  f"name = {_value(b.name)}"] + ([f"size = {b.size}"] if b.size > 1 else [])
        lines.append("")
    return "\n".join(lines)


def _check_writable(graph: BondGraph, el: Element) -> None:
    if el.kind not in _KEYS:
        raise InputError(f"graph {graph.name!r}: {el.label} has a Python law and cannot "
                         "be written in the text format")
    if not isinstance(el, Se | Sf) and _KEYS[el.kind] and not el.parameters():
        raise InputError(f"graph {graph.name!r}: {el.label} has a Python law and cannot "
                         "be written in the text format")
