"""The models of the OCP: the one it plans on (:func:`ocp_model`), the full one a plan is
judged on (:func:`execution_model`) and the drive limits of a robot (:func:`drive_limits`).
"""

from __future__ import annotations

import numpy as np

from ...errors import InputError
from ...models import robots
from ...models.system import System
from ...params import Robot

__all__ = ["drive_limits", "execution_model", "ocp_model"]


def ocp_model(robot: Robot | str, cable: str = "four_element", *,
              friction_band: float = 10.0) -> System:
    """The model the OCP plans on.

    Parameters
    ----------
    robot : Robot or str
        Parameter set (the object is used as it is) or its name.
    cable : str
        ``"four_element"`` (default, eq. (2.25)), ``"spring"`` (K_1 only) or ``"rigid"``.
    friction_band : float
        Width of the ``tanh`` that replaces ``sign`` in the screw-nut friction of
        eq. (2.22) [rad/s at the motor]. The default 10 rad/s is 1.2 % of the prototype's
        48 V no-load speed (857 rad/s), 1e-3 rad/s at the joints: the friction is within
        1 % of eq. (2.22) above 26.5 rad/s. Measured on the manhole task (N = 100): 1 rad/s
        gives the same optimum (objective 0.4 % lower) in 53 instead of 19 exact-Hessian
        iterations, and the Gauss-Newton iteration does not converge with it.

    Returns
    -------
    System
        Elastic cables: reduced DC motor (input voltage [V], inductance neglected) and
        smooth friction. ``cable="rigid"``: the full DC motor (the only motor a rigid cable
        admits) without friction (eq. (2.22) with inextensible cables is an algebraic
        loop).

    Examples
    --------
    >>> ocp_model("two_link_rig").state_names[:2]
    ('actuator.p_m[0]', 'actuator.p_m[1]')
    """
    if cable == "rigid":
        return robots.build(robot, cable="rigid", actuator="dc_motor", friction=False)
    if cable not in ("four_element", "spring"):
        raise InputError(f"OCP cable model must be 'four_element', 'spring' or 'rigid', got "
                         f"{cable!r}")
    return robots.build(robot, cable=cable, actuator="dc_motor_reduced", friction=True,
                        friction_law="tanh", friction_band=friction_band)


def execution_model(robot: Robot | str) -> System:
    """The full model a plan is judged on: eq. (2.40) with four-element cables, the full DC
    motor and the actuator friction in the form the simulator integrates (Karnopp's
    stick-slip form of eq. (2.22) for a screw-nut, band 1e-2 rad/s; the exact law
    otherwise).

    Parameters
    ----------
    robot : Robot or str
        Parameter set or its name.

    Returns
    -------
    System
    """
    robot = robots.load_robot(robot) if isinstance(robot, str) else robot
    law = "karnopp" if robot.actuator_friction == "screw_nut" else "exact"
    return robots.build(robot, friction_law=law)


def drive_limits(robot: Robot, voltage_max=None, current_max=None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Voltage [V] and current [A] limits per joint: ``voltage_max`` and ``current_max``
    if given (scalars broadcast), else the driver data of the parameter set (Table A.4)."""
    n = robot.n_joints
    vmax = np.broadcast_to(np.asarray(robot.driver.voltage_max if voltage_max is None
                                      else voltage_max, float), (n,)).copy()
    imax = np.broadcast_to(np.asarray(robot.driver.current_max if current_max is None
                                      else current_max, float), (n,)).copy()
    return vmax, imax
