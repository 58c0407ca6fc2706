"""Controller synthesis: inner-loop plants from the models, H-infinity by LMIs."""

from .plant import Factored, JointPlants, NominalPlants, joint_plants, nominal

__all__ = ["Factored", "JointPlants", "NominalPlants", "joint_plants", "nominal"]
