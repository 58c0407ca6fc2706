"""The SDPs assembled directly for Clarabel (synthesis.hinf.conic) against cvxpy's
canonicalisation of the same problem: the same conic data entry by entry, and the same
optimum through cvxpy's own call of Clarabel and through the cvxpy fallback."""

import control
import cvxpy as cp
import numpy as np
import pytest

from cdhr_design.synthesis.hinf.conic import Sdp, bmat, eye_times
from cdhr_design.synthesis.hinf.lmi_sdp import CLARABEL_SETTINGS

RNG = np.random.default_rng(3)
N, M = 4, 2
A = RNG.normal(size=(N, N)) - 3.0 * np.eye(N)
B = RNG.normal(size=(N, M))
C = RNG.normal(size=(M, N))


def _ours():
    """min gamma s.t. the bounded-real inequality of (A, B, C, 0) with a Lyapunov matrix P,
    P <= 10 I, and a full 2 x 4 variable W with ||W|| <= 1 (every kind of variable)."""
    sdp = Sdp()
    gamma, P, W = sdp.variables(("scalar",), ("sym", N), ("full", M, N))
    nv = sdp.nvar
    gi = eye_times(gamma, M)
    sdp.psd(-1e-9 * np.eye(N + 2 * M) - bmat([[A.T @ P + P @ A, P @ B, C.T],
                                              [B.T @ P, -gi, np.zeros((M, M))],
                                              [C, np.zeros((M, M)), -gi]], nv))
    sdp.psd(P - 1e-9 * np.eye(N))
    sdp.psd(10.0 * np.eye(N) - P)
    sdp.psd(bmat([[np.eye(M), W], [W.T, np.eye(N)]], nv))
    sdp.minimize(gamma)
    return sdp, gamma, P, W


def _cvxpy():
    gamma = cp.Variable()
    P = cp.Variable((N, N), symmetric=True)
    W = cp.Variable((M, N))
    z = np.zeros((M, M))
    cons = [cp.bmat([[A.T @ P + P @ A, P @ B, C.T], [B.T @ P, -gamma * np.eye(M), z],
                     [C, z, -gamma * np.eye(M)]]) << -1e-9 * np.eye(N + 2 * M),
            P >> 1e-9 * np.eye(N), P << 10.0 * np.eye(N),
            cp.bmat([[np.eye(M), W], [W.T, np.eye(N)]]) >> 0]
    return cp.Problem(cp.Minimize(gamma), cons), gamma, P, W


def test_the_conic_data_are_cvxpys():
    sdp, *_ = _ours()
    a, b, dims = sdp.data()
    prob, *_ = _cvxpy()
    data, _, _ = prob.get_problem_data(cp.CLARABEL)
    assert dims == list(data["dims"].psd)
    assert a.shape == data["A"].shape
    scale = np.abs(data["A"]).max()
    assert np.abs((a - data["A"]).toarray()).max() <= 1e-14 * scale
    assert ((a != 0).toarray() == (data["A"] != 0).toarray()).all()     # the same pattern
    np.testing.assert_allclose(b, data["b"], rtol=0, atol=1e-14)
    np.testing.assert_array_equal(sdp.q, data["c"])


@pytest.fixture(scope="module")
def solved():
    sdp, gamma, P, W = _ours()
    sol = sdp.solve(CLARABEL_SETTINGS)
    assert sol.status == "optimal" and sol.solver_status == "Solved"
    return sdp, sol, gamma, P


def test_the_optimum_is_cvxpys(solved):
    _sdp, sol, gamma, P = solved
    prob, g_ref, p_ref, _ = _cvxpy()
    prob.solve(solver=cp.CLARABEL, **CLARABEL_SETTINGS)
    assert prob.status == cp.OPTIMAL
    g = gamma.value(sol.x)[0, 0]
    assert g == pytest.approx(float(g_ref.value), rel=1e-7)
    # the bounded-real lemma: the optimum is the H-infinity norm (SLICOT AB13DD)
    norm = float(control.linfnorm(control.ss(A, B, C, np.zeros((M, M))))[0])
    assert g == pytest.approx(norm, rel=1e-5)
    assert np.linalg.eigvalsh(P.value(sol.x)).max() <= 10.0 * (1 + 1e-8)


def test_the_cvxpy_fallback_gives_the_same_optimum(solved):
    sdp, sol, gamma, _ = solved
    other = sdp.solve_cvxpy("SCS")
    assert other.status in ("optimal", "optimal_inaccurate")
    assert gamma.value(other.x)[0, 0] == pytest.approx(gamma.value(sol.x)[0, 0], rel=1e-3)


def test_an_infeasible_sdp_says_so():
    sdp = Sdp()
    (p,) = sdp.variables(("sym", 2))
    sdp.psd(p - np.eye(2))            # P >= I and P <= -I
    sdp.psd(-np.eye(2) - p)
    e = np.array([[1.0], [0.0]])
    sdp.minimize(e.T @ p @ e)
    sol = sdp.solve(CLARABEL_SETTINGS)
    assert sol.status == "infeasible" and sol.x is None


def test_variables_are_declared_once():
    sdp = Sdp()
    sdp.variables(("scalar",))
    with pytest.raises(ValueError, match="declared once"):
        sdp.variables(("sym", 2))
