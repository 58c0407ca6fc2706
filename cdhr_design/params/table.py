"""A parameter set as table rows: name, value in SI, unit and description per field.

Used by ``cdhr params show`` and the report's parameter table; needs only numpy.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from .schema import Robot, numeric_fields
from .units import label

__all__ = ["SECTIONS", "ParameterRow", "format_array", "parameter_rows"]

#: sections of a robot parameter set, in the order of the table
SECTIONS = ("kinematics", "links", "motor", "driver", "screw", "cables", "routing",
            "harmonic_friction", "bushing_friction", "force_sensors")


@dataclass(frozen=True, eq=False)
class ParameterRow:
    """One line of the parameter table.

    Parameters
    ----------
    section : str
        Section of the set (``motor``, ``cable_material``, ...).
    name : str
        Field name.
    value : str
        Value in SI, formatted with 5 significant digits.
    unit : str
        Unit label of the value (empty for text fields).
    description : str
        The field's documentation.
    """

    section: str
    name: str
    value: str
    unit: str
    description: str


def format_array(values, digits: int = 5) -> str:
    """Numbers as a bracketed list with ``digits`` significant digits each.

    Parameters
    ----------
    values : array_like
        Numbers in any unit (the caller says which).
    digits : int
        Significant digits.

    Returns
    -------
    str
        ``[640.68, 7.285e-06, 18789]``; nested lists for 2-D arrays, one line.

    Examples
    --------
    >>> format_array([640.675463, 7.285e-06, 18789.0, 0.0])
    '[640.68, 7.285e-06, 18789, 0]'
    """
    arr = np.asarray(values, dtype=float)
    text = np.array2string(arr, separator=", ", max_line_width=10**6,
                           formatter={"float_kind": lambda x: f"{x:.{digits}g}"})
    return text.replace("\n", "")


def parameter_rows(robot: Robot) -> tuple[ParameterRow, ...]:
    """The parameter set as table rows (values in SI with their units).

    Parameters
    ----------
    robot : Robot
        A loaded parameter set.

    Returns
    -------
    tuple of ParameterRow
        Every field that is set, section by section, then the cable material.
    """
    rows = []
    for section in SECTIONS:
        obj = getattr(robot, section)
        if obj is None:
            continue
        for f in fields(obj):
            value = getattr(obj, f.name)
            if value is None:
                continue
            if f in numeric_fields(type(obj)):
                arr = np.asarray(value, dtype=float)
                doc = f.metadata["doc"]
                if f.metadata["shape"] == "row_inertia":
                    arr = np.array([np.diag(m) for m in arr])
                    doc = "principal entries Ixx, Iyy, Izz of the inertia about the COM"
                text = format_array(arr)
                unit = label(f.metadata["quantity"])
                rows.append(ParameterRow(section, f.name, text, unit, doc))
            else:
                rows.append(ParameterRow(section, f.name, str(value), "", f.metadata["doc"]))
    mat = robot.cable_material
    for f in numeric_fields(type(mat)):
        value = getattr(mat, f.name)
        if value is not None:
            rows.append(ParameterRow("cable_material", f.name, f"{value:.5g}",
                                     label(f.metadata["quantity"]),
                                     f.metadata["doc"]))
    return tuple(rows)
