"""Gravity-compensating pulley pairs as passive torque components (chapter 4).

A designed pair (spring + non-circular pulley, :mod:`cdhr_design.pulley`) applies a torque
tau_p(q) on its joint over its range of motion.  It is conservative: the component keeps
its own copy of the joint angle as a state and stores the potential
V(theta) = -int tau_p dtheta, a smoothing spline through the tabulated torque integral,
with tau_p = -dV/dtheta taken from the same spline so that the power balance holds to
round-off.
"""

from __future__ import annotations

from collections.abc import Mapping

import casadi as ca
import numpy as np

from ..errors import InputError, ModelError
from .ports import Component, Port, component


class PulleyRangeError(ModelError):
    """A joint angle outside the range a pulley pair was designed for."""


def pulley_component(n: int, tables: Mapping[int, tuple[np.ndarray, np.ndarray]], *,
                     name: str = "pulleys") -> Component:
    """Passive pulley torques on some of ``n`` joints.

    Parameters
    ----------
    n : int
        Number of joints of the chain.
    tables : mapping joint index (0-based) -> (theta [rad], torque [N m])
        The verified net torque of each pair over its design range (increasing theta).

    Returns
    -------
    Component
        Port ``"chain"`` (flow_in: receives -qdot [rad/s], returns the torques [N m] on
        every joint, zero on joints without a pair), one state ``theta[i]`` per joint (the
        joint angle, set it to q at the start), signals ``torque`` [N m].
    """
    if not tables:
        raise InputError("pulley_component: no pulley tables given")
    f = ca.SX.sym(f"{name}_f", n)
    th = ca.SX.sym(f"{name}_theta", n)
    energy = ca.SX(0)
    tau = [ca.SX(0)] * n
    for i, (grid, torque) in tables.items():
        if not 0 <= i < n:
            raise InputError(f"pulley on joint index {i}: the chain has {n} joints")
        grid, torque = np.asarray(grid, float), np.asarray(torque, float)
        if grid.ndim != 1 or grid.size < 4 or grid.shape != torque.shape or \
                np.any(np.diff(grid) <= 0) or not np.all(np.isfinite(torque)):
            raise InputError(f"pulley on joint index {i}: expected increasing angles and "
                             "finite torques of the same length (>= 4 samples)")
        pot = -np.concatenate([[0.0], np.cumsum(0.5 * (torque[1:] + torque[:-1])
                                                * np.diff(grid))])
        spline = ca.interpolant(f"{name}_V{i}", "bspline", [grid.tolist()], pot.tolist())
        v = spline(th[i])
        energy = energy + v
        tau[i] = -ca.jacobian(v, th[i])
    tau_vec = ca.vertcat(*tau)
    return component(name, states=th, state_names=[f"theta[{i}]" for i in range(n)],
                     state_derivative=-f, energy=energy,
                     ports=[Port("chain", "flow_in", f, tau_vec, "N m", "rad/s")],
                     signals=[("torque", tau_vec)],
                     description=f"gravity-compensating pulley pairs on joints "
                                 f"{sorted(i + 1 for i in tables)}")


def pulley_table(method_result) -> tuple[np.ndarray, np.ndarray]:
    """(theta [rad], net torque [N m]) of a verified pulley design
    (:class:`cdhr_design.pulley.design.MethodResult`).

    Raises
    ------
    PulleyRangeError
        If the design is infeasible (no torque to tabulate).
    """
    ver = method_result.verification
    if not ver.feasible:
        raise PulleyRangeError(f"pulley design ({method_result.method}) is infeasible: "
                               + "; ".join(str(f.kind) for f in ver.failures[:3]))
    return np.asarray(ver.theta, float), np.asarray(ver.net, float)
