"""Identified values back into parameter sets (what the models load)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..params import CableMaterial, Robot, load, load_robot
from ..params.schema import BushingFriction, HarmonicFriction
from .fit import FitResult


def _half(result: FitResult, name: str) -> float:
    lo, hi = result.interval(name)
    return 0.5 * (hi - lo)


def to_params(result: FitResult, base: Robot | CableMaterial | str | None = None):
    """A copy of ``base`` with the identified values of ``result``.

    - harmonic: the robot's [harmonic_friction] (alpha, beta and their 95 % half-widths),
      every joint; default base ``gear_joint_bench``.
    - bushing: the robot's [bushing_friction] (Table 5.3 layout); default
      ``gear_joint_bench``.
    - cable: a cable material (K1, c2, K3, c3 with uncertainties); default base
      ``zylon_pbo`` for the fields not identified (diameter, mass, ...).
    """
    if result.kind == "cable":
        mat = load(base or "zylon_pbo") if not isinstance(base, CableMaterial) else base
        if not isinstance(mat, CableMaterial):
            mat = mat.cable_material
        kw = {n: result.value(n) for n in ("K1", "c2", "K3", "c3")}
        kw.update({f"{n}_uncertainty": _half(result, n) for n in ("K1", "c2", "K3", "c3")})
        return replace(mat, name=f"{mat.name} (identified)",
                       source=f"identified from {', '.join(result.sources)}", **kw)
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
        return replace(robot, bushing_friction=BushingFriction(**kw),
                       source=f"{robot.source}; bushing friction identified from "
                              f"{', '.join(result.sources)}")
    raise ValueError(f"no parameter export for a {result.kind!r} fit")
