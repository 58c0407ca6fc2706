"""The report's validation section (section 8) on its real inputs, with few samples: the
nominal and pulley runs, the closed-loop sweep, and the HTML that shows them."""

from __future__ import annotations

from types import SimpleNamespace

from cdhr_design.params import load_robot
from cdhr_design.report.compute import validation_runs
from cdhr_design.report.html import _validation_html


def test_validation_section_computes_and_renders(shared_results):
    """(The J5/J6 designs and the rig's arm design are shared with tests/synthesis/
    test_inner.py and the ch3 studies' tests: tests/conftest.py.)"""
    robot = load_robot("planar6_ansaldo")
    inner = tuple(shared_results.design_inner_loop(robot, j) for j in (5, 6))
    v = validation_runs(load_robot("two_link_rig"), inner, samples=4)
    nom, pul, cl = v["nominal"], v["with_pulley"], v["closed_loop_robustness"]
    assert cl.n == 4 and cl.n_failed == 0
    # the J5 pair takes the gravity load off the cables: less force in the loop
    assert abs(pul.dF[:, 0]).mean() < 0.5 * abs(nom.dF[:, 0]).mean()
    # the sweep's samples are the nominal design on perturbed cables: same order
    worst = cl.worst["e_q J5 (acceleration)"].value
    assert 0.5 < worst / nom.value("e_q J5 (acceleration)") < 2.0
    page = _validation_html(SimpleNamespace(validation=v))
    assert "Closed loop over the parameter uncertainty" in page
    assert "robustness_closed_loop.png" in page and "pass rate" in page
    # the rig's arm design passes the validator where B.13 as printed does not
    assert v["arm"].passed and v["arm_nominal"].passed and not nom.passed
    assert "The same move with the arm-designed cascade" in page
    assert "validation_rig_arm.png" in page
