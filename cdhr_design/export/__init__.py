"""File exports of results for other tools (CAD viewers).

:mod:`.arm_mesh` writes the arm along a plan as an STL solid (mm), a GLB scene (m, one
node per configuration and per obstacle) or a self-contained interactive HTML view of
that scene (trimesh's three.js viewer). Pulley exports (STL/DXF of a designed profile) live with the
pulley tool, :mod:`cdhr_design.pulley.export`.
"""

from .arm_mesh import ArmMeshInfo, arm_meshes, arm_solid, export_arm

__all__ = ["ArmMeshInfo", "arm_meshes", "arm_solid", "export_arm"]
