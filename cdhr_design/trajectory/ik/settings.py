"""Settings of the null-space IK (eqs. (1.1)-(1.4)): the solution methods and
:class:`IKGains`, the gains and thresholds as a documented settings dataclass."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...errors import InputError

__all__ = ["IK_METHODS", "IKGains"]

#: solution methods of :func:`~.planner.plan_kinematic`
IK_METHODS: tuple[str, ...] = ("recursive", "eq1_1")

# --------------------------------------------------------------------------- settings


@dataclass(frozen=True)
class IKGains:
    """Gains and thresholds of the null-space IK.

    Attributes
    ----------
    kp : float
        Position feedback gain of the tracking task, 1/s.
    qd_l : float
        Joint velocity ``qd_l`` of eq. (1.3) that brings a joint back into its range, rad/s
        (clipped to the joint's ``qd_max``).
    limit_margin : float
        ``delta_q``: the limit task activates this far inside the hard limits, rad.
    obstacle_speed : float
        ``v_o``: speed away from an obstacle at the safety distance, m/s.
    activation_margin : float
        ``margin``, m: points are held at ``d_act = safety + margin`` from an obstacle
        (``v_2 = 0`` there), pushed away inside it and slowed down on approach from
        ``d_act + 2 margin``.
    posture : float
        Gain of the optional lowest-priority posture task, 1/s: ``k (q_c - q)`` with ``q_c``
        the middle of the joint ranges, projected into the null space of the three tasks
        (gradient projection, Liegeois 1977). It only resolves the redundancy the three
        tasks of eq. (1.1) leave free (the minimum-norm solution lets the posture drift);
        0, the default, is the three-task scheme of the text, which the built-in task
        needs no more than.
    approach : float
        Gain of the optional approach-direction task, 1/s: the tool axis (the last link)
        is turned towards the scenario's target, below the tracking task and above the
        posture task (method ``"recursive"`` only). 0, the default, leaves it off.
    eps : float
        Singular-value threshold below which damping starts, m/rad.
    lambda_max : float
        Largest damping factor, m/rad.
    """

    kp: float = 10.0
    qd_l: float = 0.2
    limit_margin: float = 0.05
    obstacle_speed: float = 0.1
    activation_margin: float = 0.05
    posture: float = 0.0
    approach: float = 0.0
    eps: float = 0.05
    lambda_max: float = 0.05

    def __post_init__(self) -> None:
        for name in ("kp", "qd_l", "limit_margin", "obstacle_speed", "activation_margin",
                     "eps", "lambda_max"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InputError(f"IKGains.{name}: expected a positive number, got {value!r}")
        for name in ("posture", "approach"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise InputError(f"IKGains.{name}: expected a non-negative number, got "
                                 f"{value!r}")

