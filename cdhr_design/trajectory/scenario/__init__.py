"""Inspection scenarios (section 1.2.2, Fig. 1.2): checkpoints, target, obstacles, limits.

A :class:`Scenario` is data: the robot it is written for, the pose of the robot base in the
world, the checkpoints the end effector must pass (A, B, ... of Fig. 1.2), the point it must
look at (F), spherical obstacles (repulsive or attractive, eq. (1.4)), planes (ground,
ceiling), the joint limits (eqs. (1.2), (1.3)) and the speed of the path. Scenarios are
read from TOML (:func:`load_scenario`); the built-in ``manhole_inspection`` follows
Fig. 1.2.

Modules, one job each:

- :mod:`.model` -- :class:`Obstacle`, :class:`Plane`, :class:`Scenario` and its reference
  path (:meth:`Scenario.path`: the cubic spline through the checkpoints, traversed with a
  trapezoidal speed profile);
- :mod:`.shapes` -- :class:`Box` and :class:`Opening` (a plate with a round hole, the
  manhole of a 3-D scene): exact signed distances and the closest point of a link;
- :mod:`.checks` -- validation, :class:`ScenarioError` (one line naming the file, the
  section and the key);
- :mod:`.io` -- TOML loading with unit suffixes (``centre_m``, ``radius_mm``,
  ``speed_m_s``, ``q_min_deg`` ...) and the built-in scenarios.

Every value inside is SI and in the world frame.

>>> sc = load_scenario("manhole_inspection")
>>> sc.checkpoint_names[0], sc.target_name
('A', 'F')
"""

from .checks import OBSTACLE_KINDS, ScenarioError, frozen_array, validate_scenario
from .io import builtin_scenarios, load_scenario, scenario_from_dict
from .model import Obstacle, Plane, Scenario
from .shapes import SOLID_SECTIONS, Box, Opening, closest_on_segments

__all__ = [
    "OBSTACLE_KINDS",
    "SOLID_SECTIONS",
    "Box",
    "Obstacle",
    "Opening",
    "Plane",
    "Scenario",
    "ScenarioError",
    "builtin_scenarios",
    "closest_on_segments",
    "frozen_array",
    "load_scenario",
    "scenario_from_dict",
    "validate_scenario",
]
