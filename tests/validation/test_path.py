"""A sampled joint path as a validation reference, and a plan followed in closed loop."""

from __future__ import annotations

import numpy as np
import pytest

from cdhr_design.models.robots import chain_of
from cdhr_design.params import load_robot
from cdhr_design.trajectory.closed_loop import closed_loop_replay
from cdhr_design.trajectory.ocp import TrackingReference
from cdhr_design.validation.trajectory import JointTrajectory, PathTrajectory, TrajectoryError
from cdhr_design.validation.validator import validate

MOVE = JointTrajectory(np.zeros(2), np.array([0.1, -0.05]), 0.02, 0.01, hold=0.0, rest=0.01,
                       settle_window=0.005)


def _as_path(traj: JointTrajectory, **kw) -> PathTrajectory:
    t = np.arange(0.0, traj.move_time + 1e-9, 0.05)
    ref = traj.samples(t)
    return PathTrajectory(t, ref[:, :2], ref[:, 2:4], **kw)


@pytest.fixture(scope="module")
def design(rig_design):
    """The rig's synthesised cascade (built once per session: tests/conftest.py)."""
    return rig_design


def test_path_reference_follows_its_samples_and_phases_partition_the_run():
    path = _as_path(MOVE, hold=0.5, rest=2.0, settle_window=1.0)
    t = np.arange(0.0, path.duration, 5e-3)
    ref = path.samples(t)
    exact = MOVE.samples(t - 0.5)
    assert np.abs(ref - exact).max() < 1e-3 * 0.02      # Hermite through exact samples
    ph = path.phases(t)
    total = sum(ph[k].astype(int) for k in ("hold", "acceleration", "constant velocity",
                                            "rest"))
    assert np.all(total == 1)
    # the trapezoid's constant-velocity stretch is labelled so, its ramps acceleration
    tau = t - 0.5
    assert ph["constant velocity"][(tau > 2.5) & (tau < MOVE.move_time - 2.5)].all()
    assert ph["acceleration"][(tau > 0.2) & (tau < 1.8)].all()
    lo, hi = path.q_range
    assert np.allclose(lo, [0.0, -0.05]) and np.allclose(hi, [0.1, 0.0])


def test_path_errors_name_the_problem():
    rig = load_robot("two_link_rig")
    t = np.linspace(0.0, 0.5, 6)
    fast = PathTrajectory(t, np.outer(t, [2.0, 0.0]))
    with pytest.raises(TrajectoryError, match=r"J5 at t = .* needs the motor at .* nominal"):
        fast.check(rig)
    with pytest.raises(TrajectoryError, match="start at 0 s and increase"):
        PathTrajectory(t[::-1], np.zeros((6, 2)))
    with pytest.raises(TrajectoryError, match="one row per sample time"):
        PathTrajectory(t, np.zeros((5, 2)))
    with pytest.raises(TrajectoryError, match="path has 2 joints"):
        PathTrajectory(t, np.zeros((6, 2))).check(load_robot("planar6_ansaldo"))


def test_closed_loop_replay_of_a_path_on_the_rig(design):
    """The same move as a sampled path and as a trapezoid gives the same validation, and
    the end-effector deviation of the replay is what the joint errors make it: it equals
    |fk(q) - fk(q_ref)| and is at most R (|e_q1| + |e_q2|), R the largest distance of
    the end effector from the first joint's axis (each joint error moves it by at most
    its lever arm)."""
    rig = design.robot
    path = _as_path(MOVE, hold=0.5, rest=3.0, settle_window=1.0)
    traj = JointTrajectory(MOVE.q0, MOVE.q1, MOVE.vmax, MOVE.amax, hold=0.5, rest=3.0,
                           settle_window=1.0)
    a, b = validate(design, path), validate(design, traj)
    assert np.abs(a.q - b.q).max() < 2e-4
    chain = chain_of(rig)
    tk = path.t
    qk = path.samples(tk + path.hold)[:, :2]
    ee = np.array([chain.frame_poses(q)[-1][:3, 3] for q in qk])
    qd = path.samples(tk + path.hold)[:, 2:4]
    ref = TrackingReference(name="rig move", robot=rig.name, t=tk, q=qk, qd=qd, ee=ee,
                            ee_velocity=np.gradient(ee, tk, axis=0))
    cl = closed_loop_replay(ref, design, hold=0.5, rest=3.0)
    rep = cl.report
    k = rep.t >= 0.5
    fk = np.array([chain.frame_poses(q)[-1][:3, 3] for q in rep.q[k]])
    fk_ref = np.array([chain.frame_poses(q)[-1][:3, 3] for q in rep.q_ref[k]])
    joint_made = np.linalg.norm(fk - fk_ref, axis=1)
    # (the replay's reference is the task's end-effector spline: 1e-4 m interpolation)
    assert np.abs(cl.deviation - joint_made).max() < 1e-4
    origin = chain.frame_poses(np.zeros(2))[0][:3, 3]
    reach = float(np.linalg.norm(np.vstack([fk, fk_ref]) - origin, axis=1).max())
    bound = reach * np.abs(rep.q[k] - rep.q_ref[k]).sum(axis=1)
    assert np.all(joint_made <= bound + 1e-12) and cl.max_deviation > 0
    assert cl.rms_deviation <= cl.max_deviation
    # linearised along the path, the rig's synthesised cascade is stable (gain margin 1.26)
    assert cl.gain_margin.stable_as_designed and "stable as designed" in cl.table()


def test_plan_feedforward_is_the_planned_dynamics(design):
    """The force feed-forward of an optimal plan is what the outer law 3.16 does not
    already command on the planned path: J_l^-T (M(q) qdd + c(q, qd)) + K_D J_l^T qd
    (the law adds the gravity and subtracts the damping), computed here by the chain's
    recursive Newton-Euler (an independent path from the model's momentum form) at the
    plan's accelerations. It is small at the plan's rest ends. Measured on the rig: the
    screw drives stretch the 3 s move to 30 s, the dynamic forces are 0.07 N."""
    import casadi as ca

    from cdhr_design.trajectory.closed_loop import plan_feedforward
    from cdhr_design.trajectory.ocp import plan_optimal

    rig = design.robot
    chain = chain_of(rig)
    t = np.linspace(0.0, 3.0, 121)
    s = t / 3.0
    q = np.array([-0.3, 0.4]) + np.outer(10 * s**3 - 15 * s**4 + 6 * s**5, [0.4, -0.4])
    qd = np.outer((30 * s**2 - 60 * s**3 + 30 * s**4) / 3.0, [0.4, -0.4])
    ee = np.array([chain.frame_poses(qk)[-1][:3, 3] for qk in q])
    ref = TrackingReference(name="quintic", robot=rig.name, t=t, q=q, qd=qd, ee=ee,
                            ee_velocity=np.gradient(ee, t, axis=0))
    plan = plan_optimal(ref, intervals=40)
    ff = plan_feedforward(plan, design)
    m = plan.model
    qdot = m.outputs["chain.qdot"]
    qdd = ca.jacobian(qdot, m.x) @ m.f(m.x, m.u)
    fun = ca.Function("plan", [m.x, m.u], [m.outputs["chain.q"], qdot, qdd])
    kd = np.asarray(design.outer.K_D)
    expected = []
    for x, u in zip(plan.x, plan.u, strict=True):
        a, b, c = (np.asarray(v).ravel() for v in fun(x, u))
        jl = rig.cable_jacobian_matrix(a)
        expected.append(np.linalg.solve(jl.T, chain.inverse_dynamics(a, b, c)
                                        - chain.gravity_torque(a)) + kd @ (jl.T @ b))
    expected = np.array(expected)
    peak = np.abs(expected).max()
    assert 0.01 < peak < 1.0                                  # [N]
    assert np.abs(ff - expected).max() <= 1e-6 * peak + 1e-9
    assert np.abs(ff[-1]).max() <= 0.3 * peak
