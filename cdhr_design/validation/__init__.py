"""Closed-loop validation of designs on the nonlinear model (Fig. 3.10, Table 3.2).

The package's entry points, importable from here:

* the design to validate (:mod:`.design`): :class:`CascadeDesign`,
  :class:`InnerController`, :func:`synthesised_design`, :func:`design_from_files`,
  :func:`load_inner_controllers`, :func:`load_outer_gains`, :func:`joint_numbers`;
  trajectories (:mod:`.trajectory`): :class:`JointTrajectory`, :class:`PathTrajectory`;
  the hardware effects (:mod:`.hardware`): :class:`HardwareModel`; the discrete cascade
  (:mod:`.cascade`): :class:`CascadeController`;
* the validator (:mod:`.validator`): :func:`validate` -> :class:`ValidationReport`
  against :class:`ValidationRequirements`, and :func:`validation_sample` for sweeps;
* Monte-Carlo robustness (:mod:`.montecarlo`): :func:`robustness` ->
  :class:`RobustnessResult`;
* the linearised closed loop (:mod:`.stability`): :func:`closed_loop_modes`,
  :func:`modes_along`, :func:`inner_gain_margin`; the coupled arm (:mod:`.coupled`):
  :func:`coupled_models`; the whole-arm design (:mod:`.arm`): :func:`arm_design`,
  :func:`coupled_verification`, :func:`design_poses`, :func:`read_poses`; the cable-mode
  damping (:mod:`.damping`): :func:`cable_mode_damping`.

Every result derives from :class:`cdhr_design.results.Result` (``status``, ``passed``,
``table()``, ``to_dict()``, ``to_json()``, ``plot()``).

The validator's module is :mod:`.validator` and the sweep's package :mod:`.montecarlo`,
named apart from the functions :func:`validate` and :func:`robustness`, so
``validation.validate`` is always the function.

The names are loaded when first used (PEP 562), so importing one light submodule --
:mod:`.trajectory`, or :mod:`.montecarlo` in a sweep's worker process -- does not import
CasADi, python-control and the validator.
"""

from __future__ import annotations

import importlib

#: submodule -> the entry points it defines
_EXPORTS = {
    "arm": ("ArmDesignResult", "CoupledVerification", "arm_design", "coupled_verification",
            "damping_range_of", "design_poses", "read_poses"),
    "cascade": ("CascadeController",),
    "coupled": ("CoupledModel", "CoupledModels", "coupled_models"),
    "damping": ("CableModeDamping", "cable_mode_damping"),
    "design": ("B13", "CascadeDesign", "InnerController", "ValidationError",
               "design_from_files", "joint_numbers", "load_inner_controllers",
               "load_outer_gains", "synthesised_design"),
    "hardware": ("HardwareModel",),
    "montecarlo": ("RobustnessResult", "robustness"),
    "stability": ("ClosedLoopModes", "GainMargin", "Linearisation", "closed_loop_modes",
                  "inner_gain_margin", "modes_along"),
    "trajectory": ("JointTrajectory", "PathTrajectory", "TrajectoryError"),
    "validator": ("ValidationReport", "ValidationRequirements", "validate",
                 "validation_sample"),
}
_HOME = {name: module for module, names in _EXPORTS.items() for name in names}
__all__ = sorted(_HOME)


def __getattr__(name: str):
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOME))
