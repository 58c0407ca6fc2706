"""The damping of the cable-link modes under each cable damping model: what the
validator, the linearised closed loop and the arm design assume, made visible.

The plant is the validator's (torque-mode drivers holding their current, four-element
cables, no friction: at rest it is not engaged), linearised at a pose; its oscillatory
modes above 1 Hz are the cable-link modes (motor, nut, cable and links moving together).
Each model of the structural damping gives them a damping ratio:

* the published four-element model (Table A.2) alone: zeta ~ 1e-5 (its dampers c_2, c_3
  act over seconds to hours);
* the Kelvin-Voigt dashpot tau_d K_1 / l_c at the nominal and both ends of the parameter
  set's interval (``[material] damping_time_s``, ``_min_s``, ``_max_s``);
* a Bouc-Wen element, when the material has one: rate independent, it has no damping at
  vanishing amplitude (it linearises to a spring); its equivalent damping ratio
  eta / 2 of the cable itself is given at strain amplitudes
  (:func:`~cdhr_design.identification.cable_damping.loss_factor`) -- an upper bound for a
  mode whose energy is shared with the links.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..models import robots
from ..models.system import EquilibriumError
from ..params import Robot
from ..results import Result, Status
from ..simulation.modes import modal_analysis
from .validator import rest_state


@dataclass(frozen=True, eq=False)
class ModelModes:
    """The cable-link modes of one robot under one damping model.

    Attributes
    ----------
    model : label of the damping model
    tau_d : Kelvin-Voigt time [s] (0: none)
    frequencies_hz : natural frequencies of the oscillatory modes above 1 Hz [Hz]
    damping : their damping ratios [-]
    """

    model: str
    tau_d: float
    frequencies_hz: np.ndarray
    damping: np.ndarray

    @property
    def least(self) -> tuple[float, float]:
        """(damping ratio [-], frequency [Hz]) of the least-damped cable-link mode."""
        k = int(np.argmin(self.damping))
        return float(self.damping[k]), float(self.frequencies_hz[k])


@dataclass(frozen=True, eq=False)
class CableModeDamping(Result):
    """The cable-link modes of ``robot`` at pose ``q`` under each damping model, and the
    Bouc-Wen element's equivalent damping at strain amplitudes when the material has
    one.  A table with no requirement: ``status`` is ``SOLVED`` when the robot was
    linearised, ``SOLVER_ERROR`` when its static equilibrium was not found (``note``
    says why, ``models`` is empty)."""

    robot: str
    q: np.ndarray
    models: tuple[ModelModes, ...]
    hysteresis: tuple[dict, ...] = ()
    note: str = ""

    @property
    def status(self) -> Status:
        """``SOLVED`` (linearised) or ``SOLVER_ERROR`` (no static equilibrium)."""
        return Status.SOLVED if self.models else Status.SOLVER_ERROR

    def table(self) -> str:
        """Per model: least damping ratio and its mode, and the lowest three modes."""
        rows = [f"{self.robot}: cable-link modes at q = "
                f"[{', '.join(f'{v:.2f}' for v in self.q)}] rad ({self.note})",
                f"  {'damping model':30s} {'tau_d [s]':>9s} {'least zeta':>10s} "
                f"{'at [Hz]':>8s}  lowest modes [Hz (zeta %)]"]
        for m in self.models:
            z, f = m.least
            low = ", ".join(f"{fr:.3g} ({100 * d:.2g})"
                            for fr, d in zip(m.frequencies_hz[:3], m.damping[:3],
                                             strict=True))
            rows.append(f"  {m.model:30s} {m.tau_d:9.3g} {z:10.3g} {f:8.3g}  {low}")
        if not self.models:
            rows.append("  (no modes)")
        for h in self.hysteresis:
            rows.append(f"  Bouc-Wen element at strain amplitude {h['amplitude']:.0e}: "
                        f"equivalent zeta of the cable {h['zeta']:.3g} (rate independent)")
        return "\n".join(rows)

    def to_dict(self) -> dict:
        """JSON-ready summary (SI)."""
        return {"status": self.status.value, "robot": self.robot, "q_rad": self.q.tolist(),
                "note": self.note,
                "models": [{"model": m.model, "tau_d_s": m.tau_d,
                            "least_damping": m.least[0], "least_damping_at_hz": m.least[1],
                            "frequencies_hz": m.frequencies_hz.tolist(),
                            "damping": m.damping.tolist()} for m in self.models],
                "hysteresis": list(self.hysteresis)}

    def plot(self, path=None, **kw):
        """Damping ratio against frequency of the cable-link modes, one series per damping
        model (:func:`~cdhr_design.plotting.stability.plot_cable_mode_damping`)."""
        from ..plotting.stability import plot_cable_mode_damping

        return plot_cable_mode_damping(self, path, **kw)


def cable_mode_damping(robot: Robot, q, *, amplitudes=(1e-5, 1e-4)) -> CableModeDamping:
    """The cable-link modes of ``robot`` at pose ``q`` [rad] under each damping model of
    its parameter set (module docstring).

    Parameters
    ----------
    robot : parameter set
    q : joint angles of the pose [rad]
    amplitudes : strain amplitudes [-] at which a Bouc-Wen element's equivalent damping
        is given

    Returns
    -------
    CableModeDamping
    """
    mat = robot.cable_material
    lo, hi = mat.damping_interval
    cases = [("four-element only (Table A.2)", 0.0)]
    if mat.damping_time is not None:
        cases += [("Kelvin-Voigt, low end", lo),
                  ("Kelvin-Voigt, nominal", float(mat.damping_time)),
                  ("Kelvin-Voigt, high end", hi)]
    seen, unique = set(), []
    for label, tau in cases:
        if tau not in seen:
            seen.add(tau)
            unique.append((label, tau))
    q = np.asarray(q, float).reshape(-1)
    out = []
    for label, tau in unique:
        system = robots.build(robot, actuator="torque_mode", friction=False,
                              cable_damping_time=tau, cable=robots.cable_model_of(robot))
        try:
            x0, tau0 = rest_state(system, robot, q)
        except EquilibriumError as exc:
            return CableModeDamping(robot.name, q, (), (), f"not linearised: {exc}")
        modes = modal_analysis(system, x0, tau0).oscillatory_modes
        cable = [m for m in modes if m.frequency_hz > 1.0]
        out.append(ModelModes(label, tau, np.array([m.frequency_hz for m in cable]),
                              np.array([m.damping for m in cable])))
    hyst = ()
    if mat.hysteresis_stiffness is not None and mat.hysteresis_beta is not None:
        from ..identification.cable_damping import loss_factor

        params = {"K1": mat.K1, "k_h": mat.hysteresis_stiffness, "beta": mat.hysteresis_beta}
        hyst = tuple({"amplitude": float(a), **loss_factor(params, a, 1.0)}
                     for a in amplitudes)
    note = "torque-mode drivers, no friction, linearised at the static equilibrium; " + \
        f"tau_d from the parameter set ({mat.damping_source or 'no source given'})" + \
        ("" if hyst else "; the material has no hysteresis element")
    return CableModeDamping(robot.name, q, tuple(out), hyst, note)
