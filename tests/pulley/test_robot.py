"""Pulleys from the multibody model's gravity torque g(q) (planar6_ansaldo)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cdhr_design.models.robots import chain_of
from cdhr_design.params import load_robot
from cdhr_design.pulley import PulleySpecError, design_for_robot, gravity_torque_samples


def test_samples_are_g_of_q():
    chain = chain_of(load_robot("planar6_ansaldo"))
    pose = [-np.pi / 2, 0.3, 0.0, 0.1, 0.0, 0.0]
    th = np.array([-0.2, 0.1, 0.7])
    got = gravity_torque_samples("planar6_ansaldo", 2, pose, th)
    for a, g in zip(th, got, strict=True):
        q = np.array(pose)
        q[1] = a
        assert g == pytest.approx(chain.gravity_torque(q)[1], abs=1e-12)


def test_design_for_last_joint():
    """Joint 6, others horizontal: g_6 > 0 on +-pi/3, one pulley; designs verified."""
    rep = design_for_robot("planar6_ansaldo", 6, np.zeros(6))
    assert rep.robot.joint == 6 and rep.robot.pose == (0.0,) * 6
    assert rep.robot.theta_range == pytest.approx((-np.pi / 3, np.pi / 3))
    assert not rep.split.antagonistic and len(rep["convex"].pulleys) == 1
    for m in ("analytic", "convex", "refined"):
        assert rep[m].feasible
    ver = rep["convex"].verification
    peak = float(np.max(np.abs(ver.desired)))
    assert rep["convex"].max_abs_error < 0.05 * peak          # 1.7 N m peak: 2.2 %
    assert rep["refined"].max_abs_error <= rep["convex"].max_abs_error
    doc = json.loads(rep.to_json())
    assert doc["robot"]["joint"] == 6 and doc["robot"]["robot"] == "planar6_ansaldo"


def test_sign_change_gives_antagonistic_pair():
    """Joint 2 with joint 1 hanging down: g_2 changes sign at q2 = 0."""
    rep = design_for_robot("planar6_ansaldo", 2, [-np.pi / 2, 0, 0, 0, 0, 0],
                           methods=("convex",), spring_catalogue=[5e4, 1e5, 2e5])
    assert rep.split.antagonistic and len(rep["convex"].pulleys) == 2
    assert rep.spec.stiffness in (5e4, 1e5, 2e5)
    assert rep["convex"].feasible


def test_bad_robot_inputs():
    with pytest.raises(ValueError, match="joint"):
        design_for_robot("planar6_ansaldo", 7, np.zeros(6))
    with pytest.raises(PulleySpecError, match="theta_range"):
        design_for_robot("planar6_ansaldo", 6, np.zeros(6), theta_range=(1.0, 0.5))
    with pytest.raises(PulleySpecError, match="too weak"):
        design_for_robot("planar6_ansaldo", 1, np.zeros(6), stiffness=100.0)
