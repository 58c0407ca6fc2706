"""The one result protocol every tool speaks, and the one ``Check`` record.

A tool (a fit, an H∞ synthesis, an inner-loop design, a pulley design, a validation, a
robustness sweep, an IK plan, an OCP) returns a frozen dataclass that derives from
:class:`Result` and so answers the same questions:

``status``
    a :class:`Status`, machine-readable (``"passed"``, ``"failed"``, ``"solved"``,
    ``"infeasible"`` ...);
``passed``
    ``True`` when the tool delivered what was asked (every check met, or the solver
    solved);
``table()``
    what a person reads, one line per figure, each with its unit;
``to_dict()``
    the JSON-ready content (plain ``dict``/``list``/``float``/``str``; the keys are the
    CLI's JSON keys);
``to_json(path=None)``
    always the JSON text; with ``path`` also written there atomically;
``plot(path=None, ...)``
    the result's figure, drawn by a function of :mod:`cdhr_design.plotting` (imported when
    called, so computing never loads matplotlib).

The module imports only the standard library, numpy and :mod:`cdhr_design.fileio`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from enum import Enum, StrEnum
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError

__all__ = ["Check", "Result", "Status", "check_rows", "jsonable"]


class Status(StrEnum):
    """Machine-readable outcome of a tool, grouped by meaning.

    Success: ``PASSED`` (every requirement met), ``SOLVED`` (an optimisation reached its
    tolerance; no requirement attached), ``SOLVED_INACCURATE`` (the solver stopped at a
    reduced accuracy that the tool accepted and says so).
    The tool ran but did not deliver: ``FAILED`` (a requirement is not met; the checks
    say which), ``INFEASIBLE`` (the problem has no solution), ``SOLVER_ERROR`` (the solver
    stopped for another reason: iterations, numerics).
    """

    PASSED = "passed"
    SOLVED = "solved"
    SOLVED_INACCURATE = "solved_inaccurate"
    FAILED = "failed"
    INFEASIBLE = "infeasible"
    SOLVER_ERROR = "solver_error"

    @property
    def ok(self) -> bool:
        """The tool delivered (one of the success statuses)."""
        return self in (Status.PASSED, Status.SOLVED, Status.SOLVED_INACCURATE)



@dataclass(frozen=True)
class Check:
    """One requirement checked: what was required against what was achieved.

    Attributes
    ----------
    name : str
        The requirement as the dissertation or the tool names it (``"t_s,2%"``).
    required : float
        The limit, in ``unit``.
    achieved : float
        The figure reached, in ``unit``; NaN when it could not be computed (never passes).
    unit : str
        Unit of both numbers (``"-"`` for a ratio or a count).
    sense : {"<=", ">="}
        ``"<="``: passes when ``achieved <= required + slack`` (an error, a time, a
        peak); ``">="``: when ``achieved >= required - slack`` (a margin, a clearance).
    slack : float
        Absolute allowance in ``unit`` (a round-off guard), 0 by default.
    """

    name: str
    required: float
    achieved: float
    unit: str = "-"
    sense: str = "<="
    slack: float = 0.0

    def __post_init__(self) -> None:
        if self.sense not in ("<=", ">="):
            raise InputError(f"Check {self.name!r}: sense must be '<=' or '>=', "
                             f"got {self.sense!r}")

    @property
    def passed(self) -> bool:
        """``achieved`` is finite and on the right side of ``required`` (with ``slack``)."""
        a, r = float(self.achieved), float(self.required)
        if not math.isfinite(a):
            return False
        return a <= r + self.slack if self.sense == "<=" else a >= r - self.slack

    def to_dict(self) -> dict[str, Any]:
        """``{required, achieved, unit, sense, pass}`` (NaN as ``null``)."""
        return {"required": _num(self.required), "achieved": _num(self.achieved),
                "unit": self.unit, "sense": self.sense, "pass": self.passed}


def check_rows(checks, name_width: int = 24) -> list[str]:
    """Table lines of ``checks``: name, required, achieved, unit, pass."""
    rows = [f"{'':{name_width}s} {'required':>11s} {'achieved':>11s} {'unit':>5s}  pass"]
    rows += [f"{c.name:{name_width}s} {c.sense:>2s}{c.required:9.4g} {c.achieved:11.4g} "
             f"{c.unit:>5s}  {'yes' if c.passed else 'NO'}" for c in checks]
    return rows


class Result:
    """Base of every tool's result (see the module docstring for the protocol).

    A subclass provides ``status`` (a field or a property giving a :class:`Status`),
    ``table()`` and ``to_dict()``; ``passed`` and ``to_json`` follow from them.  A result
    that has a figure overrides ``plot``.
    """

    @property
    def passed(self) -> bool:
        """The tool delivered what was asked (``status.ok``)."""
        return Status(self.status).ok

    def table(self) -> str:                                      # pragma: no cover
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:                          # pragma: no cover
        raise NotImplementedError

    def to_json(self, path: str | Path | None = None, *, indent: int = 2) -> str:
        """The result as JSON text (:meth:`to_dict`, NaN and infinities as ``null``);
        written atomically to ``path`` too when one is given."""
        text = json.dumps(jsonable(self.to_dict()), indent=indent, allow_nan=False) + "\n"
        if path is not None:
            from .fileio import atomic_write_text

            atomic_write_text(path, text)
        return text

    def plot(self, path: str | Path | None = None, **kw: Any) -> Any:
        """The result's figure (saved to ``path`` if given)."""
        raise NotImplementedError(f"{type(self).__name__} has no figure")

    def __str__(self) -> str:
        return self.table()


def _num(x: Any) -> Any:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return x
    return v if math.isfinite(v) else None


def jsonable(obj: Any) -> Any:
    """``obj`` with numpy scalars and arrays, tuples, Paths, enums and dataclass-free
    containers turned into JSON types; non-finite floats become ``None``."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, Enum):
        return obj.value
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(float(obj)) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj
