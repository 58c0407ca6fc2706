"""Scenarios in 3-D (issue 19) on the spatial five-joint concept (chapter 5, Fig. 5.1):
boxes and a plate with a manhole beside the spheres of eq. (1.4), the task-priority IK
in space, the built-in ``manhole_inspection_3d`` and its bad input.

The distance functions are checked against brute-force sampling of the solids'
surfaces; the plan's clearances are recomputed from ``Chain.frame_poses`` and judged by
dense sampling of every link (2 mm), independently of the IK's closest-point search.
"""

from __future__ import annotations

import json
import math
import tomllib
from importlib import resources

import numpy as np
import pytest
import tomli_w

from cdhr_design.cli import main
from cdhr_design.models.robots import chain_of
from cdhr_design.params import load_robot
from cdhr_design.trajectory import (
    Box,
    IKGains,
    Opening,
    ScenarioError,
    load_scenario,
    plan_kinematic,
)
from cdhr_design.trajectory.clearance import link_clearance
from cdhr_design.trajectory.scenario import closest_on_segments

NAME = "manhole_inspection_3d"
#: reach requirement of the task (issue 19: every checkpoint within 5 mm)
REACH_TOL = 5e-3
#: IK step of the module's plan, s (the CLI's default is 0.01 s)
DT = 0.02


@pytest.fixture(scope="module")
def sc():
    return load_scenario(NAME)


@pytest.fixture(scope="module")
def plan(sc):
    return plan_kinematic(sc, dt=DT, reach_tol=REACH_TOL)


def _rot(rpy):
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


# ------------------------------------------------------------------ distance functions


def _box_surface(box, n=81):
    """Points on the six faces of a box, spaced at most 2 h / (n - 1)."""
    g = np.linspace(-1.0, 1.0, n)
    a, b = np.meshgrid(g, g, indexing="ij")
    a, b = a.ravel(), b.ravel()
    faces = []
    for axis in range(3):
        i, j = [k for k in range(3) if k != axis]
        for sign in (-1.0, 1.0):
            u = np.empty((a.size, 3))
            u[:, axis], u[:, i], u[:, j] = sign, a, b
            faces.append(u)
    u = np.vstack(faces) * box.half_size
    return u @ box.rotation.T + box.centre


def _opening_surface(op, n=61):
    """Points on the faces of the annular plate: both flat faces, the hole's and the outer
    cylinder."""
    helper = np.array([0.0, 0.0, 1.0]) if abs(op.normal[2]) < 0.9 else np.array([1.0, 0, 0])
    e1 = np.cross(op.normal, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(op.normal, e1)
    phi = np.linspace(0.0, 2 * np.pi, 8 * n, endpoint=False)
    rho = np.linspace(op.hole_radius, op.outer_radius, n)
    z = np.linspace(-op.thickness / 2, op.thickness / 2, 9)
    pts = []
    for zz in (-op.thickness / 2, op.thickness / 2):
        pp, rr = np.meshgrid(phi, rho, indexing="ij")
        pts.append(np.stack([rr.ravel(), pp.ravel(), np.full(rr.size, zz)], axis=1))
    for rr in (op.hole_radius, op.outer_radius):
        pp, zz = np.meshgrid(phi, z, indexing="ij")
        pts.append(np.stack([np.full(pp.size, rr), pp.ravel(), zz.ravel()], axis=1))
    c = np.vstack(pts)
    return (op.centre + (c[:, :1] * np.cos(c[:, 1:2])) * e1 + (c[:, :1] * np.sin(c[:, 1:2]))
            * e2 + c[:, 2:3] * op.normal)


def _inside_opening(op, p):
    rel = p - op.centre
    z = rel @ op.normal
    rho = np.linalg.norm(rel - np.outer(z, op.normal), axis=1)
    return (np.abs(z) <= op.thickness / 2) & (rho >= op.hole_radius) & (rho <= op.outer_radius)


def _inside_box(box, p):
    u = (p - box.centre) @ box.rotation
    return np.all(np.abs(u) <= box.half_size, axis=1)


SOLIDS = {
    "box": Box("b", centre=[0.3, -0.2, 0.5], half_size=[0.2, 0.1, 0.3]),
    "rotated box": Box("r", centre=[0.0, 0.1, 0.0], half_size=[0.15, 0.3, 0.05],
                       rotation=_rot([0.3, -0.5, 1.1])),
    "opening": Opening("o", centre=[0.1, 0.0, 0.2], normal=[1.0, 0.5, -0.3],
                       hole_radius=0.15, outer_radius=0.4, thickness=0.04),
}


@pytest.mark.parametrize("kind", sorted(SOLIDS))
def test_signed_distance_matches_brute_force(kind):
    """|signed distance| equals the least distance to a dense sampling of the surface (up
    to the sampling step), negative exactly inside; the returned normal is the gradient
    (central differences, 1e-6 m)."""
    solid = SOLIDS[kind]
    if isinstance(solid, Box):
        surface, inside = _box_surface(solid), _inside_box
        step = 2 * solid.half_size.max() / 80
    else:
        surface, inside = _opening_surface(solid), _inside_opening
        # the diagonal of a sampling cell: arc 2 pi R / 488, radial (R - r_h) / 60, t / 8
        step = math.hypot(2 * np.pi * solid.outer_radius / 488,
                          (solid.outer_radius - solid.hole_radius) / 60, solid.thickness / 8)
    rng = np.random.default_rng(3)
    pts = solid.centre + rng.uniform(-0.6, 0.6, (300, 3))
    pts = np.vstack([pts, solid.centre + rng.uniform(-0.05, 0.05, (100, 3))])
    dist, normal = solid.signed_distance(pts)
    brute = np.array([np.min(np.linalg.norm(surface - p, axis=1)) for p in pts])
    assert np.all(np.abs(np.abs(dist) - brute) <= step), kind
    assert np.array_equal(dist < 0, inside(solid, pts)), kind
    assert np.allclose(solid.distance(pts), dist, atol=1e-12)
    assert np.allclose(solid.clearance(pts), dist - solid.safety)
    h = 1e-6
    away = np.abs(dist) > 1e-3
    for axis in range(3):
        e = np.zeros(3)
        e[axis] = h
        fd = (solid.distance(pts + e) - solid.distance(pts - e)) / (2 * h)
        assert np.allclose(fd[away], normal[away, axis], atol=1e-4), (kind, axis)


@pytest.mark.parametrize("kind", sorted(SOLIDS))
def test_closest_point_of_a_segment_matches_dense_sampling(kind):
    """The grid search finds each segment's least distance to within 1 mm of 20 001
    samples of the segment."""
    solid = SOLIDS[kind]
    rng = np.random.default_rng(7)
    a = solid.centre + rng.uniform(-0.7, 0.7, (40, 3))
    b = solid.centre + rng.uniform(-0.7, 0.7, (40, 3))
    s, point, dist, _n = closest_on_segments(solid, a, b)
    t = np.linspace(0.0, 1.0, 20001)
    for i in range(len(a)):
        dense = solid.distance(a[i] + t[:, None] * (b[i] - a[i]))
        assert dist[i] <= dense.min() + 1e-3, (kind, i)
        assert np.allclose(point[i], a[i] + s[i] * (b[i] - a[i]))


@pytest.mark.parametrize("kind", sorted(SOLIDS))
def test_segments_the_planner_skips_cannot_be_near(kind):
    """The planner searches only the links whose Lipschitz bound (d_a + d_b - L) / 2 is
    below the row limit: no skipped segment comes nearer than the limit anywhere on it
    (20 001 samples)."""
    from cdhr_design.trajectory.ik.planner import _solid_candidates

    solid = SOLIDS[kind]
    rng = np.random.default_rng(11)
    pts = solid.centre + rng.uniform(-0.7, 0.7, (60, 3))
    t = np.linspace(0.0, 1.0, 20001)
    for limit in (0.02, 0.1, 0.3):
        near = set(_solid_candidates(solid, pts, limit).tolist())
        assert 0 < len(near) < len(pts) - 1, limit     # the case is not trivial
        for i in range(len(pts) - 1):
            dense = solid.distance(pts[i] + t[:, None] * (pts[i + 1] - pts[i])).min()
            if i not in near:
                assert dense >= limit, (kind, limit, i)


# ------------------------------------------------------------------ the built-in scene


def test_builtin_3d_scenario_loads(sc):
    assert sc.robot == "spatial5_concept" and sc.n_joints == 5
    assert {type(s).__name__ for s in sc.solids} == {"Box", "Opening"}
    assert {o.name for o in sc.keep_out} == {"nozzle", "baffle", "manhole"}
    assert np.ptp(sc.checkpoints[:, 1]) > 0.5              # a scene in space, not a plane
    reach = 2.5                                            # 5 x (0.15 + 0.35) m, Table 5.1
    assert np.all(np.linalg.norm(sc.checkpoints - sc.base[:3, 3], axis=1) < reach)


def test_plan_reaches_every_checkpoint_in_3d(plan):
    assert all(c.reached for c in plan.checkpoints), plan.table()
    assert max(c.distance for c in plan.checkpoints) <= REACH_TOL
    assert plan.plane_normal is None                      # planned in space
    assert np.ptp(plan.ee[:, 1]) > 0.5
    assert plan.passed, plan.table()
    assert np.all(plan.q >= plan.scenario.q_min) and np.all(plan.q <= plan.scenario.q_max)


def test_clearances_hold_by_an_independent_dense_check(sc, plan):
    """Links recomputed from Chain.frame_poses, sampled every 2 mm: every sample keeps the
    safety distance of the nozzle, the baffle, the manhole plate and the floor; the
    planner's own clearances agree to 2 mm (every second sample of the plan)."""
    chain = chain_of(load_robot(sc.robot))
    frames = np.array([[t[:3, 3] for t in chain.frame_poses(q)] for q in plan.q[::2]])
    pts = sc.to_world(frames)
    keep = [0] + [k for k in range(1, pts.shape[1])
                  if np.linalg.norm(pts[0, k] - pts[0, k - 1]) > 1e-9]
    check = link_clearance(sc, pts[:, keep], spacing=0.002)
    assert check.passed, check.table()
    assert set(check.min_clearance) == set(plan.min_clearance)
    for name, value in check.min_clearance.items():
        assert value >= 0.0, name
        assert value == pytest.approx(plan.min_clearance[name], abs=2e-3), name
    # the manhole and the nozzle are active constraints of this task
    assert check.min_clearance["manhole"] < IKGains().activation_margin + 1e-3
    assert check.min_clearance["nozzle"] < IKGains().activation_margin


def test_approach_task_turns_the_tool_towards_the_target(sc):
    """IKGains.approach (the fourth task, below tracking), on the first leg A-B-C at
    dt = 0.05 s: the angle between the tool axis and the direction to F drops on average,
    every checkpoint is still reached and every clearance kept."""
    leg = sc.with_(checkpoints=sc.checkpoints[:3], checkpoint_names=sc.checkpoint_names[:3])
    plan = plan_kinematic(leg, dt=0.05, reach_tol=REACH_TOL)
    aimed = plan_kinematic(leg, dt=0.05, gains=IKGains(approach=1.0), reach_tol=REACH_TOL)

    def angle(p):
        axis = p.points[:, -1] - p.points[:, -2]
        to_f = sc.target - p.points[:, -1]
        cos = np.sum(axis * to_f, axis=1) / np.linalg.norm(axis, axis=1) \
            / np.linalg.norm(to_f, axis=1)
        return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))

    assert angle(aimed).mean() < angle(plan).mean() - 10.0
    assert aimed.passed, aimed.table()
    assert link_clearance(leg, aimed.points).passed
    with pytest.raises(ValueError, match="recursive"):
        plan_kinematic(sc, method="eq1_1", gains=IKGains(approach=1.0))


# ------------------------------------------------------------------ bad input


def _doc():
    path = resources.files("cdhr_design.trajectory") / "data" / f"{NAME}.toml"
    return tomllib.loads(path.read_text())


def _box(doc):
    return doc["boxes"][0]


BAD = {
    "sphere encloses the base": (
        lambda d: d["obstacles"][0].update(centre_m=[0.1, 0.0, 1.0]),
        ("[obstacles.nozzle]", "centre_m", "encloses the robot base")),
    "box encloses the base": (
        lambda d: _box(d).update(centre_m=[0.0, 0.0, 1.1]),
        ("[boxes.baffle]", "centre_m", "encloses the robot base")),
    "checkpoint beyond the reach": (
        lambda d: d["checkpoints"][2].update(position_m=[2.6, 0.5, 0.7]),
        ("[checkpoints.C]", "position_m", "beyond the reach")),
    "checkpoint inside the box": (
        lambda d: d["checkpoints"][2].update(position_m=[2.3, 0.1, 0.7]),
        ("[checkpoints.C]", "position_m", "inside [boxes.baffle]")),
    "checkpoint inside the sphere": (
        lambda d: d["checkpoints"][1].update(position_m=[1.7, 0.05, 1.5]),
        ("[checkpoints.B]", "position_m", "inside [obstacles.nozzle]")),
    "negative box size": (
        lambda d: _box(d).update(half_size_m=[0.15, -0.25, 0.3]),
        ("[boxes.baffle]", "half_size_m", "positive")),
    "zero box size": (
        lambda d: _box(d).update(half_size_m=[0.0, 0.25, 0.3]),
        ("[boxes.baffle]", "half_size_m", "positive")),
    "hole wider than the plate": (
        lambda d: d["openings"][0].update(hole_radius_m=1.2),
        ("[openings.manhole]", "outer_radius_m")),
    "unknown box key": (
        lambda d: _box(d).update(size_m=[1.0, 1.0, 1.0]),
        ("[boxes.baffle]", "size_m", "unknown field")),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_3d_input_is_one_line_naming_file_and_key(case, tmp_path, capsys):
    """`cdhr plan FILE --json OUT`: exit 2, one line on stderr naming the file and the key,
    nothing written."""
    change, words = BAD[case]
    doc = _doc()
    change(doc)
    file = tmp_path / "bad.toml"
    file.write_text(tomli_w.dumps(doc))
    out = tmp_path / "plan.json"
    try:
        code = main(["plan", str(file), "--json", str(out)])
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err.strip()
    assert code == 2, (case, err)
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert str(file) in err, err
    for word in words:
        assert word in err, (case, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_solids_refuse_bad_values_directly():
    with pytest.raises(ScenarioError, match=r"\[boxes.x\] half_size_m"):
        Box("x", centre=[0, 0, 0], half_size=[0.1, 0.1, -0.1])
    with pytest.raises(ScenarioError, match=r"\[openings.x\] thickness_m"):
        Opening("x", centre=[0, 0, 0], normal=[0, 0, 1], hole_radius=0.1, outer_radius=0.2,
                thickness=0.0)
    with pytest.raises(ScenarioError, match=r"\[openings.x\] normal"):
        Opening("x", centre=[0, 0, 0], normal=[0, 0, 0], hole_radius=0.1, outer_radius=0.2,
                thickness=0.01)


# ------------------------------------------------------------------ the planar case


def test_planar_scenario_has_no_solids_and_the_dense_check_agrees():
    """The planar built-in is read as before (no solids); the dense check of its links
    gives the planner's clearances (spheres: exact segment distance) to 1 mm."""
    planar = load_scenario("manhole_inspection")
    assert planar.solids == () and planar.keep_out == planar.repulsive
    plan = plan_kinematic(planar, dt=0.05)
    check = link_clearance(planar, plan.points, spacing=0.002)
    for name, value in check.min_clearance.items():
        assert value == pytest.approx(plan.min_clearance[name], abs=1e-3), name


def test_cli_plans_the_3d_example(tmp_path, capsys):
    """cdhr plan on the 3-D example: the plan and its independent clearances pass, the
    figures include the 3-D view, and --mesh writes the arm at 8 poses as an STL in mm
    whose bounds contain the planned joint origins."""
    import trimesh

    out, figs, mesh = tmp_path / "plan.json", tmp_path / "figs", tmp_path / "arm.stl"
    code = main(["plan", "--example", NAME, "--dt", "0.05", "--json", str(out),
                 "--plot", str(figs), "--mesh", str(mesh)])
    text = capsys.readouterr().out
    assert code == 0, text
    assert "Independent clearance check" in text
    doc = json.loads(out.read_text())
    assert doc["kinematic"]["passed"] and doc["kinematic"]["independent_clearance"]["passed"]
    assert doc["kinematic"]["robot"] == "spatial5_concept"
    assert (figs / "plan_3d.png").stat().st_size > 0
    solid = trimesh.load(mesh)
    assert solid.is_watertight
    plan = plan_kinematic(load_scenario(NAME), dt=0.05)
    chain, base = chain_of(plan.robot), np.asarray(plan.scenario.base, float)
    origins = np.array([base[:3, :3] @ t[:3, 3] + base[:3, 3] for q in plan.poses(8)
                        for t in chain.frame_poses(q)]) * 1e3                     # mm
    lo, hi = solid.bounds
    assert np.all(origins >= lo - 1e-3) and np.all(origins <= hi + 1e-3)
