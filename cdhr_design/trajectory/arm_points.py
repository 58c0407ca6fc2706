"""The arm's joint origins at a set of configurations: the polyline the 3-D figures
(:mod:`cdhr_design.plotting.arm3d`) draw and the mesh export
(:mod:`cdhr_design.export.arm_mesh`) turns into cylinders and spheres.

The points are the link end points of :mod:`.geometry` (the base origin, then every frame
origin of :attr:`Chain.fk` at a non-zero distance from the previous one, the tool last),
so a figure, a CAD file and the clearances of a plan show the same links. The input is
checked once here, so every caller refuses a bad ``q_samples`` with the same one line.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError
from ..models.robots import chain_of
from ..params import Robot, load_robot
from .geometry import distinct_frames, frame_origins

__all__ = ["as_robot", "checked_samples", "joint_points"]


def as_robot(robot: Robot | str, name: str = "robot") -> Robot:
    """A parameter set, loaded if given by its name or file.

    Parameters
    ----------
    robot : Robot or str
        Parameter set, or the name of a built-in set / a TOML file.
    name : str
        Argument name used in the error message.

    Raises
    ------
    InputError
        Neither a Robot nor a loadable robot parameter set.
    """
    if isinstance(robot, Robot):
        return robot
    if isinstance(robot, str):
        return load_robot(robot)
    raise InputError(f"{name}: expected a Robot parameter set or its name, got "
                     f"{type(robot).__name__}")


def checked_samples(q_samples: Any, n_q: int, name: str = "q_samples",
                    robot_name: str = "the robot") -> np.ndarray:
    """``q_samples`` as a (k, n_q) float array [rad], or a one-line :class:`InputError`.

    Parameters
    ----------
    q_samples : array_like
        (k, n_q) configurations, rad; a single (n_q,) configuration is one row.
    n_q : int
        Number of joint coordinates of the robot.
    name, robot_name : str
        Argument and robot names used in the message.

    Returns
    -------
    numpy.ndarray
        (k, n_q) configurations, rad (k >= 1), all finite.
    """
    try:
        arr = np.array(q_samples, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected an array of joint angles [rad] of shape "
                         f"(k, {n_q}), got {type(q_samples).__name__}") from None
    if arr.ndim == 1 and arr.shape[0] == n_q:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != n_q or arr.shape[0] < 1:
        raise InputError(f"{name}: expected shape (k, {n_q}) [rad] for {robot_name} "
                         f"(k >= 1), got {arr.shape}")
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        i, j = (int(v) for v in bad[0])
        raise InputError(f"{name}: configuration {i} joint {j + 1} is {arr[i, j]} "
                         "(expected finite angles in rad)")
    return arr


def joint_points(robot: Robot | str, q_samples: Any, base: Any = None) -> np.ndarray:
    """World positions of the joint origins (link end points) at every configuration.

    Parameters
    ----------
    robot : Robot or str
        Parameter set (or its name).
    q_samples : array_like
        (k, n_q) configurations, rad (a single (n_q,) configuration is accepted).
    base : array_like, optional
        4x4 pose of the robot base in the world (translation in m); default identity.

    Returns
    -------
    numpy.ndarray
        (k, p, 3) points, m: per configuration the base origin first, then every link end
        point, the tool (end effector) last.

    Raises
    ------
    InputError
        ``q_samples`` of the wrong shape or not finite, ``base`` not a finite 4x4 matrix.

    Examples
    --------
    >>> import numpy as np
    >>> joint_points("planar6_ansaldo", np.zeros(6))[0, -1].round(3).tolist()
    [3.0, 0.0, 0.0]
    """
    rob = as_robot(robot)
    chain = chain_of(rob)
    qs = checked_samples(q_samples, chain.n_q, robot_name=rob.name)
    if base is not None:
        base = np.array(base, dtype=float)
        if base.shape != (4, 4) or not np.all(np.isfinite(base)):
            raise InputError(f"base: expected a finite 4x4 pose matrix, got shape {base.shape}")
    keep, _lengths = distinct_frames(chain)
    idx = list(keep)
    return np.stack([frame_origins(chain, q, base)[idx] for q in qs])
