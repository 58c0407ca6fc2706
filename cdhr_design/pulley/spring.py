"""Spring sizing for a desired pulley size (eqs. (4.39)-(4.42)).

With the cable wrapped on a circular pulley of radius r over the range of motion
``theta_f - theta_i``, the largest elongation is ``u_max = (theta_f - theta_i) r + u0``
eq. (4.39) and the largest torque ``tau_max = k u_max r`` eq. (4.40). Hence, for a desired radius,
the stiffness eq. (4.41) or - for a commercial stiffness - the initial elongation eq. (4.42).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from .errors import PulleySpecError

__all__ = ["SpringChoice", "choose_spring", "initial_elongation_for_radius",
           "stiffness_for_radius"]


@dataclass(frozen=True)
class SpringChoice:
    """A spring chosen for a desired pulley radius.

    Parameters
    ----------
    stiffness : float
        Chosen stiffness k, N/m.
    initial_elongation : float
        Initial elongation u0 from 4.42 for that stiffness, m.
    stiffness_estimate : float
        Stiffness from 4.41 with the preliminary elongation, N/m.
    radius : float
        Desired radius, m.
    tau_max : float
        Largest torque, N m.
    """

    stiffness: float
    initial_elongation: float
    stiffness_estimate: float
    radius: float
    tau_max: float


def stiffness_for_radius(tau_max: float, radius: float, initial_elongation: float,
                         motion_range: float) -> float:
    """Spring stiffness for a desired radius, eq. (4.41).

    Parameters
    ----------
    tau_max : float
        Largest torque, N m.
    radius : float
        Desired pulley radius, m.
    initial_elongation : float
        Preliminary initial elongation u0, m.
    motion_range : float
        ``theta_f - theta_i``, rad.

    Returns
    -------
    float
        k, N/m.

    Examples
    --------
    Section 4.4.1: 45 mm and 90 mm with u0 = 0.015 m give about 30e3 and 8e3 N/m.

    >>> round(stiffness_for_radius(147.1, 0.045, 0.015, 2 * 3.14159265 / 3), -3)
    30000.0
    >>> round(stiffness_for_radius(147.1, 0.090, 0.015, 2 * 3.14159265 / 3), -3)
    8000.0
    """
    _positive(tau_max=tau_max, radius=radius, motion_range=motion_range)
    if initial_elongation < 0:
        raise PulleySpecError(f"initial_elongation must be >= 0, got "
                              f"{initial_elongation:g} m")
    return tau_max / (motion_range * radius**2 + initial_elongation * radius)


def initial_elongation_for_radius(tau_max: float, radius: float, stiffness: float,
                                  motion_range: float) -> float:
    """Initial spring elongation for a desired radius and a given stiffness, eq. (4.42).

    Parameters
    ----------
    tau_max : float
        Largest torque, N m.
    radius : float
        Desired pulley radius, m.
    stiffness : float
        Spring stiffness k, N/m.
    motion_range : float
        ``theta_f - theta_i``, rad.

    Returns
    -------
    float
        u0, m (negative if the spring is too stiff for that radius).
    """
    _positive(tau_max=tau_max, radius=radius, stiffness=stiffness, motion_range=motion_range)
    return tau_max / (stiffness * radius) - motion_range * radius


def choose_spring(tau_max: float, radius: float, initial_elongation: float,
                  motion_range: float, catalogue: Sequence[float]) -> SpringChoice:
    """Pick a commercial stiffness and compute its initial elongation (eqs. (4.41), (4.42)).

    The estimate of eq. (4.41) is rounded to the catalogue stiffness closest to it (on a log
    scale) among those that leave a positive u0 in 4.42.

    Parameters
    ----------
    tau_max : float
        Largest torque, N m.
    radius : float
        Desired radius, m.
    initial_elongation : float
        Preliminary u0 for the estimate, m.
    motion_range : float
        ``theta_f - theta_i``, rad.
    catalogue : sequence of float
        Available stiffnesses, N/m.

    Returns
    -------
    SpringChoice

    Raises
    ------
    PulleySpecError
        If the catalogue is empty or every spring is too stiff for the radius.
    """
    import math

    k_est = stiffness_for_radius(tau_max, radius, initial_elongation, motion_range)
    usable = [k for k in catalogue
              if k > 0 and initial_elongation_for_radius(tau_max, radius, k, motion_range) > 0]
    if not usable:
        raise PulleySpecError(f"no catalogue spring gives a positive initial elongation "
                              f"for a {1e3 * radius:g} mm pulley (need k < "
                              f"{tau_max / (motion_range * radius**2):.4g} N/m)")
    k = min(usable, key=lambda c: abs(math.log(c / k_est)))
    u0 = initial_elongation_for_radius(tau_max, radius, k, motion_range)
    return SpringChoice(float(k), float(u0), float(k_est), float(radius), float(tau_max))


def _positive(**values: float) -> None:
    for name, value in values.items():
        if not value > 0:
            raise PulleySpecError(f"{name} must be positive, got {value:g}")
