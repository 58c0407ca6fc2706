"""Multiplicative uncertainty weight W_u eq. (3.13) from the parameter uncertainty and the
neglected dynamics.

The relative error |(P - P_n) / P_n| of the real loop plant P = G_p G_a eq. (3.11) against
the nominal P_n eq. (3.12) is evaluated on a frequency grid for every cable parameter set in
the uncertainty box (Table A.2 value +- its uncertainty: all 16 corners, the centre and
random interior points), its maximum is the envelope l(w), and W_u is a stable
minimum-phase rational function with |W_u(jw)| >= l(w) on the whole grid, fitted in
log-magnitude (second order by default, the structure of eq. (B.5)).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

import control
import numpy as np
from scipy import optimize

from ..params import Robot, load_robot
from .plant import cable_plant, joint_plants, nominal


@dataclass(frozen=True, eq=False)
class UncertaintyWeight:
    """Envelope of the relative model error and the rational weight bounding it."""

    frequencies: np.ndarray      #: [rad/s]
    envelope: np.ndarray         #: max relative error l(w) [-]
    weight: control.TransferFunction
    margin: float                #: min over w of |W_u(jw)| / l(w) (>= 1)
    samples: int                 #: parameter sets evaluated

    def magnitude(self, w=None) -> np.ndarray:
        """|W_u(jw)| on ``w`` [rad/s] (default the grid)."""
        w = self.frequencies if w is None else np.asarray(w, float)
        return np.abs(control.frequency_response(self.weight, w).complex).ravel()


def parameter_box(robot: Robot | str, n_random: int = 32, seed: int = 0) -> list[Robot]:
    """Parameter sets spanning the cable-parameter uncertainty (Table A.2 value +- its
    uncertainty): the 16 corners of the (K1, c2, K3, c3) box, the centre and ``n_random``
    uniformly drawn interior points (seeded)."""
    robot = load_robot(robot) if isinstance(robot, str) else robot
    mat = robot.cable_material
    names = ("K1", "c2", "K3", "c3")
    centre = np.array([getattr(mat, n) for n in names])
    half = np.array([getattr(mat, f"{n}_uncertainty") for n in names])
    rng = np.random.default_rng(seed)
    points = [centre + half * np.array(c) for c in itertools.product((-1, 1), repeat=4)]
    points += [centre] + [centre + half * rng.uniform(-1, 1, 4) for _ in range(n_random)]
    return [replace(robot, cable_material=replace(mat, **dict(zip(names, pt, strict=True))))
            for pt in points]


def relative_error_envelope(robot: Robot | str, joint: int, w: np.ndarray,
                            n_random: int = 32, seed: int = 0) -> tuple[np.ndarray, int]:
    """max over the cable-parameter box of |(P(jw) - P_n(jw)) / P_n(jw)| on ``w`` [rad/s],
    and the number of parameter sets evaluated."""
    robot = load_robot(robot) if isinstance(robot, str) else robot
    base = joint_plants(robot, joint)

    def response(tf) -> np.ndarray:
        return np.asarray(control.frequency_response(tf, w).complex).ravel()

    pn = response(nominal(base).loop)
    # the box varies the cable material only: P(jw) = G_p(jw) G_a(jw) with G_a the same
    # for every set, so only the cable plant is rebuilt
    g_a = response(base.actuator)
    env = np.zeros_like(w)
    box = parameter_box(robot, n_random, seed)
    for r in box:
        p = response(cable_plant(r, joint)) * g_a
        env = np.maximum(env, np.abs((p - pn) / pn))
    return env, len(box)


def fit_weight(w: np.ndarray, envelope: np.ndarray, order: int = 2) -> tuple[
        control.TransferFunction, float]:
    """Stable minimum-phase W_u = k prod(s + z_i) / prod(s + p_i) with
    |W_u(jw)| >= envelope, closest in log-magnitude (least squares, SLSQP)."""
    logl = np.log(envelope)

    def unpack(v):
        return np.exp(v[0]), np.exp(v[1:1 + order]), np.exp(v[1 + order:])

    def logmag(v):
        k, z, p = unpack(v)
        jw = 1j * w[:, None]
        return (np.log(k) + np.sum(np.log(np.abs(jw + z[None, :])), axis=1)
                - np.sum(np.log(np.abs(jw + p[None, :])), axis=1))

    # start: poles/zeros log-spread over the grid, gain at the high-frequency level
    lo, hi = np.log(w[0]), np.log(w[-1])
    z0 = np.linspace(lo + 0.3 * (hi - lo), hi - 0.2 * (hi - lo), order)
    p0 = z0 - 1.0
    v0 = np.concatenate([[logl[-1]], z0, p0])
    v0[0] += np.max(logl - logmag(v0)) + 0.01
    res = optimize.minimize(lambda v: np.mean((logmag(v) - logl) ** 2), v0,
                            method="SLSQP",
                            constraints=[{"type": "ineq", "fun": lambda v: logmag(v) - logl}],
                            options={"maxiter": 500, "ftol": 1e-12})
    v = res.x
    gap = np.min(logmag(v) - logl)
    if gap < 0:                     # lift the gain to bound the envelope strictly
        v = v.copy()
        v[0] -= gap
    k, z, p = unpack(v)
    s = control.tf("s")
    tf = k * np.prod([s + zi for zi in z]) / np.prod([s + pi for pi in p])
    margin = float(np.exp(np.min(logmag(v) - logl)))
    return tf, margin


def uncertainty_weight(robot: Robot | str = "planar6_ansaldo", joint: int = 5, *,
                       w: np.ndarray | None = None, order: int = 2) -> UncertaintyWeight:
    """W_u of eq. (3.13) for one joint (compare eqs. (B.5), (B.6)); ``w`` the frequency
    grid [rad/s]."""
    w = np.logspace(-7, 5, 241) if w is None else np.asarray(w, float)
    env, n = relative_error_envelope(robot, joint, w)
    tf, margin = fit_weight(w, env, order)
    return UncertaintyWeight(frequencies=w, envelope=env, weight=tf, margin=margin, samples=n)
