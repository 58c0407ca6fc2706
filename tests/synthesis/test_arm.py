"""The whole-arm optimiser's pieces (cdhr_design.synthesis.arm): the modal structure holds
the per-joint controller exactly, and the analytic eigenvalue derivatives agree with
finite differences."""

from __future__ import annotations

import control
import numpy as np
import pytest

from cdhr_design.synthesis.arm import ModalController, least_damping, optimise_arm


def test_modal_fit_is_exact():
    """A controller with an integrator, a real pole and a complex pair, written in the
    structure with one spare block: the same frequency response within 1e-10."""
    s = control.tf("s")
    k = control.ss(3.0 * (s + 2) * (s + 0.5) * (s + 40) / (s * (s + 0.1) * (s**2 + 50 * s + 1300)))
    st = ModalController(3)
    th = st.fit(k, (300.0, 600.0, 1200.0))
    w = np.logspace(-3, 3, 31)
    np.testing.assert_allclose(np.abs(k(1j * w)), np.abs(st.continuous(th)(1j * w)),
                               rtol=1e-10)
    disc = st.discrete(th, 0.005)
    ref = control.sample_system(st.continuous(th), 0.005, method="tustin")
    for a, b in zip(disc, (ref.A, ref.B, ref.C, ref.D), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12)


def test_modal_fit_refuses_what_it_cannot_hold():
    s = control.tf("s")
    with pytest.raises(ValueError, match="expected one integrator"):
        ModalController(1).fit(control.ss(1 / (s + 1) / (s + 2)))
    with pytest.raises(ValueError, match="cannot hold them"):
        ModalController(1).fit(control.ss(1 / (s * (s + 1) * (s + 2) * (s + 3))))


def test_least_damping_of_known_modes():
    """A discrete matrix with modes s = -0.5 +- 10j and a real pole: zeta = 0.05; a real
    eigenvalue outside the unit circle gives -1."""
    dt = 0.005
    lam = np.exp(dt * np.array([-0.5 + 10j, -0.5 - 10j]))
    m = np.diag([lam[0], lam[1], 0.9])
    assert least_damping(m, dt) == pytest.approx(0.5 / np.hypot(0.5, 10), rel=1e-9)
    assert least_damping(np.diag([1.01, 0.5]), dt) == -1.0


def _toy_model():
    """A coupled model of two masses on springs, force-controlled through the ideal
    torques: enough structure for the derivative check."""
    from scipy.linalg import expm

    from cdhr_design.validation.coupled import CoupledModel

    dt = 0.005
    a = np.array([[0, 1, 0, 0], [-400, -0.2, 100, 0], [0, 0, 0, 1], [100, 0, -300, -0.1]])
    b = np.array([[0, 0], [1, 0], [0, 0], [0, 1.0]])
    aug = np.zeros((6, 6))
    aug[:4, :4], aug[:4, 4:] = a, b
    e = expm(aug * dt)
    n = 2
    return CoupledModel(q=np.zeros(2), cable_damping_time=0.0, plant="toy", A=e[:4, :4],
                        B=e[:4, 4:], E=-np.array([[4.0, 0, -1, 0], [0, 0, 3, 0]]),
                        E_p=np.zeros((n, n)), F=np.zeros((n, 4)), F_p=np.zeros((n, n)),
                        C_q=np.array([[1.0, 0, 0, 0], [0, 0, 1, 0]]), scale=np.ones(n),
                        dt=dt, state_names=("x1", "v1", "x2", "v2"))


def test_eigenvalue_derivatives_match_finite_differences():
    """The SLSQP constraint Jacobian (eigenvector formula through the Tustin map) equals
    central differences of the constraint values within 1e-4 of its scale."""
    from cdhr_design.synthesis.arm import ArmProblem
    from cdhr_design.synthesis.requirements import Requirements

    s = control.tf("s")
    k0 = control.ss(2.0 * (s + 1) / (s * (s + 30)))
    st = ModalController(2)
    theta0 = np.array([st.fit(k0, (300.0, 600.0, 1200.0)) for _ in range(2)])
    toy = _toy_model()
    prob = ArmProblem(st, theta0, [toy], [None, None], Requirements(), 0.01, 1.5, toy.dt, 2001)
    x = 0.05 * np.random.default_rng(1).normal(size=theta0.size + 1)
    v, g = prob.coupled(x, True)
    scale = np.abs(g).max()
    for k in range(theta0.size):
        e = np.zeros_like(x)
        e[k] = 1e-6
        fd = (prob.coupled(x + e, False)[0] - prob.coupled(x - e, False)[0]) / 2e-6
        assert np.max(np.abs(fd - g[:, k])) < 1e-4 * scale


def test_inputs_checked():
    with pytest.raises(ValueError, match="no coupled models"):
        optimise_arm([], [], [])


def test_arm_design_speaks_the_result_protocol():
    """A few iterations on the toy model: the outcome word and the machine-readable status
    agree, and table / to_dict / to_json give the same design."""
    import json

    from cdhr_design.results import Status

    s = control.tf("s")
    k0 = control.ss(2.0 * (s + 1) / (s * (s + 30)))
    plant = control.tf(50, [1, 5, 0.01])
    res = optimise_arm([k0, k0], [plant, plant], [_toy_model()], max_iter=3, points=2001)
    assert res.outcome in ("met", "relaxed", "not met")
    assert res.status is (Status.PASSED if res.outcome == "met" else Status.FAILED)
    assert res.passed == (res.outcome == "met") == res.status.ok
    doc = json.loads(res.to_json())
    assert doc["status"] == res.status.value and doc["outcome"] == res.outcome
    assert len(doc["controllers"]) == 2 and doc["iterations"] == res.iterations
    assert doc["margins"][0]["least_damping"] == pytest.approx(res.margins[0].damping)
    assert res.outcome in res.table() and "model 0" in res.table()
