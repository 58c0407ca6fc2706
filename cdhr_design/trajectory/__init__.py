"""Trajectories for inspection tasks (section 1.2.2): scenarios and null-space IK
(eqs. (1.1)-(1.4)), optimal control, replay.

A :class:`Scenario` (checkpoints, target, obstacles, planes, joint limits) is read from
TOML (:mod:`.scenario`); :func:`plan_kinematic` turns it into a joint trajectory by
task-priority differential inverse kinematics (joint limits > obstacle avoidance >
end-effector tracking, :mod:`.ik`), and :func:`actuator_trajectory` maps that to the
cable anchors through J_l (:func:`cdhr_design.models.routing.anchor_trajectory`);
:func:`plan_optimal` refines it by optimal control on the elastic model (CasADi Opti +
IPOPT, collocation or multiple shooting, :mod:`.ocp`); :mod:`.closed_loop` follows a plan
with the cascade. The link points and distances all of them use are :mod:`.geometry`.
The Fig. 1.3 comparison of a rigid-model plan and the elastic-aware one is a study,
:func:`cdhr_design.analysis.elasticity.elasticity_comparison` (also reachable here).

>>> from cdhr_design.trajectory import load_scenario, plan_kinematic
>>> sc = load_scenario("manhole_inspection")
>>> len(sc.checkpoints), sc.target_name
(5, 'F')
>>> plan = plan_kinematic(sc, dt=0.02)
>>> all(c.reached for c in plan.checkpoints), min(plan.min_clearance.values()) >= 0
(True, True)
"""

from .geometry import LinkKinematics, link_kinematics, segment_closest_point, segment_distance
from .ik import (
    IK_METHODS,
    Check,
    CheckpointReach,
    IKGains,
    KinematicPlan,
    actuator_trajectory,
    anchor_trajectory,
    plan_kinematic,
)
from .ocp import (
    METHODS,
    OcpError,
    OcpResult,
    OcpSettings,
    OcpWeights,
    TrackingReference,
    plan_optimal,
    tracking_reference,
)
from .scenario import (
    OBSTACLE_KINDS,
    Box,
    Obstacle,
    Opening,
    Plane,
    Scenario,
    ScenarioError,
    builtin_scenarios,
    load_scenario,
    scenario_from_dict,
)

__all__ = [
    "METHODS", "ElasticityComparison", "OcpError", "OcpResult", "OcpSettings", "OcpWeights",
    "TrackingReference", "elasticity_comparison", "plan_optimal", "tracking_reference",
    "IK_METHODS", "OBSTACLE_KINDS", "Check", "CheckpointReach", "IKGains", "KinematicPlan",
    "Box", "LinkKinematics", "Obstacle", "Opening", "Plane", "Scenario", "ScenarioError",
    "actuator_trajectory",
    "anchor_trajectory", "builtin_scenarios", "link_kinematics", "load_scenario",
    "plan_kinematic", "scenario_from_dict", "segment_closest_point", "segment_distance",
]


def __getattr__(name: str):
    """:func:`elasticity_comparison` and :class:`ElasticityComparison` live in
    :mod:`cdhr_design.analysis.elasticity` (a study above the trajectory tools); they are
    reached from here on first use, so importing the trajectory package does not import
    the analysis package."""
    if name in ("elasticity_comparison", "ElasticityComparison"):
        from ..analysis import elasticity

        return getattr(elasticity, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
