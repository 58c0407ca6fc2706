"""A grasp during a move (section 6.2): the hydraulic gripper of
:mod:`cdhr_design.models.bondgraph.gripper` on the arm's last link, the valve opening
while the arm is at rest, the jaw closing on the object and holding it while the motors
move the arm; checked against the static grasp balance and the power balance.

The run is open loop: the supply pressure is held, the valve steps open at ``t_valve``
and every motor gets ``voltage`` during ``move``; CVODES at tight tolerances (rtol
1e-13, atol 1e-17: the compressed oil volume is ~1e-8 m^3, so a looser atol leaves the
audit near 1e-9) integrates the supplied and dissipated power as quadratures, so the
energy audit H(t) - H(0) = int (P_supplied - P_dissipated) dt closes to about 1e-11
relative; the pointwise balance dH/dt = P_s - P_d is checked at every sample too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..models import robots
from ..models.bondgraph.gripper import (
    SIMPLIFICATIONS,
    GripperParameters,
    StaticGrasp,
    gripper_arm,
    gripper_state,
    load_gripper,
    static_grasp,
)
from ..params import Robot, load_robot
from ..results import Check, Result, Status, check_rows
from ..simulation import simulate
from ..simulation.energy import EnergyAudit, PowerBalanceCheck, energy_audit, power_balance_check
from ..simulation.simulate import SimulationResult

__all__ = ["GRASP_TOL", "POWER_TOL", "GraspRun", "grasp_during_move", "hanging_pose"]

#: relative tolerance of the held grasp force against the static balance (-): the jaw's
#: inertial force while the arm moves and what is left of the closing transient
GRASP_TOL = 1e-3
#: relative tolerance of the energy audit and of the pointwise power balance (-)
POWER_TOL = 1e-9

#: the outputs recorded (and drawn by :func:`cdhr_design.plotting.gripper.plot_grasp`)
OUTPUTS = ("gripper.pressure", "gripper.contact_force", "gripper.jaw_position",
           "gripper.valve_flow", "gripper.reaction", "chain.q")


@dataclass(frozen=True, eq=False)
class GraspRun(Result):
    """A simulated grasp during a move.

    Attributes
    ----------
    robot : str
        The arm's parameter set.
    parameters : GripperParameters
    t_valve : float
        When the valve opens [s].
    move : tuple
        (t_on, t_off) of the motor voltage [s].
    voltage : float
        Voltage on every motor during the move [V].
    result : SimulationResult
        The run (outputs :data:`OUTPUTS`).
    audit : EnergyAudit
        Integrated power balance, tolerance :data:`POWER_TOL`.
    pointwise : PowerBalanceCheck
        dH/dt = P_s - P_d at every sample, tolerance :data:`POWER_TOL`.
    static : StaticGrasp
        The static balance the held force is compared with.
    held_force : float
        Grasp force over the last ``window`` seconds, mean [N].
    window : float
        [s].
    simplifications : tuple of str
        What the attached model leaves out.
    """

    robot: str
    parameters: GripperParameters
    t_valve: float
    move: tuple[float, float]
    voltage: float
    result: SimulationResult
    audit: EnergyAudit
    pointwise: PowerBalanceCheck
    static: StaticGrasp
    held_force: float
    window: float
    simplifications: tuple[str, ...] = field(default=SIMPLIFICATIONS)

    @property
    def force_error(self) -> float:
        """|held - static| / static (-)."""
        return abs(self.held_force - self.static.force) / abs(self.static.force)

    @property
    def checks(self) -> tuple[Check, ...]:
        """Grasp force against the static balance, energy audit, pointwise balance."""
        return (Check("grasp force vs static", GRASP_TOL, self.force_error),
                self.audit.check, self.pointwise.check)

    @property
    def status(self) -> Status:
        """``passed`` if every check holds."""
        return Status.PASSED if all(c.passed for c in self.checks) else Status.FAILED

    @property
    def joint_excursion(self) -> np.ndarray:
        """Peak-to-peak joint angles during the run [rad]."""
        return np.ptp(self.result.output("chain.q").reshape(len(self.result.t), -1), axis=0)

    def table(self) -> str:
        """Run, grasp figures with units, the checks, the simplifications."""
        s, r = self.static, self.result
        p = self.parameters
        rows = [f"grasp during a move: {p.name} on {self.robot}, valve open at "
                f"{self.t_valve:g} s, {self.voltage:g} V on every motor in "
                f"[{self.move[0]:g}, {self.move[1]:g}] s, {r.t[-1]:g} s simulated",
                f"  supply pressure p_s              {p.supply_pressure / 1e6:10.4f} MPa",
                f"  piston area A                    {p.piston_area * 1e6:10.4f} mm^2",
                f"  p_s A                            {p.supply_pressure * p.piston_area:10.4f} N",
                f"  static chamber pressure          {s.pressure / 1e6:10.6f} MPa "
                "(valve / leakage divider)",
                f"  spring at the grasp              {s.spring_force:10.4f} N",
                f"  static grasp p A - spring        {s.force:10.4f} N",
                f"  p_s A - spring (no leakage)      {s.simple_force:10.4f} N",
                f"  held grasp force (last {self.window:g} s)   {self.held_force:10.4f} N",
                f"  relative difference to static    {self.force_error:10.3e} -",
                f"  pad penetration                  {s.penetration * 1e3:10.4f} mm",
                "  joint excursion (peak-to-peak)   "
                + ", ".join(f"{v:.4g}" for v in self.joint_excursion) + " rad",
                f"  energy: supplied {self.audit.supplied[-1]:.6g} J, dissipated "
                f"{self.audit.dissipated[-1]:.6g} J, stored {self.audit.stored[-1]:.6g} J",
                *check_rows(self.checks),
                "simplifications:", *(f"  - {x}" for x in self.simplifications)]
        return "\n".join(rows)

    def to_dict(self) -> dict[str, Any]:
        """``{robot, gripper, t_valve_s, move_s, voltage_V, static_force_N,
        simple_static_force_N, static_pressure_Pa, held_force_N, force_error,
        energy_audit_relative_error, pointwise_relative_error, joint_excursion_rad,
        wall_time_s, checks, simplifications, status, passed}``."""
        return {"robot": self.robot, "gripper": self.parameters.name,
                "t_valve_s": self.t_valve, "move_s": list(self.move),
                "voltage_V": self.voltage, "static_force_N": self.static.force,
                "simple_static_force_N": self.static.simple_force,
                "static_pressure_Pa": self.static.pressure,
                "held_force_N": self.held_force, "force_error": self.force_error,
                "energy_audit_relative_error": self.audit.relative_error,
                "pointwise_relative_error": self.pointwise.max_relative_error,
                "joint_excursion_rad": self.joint_excursion.tolist(),
                "wall_time_s": self.result.wall_time,
                "checks": {c.name: c.to_dict() for c in self.checks},
                "simplifications": list(self.simplifications),
                "status": self.status.value, "passed": self.passed}

    def plot(self, path: str | Path | None = None, **kw: Any) -> Any:
        """Pressure, jaw position, contact force and joint angles against time (see
        :func:`cdhr_design.plotting.gripper.plot_grasp`)."""
        from ..plotting.gripper import plot_grasp

        return plot_grasp(self, path=path, **kw)


def hanging_pose(robot: Robot) -> np.ndarray:
    """The pose where gravity needs no joint torque for a vertical-plane chain (first
    twist pi/2): the first joint pointing down (-pi/2), the others straight [rad]."""
    q = np.zeros(robot.n_joints)
    if abs(abs(robot.kinematics.alpha[0]) - np.pi / 2) < 1e-9:
        q[0] = -np.pi / 2
    return q


def grasp_during_move(robot: Robot | str = "planar6_ansaldo",
                      gripper: GripperParameters | str = "hydraulic_gripper", *,
                      t_final: float = 3.0, t_valve: float = 0.1,
                      move: tuple[float, float] = (0.6, 2.0), voltage: float = 24.0,
                      rate: float = 1000.0, rtol: float = 1e-13, atol: float = 1e-17,
                      window: float = 0.1) -> GraspRun:
    """Simulate the grasp during a move and check it (module docstring).

    Parameters
    ----------
    robot : Robot or str
        The arm (default the prototype of Table A.4); it starts at rest in its hanging
        pose (:func:`hanging_pose`), cables at their preload.
    gripper : GripperParameters or str
        The gripper's parameter set.
    t_final : float
        Duration [s].
    t_valve : float
        Valve opening time [s] (opening 1 from then on).
    move : (float, float)
        Motor voltage on during [t_on, t_off) [s].
    voltage : float
        Voltage on every motor during the move [V].
    rate : float
        Sample rate of the hold and of the histories [Hz].
    rtol, atol : float
        CVODES tolerances.
    window : float
        The held force is the mean contact force over the last ``window`` seconds [s].

    Returns
    -------
    GraspRun
    """
    robot = load_robot(robot) if isinstance(robot, str) else robot
    par = load_gripper(gripper) if isinstance(gripper, str) else gripper
    system = gripper_arm(robot, par)
    n = robot.n_joints
    x0 = gripper_state(system, par, robots.state_at(system, q=hanging_pose(robot)))
    i_p = system.input_index("gripper.p_supply")
    i_v = system.input_index("gripper.valve")
    volts = [system.input_index(f"actuator.V[{i}]") for i in range(n)]

    def inputs(t: float) -> np.ndarray:
        u = np.zeros(system.nu)
        u[i_p] = par.supply_pressure
        u[i_v] = 1.0 if t >= t_valve else 0.0
        if move[0] <= t < move[1]:
            u[volts] = voltage
        return u

    res = simulate(system, t_final, x0=x0, inputs=inputs, rate=rate, rtol=rtol, atol=atol,
                   outputs=list(OUTPUTS))
    audit = energy_audit(res, tol=POWER_TOL)
    pointwise = power_balance_check(system, res.x, res.u, tol=POWER_TOL)
    last = res.t >= res.t[-1] - window
    held = float(np.mean(res.output("gripper.contact_force")[last]))
    return GraspRun(robot=robot.name, parameters=par, t_valve=float(t_valve),
                    move=(float(move[0]), float(move[1])), voltage=float(voltage),
                    result=res, audit=audit, pointwise=pointwise, static=static_grasp(par),
                    held_force=held, window=float(window))
