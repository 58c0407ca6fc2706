"""The pulley results speak the result protocol (cdhr_design.results): status, passed,
table(), to_dict(), to_json(path=None) -> str."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cdhr_design.pulley import PulleySpecError, split_problem
from cdhr_design.results import Result, Status


def test_report_status_follows_the_methods(generic_report):
    """Generic torque (4.4.2): the analytic pair fails (curvature and regularity), the
    convex one is feasible; the report has a usable design, so it passed."""
    an, cv = generic_report["analytic"], generic_report["convex"]
    for r in (generic_report, an, cv, an.verification, cv.verification):
        assert isinstance(r, Result)
    assert an.status is Status.FAILED and not an.passed
    assert an.verification.status is Status.FAILED
    assert cv.status is Status.PASSED and cv.passed and cv.verification.passed
    assert generic_report.status is Status.PASSED and generic_report.passed
    table = generic_report.table()
    assert "analytic  infeasible (pulley 1 curvature" in table
    assert f"max |error| {cv.max_abs_error:.4g} N m" in table
    assert "infeasible" in an.verification.table()


def test_method_and_verification_json(generic_report, tmp_path):
    cv = generic_report["convex"]
    doc = json.loads(cv.to_json(tmp_path / "convex.json"))
    assert doc == json.loads((tmp_path / "convex.json").read_text())
    assert doc["feasible"] is True and doc["max_abs_error_Nm"] == cv.max_abs_error
    assert {"profile"} <= set(doc["pulleys"][0]) and "profile_m" not in doc["pulleys"][0]
    ver = json.loads(cv.verification.to_json())
    assert ver["status"] == "passed" and ver["max_abs_error_Nm"] == cv.max_abs_error
    assert np.allclose(ver["error_Nm"], cv.verification.error)
    assert len(ver["torque_Nm"]) == 2                  # antagonistic pair
    an = json.loads(generic_report["analytic"].verification.to_json())
    assert an["status"] == "failed" and an["max_abs_error_Nm"] is None
    assert {f["kind"] for f in an["failures"]} == {"curvature", "non_regular"}


def test_dense_document_on_request(pendulum_report):
    dense = json.loads(pendulum_report.to_json(points=True))
    small = json.loads(pendulum_report.to_json())
    p_dense = dense["designs"]["convex"]["pulleys"][0]
    p_small = small["designs"]["convex"]["pulleys"][0]
    assert len(p_dense["profile_m"]) == 2001 and "profile" not in p_dense
    assert "dense_points" in small and "dense_points" not in dense
    assert p_small["profile"]["samples"] == 101


def test_split_problem_is_public_and_names_the_field():
    from cdhr_design.pulley import load_spec

    spec = load_spec("generic")
    assert split_problem(spec) is None
    with pytest.raises(PulleySpecError, match=r"\[spring\] stiffness_N_m"):
        spec.with_(stiffness=10.0)         # validation runs split_problem: too weak


def test_bad_arguments_are_input_errors(pendulum_report):
    from cdhr_design.errors import InputError

    with pytest.raises(InputError, match="angle 9 rad was not verified"):
        pendulum_report["convex"].verification.error_at([9.0])
    with pytest.raises(InputError, match="samples must be >= 2"):
        pendulum_report["convex"].pulleys[0].profile_samples(1)
