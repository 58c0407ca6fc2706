"""The OCP's reference carries the Robot object (not its name): a plan made for an edited
in-memory robot is optimised on that robot, and the OCP settings are one documented
dataclass whose keyword form keeps working."""

from __future__ import annotations

import json
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from cdhr_design.errors import InputError
from cdhr_design.models import robots
from cdhr_design.params import Robot, load_robot
from cdhr_design.results import Status
from cdhr_design.trajectory import (
    OcpSettings,
    load_scenario,
    plan_kinematic,
    plan_optimal,
    tracking_reference,
)
from cdhr_design.trajectory.closed_loop import ClosedLoopReplay
from cdhr_design.trajectory.ocp import TrackingReference

ROBOT = "two_link_rig"


def heavier(robot: Robot, factor: float = 2.0) -> Robot:
    """The same robot, same name, with every link ``factor`` times heavier."""
    return replace(robot, links=replace(robot.links, mass=robot.links.mass * factor))


def quintic(robot, duration=32.0, samples=201):
    chain = robots.chain_of(robot)
    t = np.linspace(0.0, duration, samples)
    s = t / duration
    pos = 10 * s**3 - 15 * s**4 + 6 * s**5
    vel = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    q0, dq = np.array([-0.3, 0.4]), np.array([0.4, -0.4])
    q, qd = q0 + np.outer(pos, dq), np.outer(vel, dq)
    ee = np.array([chain.frame_poses(qk)[-1][:3, 3] for qk in q])
    ev = np.gradient(ee, t, axis=0)
    return TrackingReference(name="quintic", robot=robot, t=t, q=q, qd=qd, ee=ee,
                             ee_velocity=ev)


def test_an_edited_robot_is_the_one_optimised_on(tmp_path):
    """Links twice as heavy (same name): the OCP's model is built from that object --
    its chain holds twice the gravity torque of the file's robot at the start pose
    (checked against the file's chain), and the optimal voltages differ from the plan
    for the file's robot."""
    file_robot = load_robot(ROBOT)
    edited = heavier(file_robot)
    ref = quintic(edited)
    assert ref.robot is edited
    res = plan_optimal(ref, intervals=10)
    assert res.model.robot_model.robot is edited
    q0 = ref.q[0]
    g_file = robots.chain_of(file_robot).gravity_torque(q0)
    g_model = res.model.robot_model.chain.gravity_torque(q0)
    np.testing.assert_allclose(g_model, 2.0 * g_file, rtol=1e-9)
    base = plan_optimal(quintic(file_robot), intervals=10)
    assert res.passed and base.passed
    assert np.max(np.abs(res.u - base.u)) > 0.1          # volts: another robot's plan
    # the result protocol: status, table, to_dict/to_json (one dict, one string), plot
    assert res.status is Status.SOLVED and res.status == "solved"
    assert f"IPOPT {res.solver_status}" in res.table() and str(res) == res.table()
    text = res.to_json(tmp_path / "ocp.json")
    assert isinstance(text, str) and json.loads(text) == json.loads(
        (tmp_path / "ocp.json").read_text())
    assert json.loads(text)["status"] == "solved" and json.loads(text)["robot"] == ROBOT
    assert res.plot(tmp_path / "ocp.png") is not None
    assert (tmp_path / "ocp.png").stat().st_size > 5_000


def test_tracking_reference_takes_the_plans_robot_object():
    """A kinematic plan made for an edited planar robot: the reference holds that very
    object; a name given to TrackingReference is loaded once into a Robot."""
    sc = load_scenario("manhole_inspection")
    edited = heavier(load_robot(sc.robot), 1.5)
    plan = plan_kinematic(sc, edited, dt=0.05)
    assert plan.robot is edited
    ref = tracking_reference(sc, plan, window=(0.0, 2.0))
    assert ref.robot is edited and ref.time_scaled(2.0).robot is edited
    by_name = replace(ref, robot=sc.robot)
    assert isinstance(by_name.robot, Robot) and by_name.robot.name == sc.robot
    with pytest.raises(InputError, match="q must be"):
        replace(ref, robot=load_robot(ROBOT))               # two joints for a six-joint path


def test_settings_and_keyword_options():
    """OcpSettings documents and checks every option; plan_optimal's keywords override
    it; an unknown keyword is an InputError naming it."""
    s = OcpSettings(method="multiple-shooting", intervals=20)
    assert s.with_(hold="linear").hold == "linear" and s.with_(hold="linear").intervals == 20
    for bad in ({"method": "pseudospectral"}, {"hold": "cubic"}, {"threads": 0},
                {"intervals": 0}, {"voltage_fraction": 1.5}, {"time_scale": -1.0}):
        with pytest.raises(InputError):
            OcpSettings(**bad)
    with pytest.raises(InputError, match="interval_count"):
        s.with_(interval_count=3)
    ref = quintic(load_robot(ROBOT))
    with pytest.raises(InputError, match="unknown OCP option"):
        plan_optimal(ref, s, interval_count=3)


def test_closed_loop_replay_speaks_the_result_protocol(tmp_path):
    """The replay's status follows the validator's report; to_dict carries the report's
    dict, to_json is its text."""
    t = np.linspace(0.0, 1.0, 11)
    ee = np.zeros((11, 3))
    dev = np.linspace(0.0, 1e-3, 11)
    for passed, status in ((True, Status.PASSED), (False, Status.FAILED)):
        report = SimpleNamespace(passed=passed, to_dict=lambda p=passed: {"passed": p})
        run = ClosedLoopReplay(t, ee, ee, dev, 5e-4, 1e-3, 1e-3, 1e-3, report,
                               source="kinematic plan")
        assert run.status is status and run.passed is passed
        doc = json.loads(run.to_json(tmp_path / "cl.json"))
        assert doc["validation"] == {"passed": passed} and doc["status"] == status.value
        assert doc["rms_deviation_m"] == pytest.approx(5e-4)
    assert "closed loop (kinematic plan)" in run.table()
    assert run.plot(tmp_path / "cl.png") is not None
