"""Non-circular pulley torque generators (chapter 4): analytic baseline, convex design,
refinement, geometric torque verification, spring sizing, STL/DXF export.

>>> from cdhr_design.pulley import design_pulleys, load_spec
>>> report = design_pulleys(load_spec("generic"))
>>> report["analytic"].feasible, report["convex"].feasible
(False, True)
"""

from .antagonistic import SubProfile, TorqueSplit, offset_rule, split_problem, split_torque
from .convex import (
    CONSTRAINT_FAMILIES,
    PulleyInfeasibleError,
    SolverInfo,
    analytic_moment_arm,
    convex_moment_arm,
    refined_moment_arm,
)
from .design import METHODS, design_method, design_pulleys, verification_angles
from .errors import PulleyProfileError, PulleySpecError
from .geometry import (
    MomentArm,
    curvature_function,
    profile_points,
    regularity_function,
    sufficient_regularity_function,
)
from .result import MethodResult, PulleyDesignReport, PulleyResult, RobotContext
from .robot import design_for_robot, gravity_torque_samples
from .spec import (
    DesiredTorque,
    PulleySpec,
    builtin_spec_names,
    dumps_spec,
    load_spec,
)
from .spring import (
    SpringChoice,
    choose_spring,
    initial_elongation_for_radius,
    stiffness_for_radius,
)
from .verify import Failure, PulleyGeometry, TorqueVerification, verify_torque

__all__ = [
    "CONSTRAINT_FAMILIES",
    "DesiredTorque",
    "Failure",
    "METHODS",
    "MethodResult",
    "MomentArm",
    "PulleyDesignReport",
    "PulleyGeometry",
    "PulleyInfeasibleError",
    "PulleyProfileError",
    "PulleyResult",
    "PulleySpec",
    "PulleySpecError",
    "RobotContext",
    "SolverInfo",
    "SpringChoice",
    "SubProfile",
    "TorqueSplit",
    "TorqueVerification",
    "analytic_moment_arm",
    "builtin_spec_names",
    "choose_spring",
    "convex_moment_arm",
    "curvature_function",
    "design_for_robot",
    "design_method",
    "design_pulleys",
    "dumps_spec",
    "gravity_torque_samples",
    "initial_elongation_for_radius",
    "load_spec",
    "offset_rule",
    "profile_points",
    "refined_moment_arm",
    "regularity_function",
    "split_problem",
    "split_torque",
    "stiffness_for_radius",
    "sufficient_regularity_function",
    "verification_angles",
    "verify_torque",
]
