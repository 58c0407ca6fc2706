"""Geometric torque verification from outline points (independent of 4.1-4.5, 4.36)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cdhr_design.pulley import PulleyGeometry, profile_points, verify_torque
from cdhr_design.pulley.verify import shape_failures

L = 0.25


def _circle(radius, n=4000, wrap=1, start=0.0):
    """Circle traversed in the wrap sense from the anchor at polar angle ``start``."""
    a = start + wrap * np.linspace(0, 2 * np.pi, n, endpoint=False)
    return radius * np.column_stack([np.cos(a), np.sin(a)])


@pytest.mark.parametrize("wrap", [1, -1])
def test_circular_pulley_torque(wrap):
    """tau = -wrap k (u0 + wrap r (theta - theta_ref)) r, to the chord error (1e-6 rel.)."""
    k, u0, r = 2e4, 0.02, 0.05
    ref = 0.5 if wrap > 0 else 2.5
    # anchor just before the tangent point of theta_ref (cable wraps from there)
    start = ref - wrap * (np.pi / 2 - np.arcsin(r / L)) - wrap * 0.1
    g = PulleyGeometry(_circle(r, wrap=wrap, start=start), L, k, u0, ref, wrap=wrap)
    th = np.linspace(0.5, 2.5, 41)
    res = verify_torque([g], th)
    assert res.feasible
    u = u0 + wrap * r * (th - ref)
    assert np.allclose(res.elongation[0], u, rtol=1e-6)
    assert np.allclose(res.torque[0], -wrap * k * u * r, rtol=1e-5)
    assert np.allclose(res.moment_arm[0], r, rtol=1e-6)


def _ode_arm(n_of_theta, theta=(0.5, 2.0), r0=0.05):
    """Moment arm with a prescribed regularity function N(theta) (4.30 solved for r'')."""
    def rhs(t, y):
        r, dr = y
        w = dr / np.sqrt(L**2 - r**2)
        return [dr, n_of_theta(t) - r * (1 + 3 * w + 3 * w**2)]

    sol = solve_ivp(rhs, theta, [r0, 0.0], dense_output=True, rtol=1e-12, atol=1e-14)
    th = np.linspace(*theta, 3001)
    r, dr = sol.sol(th)
    return th, r, dr


def _arc_geometry(th, r, dr):
    pts, _ = profile_points(th, r, dr, L)
    return PulleyGeometry(pts, L, 2e4, 0.02, th[0], wrap=1, arc_stop=pts.shape[0])


def test_sign_change_of_N_is_a_cusp():
    """A simple zero of N (4.30) at 1.2 rad: one non-regular point there (+-0.01 rad)."""
    th, r, dr = _ode_arm(lambda t: 0.05 * (t - 1.2))
    assert r.min() > 0
    fails = verify_torque([_arc_geometry(th, r, dr)], th).failures
    assert [f.kind for f in fails] == ["non_regular"]
    assert fails[0].angle_rad == pytest.approx(1.2, abs=0.01)


def test_touching_zero_of_N_is_not_a_cusp():
    """N = 0.5 (theta - 1.2)^2 vanishes without changing sign: the profile stays regular
    (a point of zero radius of curvature, no reversal): no failure."""
    th, r, dr = _ode_arm(lambda t: 0.5 * (t - 1.2) ** 2)
    assert r.min() > 0
    geom = _arc_geometry(th, r, dr)
    assert shape_failures(geom) == []
    assert verify_torque([geom], th[::50]).feasible


def test_concave_outline_and_wrong_orientation_and_collision():
    a = np.linspace(0, 2 * np.pi, 3000, endpoint=False)
    rad = 0.05 * (1 + 0.4 * np.cos(3 * a))
    lobes = rad[:, None] * np.column_stack([np.cos(a), np.sin(a)])
    fails = verify_torque([PulleyGeometry(lobes, L, 2e4, 0.02, 0.0)], [0.0]).failures
    assert fails and {f.kind for f in fails} == {"curvature"}
    cw = PulleyGeometry(_circle(0.05)[::-1], L, 2e4, 0.02, 0.0, wrap=1)
    assert verify_torque([cw], [0.0]).failures[0].kind == "curvature"
    big = PulleyGeometry(_circle(0.3), L, 2e4, 0.02, 0.0)
    res = verify_torque([big], [0.0, 0.5])
    assert [f.kind for f in res.failures] == ["collision"]
    assert res.max_abs_error is None


def test_analytic_design_verified_against_its_own_formulas(pendulum_report):
    """The outline alone reproduces the moment arm, elongation u0 + int r and torque 4.1."""
    res = pendulum_report["analytic"]
    ver = res.verification
    for j, pr in enumerate(res.pulleys):
        td = pr.sub.design_angle(ver.theta)
        assert np.allclose(ver.moment_arm[j], pr.arm(td), atol=1e-8)
        assert np.allclose(np.abs(ver.torque[j]), pr.sub(td), atol=1e-4)
        assert np.all(np.sign(ver.torque[j]) == pr.direction)
