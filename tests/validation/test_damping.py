"""The cable-mode damping table speaks the result protocol: a table with no requirement,
solved when the robot was linearised; its JSON and its figure show every damping model."""

from __future__ import annotations

import json

import numpy as np

from cdhr_design.params import load_robot
from cdhr_design.results import Status
from cdhr_design.validation import CableModeDamping, cable_mode_damping


def test_cable_mode_damping_table_json_and_plot(tmp_path):
    rig = load_robot("two_link_rig")
    res = cable_mode_damping(rig, [-np.pi / 2, 0.0])
    assert isinstance(res, CableModeDamping)
    assert res.status is Status.SOLVED and res.passed and len(res.models) >= 2
    doc = json.loads(res.to_json(tmp_path / "damping.json"))
    assert doc["status"] == "solved" and doc["robot"] == "two_link_rig"
    assert [m["model"] for m in doc["models"]] == [m.model for m in res.models]
    assert doc["models"][0]["least_damping"] == res.models[0].least[0]
    assert res.models[0].model in res.table()
    res.plot(tmp_path / "damping.png")
    assert (tmp_path / "damping.png").stat().st_size > 0
    failed = CableModeDamping("x", np.zeros(2), (), (), "not linearised: no equilibrium")
    assert failed.status is Status.SOLVER_ERROR and not failed.passed
