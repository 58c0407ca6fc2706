"""The 3-D arm figure (issue 19, "3-D figures"): the drawn links are the chain's forward
kinematics, the axes are to scale, obstacles are drawn by their shape, bad input is
refused with one line and no file."""

from __future__ import annotations

from types import SimpleNamespace

import matplotlib.pyplot as plt
import numpy as np
import pytest
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from cdhr_design.errors import InputError
from cdhr_design.models.robots import chain_of
from cdhr_design.params import load_robot
from cdhr_design.plotting.arm3d import DEFAULT_VIEWS, plot_arm_3d, plot_plan_3d

ROBOTS = ("spatial5_concept", "planar6_ansaldo")


def _fk_polyline(robot, q) -> np.ndarray:
    """Base origin, then every frame origin of the chain's FK (tool last), each origin
    that coincides with the previous one dropped -- computed here from Chain.frame_poses,
    independently of the module under test."""
    origins = [np.zeros(3)] + [t[:3, 3] for t in chain_of(robot).frame_poses(q)]
    keep = [origins[0]]
    for p in origins[1:]:
        if np.linalg.norm(p - keep[-1]) > 1e-9:
            keep.append(p)
    return np.array(keep)


def _arm_lines(ax) -> dict[int, np.ndarray]:
    return {int(ln.get_gid().split(":")[1]): np.column_stack(ln.get_data_3d())
            for ln in ax.get_lines() if (ln.get_gid() or "").startswith("arm:")}


OBSTACLES = (
    SimpleNamespace(name="S1", centre=np.array([0.8, 0.4, 0.3]), radius=0.2, safety=0.05),
    SimpleNamespace(name="B1", centre=np.array([1.2, -0.5, 0.0]), half_size=[0.1, 0.2, 0.3]),
    SimpleNamespace(name="ground", point=np.zeros(3) - 0.9, normal=np.array([0, 0, 1.0])),
    SimpleNamespace(name="hole", centre=np.array([1.5, 0.0, 0.5]), radius=0.3,
                    axis=np.array([0.0, 0.0, 2.0]), half_length=0.1, kind="opening"),
    SimpleNamespace(name="manhole", centre=np.array([0.4, 0.0, 0.0]),       # as Opening
                    normal=np.array([1.0, 0.0, 0.0]), hole_radius=0.3, outer_radius=0.8,
                    thickness=0.02, safety=0.03),
    SimpleNamespace(name="mystery", vertices=np.zeros((4, 3))),
    SimpleNamespace(name="tube", centre=np.zeros(3), radius=0.1, axis=np.array([1, 0, 0])),
)


@pytest.mark.parametrize("name", ROBOTS)
def test_drawn_links_are_the_forward_kinematics_in_every_view(name):
    robot = load_robot(name)
    rng = np.random.default_rng(19)
    q = rng.uniform(-1.0, 1.0, (3, chain_of(robot).n_q))
    ee = np.array([_fk_polyline(robot, qi)[-1] for qi in q])
    fig = plot_arm_3d(robot, q, OBSTACLES, path=ee)
    try:
        assert len(fig.axes) == len(DEFAULT_VIEWS)
        for ax, (elev, azim) in zip(fig.axes, DEFAULT_VIEWS, strict=True):
            lines = _arm_lines(ax)
            assert sorted(lines) == [0, 1, 2]
            for j, qj in enumerate(q):
                np.testing.assert_allclose(lines[j], _fk_polyline(robot, qj), atol=1e-12)
            (path_line,) = [ln for ln in ax.get_lines() if ln.get_gid() == "ee_path"]
            np.testing.assert_allclose(np.column_stack(path_line.get_data_3d()), ee)
            spans = [np.ptp(lim) for lim in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
            np.testing.assert_allclose(spans, spans[0], rtol=1e-9)     # to scale
            assert (ax.elev, ax.azim) == (elev, azim)
    finally:
        plt.close(fig)


def test_obstacles_are_drawn_by_shape_and_unknown_ones_named():
    fig = plot_arm_3d("spatial5_concept", np.zeros(5), OBSTACLES)
    try:
        ax = fig.axes[0]
        drawn = {c.get_gid(): c for c in ax.collections}
        drawn.pop(None, None)                   # the manhole's second face, the rims
        assert set(drawn) == {"sphere:S1", "safety:S1", "box:B1", "plane:ground",
                              "cylinder:hole", "opening:manhole"}
        assert isinstance(drawn["box:B1"], Poly3DCollection)
        (note,) = [t for t in fig.texts if t.get_gid() == "skipped"]
        assert "mystery" in note.get_text() and "tube" in note.get_text()
        assert "S1" not in note.get_text()
        lo, hi = ax.get_zlim()
        assert lo <= -0.8 and hi >= 0.8               # the manhole's wall is inside the view
    finally:
        plt.close(fig)


def test_plan_figure_faces_the_plane_of_motion_and_writes_png(tmp_path):
    robot = load_robot("planar6_ansaldo")
    q = np.linspace(0.0, 0.4, 20)[:, None] * np.ones(6)
    base = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0.5], [0, 0, 0, 1.0]])
    ee = np.array([_fk_polyline(robot, qi)[-1] for qi in q]) @ base[:3, :3].T + base[:3, 3]
    scenario = SimpleNamespace(name="toy", base=base, obstacles=OBSTACLES[:1],
                               solids=OBSTACLES[1:2], planes=OBSTACLES[2:3],
                               checkpoints=ee[[0, -1]])
    plan = SimpleNamespace(robot=robot, q=q, ee=ee, scenario=scenario,
                           plane_normal=np.array([0.0, -1.0, 0.0]))
    out = tmp_path / "plan3d.png"
    fig = plot_plan_3d(plan, out, n_poses=4)
    try:
        assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert [(ax.elev, ax.azim) for ax in fig.axes][-1] == (0.0, -90.0)
        gids = {c.get_gid() for c in fig.axes[0].collections}
        assert {"sphere:S1", "box:B1", "plane:ground"} <= gids     # obstacles, solids, planes
        last = _arm_lines(fig.axes[0])[3]
        np.testing.assert_allclose(last[-1], ee[-1], atol=1e-12)       # base pose applied
    finally:
        plt.close(fig)


@pytest.mark.parametrize(("kwargs", "word"), [
    ({"q_samples": np.zeros((2, 4))}, "q_samples"),
    ({"q_samples": np.array([[0.0, np.nan, 0, 0, 0]])}, "q_samples"),
    ({"path": np.zeros((3, 2))}, "path"),
    ({"views": ((30.0,),)}, "views"),
    ({"out": "figure.txt"}, "out"),
])
def test_bad_input_is_one_line_naming_the_argument_and_writes_nothing(tmp_path, kwargs,
                                                                      word):
    args = {"q_samples": np.zeros((2, 5))} | kwargs
    if "out" in kwargs:
        args["out"] = tmp_path / kwargs["out"]
    n_fig = len(plt.get_fignums())
    with pytest.raises(InputError) as err:
        plot_arm_3d("spatial5_concept", **args)
    msg = str(err.value)
    assert msg.startswith(word) and "\n" not in msg
    assert list(tmp_path.iterdir()) == []
    assert len(plt.get_fignums()) == n_fig                  # refused before drawing
