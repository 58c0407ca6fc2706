"""Controller synthesis: inner-loop plants from the models, weights, H-infinity synthesis
(LMI and certified Riccati paths), reduction, verification, the whole-arm design, the
outer PD + gravity loop, export.

Entry points: :func:`design_inner_loop` (one joint's force loop, Table 3.1 verified),
:func:`hinf_syn` (any generalized plant, built with :func:`partitioned_plant`),
:func:`load_requirements` (a requirements file).
"""

from .hinf import (
    HinfResult,
    SynthesisError,
    hinf_lmi,
    hinf_riccati,
    hinf_syn,
    partitioned_plant,
)
from .inner import InnerLoopDesign, design_inner_loop, mixed_sensitivity_plant
from .plant import Factored, JointPlants, NominalPlants, joint_plants, nominal
from .requirements import Requirements, Weights, load_requirements
from .verification import RobustVerification, Verification, verify, verify_robust

__all__ = ["Factored", "HinfResult", "InnerLoopDesign", "JointPlants", "NominalPlants",
           "Requirements", "RobustVerification", "SynthesisError", "Verification", "Weights",
           "design_inner_loop", "hinf_lmi", "hinf_riccati", "hinf_syn", "joint_plants",
           "load_requirements", "mixed_sensitivity_plant", "nominal", "partitioned_plant",
           "verify", "verify_robust"]
