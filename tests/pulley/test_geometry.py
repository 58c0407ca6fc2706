"""Geometry: the singularity-free profile equals 4.5, the test functions are 4.6/4.30/4.35,
the Chebyshev bases are exact."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import polynomial as P

from cdhr_design.pulley import MomentArm, load_spec, split_torque
from cdhr_design.pulley.geometry import (
    chebyshev_basis,
    chebyshev_integral_basis,
    curvature_function,
    profile_points,
    reflect,
    regularity_function,
    sign_changes,
    sufficient_regularity_function,
)

L = 0.25


def _arm():
    spec = load_spec("pendulum")
    sub = split_torque(spec).subs[1]
    return MomentArm("closed_form", spec.theta_i, spec.theta_f, sub=sub,
                     stiffness=spec.stiffness, initial_elongation=spec.initial_elongation)


def _literal_4_5(theta, arm, h=1e-6):
    """Eqs. 4.2-4.5 taken literally, derivatives of S and Y by central differences."""
    def S(t):
        return np.tan(t + np.arcsin(arm(t) / L))

    def Y(t):
        return L * (np.sin(t) - np.cos(t) * S(t))

    dS = (S(theta + h) - S(theta - h)) / (2 * h)
    dY = (Y(theta + h) - Y(theta - h)) / (2 * h)
    x = -dY / dS
    return np.column_stack([x, Y(theta) + x * S(theta)])


def test_profile_equals_literal_4_5_away_from_its_singularity():
    arm = _arm()
    th = np.linspace(arm.theta_i, arm.theta_f, 400)
    pts, psi = profile_points(th, arm(th), arm(th, 1), L)
    far = np.abs(np.cos(psi)) > 0.2
    lit = _literal_4_5(th[far], arm)
    assert np.max(np.abs(pts[far] - lit)) < 1e-6                 # m (difference step)
    # 4.5 is singular where theta + phi = pi/2; the normal form is finite and continuous
    i = int(np.argmin(np.abs(psi - np.pi / 2)))
    assert np.all(np.isfinite(pts))
    assert np.max(np.linalg.norm(np.diff(pts, axis=0), axis=1)) < 1e-3
    assert abs(np.cos(psi[i])) < 0.01


def test_profile_is_the_envelope_of_the_cable_lines():
    """Each point lies on its cable line through R, and the line is tangent there."""
    arm = _arm()
    th = np.linspace(arm.theta_i, arm.theta_f, 2001)
    pts, psi = profile_points(th, arm(th), arm(th, 1), L)
    t = np.column_stack([np.cos(psi), np.sin(psi)])
    r = L * np.column_stack([np.cos(th), np.sin(th)])
    cross = (r - pts)[:, 0] * t[:, 1] - (r - pts)[:, 1] * t[:, 0]
    assert np.max(np.abs(cross)) < 1e-12
    tangent = np.gradient(pts, th, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    assert np.max(np.abs(tangent[1:-1, 0] * t[1:-1, 1] - tangent[1:-1, 1] * t[1:-1, 0])) < 1e-5
    # distance from O to the line is the moment arm
    dist = np.abs(pts[:, 0] * t[:, 1] - pts[:, 1] * t[:, 0])
    assert np.allclose(dist, arm(th), atol=1e-14)


def test_regularity_function_is_the_profile_speed():
    """|dP/dtheta| = |N| / psi'^2 (4.18-4.30 without the slope form)."""
    arm = _arm()
    th = np.linspace(arm.theta_i, arm.theta_f, 4001)
    r, dr, ddr = arm(th), arm(th, 1), arm(th, 2)
    pts, _ = profile_points(th, r, dr, L)
    speed = np.linalg.norm(np.gradient(pts, th, axis=0), axis=1)
    model = np.abs(regularity_function(r, dr, ddr, L)) / curvature_function(r, dr, L) ** 2
    assert np.allclose(speed[2:-2], model[2:-2], rtol=1e-4)


def test_bound_4_31_and_sufficiency_4_33():
    rng = np.random.default_rng(1)
    r = rng.uniform(0.001, 0.24, 10000)
    dr = rng.uniform(-1, 1, 10000) * np.sqrt(L**2 - r**2)
    ddr = rng.uniform(-0.5, 0.5, 10000)
    n = regularity_function(r, dr, ddr, L)
    suff = sufficient_regularity_function(r, ddr)
    assert np.all(n >= suff - 1e-15)                  # (4.32)
    assert np.all(n[suff > 0] > 0)                    # (4.33)


def test_closed_form_derivatives():
    arm = _arm()
    th = np.linspace(arm.theta_i + 0.01, arm.theta_f - 0.01, 50)
    h = 1e-5
    assert np.allclose(arm(th, 1), (arm(th + h) - arm(th - h)) / (2 * h), atol=1e-8)
    assert np.allclose(arm(th, 2), (arm(th + h, 1) - arm(th - h, 1)) / (2 * h), atol=1e-6)


@pytest.mark.parametrize("order", [1, 5, 12, 30])
def test_chebyshev_bases_are_exact_and_well_conditioned(order):
    rng = (0.5, 2.6)
    th = np.linspace(*rng, 301)
    c = np.random.default_rng(order).normal(size=order + 1)
    arm = MomentArm("chebyshev", *rng, coefficients=tuple(c))
    beta = arm.power_coefficients()
    if order <= 12:                                   # monomials only for low orders
        for der in range(3):
            assert np.allclose(chebyshev_basis(th, rng, order, der) @ c,
                               P.polyval(th, P.polyder(beta, der)), atol=1e-7)
    g = chebyshev_integral_basis(th, rng, order)
    h = 1e-6
    mid = th[1:-1]
    gm = chebyshev_integral_basis(np.r_[mid - h, mid + h], rng, order) @ c
    assert np.allclose((gm[mid.size:] - gm[:mid.size]) / (2 * h), arm(mid), atol=1e-6)
    assert abs((g @ c)[0]) < 1e-14                      # the integral starts at theta_i
    assert np.linalg.cond(chebyshev_basis(th, rng, order)) < 30


def test_reflect_and_sign_changes():
    p = np.random.default_rng(0).normal(size=(10, 2))
    assert np.allclose(reflect(reflect(p, 0.7), 0.7), p)
    assert np.allclose(reflect(np.array([[1.0, 0.0]]), np.pi / 2), [[-1.0, 0.0]])
    x = np.linspace(0, 3, 301)
    assert sign_changes(x, np.sin(2 * x)) == pytest.approx([np.pi / 2], abs=1e-4)
    assert sign_changes(x, (x - 1.5) ** 2) == []      # touching zero is no sign change
