"""The path constraints of the OCP as groups of margins ``margin(x, u) >= 0`` in physical
units: joint limits, current limits, cable slack (F_1, F_2 >= 0), the distance of every
link segment from every repulsive sphere and of every frame origin from every plane
(section 1.2.2; the link geometry is :mod:`cdhr_design.trajectory.geometry`)."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...models.system import System
from ..geometry import distinct_frames, frame_origins, segment_distance_sq
from .reference import TrackingReference
from .statemap import depends

__all__ = ["ConstraintGroup", "frame_points", "link_segments", "margin_violation",
           "path_groups"]


@dataclass
class ConstraintGroup:
    """A family of path constraints ``margin(x, u) >= 0`` in physical units.

    Attributes
    ----------
    kind : str
        ``"joint"``, ``"current"``, ``"slack"``, ``"obstacle"``, ``"plane"``.
    labels : list of str
        One per scalar constraint (``"obstacle 'rock' on link 2"``).
    unit : str
        Unit of the margins (``"rad"``, ``"A"``, ``"N"``, ``"m"``).
    scale : numpy.ndarray
        Per scalar, the magnitude the NLP divides the margin by.
    expr : casadi.SX
        The margins as a function of the model's (x, u).
    squared : numpy.ndarray or None
        Obstacles: the margin is d^2 - R^2 (smooth); R [m] per scalar.
    """

    kind: str
    labels: list[str]
    unit: str
    scale: np.ndarray
    expr: ca.SX | None = None
    squared: np.ndarray | None = None


def frame_points(system: System, base: np.ndarray) -> tuple[list[ca.SX], list[str]]:
    """World positions of the base origin and of every frame origin as expressions in the
    model's state (:func:`~cdhr_design.trajectory.geometry.frame_origins`), and their
    labels (``"base"``, ``"frame k"``, ``"end effector"``)."""
    chain = system.robot_model.chain
    pts = frame_origins(chain, system.outputs["chain.q"], base)
    labels = ["base"] + [f"frame {i}" for i in range(chain.n_rows)]
    if chain.tool is not None:
        labels.append("end effector")
    return pts, labels


def link_segments(system: System, base: np.ndarray) -> list[tuple[ca.SX, ca.SX, int]]:
    """Segments between consecutive distinct frame origins, with the link (1-based DH
    row) carrying each; link 0 is the base
    (:func:`~cdhr_design.trajectory.geometry.distinct_frames`)."""
    pts, _ = frame_points(system, base)
    keep, _lengths = distinct_frames(system.robot_model.chain)
    return [(pts[a], pts[b], b - 1) for a, b in zip(keep[:-1], keep[1:], strict=True)]


def path_groups(system: System, ref: TrackingReference, vmax, imax) -> list[ConstraintGroup]:
    """The path constraints on (x, u) as margins (>= 0 is satisfied); ``vmax`` [V] (unused:
    the voltage bound is a bound on the NLP's inputs) and ``imax`` [A] per joint."""
    out = system.outputs
    n = system.robot_model.n_joints
    groups = []
    qv = out["chain.q"]
    if ref.q_min is not None and ref.q_max is not None:
        groups.append(ConstraintGroup(
            "joint", [f"lower joint limit on joint {i + 1}" for i in range(n)]
            + [f"upper joint limit on joint {i + 1}" for i in range(n)], "rad", np.ones(2 * n),
            ca.vertcat(qv - ca.DM(ref.q_min), ca.DM(ref.q_max) - qv)))
    cur = out["actuator.current"]
    groups.append(ConstraintGroup(
        "current", [f"current limit on joint {i + 1}" for i in range(n)] * 2, "A",
        np.concatenate([imax, imax]), ca.vertcat(ca.DM(imax) - cur, ca.DM(imax) + cur)))
    if "cables" in system.component_states:
        groups.append(ConstraintGroup(
            "slack", [f"cable 1 of joint {i + 1} slack" for i in range(n)]
            + [f"cable 2 of joint {i + 1} slack" for i in range(n)], "N",
            np.concatenate([np.asarray(system.robot_model.robot.cables.preload, float)] * 2),
            ca.vertcat(out["cables.F1"], out["cables.F2"])))
    rep = [o for o in ref.obstacles if getattr(o, "kind", "repulsive") == "repulsive"]
    if rep:
        segs = link_segments(system, ref.base)
        exprs, labels, radii = [], [], []
        for ob in rep:
            c = ca.DM(np.asarray(ob.centre, float))
            rad = float(ob.radius) + float(getattr(ob, "safety", 0.0))
            for a, b, link in segs:
                exprs.append(segment_distance_sq(a, b, c) - rad**2)
                labels.append(f"obstacle {ob.name!r} on link {link}")
                radii.append(rad)
        radii = np.asarray(radii)
        groups.append(ConstraintGroup("obstacle", labels, "m", radii**2, ca.vertcat(*exprs),
                                      squared=radii))
    if ref.planes:
        pts, names = frame_points(system, ref.base)
        exprs, labels = [], []
        for pl in ref.planes:
            nrm = np.asarray(pl.normal, float)
            nrm = nrm / np.linalg.norm(nrm)
            for p, name in zip(pts, names, strict=True):
                if not depends(p, system.x):
                    continue
                exprs.append(ca.dot(ca.DM(nrm), p - ca.DM(np.asarray(pl.point, float)))
                             - float(getattr(pl, "safety", 0.0)))
                labels.append(f"plane {pl.name!r} at {name}")
        groups.append(ConstraintGroup("plane", labels, "m", np.ones(len(labels)),
                                      ca.vertcat(*exprs)))
    return groups


def margin_violation(group: ConstraintGroup, value: np.ndarray) -> np.ndarray:
    """Violation in the group's units (positive = violated) from raw margin values."""
    value = np.asarray(value, float)
    if group.squared is not None:
        rad = group.squared.reshape((-1,) + (1,) * (value.ndim - 1))
        return rad - np.sqrt(np.maximum(value + rad**2, 0.0))
    return -value
