"""Identified values back into parameter sets (what the models load)."""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from ..params import CableMaterial, Robot, load, load_robot
from ..params.schema import BushingFriction, HarmonicFriction
from .errors import IdentificationError

if TYPE_CHECKING:                      # the result imports this module, not the reverse
    from .result import FitResult

__all__ = ["to_params"]


def _half(result: FitResult, name: str) -> float:
    return result.half_width(name)


def to_params(result: FitResult, base: Robot | CableMaterial | str | None = None):
    """A copy of ``base`` with the identified values of ``result``.

    - harmonic: the robot's [harmonic_friction] (alpha, beta and their 95 % half-widths),
      every joint; default base ``gear_joint_bench``.
    - bushing: the robot's [bushing_friction] (Table 5.3 layout), a1 and a2 referred to
      the cable's rest tension as the table's are (the fit's are to the mean tension the
      procedure subtracts; :func:`~.bushing.reference_tensions`), unless the logs have no
      rest; default ``gear_joint_bench``.
    - cable: a cable material (K1, c2, K3, c3 with uncertainties); default base
      ``zylon_pbo`` for the fields not identified (diameter, mass, ...).
    - cable_damping: the material's structural damping -- tau_d with its 95 % interval
      (``damping_time_s``, ``_min_s``, ``_max_s``, ``damping_source``) and the Bouc-Wen
      element (k_h, beta with their 95 % half-widths, gamma = 0) when fitted; K1 is left
      as it was (Table A.2's).
    - cable_flory: the material's Flory part K_p with its 95 % half-width (and the
      ratchet's c_p = 1e-3 s x K_p, the regularisation of an ideal ratchet, unless the
      base has one).
    """
    if result.kind == "cable":
        mat = load(base or "zylon_pbo") if not isinstance(base, CableMaterial) else base
        if not isinstance(mat, CableMaterial):
            mat = mat.cable_material
        kw = {n: result.value(n) for n in ("K1", "c2", "K3", "c3")}
        kw.update({f"{n}_uncertainty": _half(result, n) for n in ("K1", "c2", "K3", "c3")})
        return replace(mat, name=f"{mat.name} (identified)",
                       source=f"identified from {', '.join(result.sources)}", **kw)
    if result.kind in ("cable_damping", "cable_flory"):
        return _damping_params(result, base)
    robot = load_robot(base or "gear_joint_bench") if not isinstance(base, Robot) else base
    n = robot.n_joints
    if result.kind == "harmonic":
        def col(v):
            return np.full(n, v)
        hf = HarmonicFriction(alpha=col(result.value("alpha")), beta=col(result.value("beta")),
                              alpha_uncertainty=col(_half(result, "alpha")),
                              beta_uncertainty=col(_half(result, "beta")))
        return replace(robot, harmonic_friction=hf, actuator_friction="harmonic",
                       source=f"{robot.source}; harmonic friction identified from "
                              f"{', '.join(result.sources)}")
    if result.kind == "bushing":
        kw = {c: np.array([result.value(f"cable1.{c}"), result.value(f"cable2.{c}")])
              for c in ("a1", "a2", "b11", "b12", "b21", "b22", "c1", "c2")}
        tension = result.data.get("tension", {})
        if tension.get("rest_N") is not None:     # Table 5.3's a's: to the rest tension
            shift = np.asarray(tension["mean_N"], float) - np.asarray(tension["rest_N"], float)
            kw["a1"], kw["a2"] = kw["a1"] + shift, kw["a2"] + shift
        return replace(robot, bushing_friction=BushingFriction(**kw),
                       source=f"{robot.source}; bushing friction identified from "
                              f"{', '.join(result.sources)}")
    raise IdentificationError(f"no parameter export for a {result.kind!r} fit (kinds: "
                              "harmonic, bushing, cable, cable_damping, cable_flory)")


def _damping_params(result: FitResult, base) -> CableMaterial:
    mat = load(base or "zylon_pbo") if not isinstance(base, CableMaterial | Robot) else base
    if isinstance(mat, Robot):
        mat = mat.cable_material
    src = ", ".join(result.sources)
    kw: dict = {}
    if result.kind == "cable_damping":
        if "tau_d" in result.names:
            lo, hi = result.interval("tau_d")
            kw.update(damping_time=result.value("tau_d"), damping_time_min=max(lo, 0.0),
                      damping_time_max=hi,
                      damping_source=f"identified ({result.data.get('model', '')}, 95 % "
                                     f"interval) from {src}")
        if "k_h" in result.names:
            kw.update(hysteresis_stiffness=result.value("k_h"),
                      hysteresis_beta=result.value("beta"), hysteresis_gamma=0.0,
                      hysteresis_stiffness_uncertainty=_half(result, "k_h"),
                      hysteresis_beta_uncertainty=_half(result, "beta"))
    else:
        kp = result.value("Kp")
        kw.update(Kp=kp, cp=mat.cp if mat.cp is not None else 1e-3 * kp,
                  Kp_uncertainty=_half(result, "Kp"))
    return replace(mat, name=f"{mat.name} (identified)" if "identified" not in mat.name
                   else mat.name, **kw)
