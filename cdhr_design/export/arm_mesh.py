"""The arm along a plan as a mesh for CAD viewers: STL (one solid, millimetres), GLB
(one node per configuration, metres) or a self-contained interactive HTML view.

Each configuration is the union (manifold3d) of a cylinder of ``link_radius`` along every
link -- between consecutive joint origins of
:func:`cdhr_design.trajectory.arm_points.joint_points`, base origin first, end effector
last -- and a sphere of ``joint_radius`` at every joint origin: a closed, watertight
solid. The links are idealised (no cable routing, no housings): the file shows where the
arm is, for a clearance check or a layout in a CAD assembly, not how it is built.

Obstacles (taken by their shape, :func:`cdhr_design.trajectory.scene_shapes.scene_shape`:
spheres, boxes, cylinders, plates with a round opening; planes are unbounded and left
out) can be added to the GLB and
HTML scenes as nodes of their own; the STL holds the arm only, a solid to be placed in an
assembly.

Units. Inside, as everywhere in the package, lengths are SI (m). The **STL** is written
in **millimetres** (what CAD programs assume for an STL, which carries no unit; the
80-byte header says ``units: mm``). The **GLB** stays in **metres**, the unit the glTF 2.0
specification fixes, so viewers show it at true size. The **HTML** page is trimesh's
three.js viewer (:func:`trimesh.viewer.scene_to_html`) with the GLB scene embedded: one
file, no network access needed to view it (drag to orbit, scroll to zoom).

Files are written through :func:`cdhr_design.fileio.atomic_write`: the content is built
completely first, so a failure (bad argument, a mesh that is not closed) writes nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, ModelError
from ..fileio import atomic_write_bytes, check_output
from ..params import Robot
from ..trajectory.arm_points import as_robot, joint_points
from ..trajectory.scene_shapes import SceneShape, scene_shape

__all__ = ["ArmMeshInfo", "arm_meshes", "arm_solid", "export_arm"]

_MM = 1e3
#: mesh export formats (file suffix -> format name)
FORMATS = {".stl": "stl", ".glb": "glb", ".html": "html"}


@dataclass(frozen=True)
class ArmMeshInfo:
    """What :func:`export_arm` wrote.

    Attributes
    ----------
    path : Path
        File written.
    format : str
        ``"stl"``, ``"glb"`` or ``"html"``.
    units : str
        Length unit of the file: ``"mm"`` (STL) or ``"m"`` (GLB, HTML).
    n_configurations : int
        Configurations of the arm in the file.
    bounds : numpy.ndarray
        (2, 3) lower and upper corner of everything in the file (arm and obstacles), in
        ``units``.
    watertight : bool
        Every solid in the file is closed and manifold.
    n_faces : int
        Triangles in the file.
    obstacles : tuple of str
        Names of the obstacles in the file (GLB, HTML).
    not_exported : tuple of str
        Obstacles left out: planes (unbounded) and objects of no known shape.
    """

    path: Path
    format: str
    units: str
    n_configurations: int
    bounds: np.ndarray
    watertight: bool
    n_faces: int
    obstacles: tuple[str, ...] = ()
    not_exported: tuple[str, ...] = ()


def _checked_sizes(link_radius: float, joint_radius: float | None, segments: int
                   ) -> tuple[float, float, int]:
    try:
        lr = float(link_radius)
        jr = 1.4 * lr if joint_radius is None else float(joint_radius)
    except (TypeError, ValueError):
        raise InputError("link_radius, joint_radius: expected numbers in m") from None
    for name, val in (("link_radius", lr), ("joint_radius", jr)):
        if not (np.isfinite(val) and val > 0):
            raise InputError(f"{name}: expected a positive radius in m, got {val:g}")
    if isinstance(segments, bool) or not isinstance(segments, (int, np.integer)) \
            or segments < 8:
        raise InputError(f"segments: expected an integer >= 8, got {segments!r}")
    return lr, jr, int(segments)


def _cylinder(a: np.ndarray, b: np.ndarray, radius: float, segments: int):
    """manifold3d cylinder of ``radius`` from ``a`` to ``b`` (m), None if a == b."""
    import manifold3d

    d = b - a
    h = float(np.linalg.norm(d))
    if h < 1e-9:
        return None
    ez = d / h
    ex = np.cross(ez, [1.0, 0.0, 0.0] if abs(ez[0]) < 0.9 else [0.0, 1.0, 0.0])
    ex /= np.linalg.norm(ex)
    ey = np.cross(ez, ex)
    m = np.column_stack([ex, ey, ez, a])
    return manifold3d.Manifold.cylinder(h, radius, radius, segments).transform(m)


def _configuration_solid(points: np.ndarray, link_radius: float, joint_radius: float,
                         segments: int):
    """manifold3d union of the links and joints of one configuration (m)."""
    import manifold3d

    parts = [manifold3d.Manifold.sphere(joint_radius, segments).translate(tuple(p))
             for p in points]
    for a, b in zip(points[:-1], points[1:], strict=True):
        c = _cylinder(a, b, link_radius, segments)
        if c is not None:
            parts.append(c)
    return manifold3d.Manifold.batch_boolean(parts, manifold3d.OpType.Add)


def _to_trimesh(solid, scale: float = 1.0):
    import trimesh

    mesh = solid.to_mesh()
    tm = trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3] * scale,
                         np.asarray(mesh.tri_verts), process=True)
    if not tm.is_watertight:
        raise ModelError("arm mesh: the union of links and joints is not a closed solid")
    return tm


def _obstacle_mesh(sh: SceneShape, segments: int):
    """trimesh of a bounded obstacle shape (m), None for a plane."""
    import trimesh

    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = sh.rotation, sh.centre
    if sh.kind == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=sh.radius)
        mesh.apply_translation(sh.centre)
    elif sh.kind == "box":
        mesh = trimesh.creation.box(extents=2.0 * sh.half, transform=pose)
    elif sh.kind == "cylinder":
        mesh = trimesh.creation.cylinder(sh.radius, height=2.0 * sh.half[2],
                                         sections=segments, transform=pose)
    elif sh.kind == "opening":
        mesh = trimesh.creation.annulus(sh.hole_radius, sh.radius, height=2.0 * sh.half[2],
                                        sections=4 * segments, transform=pose)
    else:
        return None
    rgba = (60, 170, 60, 90) if sh.free else (150, 150, 150, 140)
    mesh.visual.face_colors = np.array(rgba, dtype=np.uint8)
    return mesh


def _add_obstacles(scene, obstacles: Any, segments: int) -> tuple[list[str], list[str]]:
    """Add the bounded obstacles to ``scene``; (names added, names left out)."""
    added, left = [], []
    try:
        items = list(obstacles)
    except TypeError:
        raise InputError(f"obstacles: expected an iterable of obstacles, got "
                         f"{type(obstacles).__name__}") from None
    for k, ob in enumerate(items):
        sh = scene_shape(ob, k)
        mesh = None if sh is None else _obstacle_mesh(sh, segments)
        if mesh is None:
            left.append(str(getattr(ob, "name", f"obstacle {k + 1}")))
            continue
        name = f"obstacle_{k:02d}_{sh.name}"
        scene.add_geometry(mesh, node_name=name, geom_name=name)
        added.append(sh.name)
    return added, left


def arm_meshes(robot: Robot | str, q_samples: Any, link_radius: float = 0.02, *,
               joint_radius: float | None = None, base: Any = None, segments: int = 24,
               obstacles: Any = ()):
    """The arm at each configuration as one watertight mesh, gathered in a scene.

    Parameters
    ----------
    robot : Robot or str
        Parameter set (or its name).
    q_samples : array_like
        (k, n_q) configurations, rad (one (n_q,) configuration accepted).
    link_radius : float
        Radius of the link cylinders, m.
    joint_radius : float, optional
        Radius of the joint spheres, m (default ``1.4 * link_radius``).
    base : array_like, optional
        4x4 pose of the robot base in the world (translation in m); default identity.
    segments : int
        Segments around a cylinder or a sphere's great circle (>= 8).
    obstacles : iterable, optional
        Obstacles added as nodes ``obstacle_<k>_<name>`` (spheres, boxes, cylinders;
        lengths in m); planes and unknown shapes are listed in
        ``scene.metadata["not_exported"]``.

    Returns
    -------
    trimesh.Scene
        In metres; node ``configuration_<j>`` holds configuration ``j``'s solid (face
        colour light for the first configuration, dark for the last).

    Raises
    ------
    InputError
        ``q_samples`` of the wrong shape or not finite, a radius not positive, ``base``
        not a 4x4 pose (one line naming the argument).

    Examples
    --------
    >>> import numpy as np
    >>> scene = arm_meshes("planar6_ansaldo", np.zeros((2, 6)))
    >>> len(scene.graph.nodes_geometry)
    2
    """
    import trimesh

    rob = as_robot(robot)
    lr, jr, seg = _checked_sizes(link_radius, joint_radius, segments)
    pts = joint_points(rob, q_samples, base)
    scene = trimesh.Scene()
    n = pts.shape[0]
    for j, p in enumerate(pts):
        mesh = _to_trimesh(_configuration_solid(p, lr, jr, seg))
        shade = 0.35 + 0.65 * j / max(n - 1, 1)
        rgb = np.array([0.85, 0.9, 1.0]) * (1 - shade) + np.array([0.03, 0.19, 0.42]) * shade
        mesh.visual.face_colors = np.append(np.round(255 * rgb), 255).astype(np.uint8)
        name = f"configuration_{j:02d}"
        scene.add_geometry(mesh, node_name=name, geom_name=name)
    added, left = _add_obstacles(scene, obstacles, seg)
    scene.metadata.update({"units": "m", "robot": rob.name, "obstacles": tuple(added),
                           "not_exported": tuple(left)})
    return scene


def arm_solid(robot: Robot | str, q_samples: Any, link_radius: float = 0.02, *,
              joint_radius: float | None = None, base: Any = None, segments: int = 24):
    """All configurations merged into one watertight solid, in millimetres (the STL body).

    Parameters are those of :func:`arm_meshes` (lengths in m, angles in rad).

    Returns
    -------
    trimesh.Trimesh
        The union of every configuration's links and joints, vertices in mm.
    """
    import manifold3d

    rob = as_robot(robot)
    lr, jr, seg = _checked_sizes(link_radius, joint_radius, segments)
    pts = joint_points(rob, q_samples, base)
    solids = [_configuration_solid(p, lr, jr, seg) for p in pts]
    return _to_trimesh(manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add),
                       scale=_MM)


def _stl_bytes(mesh, robot_name: str, n: int) -> bytes:
    data = bytearray(mesh.export(file_type="stl"))
    # a binary STL header must not start with "solid" (readers would take it for ASCII)
    head = f"cdhr_design arm {robot_name}, {n} configurations, units: mm"
    data[:80] = head.encode("ascii", "replace")[:80].ljust(80, b" ")
    return bytes(data)


def _non_empty(obstacles: Any) -> bool:
    if obstacles is None:
        return False
    try:
        return len(obstacles) > 0
    except TypeError:
        return True


def export_arm(path: str | Path, robot: Robot | str, q_samples: Any,
               link_radius: float = 0.02, *, joint_radius: float | None = None,
               base: Any = None, segments: int = 24, obstacles: Any = ()) -> ArmMeshInfo:
    """Write the arm along a plan for a CAD viewer, atomically.

    ``.stl``: every configuration merged into one watertight solid, in **millimetres**
    (STL carries no unit; CAD programs assume mm, and the header says so). ``.glb``: a
    glTF binary scene with one node per configuration (and one per obstacle), in
    **metres** (the glTF unit). ``.html``: that scene in trimesh's self-contained
    three.js viewer, for a browser or a report.

    Parameters
    ----------
    path : str or Path
        Target file, ending in ``.stl`` or ``.glb``.
    robot : Robot or str
        Parameter set (or its name).
    q_samples : array_like
        (k, n_q) configurations, rad, e.g. ``plan.poses(8)`` of a
        :class:`~cdhr_design.trajectory.KinematicPlan`.
    link_radius : float
        Radius of the link cylinders, m.
    joint_radius : float, optional
        Radius of the joint spheres, m (default ``1.4 * link_radius``).
    base : array_like, optional
        4x4 pose of the robot base in the world (translation in m), e.g.
        ``plan.scenario.base``; default identity.
    segments : int
        Segments around a cylinder or a sphere's great circle (>= 8).
    obstacles : iterable, optional
        Obstacles for the GLB and HTML scenes (spheres, boxes, cylinders; lengths in m),
        e.g. ``plan.scenario.obstacles``; refused for an STL, which holds the arm only.

    Returns
    -------
    ArmMeshInfo
        What was written (bounds in the file's unit).

    Raises
    ------
    InputError
        ``path`` with another suffix or not writable, ``q_samples`` of the wrong shape or
        not finite, a radius not positive, obstacles for an STL (one line naming the
        argument; nothing written).

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "arm.stl"
    >>> info = export_arm(out, "planar6_ansaldo", np.zeros(6))
    >>> info.units, info.watertight, bool(info.bounds[1, 0] > 3000.0)
    ('mm', True, True)
    """
    target = check_output(path, "path", suffixes=tuple(FORMATS))
    fmt = FORMATS[target.suffix.lower()]
    rob = as_robot(robot)
    kw = {"joint_radius": joint_radius, "base": base, "segments": segments}
    if fmt == "stl":
        if _non_empty(obstacles):
            raise InputError("obstacles: an STL holds the arm only (one solid); export the "
                             "obstacles to a .glb or .html scene")
        mesh = arm_solid(rob, q_samples, link_radius, **kw)
        n = joint_points(rob, q_samples, base).shape[0]
        data = _stl_bytes(mesh, rob.name, n)
        info = ArmMeshInfo(target, "stl", "mm", n, np.array(mesh.bounds), True,
                           len(mesh.faces))
    else:
        scene = arm_meshes(rob, q_samples, link_radius, obstacles=obstacles, **kw)
        if fmt == "glb":
            data = scene.export(file_type="glb")
        else:
            from trimesh.viewer import scene_to_html

            data = scene_to_html(scene).encode("utf-8")
        arms = [m for name, m in scene.geometry.items() if name.startswith("configuration_")]
        info = ArmMeshInfo(target, fmt, "m", len(arms), np.array(scene.bounds),
                           all(m.is_watertight for m in arms),
                           sum(len(m.faces) for m in scene.geometry.values()),
                           scene.metadata["obstacles"], scene.metadata["not_exported"])
    atomic_write_bytes(target, data)
    return info
