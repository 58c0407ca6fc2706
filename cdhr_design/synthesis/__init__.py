"""Controller synthesis: inner-loop plants from the models, weights, LMI H-infinity,
reduction, verification, outer PD + gravity loop, export."""

from .hinf import HinfResult, SynthesisError, generalized_plant, hinf_lmi, hinf_syn
from .plant import Factored, JointPlants, NominalPlants, joint_plants, nominal

__all__ = ["Factored", "HinfResult", "JointPlants", "NominalPlants", "SynthesisError",
           "generalized_plant", "hinf_lmi", "hinf_syn", "joint_plants", "nominal"]
