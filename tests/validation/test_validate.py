"""The closed-loop validator on the two-link rig: a working cascade, designs known to be
bad failing with the requirement named, and one-line errors on bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cdhr_design.params import ParameterError, load_robot
from cdhr_design.synthesis.export import state_space_json
from cdhr_design.validation.design import (
    CascadeDesign,
    InnerController,
    load_inner_controllers,
)
from cdhr_design.validation.hardware import HardwareModel, Sensors
from cdhr_design.validation.trajectory import JointTrajectory, TrajectoryError
from cdhr_design.validation.validator import ValidationError, validate

#: a short move (0 -> 0.1 rad) keeps the tests quick; the study runs Table 3.2's
SHORT = JointTrajectory(np.zeros(2), np.full(2, 0.1), 0.02, 0.01, hold=0.5, rest=4.0)


@pytest.fixture(scope="module")
def design(rig_design):
    """The rig's synthesised cascade (built once per session: tests/conftest.py)."""
    return rig_design


@pytest.fixture(scope="module")
def good(design):
    return validate(design, SHORT)


def test_cascade_holds_the_start_pose_and_stays_bounded(good):
    """Started at the static equilibrium under gravity, the loop holds it to within the
    encoder resolution while the reference waits; after the move it settles (residual
    vibration far below the 5e-4 rad limit); no saturation; force errors of a few N."""
    hold = good.phases["hold"]
    assert np.abs(good.q_ref[hold] - good.q[hold]).max() < 5 * 2 * np.pi / 2**18
    for nm in good.joint_names:
        assert good.value(f"residual vibration {nm}") < 1e-4
        assert good.value(f"saturation time {nm}") == 0.0
        assert good.value(f"peak current {nm}") < 1.0
        assert good.value(f"e_dF {nm} (acceleration)") < 30.0
    # the final error is stiction-limited (the actuators stick once the reference stops and
    # the soft outer loop of the printed reading tolerates it): tens of mrad, not more
    assert np.isfinite(good.q).all() and good.q[-1] == pytest.approx(SHORT.q1, abs=0.03)


def test_force_loop_tracks_the_reference_on_average(good):
    """Mean force error over the move is small against the dF the joints carry
    (gravity ~ 180 N on J5): the inner loop does its job."""
    move = good.phases["acceleration"] | good.phases["constant velocity"]
    err = good.dF_ref[move] - good.dF[move]
    assert np.abs(err.mean(axis=0)).max() < 0.05 * np.abs(good.dF[move]).mean()


def test_report_speaks_the_result_protocol(good, tmp_path):
    """The report's metrics are results.Check records; to_dict keeps the CLI's keys
    (value, limit, unit, pass under metrics); to_json is the JSON text (and the file)."""
    from cdhr_design.results import Check, Status

    m = good.metric("e_q J5 (final)")
    assert isinstance(m, Check) and m.unit == "rad" and m.sense == "<="
    assert m.achieved == good.value(m.name) and m.required == 1e-3
    with pytest.raises(KeyError):
        good.metric("no such metric")
    doc = good.to_dict()
    assert doc["metrics"][m.name] == {"value": m.achieved, "limit": m.required,
                                      "unit": "rad", "pass": m.passed}
    assert doc["passed"] is good.passed and doc["failing"] == [c.name for c in good.failing]
    text = good.to_json(tmp_path / "validation.json")
    assert json.loads(text)["metrics"][m.name]["limit"] == 1e-3
    assert (tmp_path / "validation.json").read_text() == text
    assert good.status is (Status.PASSED if all(c.passed for c in good.metrics)
                           else Status.FAILED)
    assert good.passed == good.status.ok


def test_inner_gain_times_ten_fails_and_names_it(design):
    """Ten times the inner gain: the J5 force loop goes into a limit cycle held by the
    driver's voltage limit -- named as saturation and residual vibration; CVODES gives up
    on the same run, which is reported as an unbounded loop."""
    bad_design = design.with_(inner=tuple(c.scaled(10.0) for c in design.inner))
    bad = validate(bad_design, SHORT)
    assert not bad.passed
    names = {m.name for m in bad.failing}
    assert {"saturation time J5", "residual vibration J5"} <= names
    assert bad.value("saturation time J5") > 0.2
    assert bad.value("peak voltage J5") == pytest.approx(48.0, rel=1e-6)
    ref = validate(bad_design, SHORT, engine="cvodes")
    assert not ref.passed and ref.failing[0].name.startswith("closed loop bounded")
    assert "stopped at t =" in ref.notes[0]


def test_no_gravity_compensation_fails_on_position(design):
    bad = validate(design.with_(gravity_compensation=False), SHORT)
    assert not bad.passed
    names = {m.name for m in bad.failing}
    assert "e_q J5 (acceleration)" in names
    assert bad.value("e_q J5 (acceleration)") > 10 * SHORT.amax   # the arm sags


def test_unreachable_trajectory_is_refused_before_simulating(design):
    fast = JointTrajectory(np.zeros(2), np.full(2, 0.5), 0.2, 0.1)
    with pytest.raises(ValidationError, match="J5 .* nominal speed"):
        validate(design, fast)
    with pytest.raises(TrajectoryError, match="q0 has 2 joints, q1 3"):
        JointTrajectory(np.zeros(2), np.zeros(3), 0.02, 0.01)


def test_controller_files_wrong_joint_or_rate(tmp_path, design):
    robot = load_robot("two_link_rig")
    k = design.inner[0]
    sys_ = discretise_like(k)
    good = {"robot": "planar6_ansaldo", "joint": 5, "discrete": state_space_json(sys_)}
    (tmp_path / "j5.json").write_text(json.dumps(good))
    (tmp_path / "j3.json").write_text(json.dumps({**good, "joint": 3}))
    with pytest.raises(ParameterError, match=r"j3.json: joint 3 is not a joint of "
                                             r"two_link_rig \(5, 6\)"):
        load_inner_controllers([tmp_path / "j3.json"], robot)
    inner = load_inner_controllers([tmp_path / "j5.json"], robot)
    with pytest.raises(ValueError, match=r"joints \[5\], expected one for each of \[5, 6\]"):
        CascadeDesign(robot=robot, inner=inner, outer=design.outer)
    slow = InnerController(6, k.A, k.B, k.C, k.D, 0.01, "j6 at 100 Hz")
    with pytest.raises(ValueError, match="sample time 0.01 s does not match the 200 Hz"):
        CascadeDesign(robot=robot, inner=(inner[0], slow), outer=design.outer)


def discretise_like(k: InnerController):
    import control

    return control.ss(k.A, k.B, k.C, k.D, k.dt)


def test_sensor_model_quantises_and_clips():
    robot = load_robot("two_link_rig")
    s = Sensors(HardwareModel(force_noise_N=0.0), robot, 1 / 200)
    f1, f2 = s.forces(np.array([100.0, 3000.0]), np.array([-5.0, 50.0]))
    lsb5 = 20.0 / 2**16 * 787.0                 # N per ADC step, joint 5 top sensor
    assert abs(f1[0] - 100.0) <= lsb5 / 2 + 1e-9
    assert f1[1] == 1250.0 and f2[0] == 0.0     # range of Table A.3 (1250 N on joint 6)
    q, qd = s.joints(np.array([1e-5, 0.1]), np.zeros(2))
    step = 2 * np.pi / 2**18
    assert np.allclose(q / step, np.round(q / step)) and q[0] == 0.0
    ideal = Sensors(HardwareModel.ideal(), robot, 1 / 200)
    assert ideal.forces(np.array([100.0, 3000.0]), np.zeros(2))[0][1] == 3000.0


def test_pulley_pair_in_the_loop_takes_the_gravity_load(design, good):
    """A pulley table equal to J5's gravity torque (J6 at 0): the cables no longer carry
    the ~180 N of gravity load, the loop still settles; a table that does not cover the
    move is refused naming the ranges."""
    from cdhr_design.models.robots import chain_of

    ch = chain_of(design.robot)
    theta = np.linspace(-0.2, 0.4, 121)
    tab = np.array([ch.gravity_torque([t, 0.0])[0] for t in theta])
    rep = validate(design.with_(pulleys={5: (theta, tab)}), SHORT)
    assert abs(rep.dF[:, 0].mean()) < 0.1 * abs(good.dF[:, 0].mean())
    assert rep.value("residual vibration J5") < 1e-4
    with pytest.raises(ValidationError, match=r"J5 covers \[-0.2, 0.05\] rad, the "
                                              r"trajectory moves J5 over \[0, 0.1\] rad"):
        validate(design.with_(pulleys={5: (theta[:51], tab[:51])}), SHORT)


def test_rodas3_engine_agrees_with_cvodes(design, good):
    """The default engine (whole run in CasADi, fixed-step RODAS3, 3 steps per period)
    against CVODES restarted every sample (rtol 1e-7): the tracking and force errors
    within 1.5 % (measured <= 0.8 %), the peaks of the fast electrical signals within 3 %
    (measured 0.1 %), the residual vibration (a few encoder steps) within 2e-5 rad, the
    joint angles within 1e-4 rad along the run."""
    ref = validate(design, SHORT, engine="cvodes")
    for m in good.metrics:
        if m.name.startswith("residual vibration"):
            assert m.achieved == pytest.approx(ref.value(m.name), abs=2e-5), m.name
        elif m.name.startswith("peak"):
            assert m.achieved == pytest.approx(ref.value(m.name), rel=0.03), m.name
        elif not m.name.startswith("saturation"):
            assert m.achieved == pytest.approx(ref.value(m.name), rel=0.015), m.name
    assert np.abs(good.q - ref.q).max() < 1e-4


def test_whole_run_equals_sample_by_sample(design):
    """simulate_sampled (one CasADi evaluation of the run) and the simulator's Python loop
    stepping the same controller Function and RODAS3 step give the same run."""
    from cdhr_design.models import robots
    from cdhr_design.simulation.sampled import simulate_sampled
    from cdhr_design.simulation.simulate import simulate
    from cdhr_design.validation.cascade import CascadeController

    robot = design.robot
    traj = JointTrajectory(np.zeros(2), np.full(2, 0.02), 0.02, 0.01, hold=0.2, rest=0.3,
                           settle_window=0.1)
    system = robots.build(robot, actuator="torque_mode", friction_law="karnopp",
                          voltage_limit=True, cable_damping_time=5e-4)
    from cdhr_design.validation.validator import rest_state

    x0, _ = rest_state(system, robot, np.zeros(2))
    ctrl = CascadeController(design, HardwareModel())
    loop = simulate(system, traj.duration, x0=x0, controller=ctrl, reference=traj.reference,
                    method="rodas3", substeps=2, outputs=["chain.q"])
    log_loop = ctrl.history()["command"]
    steps = len(loop.t) - 1
    t_k = np.arange(steps) / design.rate
    ctrl.reset()
    run = simulate_sampled(system, ctrl.function, traj.duration, x0=x0,
                           z0=ctrl.initial_state,
                           references=np.array([traj.reference(t) for t in t_k]),
                           exogenous=ctrl.noise(steps), measurements=ctrl.measurements,
                           substeps=2, outputs=["chain.q"])
    assert np.allclose(run.result.x, loop.x, rtol=1e-9, atol=1e-12)
    assert np.allclose(run.logs[:, -2:], log_loop, rtol=1e-9, atol=1e-12)


def test_vectorised_reference_equals_the_pointwise_one():
    """JointTrajectory.samples (used for whole runs) is reference(t) at every t, across
    all phases, and the trapezoid reaches q1 with zero velocity."""
    for traj in (JointTrajectory.table_3_2(), SHORT):
        t = np.arange(0.0, traj.duration, 1e-3)
        pointwise = np.array([traj.reference(tk) for tk in t])
        assert np.array_equal(traj.samples(t), pointwise)
        end = traj.samples([traj.duration])[0]
        assert np.allclose(end[:2], traj.q1) and np.allclose(end[2:], 0.0)


def test_symbolic_material_model_equals_the_numeric_one(design):
    """The shared model with the cable material left symbolic (what a Table A.2 sweep
    uses) has the same dynamics as the model built with the sample's numbers."""
    from cdhr_design.validation.montecarlo import apply_sample, draw_samples, nominal_robot
    from cdhr_design.validation.validator import plant_model

    plant = apply_sample(nominal_robot("two_link_rig"), draw_samples("two_link_rig", 1, seed=3)[0])
    assert plant.cable_material.K1 != design.robot.cable_material.K1
    numeric, none = plant_model(plant, voltage_limit=True, cable_damping_time=5e-4,
                                     pulleys=None, symbolic=False)
    assert none is None and numeric.parameters is None
    shared, values = plant_model(plant, voltage_limit=True, cable_damping_time=5e-4,
                                      pulleys=None)
    assert values[0] == plant.cable_material.K1
    x = np.linspace(0.1, 1.0, numeric.nx) * 1e-3
    u = np.array([0.01, -0.02])
    import casadi as ca

    f_shared = ca.Function("f", [shared.x, shared.u, shared.parameters],
                           [shared.xdot])
    assert np.allclose(np.asarray(f_shared(x, u, values)).ravel(), numeric.rhs(x, u),
                       rtol=1e-12, atol=1e-12)


def test_no_run_exceeds_the_drivers_current_limit(rig_design_riccati):
    """A torque-mode driver holds its current limit.  The rig with three times its inner
    gains (unstable, saturating): with 3 RODAS3 steps per period the fixed step stepped
    over the driver's voltage saturation and showed 27 A against 8.32 A; the validator
    now integrates such a run again with more steps, and the peak current is within the
    limit plus the current loop's overshoot (zero for Table A.4's gains) and agrees with
    CVODES within 5 %."""
    from cdhr_design.validation.validator import current_allowance

    d = rig_design_riccati      # synthesised_design("two_link_rig", synthesis="riccati")
    bad = d.with_(inner=tuple(c.scaled(3.0) for c in d.inner))
    move = JointTrajectory(np.zeros(2), np.full(2, 0.05), 0.02, 0.01, hold=0.5, rest=2.0,
                           settle_window=0.5)
    fixed = validate(bad, move)
    ref = validate(bad, move, engine="cvodes")
    allowed = current_allowance(bad.robot)
    peak = np.abs(fixed.current).max(axis=0)
    assert np.all(peak <= allowed)
    assert any("re-integrated with 12 RODAS3 steps" in n for n in fixed.notes)
    np.testing.assert_allclose(peak, np.abs(ref.current).max(axis=0), rtol=0.05)


def test_current_loop_overshoot_against_python_control():
    """The PI current loop's step overshoot equals python-control's step_info on the
    same loop (an underdamped set of gains; Table A.4's loop does not overshoot)."""
    import control

    from cdhr_design.models.actuator import current_loop_overshoot

    r, l_, kp, ki = 1.0, 1e-3, 0.5, 2e5
    tf = control.tf([kp, ki], [l_, r + kp, ki])
    ref = control.step_info(tf, T=np.linspace(0.0, 0.01, 100001))["Overshoot"] / 100.0
    assert ref > 0.1
    assert current_loop_overshoot(r, l_, kp, ki)[0] == pytest.approx(ref, rel=1e-3)
    robot = load_robot("two_link_rig")
    m, dr = robot.motor, robot.driver
    assert np.all(current_loop_overshoot(m.resistance, m.inductance, dr.kp, dr.ki) == 0.0)


def test_a_controller_file_names_the_robot_it_was_designed_for(tmp_path):
    import json as _json

    from cdhr_design.params import ParameterError, load_robot
    from cdhr_design.validation.design import load_inner_controllers

    doc = {"robot": "planar6_ansaldo", "joint": 5,
           "discrete": {"A": [[0.5]], "B": [[1.0]], "C": [[1.0]], "D": [[0.1]],
                        "dt_s": 0.005}}
    path = tmp_path / "j5.json"
    path.write_text(_json.dumps(doc))
    (c,) = load_inner_controllers([path], load_robot("two_link_rig"))
    assert c.designed_for == "planar6_ansaldo"
    path.write_text(_json.dumps({**doc, "joint": True}))
    with pytest.raises(ParameterError, match="joint True"):
        load_inner_controllers([path], load_robot("two_link_rig"))
    path.write_text(_json.dumps({**doc, "discrete": {**doc["discrete"], "A": [[float("nan")]]}}))
    with pytest.raises(ParameterError, match="finite"):
        load_inner_controllers([path], load_robot("two_link_rig"))


def test_hold_with_a_nearly_cancelled_integrator(design):
    """A controller whose zero nearly cancels its integrator (the whole-arm optimiser can
    leave one at z = 1 - 1e-6 with the state scaled badly; here 1 - 1e-8, which the
    least-squares solve of the whole steady-state system refused) still has the steady
    state e = 0, x on the integrator's direction: one step from it keeps x and outputs
    the command."""
    from dataclasses import replace

    from scipy.signal import zpk2ss

    from cdhr_design.validation.cascade import CascadeController

    a, b, c, d = zpk2ss([1 - 1e-8, 0.3], [1.0, 0.5], 2.0)
    tustin = InnerController(design.inner[0].joint, a, b, c, d, design.inner[0].dt, "test")
    near = replace(design, inner=(tustin,) + tuple(design.inner[1:]))
    ctrl = CascadeController(near)
    commands = np.array([-0.2059, 0.37])
    errors = ctrl.hold(commands)
    x = ctrl.initial_state[:2]
    assert errors[0] == 0.0
    np.testing.assert_allclose(a @ x + b[:, 0] * errors[0], x, rtol=1e-12)
    assert (c @ x + d[0, 0] * errors[0]).item() == pytest.approx(commands[0], rel=1e-7)


def test_hold_with_a_cancelled_integrator(design):
    """An integrator a zero cancels exactly (not seen at the output, as the whole-arm
    optimiser left J4 of the spatial arm with c_I ~ 5e-11): the hold is the other modes'
    steady state, and the controller run from it keeps its output at the command (1e-9)
    over 2000 samples with that constant error."""
    from dataclasses import replace

    from scipy.signal import zpk2ss

    from cdhr_design.validation.cascade import CascadeController

    a, b, c, d = zpk2ss([1.0, 0.3], [1.0, 0.5], 2.0)
    k = InnerController(design.inner[0].joint, a, b, c, d, design.inner[0].dt, "test")
    ctrl = CascadeController(replace(design, inner=(k,) + tuple(design.inner[1:])))
    commands = np.array([-0.2059, 0.37])
    errors = ctrl.hold(commands)
    assert errors[0] == pytest.approx(commands[0] / 2.8, rel=1e-9)   # K(1) = 2 * 0.7 / 0.5
    x = ctrl.initial_state[:2]
    for _ in range(2000):
        assert (c @ x + d[0, 0] * errors[0]).item() == pytest.approx(commands[0], rel=1e-9)
        x = a @ x + b[:, 0] * errors[0]
