"""The parameter table rows (``cdhr params show``, the report's parameter table)."""

from __future__ import annotations

from cdhr_design import params
from cdhr_design.params.table import format_array, parameter_rows


def test_rows_carry_si_values_with_units():
    rows = {(r.section, r.name): r for r in parameter_rows(params.load_robot("planar6_ansaldo"))}
    ind = rows[("motor", "inductance")]
    assert ind.unit == "H" and ind.value.startswith("[0.001139, 0.000691,")  # Table A.4, mH
    assert rows[("kinematics", "convention")].unit == ""
    assert all(r.description for r in rows.values())


def test_values_have_significant_digits():
    assert format_array([640.675463, 7.285e-06, 18789.0, 0.0]) == \
        "[640.68, 7.285e-06, 18789, 0]"
    assert format_array([[1.0, 2.5], [0.136, 3e-3]], 3) == "[[1, 2.5], [0.136, 0.003]]"
    rows = {(r.section, r.name): r.value
            for r in parameter_rows(params.load_robot("two_link_rig"))}
    assert rows[("motor", "nominal_speed")] == "[640.68, 640.68]"       # 6118 rpm


def test_docstring_examples():
    import doctest

    from cdhr_design.params import table

    assert doctest.testmod(table).failed == 0
