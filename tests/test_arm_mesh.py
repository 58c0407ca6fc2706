"""The arm mesh export for CAD viewers (issue 19, "3-D figures"): the STL (mm) reloads as
a closed solid whose bounding box is the forward kinematics' extent grown by the joint
radius; the GLB (m) reloads with one node per configuration; bad input is refused with
one line naming the argument, and nothing is written (an existing file is kept)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
import trimesh

from cdhr_design.errors import InputError
from cdhr_design.export import arm_meshes, export_arm
from cdhr_design.models.robots import chain_of
from cdhr_design.params import load_robot

LINK_R, JOINT_R = 0.02, 0.03          # m


def _joint_origins(robot, q) -> np.ndarray:
    """(p, 3) base origin and every frame origin of the chain's FK, m (independent of the
    module under test; coincident origins repeat, which does not change an extent)."""
    return np.array([np.zeros(3)] + [t[:3, 3] for t in chain_of(robot).frame_poses(q)])


def _random_q(robot, k: int, seed: int = 5) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (k, chain_of(robot).n_q))


@pytest.mark.parametrize("name", ["spatial5_concept", "planar6_ansaldo"])
def test_stl_is_a_closed_solid_in_mm_spanning_the_forward_kinematics(tmp_path, name):
    robot = load_robot(name)
    q = _random_q(robot, 2)
    out = tmp_path / "arm.stl"
    info = export_arm(out, robot, q, LINK_R, joint_radius=JOINT_R, segments=16)
    assert (info.format, info.units, info.n_configurations) == ("stl", "mm", 2)
    assert b"units: mm" in out.read_bytes()[:80]
    mesh = trimesh.load(out)
    assert isinstance(mesh, trimesh.Trimesh) and mesh.is_watertight
    pts_mm = 1e3 * np.vstack([_joint_origins(robot, qi) for qi in q])
    lo, hi = mesh.bounds
    assert np.all(pts_mm >= lo) and np.all(pts_mm <= hi)       # every joint origin inside
    # the box is the joints' extent grown by the joint-sphere radius (the spheres have
    # vertices on their axis points; STL stores float32, hence 0.01 mm)
    np.testing.assert_allclose(lo, pts_mm.min(axis=0) - 1e3 * JOINT_R, atol=0.01)
    np.testing.assert_allclose(hi, pts_mm.max(axis=0) + 1e3 * JOINT_R, atol=0.01)
    np.testing.assert_allclose(info.bounds, mesh.bounds, atol=0.01)


def test_glb_has_one_node_per_configuration_in_metres(tmp_path):
    robot = load_robot("spatial5_concept")
    q = _random_q(robot, 3, seed=7)
    base = np.eye(4)
    base[:3, 3] = [0.5, -0.2, 1.0]
    out = tmp_path / "arm.glb"
    info = export_arm(out, robot, q, LINK_R, joint_radius=JOINT_R, base=base, segments=12)
    assert (info.format, info.units, info.n_configurations, info.watertight) == (
        "glb", "m", 3, True)
    scene = trimesh.load(out, force="scene")
    assert len(scene.graph.nodes_geometry) == 3
    pts = np.vstack([_joint_origins(robot, qi) for qi in q]) + base[:3, 3]
    np.testing.assert_allclose(scene.bounds, [pts.min(axis=0) - JOINT_R,
                                              pts.max(axis=0) + JOINT_R], atol=1e-6)
    in_memory = arm_meshes(robot, q, LINK_R, joint_radius=JOINT_R, base=base, segments=12)
    assert sorted(in_memory.graph.nodes_geometry) == [f"configuration_{j:02d}"
                                                      for j in range(3)]
    assert all(m.is_watertight for m in in_memory.geometry.values())


OBSTACLES = (
    SimpleNamespace(name="S1", centre=np.array([0.8, 0.4, 0.3]), radius=0.2, safety=0.05),
    SimpleNamespace(name="B1", centre=np.array([1.2, -0.5, 0.0]), half_size=[0.1, 0.2, 0.3]),
    SimpleNamespace(name="hole", centre=np.array([1.5, 0.0, 0.5]), radius=0.3,
                    axis=np.array([0.0, 0.0, 1.0]), height=0.2, kind="opening"),
    SimpleNamespace(name="manhole", centre=np.array([0.4, 0.0, 0.0]),       # as Opening
                    normal=np.array([1.0, 0.0, 0.0]), hole_radius=0.3, outer_radius=0.8,
                    thickness=0.02, safety=0.03),
    SimpleNamespace(name="ground", point=np.zeros(3), normal=np.array([0.0, 0.0, 1.0])),
    SimpleNamespace(name="mystery"),
)


def test_glb_and_html_scenes_carry_the_bounded_obstacles(tmp_path):
    q = np.zeros((2, 5))
    info = export_arm(tmp_path / "scene.glb", "spatial5_concept", q, segments=12,
                      obstacles=OBSTACLES)
    assert info.obstacles == ("S1", "B1", "hole", "manhole")
    assert info.not_exported == ("ground", "mystery")
    scene = trimesh.load(tmp_path / "scene.glb", force="scene")
    assert len(scene.graph.nodes_geometry) == 2 + 4
    # the manhole's wall spans y, z = -0.8 .. 0.8 m (less its facets), the box's face
    # x = 1.1 .. 1.3 m: all inside the scene
    lo, hi = scene.bounds
    assert np.all(lo[1:] <= -0.79) and np.all(hi[1:] >= 0.79)
    assert np.all(lo[1:] >= -0.8 - 1e-6) and np.all(hi[1:] <= 0.8 + 1e-6)   # GLB: float32
    manhole = [g for n, g in scene.geometry.items() if "manhole" in n]
    assert len(manhole) == 1 and manhole[0].is_watertight        # an annulus, hole open
    annulus = np.pi * (0.8**2 - 0.3**2) * 0.02                       # m^3
    assert manhole[0].volume == pytest.approx(annulus, rel=0.01)
    html = export_arm(tmp_path / "scene.html", "spatial5_concept", q, segments=12,
                      obstacles=OBSTACLES)
    assert (html.format, html.units, html.n_configurations) == ("html", "m", 2)
    text = (tmp_path / "scene.html").read_text(encoding="utf-8")
    assert "<script>" in text and "<script src" not in text      # viewable offline
    assert len(text) > 1e5                     # three.js and the scene are inlined


@pytest.mark.parametrize(("args", "word"), [
    ({"obstacles": OBSTACLES[:1]}, "obstacles"),
    ({"path": "arm.obj"}, "path"),
    ({"q_samples": np.zeros((2, 4))}, "q_samples"),
    ({"q_samples": np.zeros((2, 5, 1))}, "q_samples"),
    ({"q_samples": np.array([[0.0, 0.1, np.nan, 0.0, 0.0]])}, "q_samples"),
    ({"q_samples": np.array([[0.0, 0.1, np.inf, 0.0, 0.0]]), "path": "arm.glb"},
     "q_samples"),
    ({"link_radius": -0.01}, "link_radius"),
])
def test_bad_input_is_one_line_naming_the_argument_and_writes_nothing(tmp_path, args,
                                                                      word):
    keep = tmp_path / "arm.stl"
    keep.write_bytes(b"an earlier file")
    glb = tmp_path / "arm.glb"
    glb.write_bytes(b"an earlier glb")
    call = {"path": "arm.stl", "robot": "spatial5_concept", "q_samples": np.zeros((2, 5)),
            "link_radius": 0.02} | args
    call["path"] = tmp_path / call["path"]
    with pytest.raises(InputError) as err:
        export_arm(**call)
    msg = str(err.value)
    assert msg.startswith(word) and "\n" not in msg
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm.glb", "arm.stl"]
    assert keep.read_bytes() == b"an earlier file" and glb.read_bytes() == b"an earlier glb"
