"""Null-space task-priority differential inverse kinematics (section 1.2.2, eqs. (1.1)-(1.4)).

Three tasks, in order of priority (the text: "setting as primary task joint limits
satisfaction, as secondary task obstacles avoidance, and as tertiary task following the
desired trajectory"):

1. **Joint limits** (eqs. (1.2), (1.3)). ``J_1^dagger = H``, a diagonal activation matrix with
   ``h_ii = 1`` when joint ``i`` is at or beyond its (activation) limit, and
   ``v_1,i = +qd_l`` below the lower limit, ``-qd_l`` above the upper one. The text's
   symmetric ``|q_i| >= q_i,max`` is generalised to ``q_i <= q_min,i + delta_q`` or
   ``q_i >= q_max,i - delta_q``: the task activates ``delta_q`` inside the hard limits so
   that the fixed-step integration never crosses them.
2. **Obstacle avoidance** (eq. (1.4)). For every repulsive sphere and every link (the segment
   between consecutive frame origins), ``p_o`` is the point of the link closest to the
   centre ``p_c`` (closest points of adjacent links less than 0.1 m apart, i.e. at their
   common joint, give one row); for every plane and every frame origin, the origin
   itself. Each gives a row ``n_o^T J(p_o)`` of ``J_2`` (``n_o`` of eq. (1.4), or the plane
   normal) and ``v_2 = v_o (d_act - d) / margin``, with ``d = |p_o - p_c| - r_o`` (plane:
   the signed distance) and ``d_act = safety + margin``: inside ``d_act`` it is the
   velocity away from the obstacle of the text (``v_o`` at the safety distance); outside,
   up to ``d_act + 2 margin``, it is negative and bounds the speed of approach (a
   velocity damper), so the obstacle rows come into play without a jump. The rows are
   lower bounds ``n_o^T J qd >= v_2``: a row is enforced as an equality only while the
   motion would otherwise violate it (see ``"recursive"`` below), so a point already
   moving away is left alone. An attractive sphere acts on the link end points (joints
   and tool) inside it: such a point is pulled back towards the centre (``-n_o``) when
   its depth ``r_o - |p_o - p_c|`` drops below ``d_act``; once deeper than the safety
   distance it is held inside (a convex sphere then holds the links between such points
   too). Points outside an attractive sphere are free. The solids of a 3-D scenario (boxes
   and plates with a round opening, :mod:`cdhr_design.trajectory.scenario.shapes`) give
   the same rows as a repulsive sphere, with ``p_o`` the link point of least signed
   distance (a grid search along the link) and ``n_o`` the outward gradient of the exact
   signed distance there.
3. **End-effector tracking**: ``J_3`` the position Jacobian of the tool point, ``v_3 =
   v_ref + K_p (p_ref - p)`` (velocity feed-forward and position feedback) on the
   reference :meth:`Scenario.path`. For a planar chain both are reduced to the plane of
   motion (the out-of-plane row of ``J_3`` is identically zero); for a spatial chain
   (``spatial5_concept``) they are the three rows of the position.
4. **Approach direction** (optional, ``IKGains.approach > 0``, method ``"recursive"``):
   the tool axis (the unit vector of the last link) is turned towards the scenario's
   target, in the null space of the three tasks above.

Two solution methods (``method=``):

* ``"recursive"`` (default): the exact task-priority form of Siciliano and Slotine (1991),
  ``qd_1 = H v_1``, ``qd_2 = qd_1 + (J_2 N_1)^# (v_2 - J_2 qd_1)``,
  ``qd = qd_2 + (J_3 N_12)^# (v_3 - J_3 qd_2)`` with ``N_1 = I - H`` and ``N_12`` the
  projector onto the null space of ``[H; J_2]``, where ``J_2`` holds the enforced rows. A
  lower-priority task never changes a higher-priority task velocity, so the enforced
  rows hold exactly (up to damping). The enforced set is found by a primal active-set
  iteration warm-started from the previous step: add the most violated row, release an
  enforced row when the solution without it satisfies it.
* ``"eq1_1"``: eq. (1.1) as printed, ``qd = J_1^# v_1 + N_1 J_2^# v_2 + N_1 N_2 J_3^# v_3``,
  every row inside ``d_act`` enforced. When ``N_1`` and ``N_2`` do not commute its
  tertiary term can disturb the secondary task, and an enforced row pushes a point away
  even when the tracking task already moves it away; clearances and checkpoints are not
  guaranteed. It is kept for comparison with the text.

An optional lowest-priority posture task (``IKGains.posture``, off by default)
pulls the joints towards the middle of their ranges in the remaining null space.

``^#`` is a damped least-squares pseudo-inverse (singularity-robust inverse of Nakamura
and Hanafusa) with the variable damping of Chiaverini: with ``sigma_min`` the least
non-zero singular value, ``lambda^2 = 0`` if ``sigma_min >= eps`` and ``lambda^2 =
lambda_max^2 (1 - (sigma_min / eps)^2)`` otherwise (``eps`` and ``lambda_max`` in m/rad,
:class:`IKGains`). Null-space projectors use the undamped pseudo-inverse (singular values
below ``1e-9 sigma_max`` count as zero). The joint velocity is then scaled uniformly so
that no ``|qd_i|`` exceeds ``qd_max,i`` (the direction of every task is kept), and
integrated with a fixed-step explicit Euler rule ``q_{k+1} = q_k + dt qd_k``.

Modules, one job each: :mod:`.settings` (:data:`IK_METHODS`, :class:`IKGains`),
:mod:`.solvers` (the damped pseudo-inverse and the two solution methods), :mod:`.planner`
(:func:`plan_kinematic`, :func:`actuator_trajectory`), :mod:`.result`
(:class:`KinematicPlan`). The link points and distances are those of
:mod:`cdhr_design.trajectory.geometry`; the cable mapping through J_l is
:func:`cdhr_design.models.routing.anchor_trajectory`.

>>> from cdhr_design.trajectory import load_scenario
>>> plan = plan_kinematic(load_scenario("manhole_inspection"), dt=0.02)
>>> plan.status.value, len(plan.checks()) > 5
('passed', True)
"""

from ...models.routing import anchor_trajectory
from ...results import Check
from ..geometry import LinkKinematics, link_kinematics, segment_closest_point
from .planner import actuator_trajectory, plan_kinematic
from .result import CheckpointReach, KinematicPlan
from .settings import IK_METHODS, IKGains

__all__ = [
    "IK_METHODS",
    "Check",
    "CheckpointReach",
    "IKGains",
    "KinematicPlan",
    "LinkKinematics",
    "actuator_trajectory",
    "anchor_trajectory",
    "link_kinematics",
    "plan_kinematic",
    "segment_closest_point",
]
