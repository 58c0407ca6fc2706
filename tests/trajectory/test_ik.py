"""Null-space task-priority IK (section 1.2.2, eqs. 1.1-1.4) on inspection scenarios.

Clearances and limits are checked independently of the planner: link positions are
recomputed from ``Chain.frame_poses`` and the segment-sphere and point-plane distances
with a vectorised formula of this file.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from cdhr_design.models.robots import chain_of  # noqa: E402
from cdhr_design.params import load_robot  # noqa: E402
from cdhr_design.trajectory import (  # noqa: E402
    IKGains,
    Obstacle,
    ScenarioError,
    actuator_trajectory,
    anchor_trajectory,
    link_kinematics,
    load_scenario,
    plan_kinematic,
)

#: reach requirement of the task (checkpoints within 5 mm)
REACH_TOL = 5e-3
STUDY = Path(__file__).resolve().parents[2] / "studies" / "ch1_inspection.py"


@pytest.fixture(scope="module")
def sc():
    return load_scenario("manhole_inspection")


@pytest.fixture(scope="module")
def chain():
    return chain_of(load_robot("planar6_ansaldo"))


@pytest.fixture(scope="module")
def plan(sc):
    return plan_kinematic(sc, dt=0.01, reach_tol=REACH_TOL)


def _world_points(chain, scenario, q):
    """(m, 7, 3) frame origins from frame_poses (T_0 at the base origin, T_1..T_5, tool)
    in the world frame: the end points of the six 500 mm links."""
    out = []
    for qk in q:
        origins = np.array([t[:3, 3] for t in chain.frame_poses(qk)])
        assert np.allclose(origins[0], 0.0)
        out.append(scenario.to_world(origins))
    return np.array(out)


def _segment_distance(a, b, c):
    """Distance of the point c from the segments a-b (arrays (..., 3))."""
    d = b - a
    s = np.clip(np.einsum("...i,...i", c - a, d) / np.einsum("...i,...i", d, d), 0.0, 1.0)
    return np.linalg.norm(a + s[..., None] * d - c, axis=-1)


def _independent_clearance(chain, scenario, q, stride=1):
    pts = _world_points(chain, scenario, q[::stride])
    out = {}
    for ob in scenario.repulsive:
        dist = _segment_distance(pts[:, :-1], pts[:, 1:], ob.centre)
        out[ob.name] = dist.min(axis=1) - ob.radius - ob.safety
    for pl in scenario.planes:
        out[pl.name] = ((pts - pl.point) @ pl.normal).min(axis=1) - pl.safety
    return out, pts


# ------------------------------------------------------------------ the built-in plan


def test_builtin_plan_reaches_every_checkpoint(plan, sc):
    assert [c.name for c in plan.checkpoints] == list(sc.checkpoint_names)
    for c in plan.checkpoints:
        assert c.reached and c.distance < REACH_TOL, c
    # checkpoints are reached when the reference passes them (within 0.2 s; E at the end)
    for c in plan.checkpoints[:-1]:
        assert abs(c.time - c.reference_time) < 0.2
    assert plan.passed
    assert not plan.limit_violations


def test_builtin_plan_keeps_clear_independently(plan, sc, chain):
    clear, pts = _independent_clearance(chain, sc, plan.q)
    assert np.allclose(pts, plan.points, atol=1e-12)
    assert np.allclose(pts[:, -1], plan.ee, atol=1e-12)
    for name, values in clear.items():
        assert values.min() >= 0.0, (name, values.min())
        assert np.allclose(values, plan.clearance[name], atol=1e-9)
    # the obstacle task is what keeps the robot out: some rows act during the plan
    assert plan.n_active.max() >= 1
    assert min(v.min() for v in clear.values()) < plan.gains.activation_margin + 0.01


def test_builtin_plan_respects_joint_limits(plan, sc):
    assert np.all(plan.q >= sc.q_min) and np.all(plan.q <= sc.q_max)
    assert np.all(np.abs(plan.qd) <= sc.qd_max * (1 + 1e-12))
    assert np.allclose(plan.q[0], sc.q0)
    # fixed-step explicit Euler: q_{k+1} = q_k + dt qd_k
    assert np.allclose(np.diff(plan.q, axis=0), plan.dt * plan.qd[:-1], atol=1e-12)


def test_builtin_plan_tracks_the_path(plan, sc):
    """Measured: max 2.7 mm (while the links slide along O1 and O2), RMS 0.44 mm."""
    assert plan.tracking_max < 5e-3
    assert plan.tracking_rms < 1e-3
    assert np.allclose(plan.ee_ref, sc.path(plan.t)[0])
    assert plan.t[-1] >= sc.duration


def test_joint_motion_is_smooth(plan):
    """The velocity-damper rows and the warm-started active set give no chattering."""
    qdd = np.diff(plan.qd[:-1], axis=0) / plan.dt
    assert np.abs(qdd).max() < 5.0                         # rad/s^2


def test_posture_task_is_optional_and_keeps_the_priorities(sc, chain):
    """The lowest-priority posture term leaves the three tasks intact on this task."""
    plan = plan_kinematic(sc, dt=0.02, gains=IKGains(posture=0.5))
    assert plan.gains.posture == 0.5
    assert all(c.reached for c in plan.checkpoints)
    clear, _pts = _independent_clearance(chain, sc, plan.q)
    assert min(v.min() for v in clear.values()) >= 0.0
    with pytest.raises(ValueError, match="posture"):
        IKGains(posture=-1.0)


def test_plan_is_insensitive_to_the_step(sc, plan):
    coarse = plan_kinematic(sc, dt=0.02)
    assert coarse.passed
    assert abs(coarse.tracking_max - plan.tracking_max) < 1e-3


# ------------------------------------------------------------------ kinematics


def test_link_jacobians_agree_with_finite_differences(sc, chain):
    kin = link_kinematics(chain, sc.base)
    rng = np.random.default_rng(3)
    h = 1e-6
    for q in rng.uniform(-1.5, 1.5, (4, 6)):
        pts, jac = kin.evaluate(q)
        assert pts.shape == (7, 3) and jac.shape == (7, 3, 6)
        fd = np.empty_like(jac)
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = h
            fd[:, :, j] = (kin.points(q + dq) - kin.points(q - dq)) / (2 * h)
        assert np.max(np.abs(fd - jac)) < 1e-8
        assert np.allclose(pts, _world_points(chain, sc, [q])[0], atol=1e-12)


def test_link_kinematics_detects_the_plane_of_motion(chain):
    kin = link_kinematics(chain)
    assert np.allclose(np.abs(kin.plane_normal), [0.0, 1.0, 0.0])
    assert kin.plane_basis.shape == (2, 3)
    assert kin.reach == pytest.approx(3.0)
    spatial = link_kinematics(chain_of(load_robot("spatial5_concept")))
    assert spatial.plane_normal is None and spatial.plane_basis.shape == (3, 3)


# ------------------------------------------------------------------ blocked tasks


def test_checkpoint_inside_an_obstacle_is_reported_not_reached(sc, chain):
    """A repulsive sphere (r = 0.08 m, safety 0.02 m) centred on checkpoint D: the plan
    keeps clear, passes the others, and reports D missed by about r + safety + margin
    (the end effector is held at the activation distance)."""
    blocker = Obstacle("blocker", centre=sc.checkpoints[3], radius=0.08, safety=0.02)
    blocked = sc.with_(obstacles=sc.obstacles + (blocker,))
    plan = plan_kinematic(blocked, dt=0.02)
    reach = {c.name: c for c in plan.checkpoints}
    assert not reach["D"].reached
    expected = blocker.radius + blocker.safety + plan.gains.activation_margin
    assert reach["D"].distance == pytest.approx(expected, abs=0.01)
    assert all(reach[n].reached for n in "ABCE")
    assert not plan.passed
    clear, _pts = _independent_clearance(chain, blocked, plan.q)
    for name, values in clear.items():
        assert values.min() >= 0.0, name
    assert np.all(plan.q >= blocked.q_min) and np.all(plan.q <= blocked.q_max)
    assert "D" in plan.table() and "NO" in plan.table()


def test_joint_limit_task_holds_a_tight_limit(sc):
    """Joint 5 would pass from -50 to +17 deg; with q_max,5 = 0 the limit task (1.2, 1.3)
    takes over and the joint stays inside its range."""
    q_max = sc.q_max.copy()
    q_max[4] = 0.0
    tight = sc.with_(q_max=q_max)
    plan = plan_kinematic(tight, dt=0.02)
    assert plan.limit_active.max() >= 1
    assert plan.q[:, 4].max() <= 0.0
    assert plan.joint_margin.min() >= 0.0
    assert plan.q[:, 4].max() >= -plan.gains.limit_margin - 0.02   # it did reach the limit


def test_attractive_region_holds_the_points_that_entered(sc, chain):
    """An attractive sphere around the end of the path: every joint or tool point that
    gets deeper than the safety distance stays deeper for the rest of the plan."""
    region = Obstacle("region", centre=[2.2, 0.0, 0.85], radius=0.45, safety=0.03,
                      kind="attractive")
    task = sc.with_(obstacles=sc.obstacles + (region,))
    plan = plan_kinematic(task, dt=0.02)
    assert plan.passed
    pts = _world_points(chain, task, plan.q)
    depth = region.radius - np.linalg.norm(pts - region.centre, axis=2) - region.safety
    captured = np.maximum.accumulate(depth >= 0.0, axis=0)
    assert captured[-1, -1]                                  # the tool ends inside
    assert depth[captured].min() >= -1e-9
    assert np.nanmin(plan.clearance["region"]) >= 0.0


# ------------------------------------------------------------------ refused up front


def _refused(scenario, *words, robot=None):
    with pytest.raises(ScenarioError) as err:
        plan_kinematic(scenario, robot=robot)
    msg = str(err.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, msg


def test_unreachable_checkpoint_is_refused(sc):
    far = sc.checkpoints.copy()
    far[4] = [3.2, 0.0, 0.75]
    _refused(sc.with_(checkpoints=far), "[checkpoints.E]", "beyond the reach 3.000 m")


def test_checkpoint_out_of_the_plane_is_refused(sc):
    off = sc.checkpoints.copy()
    off[2, 1] = 0.05
    _refused(sc.with_(checkpoints=off), "[checkpoints.C]", "plane of motion")


def test_obstacle_enclosing_the_base_is_refused(sc):
    cage = Obstacle("cage", centre=sc.base[:3, 3] + [0.05, 0.0, 0.0], radius=0.2)
    _refused(sc.with_(obstacles=sc.obstacles + (cage,)), "[obstacles.cage]", "base")
    planes = list(sc.planes)
    planes[0] = planes[0].__class__("ground", point=[0, 0, 0.28], normal=[0, 0, 1],
                                    safety=0.05)
    _refused(sc.with_(planes=tuple(planes)), "[planes.ground]", "base")


def test_q0_away_from_the_first_checkpoint_is_refused(sc):
    q0 = sc.q0.copy()
    q0[0] -= 0.05
    _refused(sc.with_(q0=q0), "[joints] q0_rad", "first checkpoint A")


def test_q0_in_collision_is_refused(sc):
    # a sphere over the middle of link 6 in the stowed pose q0
    middle = sc.to_world(np.mean([t[:3, 3] for t in
                                  chain_of(load_robot("planar6_ansaldo")).frame_poses(sc.q0)[-2:]],
                                 axis=0))
    touching = Obstacle("touch", centre=middle + [0.0, 0.0, 0.05], radius=0.1)
    _refused(sc.with_(obstacles=sc.obstacles + (touching,)), "q0_rad", "touch")


def test_wrong_robot_is_refused(sc):
    _refused(sc, "[joints] q0_rad", "2 joints", robot="two_link_rig")


def test_bad_arguments(sc):
    with pytest.raises(ValueError, match="method"):
        plan_kinematic(sc, method="nope")
    with pytest.raises(ValueError, match="dt"):
        plan_kinematic(sc, dt=0.0)
    with pytest.raises(ValueError, match="kp"):
        IKGains(kp=-1.0)


def test_eq1_1_as_printed_runs(sc):
    """Eq. 1.1 as printed: runs and reports honestly (on this task it misses C-E, see
    studies/ch1_inspection.py); the recursive form tracks better."""
    literal = plan_kinematic(sc, dt=0.02, method="eq1_1")
    assert literal.method == "eq1_1" and literal.q.shape[1] == 6
    assert all(c.reached for c in literal.checkpoints[:2])
    recursive = plan_kinematic(sc, dt=0.02)
    assert recursive.tracking_max < literal.tracking_max


# ------------------------------------------------------------------ actuators


def test_actuator_trajectory_is_jl_times_qd(plan):
    """Diagonal routing (section 1.2.1): L = r (q - q0), Ldot = r qd; with the explicit
    Euler rule the anchor displacement steps are exactly dt times the velocity."""
    robot = load_robot("planar6_ansaldo")
    t, disp, vel = actuator_trajectory(plan)
    r = robot.routing.radius
    assert np.allclose(t, plan.t)
    assert np.allclose(disp, (plan.q - plan.q[0]) * r)
    assert np.allclose(vel, plan.qd * r)
    assert np.allclose(np.diff(disp, axis=0), plan.dt * vel[:-1], atol=1e-14)


def test_anchor_trajectory_coupled_routing_agrees_with_eq_5_7():
    """Coupled routing (spatial concept, eqs. 5.7/5.8): J_l(q) qd equals the time
    derivative of the anchor displacement L(q), by central differences."""
    robot = load_robot("spatial5_concept")
    t = np.linspace(0.0, 2.0, 4001)
    amp = np.array([0.3, -0.5, 0.7, 0.4, -0.6])
    q = amp * np.sin(2.0 * t[:, None] + np.arange(5))
    qd = 2.0 * amp * np.cos(2.0 * t[:, None] + np.arange(5))
    disp, vel = anchor_trajectory(q, qd, robot)
    fd = np.gradient(disp, t, axis=0)
    assert np.max(np.abs(fd[1:-1] - vel[1:-1])) < 1e-5
    assert np.allclose(disp[0], 0.0)
    with pytest.raises(ValueError, match="shape"):
        anchor_trajectory(q[:, :3], qd[:, :3], robot)


# ------------------------------------------------------------------ exports and figures


def test_to_csv_and_json(plan, tmp_path):
    path = plan.to_csv(tmp_path / "plan.csv")
    with open(path) as fh:
        rows = list(csv.reader(fh))
    head = rows[0]
    assert head[:2] == ["t_s", "q1_rad"] and "clearance_O1_m" in head
    assert len(rows) == len(plan.t) + 1
    data = np.array(rows[1:], dtype=float)
    assert np.allclose(data[:, head.index("q3_rad")], plan.q[:, 2], rtol=1e-8)
    assert [p.name for p in tmp_path.iterdir()] == ["plan.csv"]   # no temporary left
    doc = plan.to_dict()
    assert json.loads(plan.to_json()) == json.loads(json.dumps(doc))
    assert doc["passed"] is True and doc["scenario"] == "manhole_inspection"
    assert {c["name"] for c in doc["checkpoints"]} == set("ABCDE")
    assert doc["tracking_error_max_m"] == pytest.approx(plan.tracking_max)
    assert [set(c) for c in doc["checks"]] == [{"name", "required", "achieved", "unit",
                                                 "pass"}] * len(plan.checks())
    full = json.loads(plan.to_json(tmp_path / "plan.json", samples=True))
    assert len(full["samples"]["t_s"]) == len(plan.t)
    assert json.loads((tmp_path / "plan.json").read_text()) == full
    assert math.isfinite(doc["min_clearance_m"]["O1"])


def test_checks_follow_the_result_protocol(plan):
    """Each requirement is a results.Check whose verdict follows from sense and slack:
    the checkpoints within the reach tolerance (<=), the clearances and the joint margin
    non-negative (>=), the speed ratio at most 1 (<=)."""
    from cdhr_design.results import Check, Status

    checks = {c.name: c for c in plan.checks()}
    assert all(isinstance(c, Check) for c in checks.values())
    reach = checks["checkpoint A"]
    assert reach.sense == "<=" and reach.required == pytest.approx(REACH_TOL)
    assert reach.passed == (reach.achieved <= REACH_TOL)
    assert checks["clearance O1"].sense == ">=" and checks["clearance O1"].required == 0.0
    assert checks["joint speed / qd_max"].sense == "<="
    assert plan.status is Status.PASSED and plan.passed
    assert str(plan) == plan.table()


def test_table_lists_checkpoints_and_clearances(plan):
    text = plan.table()
    for word in ("A", "E", "O1", "O2", "ground", "ceiling", "tracking error", "reached"):
        assert word in text
    assert any(c.name.startswith("checkpoint") for c in plan.checks())


def test_plots(plan, sc, tmp_path):
    from cdhr_design.plotting.trajectory import plot_scenario

    for kind in ("scenario", "joints", "errors", "strip"):
        fig = plan.plot(kind, path=tmp_path / f"{kind}.png")
        assert (tmp_path / f"{kind}.png").stat().st_size > 5_000
        plt.close(fig)
    fig = plan.plot("strip", n_frames=4)
    assert len(fig.axes) == 4
    plt.close(fig)
    fig = plot_scenario(sc)                                   # the scene without a plan
    plt.close(fig)
    with pytest.raises(ValueError, match="kind"):
        plan.plot("movie")


def test_study_runs(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("ch1_inspection", STUDY)
    study = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(study)
    out = study.run(tmp_path, dt=0.02)
    assert out["passed"]
    assert max(out["checkpoints"].values()) < study.REACH_TOL
    assert min(out["min_clearance_m"].values()) >= 0.0
    for name in ("ch1_scenario", "ch1_joints", "ch1_errors", "ch1_frames"):
        assert (tmp_path / f"{name}.png").stat().st_size > 5_000
    assert (tmp_path / "ch1_plan.csv").exists()
    text = capsys.readouterr().out
    assert "checkpoint" in text and "eq. 1.1" in text


@pytest.mark.parametrize("module", ["cdhr_design.trajectory", "cdhr_design.trajectory.ik"])
def test_docstring_examples(module):
    import doctest
    import importlib

    result = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0 and result.attempted > 0


def test_an_absurd_plan_size_is_refused_before_allocating(tmp_path):
    from cdhr_design.trajectory import ScenarioError, load_scenario, plan_kinematic
    from cdhr_design.trajectory.ik.planner import MAX_STEPS

    src = Path(__file__).resolve().parents[2] / "cdhr_design" / "trajectory" / "data" / \
        "manhole_inspection.toml"
    text = src.read_text(encoding="utf-8").replace("accel_m_s2 = 0.05", "accel_m_s2 = 1e-12")
    path = tmp_path / "slow.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        plan_kinematic(load_scenario(path), dt=0.01)
    msg = str(info.value)
    assert f"{MAX_STEPS:.0e}" in msg and "accel_m_s2" in msg and "\n" not in msg
