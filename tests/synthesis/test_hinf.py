"""Tests of the LMI H-infinity synthesis (cdhr_design.synthesis.hinf).

Every reported level is re-checked here independently of the module: the loop is closed
with python-control's ``StateSpace.lft`` (positive feedback, ``u = K y``), the H-infinity
norm is bracketed by a refined frequency sweep (lower bound) and by the Hamiltonian test
(upper bound: no imaginary-axis eigenvalue slightly above the level).
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import control
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from cdhr_design.errors import InputError, SolverError
from cdhr_design.results import Status
from cdhr_design.synthesis.hinf import (
    METHODS,
    OPTIMAL,
    STATUSES,
    HinfResult,
    SynthesisError,
    hinf_lmi,
    hinf_riccati,
    hinf_syn,
    partitioned_plant,
    riccati_assumptions,
)

COMPLEIB = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "compleib"
COMPLEIB_NAMES = ["AC2", "AC4", "HE5", "REA1", "DIS2"]


# ---------------------------------------------------------------------------------------
# independent verification helpers
# ---------------------------------------------------------------------------------------


def _sigma_max(sys: control.StateSpace, w: np.ndarray) -> np.ndarray:
    """Largest singular value of ``sys(j w)`` for each frequency in ``w`` (rad/s)."""
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    resp = C @ np.linalg.solve(1j * w[:, None, None] * np.eye(n) - A, B) + D
    return np.linalg.svd(resp, compute_uv=False)[:, 0]


def _sweep_lower_bound(sys: control.StateSpace) -> float:
    """Frequency-sweep lower bound of ``||sys||_inf``, refined around the grid maxima."""
    poles = np.abs(np.linalg.eigvals(np.asarray(sys.A, dtype=float)))
    lo = np.log10(max(min(poles[poles > 0], default=1.0), 1e-8)) - 2
    hi = np.log10(max(poles.max(initial=1.0), 1.0)) + 2
    w = np.logspace(lo, hi, 3000)
    sig = _sigma_max(sys, w)
    best = max(float(sig.max()), float(_sigma_max(sys, np.array([0.0]))[0]))
    dlog = (hi - lo) / (len(w) - 1)
    for i in np.argsort(sig)[-5:]:
        res = minimize_scalar(
            lambda lw: -_sigma_max(sys, np.array([10.0**lw]))[0],
            bounds=(np.log10(w[i]) - dlog, np.log10(w[i]) + dlog),
            method="bounded",
            options={"xatol": 1e-10},
        )
        best = max(best, -float(res.fun))
    return best


def _hamiltonian_has_axis_eig(sys: control.StateSpace, gamma: float) -> bool:
    """True if the Hamiltonian of the bounded-real lemma at ``gamma`` has j-axis eigenvalues.

    For a stable system, ``||sys||_inf < gamma`` iff ``gamma > sigma_max(D)`` and the
    Hamiltonian has no eigenvalue on the imaginary axis.
    """
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    R = gamma**2 * np.eye(D.shape[1]) - D.T @ D
    if np.min(np.linalg.eigvalsh(R)) <= 0:
        return True
    Ri = np.linalg.inv(R)
    Ah = A + B @ Ri @ D.T @ C
    H = np.block([
        [Ah, B @ Ri @ B.T],
        [-C.T @ (np.eye(D.shape[0]) + D @ Ri @ D.T) @ C, -Ah.T],
    ])
    lam = np.linalg.eigvals(H)
    return bool(np.any(np.abs(lam.real) < 1e-7 * np.maximum(1.0, np.abs(lam))))


def _closed_loop(plant, controller, nmeas: int, ncon: int) -> control.StateSpace:
    return plant.lft(controller, ncon, nmeas)


def _verified_norm(plant, controller, nmeas: int, ncon: int) -> float:
    """Independent ``||T_zw||_inf`` (asserts internal stability); sweep-refined value."""
    cl = _closed_loop(plant, controller, nmeas, ncon)
    poles = np.linalg.eigvals(np.asarray(cl.A, dtype=float))
    assert np.all(poles.real < 0), f"closed loop unstable: max Re = {poles.real.max()}"
    lower = _sweep_lower_bound(cl)
    # the Hamiltonian must certify an upper bound just above the sweep value ...
    assert not _hamiltonian_has_axis_eig(cl, lower * (1 + 2e-3)), "sweep missed the peak"
    return lower


def _check_result(res: HinfResult, plant, nmeas: int, ncon: int) -> float:
    """Check the reported level and stability against the independent computation."""
    assert res.stable
    assert np.all(res.closed_loop_poles.real < 0)
    g = _verified_norm(plant, res.controller, nmeas, ncon)
    assert g == pytest.approx(res.gamma_achieved, rel=2e-3)
    # ... and the reported level must be an upper bound up to round-off, and tight
    assert not _hamiltonian_has_axis_eig(
        _closed_loop(plant, res.controller, nmeas, ncon), res.gamma_achieved * (1 + 1e-6)
    )
    assert _hamiltonian_has_axis_eig(
        _closed_loop(plant, res.controller, nmeas, ncon), res.gamma_achieved * (1 - 1e-4)
    )
    return g


def _hinfsyn_level(plant, nmeas: int, ncon: int) -> tuple[float, float]:
    """``(gamma returned by hinfsyn, its closed-loop norm verified independently)``."""
    k, _, gam, _ = control.hinfsyn(plant, nmeas, ncon)
    return float(gam), _verified_norm(plant, k, nmeas, ncon)


# ---------------------------------------------------------------------------------------
# plants
# ---------------------------------------------------------------------------------------


def _compleib(name: str):
    if not COMPLEIB.is_dir():
        pytest.skip(f"COMPleib data folder not found at {COMPLEIB} (shared/ beside the repo)")
    d = np.load(COMPLEIB / f"{name}.npz")
    plant = partitioned_plant(d["A"], d["B1"], d["B"], d["C1"], d["C"], d["D11"], d["D12"],
                              d["D21"])
    ref = json.loads((COMPLEIB / "reference.json").read_text())[name]
    return plant, ref


def _regular_plant(seed: int):
    """Random plant meeting the Riccati assumptions: ``z = [C x; u]``, ``y = C2 x + v``."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 5))
    nu, ny = int(rng.integers(1, 3)), int(rng.integers(1, 3))
    npw, npz = int(rng.integers(1, 3)), int(rng.integers(1, 3))
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    B1 = np.hstack([rng.standard_normal((n, npw)), np.zeros((n, ny))])
    B2 = rng.standard_normal((n, nu))
    C1 = np.vstack([rng.standard_normal((npz, n)), np.zeros((nu, n))])
    C2 = rng.standard_normal((ny, n))
    D11 = np.zeros((npz + nu, npw + ny))
    D12 = np.vstack([np.zeros((npz, nu)), np.eye(nu)])
    D21 = np.hstack([np.zeros((ny, npw)), np.eye(ny)])
    return partitioned_plant(A, B1, B2, C1, C2, D11, D12, D21), ny, nu


def _mixed_sensitivity(kind: str = "lag"):
    """``augw`` mixed-sensitivity plant ``[W1 S; W2 K S]`` (one measurement, one control).

    ``"lag"``: ``G = 1/(s+1)^2``; ``"biproper"``: ``G = (s-1)/(s+3)`` (``D22 != 0``);
    ``"resonance"``: a lightly damped mode (141 rad/s, damping 0.035) with the textbook
    ``W1 = (s/M + wb)/(s + wb A)``, ``A = 1e-4`` (a slow, large-gain weight state: the
    optimal Lyapunov variables span many decades).
    """
    s = control.tf("s")
    w1, w2 = (s + 10) / (10 * s + 1), control.tf(0.1, 1)
    if kind == "lag":
        g = 1 / (s + 1) ** 2
    elif kind == "biproper":
        g = (s - 1) / (s + 3)
    else:
        g = 141.0**2 / (s**2 + 2 * 0.035 * 141.0 * s + 141.0**2)
        w1 = (s / 2 + 10) / (s + 10 * 1e-4)
    with warnings.catch_warnings():  # augw uses the deprecated control.connect
        warnings.simplefilter("ignore", FutureWarning)
        return control.augw(g, w1, w2), 1, 1


def _near_integrator_plant(pole: float, d12_rank_deficient: bool):
    """Plant with a pole at ``pole`` (~5e-5 rad/s) and a rank-deficient ``D12`` or ``D21``.

    Position-like state with a near-integrator, an actuator lag; ``z = [x1; u]``.
    """
    A = np.array([[pole, 1.0, 0.0], [0.0, -2.0, 1.0], [0.0, 0.0, -10.0]])
    B1 = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    B2 = np.array([[0.0], [0.0], [10.0]])
    C2 = np.array([[1.0, 0.0, 0.0]])
    D11 = np.zeros((2, 2))
    if d12_rank_deficient:  # no control penalty (D12 = 0), noisy measurement (D21 full)
        C1, D12 = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), np.zeros((2, 1))
        D21 = np.array([[0.0, 0.1]])
    else:  # control penalty, noise-free measurement (D21 = 0)
        C1, D12 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]), np.array([[0.0], [1.0]])
        D21 = np.zeros((1, 2))
    return partitioned_plant(A, B1, B2, C1, C2, D11, D12, D21), 1, 1


# ---------------------------------------------------------------------------------------
# tests
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", COMPLEIB_NAMES)
def test_compleib_reference_levels(name):
    plant, ref = _compleib(name)
    assert (plant.nstates, plant.ninputs, plant.noutputs) == (
        ref["nx"], ref["nw"] + ref["nu"], ref["nz"] + ref["ny"])
    res = hinf_syn(plant, ref["ny"], ref["nu"])
    print(f"{name}: {res.method}, gamma_lmi {res.gamma_lmi:.6f}, gamma_riccati "
          f"{res.gamma_riccati:.6f}, gamma_achieved {res.gamma_achieved:.6f}, reference "
          f"{ref['gamma_lmi']:.6f} (best verified {ref['best_verified']:.6f}), "
          f"time {res.time_s:.3f} s")
    g = _check_result(res, plant, ref["ny"], ref["nu"])
    assert g <= 1.01 * ref["gamma_lmi"]
    assert g >= ref["best_verified"] * (1 - 1e-6)
    assert res.gamma_lmi == pytest.approx(ref["gamma_lmi"], rel=2e-3)
    assert res.solver_status in STATUSES and res.status.ok and res.passed
    # the Riccati path exactly where the Glover-Doyle assumptions hold (README: D21 = 0 in
    # AC2, REA1, DIS2), and the better verified level of the two kept
    regular = ref["rank_D21"] == ref["ny"] and ref["rank_D12"] == ref["nu"]
    assert (riccati_assumptions(plant, ref["ny"], ref["nu"]) == ()) == regular
    assert np.isfinite(res.gamma_riccati) == regular
    if regular:  # the LMI controller within 1 % of the Riccati level, else the Riccati one
        assert res.gamma_achieved <= res.gamma_riccati * 1.01
        assert res.method == "lmi" or res.gamma_achieved == res.gamma_riccati
    else:
        assert res.method == "lmi"


def test_riccati_path_refuses_a_singular_plant_and_says_why():
    plant, ref = _compleib("AC2")  # D21 = 0
    with pytest.raises(SynthesisError, match="not regular.*A2: D21"):
        hinf_riccati(plant, ref["ny"], ref["nu"])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_riccati_path_matches_hinfsyn_on_regular_plants(seed):
    """The certified bisection reaches the optimum computed by the other path (the SDP
    level, no controller involved) within 0.2 %, and never goes below it.  (python-control's
    hinfsyn is no reference here: on seed 2 SB10AD's own gamma iteration returns a
    controller whose closed loop has a pole at +0.58.)"""
    plant, ny, nu = _regular_plant(seed)
    res = hinf_riccati(plant, ny, nu)
    assert res.method == "riccati" and res.solver_status == OPTIMAL
    assert res.status is Status.SOLVED and np.isnan(res.gamma_lmi)
    g = _check_result(res, plant, ny, nu)
    gamma_opt = hinf_lmi(plant, ny, nu).gamma_lmi
    assert gamma_opt * (1 - 1e-4) <= g <= gamma_opt * (1 + 2e-3)


def test_riccati_path_regularises_an_integrator_the_disturbance_does_not_reach():
    """G = 1/(s (s + 1)) in the mixed-sensitivity plant: the integrator is not reached by
    r, assumption (A4) fails, and the input-regularised Riccati level is verified on the
    plant itself and agrees with the LMI level (which needs no regularisation)."""
    s = control.tf("s")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        plant = control.augw(1 / (s * (s + 1)), (s + 10) / (10 * s + 1), control.tf(0.1, 1))
    assert any(f.startswith("A4") for f in riccati_assumptions(plant, 1, 1))
    ric = hinf_riccati(plant, 1, 1)
    g = _check_result(ric, plant, 1, 1)
    lmi = hinf_lmi(plant, 1, 1)
    assert g == pytest.approx(lmi.gamma_lmi, rel=0.01)
    assert g >= lmi.gamma_lmi * (1 - 1e-3)  # no controller beats the optimum


def test_hinf_syn_methods_and_bad_method():
    plant, ny, nu = _mixed_sensitivity()
    for method in METHODS:
        assert hinf_syn(plant, ny, nu, method=method).method == method
    with pytest.raises(InputError, match="method"):
        hinf_syn(plant, ny, nu, method="newton")
    with pytest.raises(InputError, match="backoff"):     # refused before any path runs
        hinf_syn(plant, ny, nu, backoff=0.5)


@pytest.mark.parametrize("seed", [109, 112, 113])
def test_agrees_with_hinfsyn_on_regular_random_plants(seed):
    plant, ny, nu = _regular_plant(seed)
    res = hinf_lmi(plant, ny, nu)
    g = _check_result(res, plant, ny, nu)
    gam_ric, g_ric = _hinfsyn_level(plant, ny, nu)
    assert res.gamma_lmi == pytest.approx(gam_ric, rel=1e-3)
    assert g == pytest.approx(g_ric, rel=0.01)


@pytest.mark.parametrize("kind", ["lag", "biproper", "resonance"])
def test_agrees_with_hinfsyn_on_mixed_sensitivity(kind):
    plant, ny, nu = _mixed_sensitivity(kind)
    assert np.any(plant.D[-ny:, -nu:]) == (kind == "biproper")
    res = hinf_lmi(plant, ny, nu)
    g = _check_result(res, plant, ny, nu)
    gam_ric, g_ric = _hinfsyn_level(plant, ny, nu)
    assert res.gamma_lmi == pytest.approx(gam_ric, rel=1e-3)
    assert g == pytest.approx(g_ric, rel=0.01)
    assert g <= 1.01 * (1 + 1e-4) * res.gamma_lmi  # accepted level of the default backoff


@pytest.mark.parametrize("pole", [-5e-5, 5e-5, 0.0])
@pytest.mark.parametrize("d12_rank_deficient", [True, False], ids=["D12=0", "D21=0"])
def test_near_integrator_with_rank_deficient_feedthrough(pole, d12_rank_deficient):
    plant, ny, nu = _near_integrator_plant(pole, d12_rank_deficient)
    res = hinf_lmi(plant, ny, nu)
    g = _check_result(res, plant, ny, nu)
    assert np.isfinite(g)
    assert np.max(res.closed_loop_poles.real) < -1e-3  # the slow mode is moved


def test_aircraft_plant_exact_integrator():
    plant, ref = _compleib("AC2")  # AC2 has an exact integrator and D21 = 0
    assert np.min(np.abs(np.linalg.eigvals(plant.A))) < 1e-12
    res = hinf_lmi(plant, ref["ny"], ref["nu"], backoff=1.05)
    g = _check_result(res, plant, ref["ny"], ref["nu"])
    assert g <= 1.05 * res.gamma_lmi


def test_unstabilisable_plant_is_infeasible():
    # unstable mode x1 (pole +1) not reachable from u
    plant = partitioned_plant(np.diag([1.0, -1.0]), np.eye(2), [[0.0], [1.0]], np.eye(2),
                              [[1.0, 1.0]], np.zeros((2, 2)), [[0.0], [1.0]], [[0.0, 1.0]])
    with pytest.raises(SynthesisError, match="infeasible") as info:
        hinf_lmi(plant, 1, 1)
    assert "not stabilisable" in str(info.value)
    # a solver's verdict, not bad input: the solver branch of the family, with its status
    assert isinstance(info.value, SolverError) and not isinstance(info.value, ValueError)
    assert info.value.status == "infeasible"
    assert info.value.requirement == "stabilising controller"


def test_undetectable_plant_is_infeasible():
    plant = partitioned_plant(np.diag([1.0, -1.0]), np.eye(2), [[1.0], [1.0]], np.eye(2),
                              [[0.0, 1.0]], np.zeros((2, 2)), [[0.0], [1.0]], [[0.0, 1.0]])
    with pytest.raises(SynthesisError, match="infeasible"):
        hinf_lmi(plant, 1, 1)


@pytest.mark.parametrize("nmeas, ncon", [(3, 1), (1, 2), (0, 1), (1, 0), (1.5, 1)])
def test_wrong_channel_counts(nmeas, ncon):
    plant, _, _ = _mixed_sensitivity()  # 2 inputs, 3 outputs
    with pytest.raises(InputError):
        hinf_lmi(plant, nmeas, ncon)


def test_bad_arguments():
    plant, ny, nu = _mixed_sensitivity()
    with pytest.raises(InputError, match="backoff"):
        hinf_lmi(plant, ny, nu, backoff=1.0)
    with pytest.raises(InputError, match="bound"):
        hinf_lmi(plant, ny, nu, bound=-1.0)
    with pytest.raises(InputError, match="continuous"):
        hinf_lmi(control.c2d(plant, 0.1), ny, nu)
    with pytest.raises(InputError, match="solver"):
        hinf_lmi(plant, ny, nu, solver="NO_SUCH_SOLVER")
    with pytest.raises(InputError, match="rtol"):
        hinf_riccati(plant, ny, nu, rtol=2.0)


def test_partitioned_plant_layout_and_checks():
    A, B1, B2 = -np.eye(2), np.ones((2, 1)), np.array([[0.0], [1.0]])
    C1, C2 = np.ones((1, 2)), np.array([[1.0, 0.0]])
    p = partitioned_plant(A, B1, B2, C1, C2, [[0.5]], [[1.0]], [[0.1]])
    assert (p.ninputs, p.noutputs, p.nstates) == (2, 2, 2)
    np.testing.assert_array_equal(p.D, [[0.5, 1.0], [0.1, 0.0]])
    np.testing.assert_array_equal(p.B, np.hstack([B1, B2]))
    with pytest.raises(InputError, match="D12"):
        partitioned_plant(A, B1, B2, C1, C2, [[0.0]], [[1.0, 0.0]], [[0.0]])
    with pytest.raises(InputError, match="C2"):
        partitioned_plant(A, B1, B2, C1, np.ones((1, 3)), [[0.0]], [[1.0]], [[0.0]])


def test_to_json_round_trip(tmp_path):
    plant, ny, nu = _mixed_sensitivity("biproper")
    res = hinf_lmi(plant, ny, nu)
    text = res.to_json(tmp_path / "k.json")
    assert (tmp_path / "k.json").read_text() == text
    data = json.loads(text)
    assert data == json.loads(json.dumps(res.to_dict()))
    assert set(data) == {"A", "B", "C", "D", "gamma_achieved", "gamma_lmi", "gamma_riccati",
                         "method", "status", "solver_status", "detail", "stable", "time_s"}
    assert data["stable"] is True
    assert data["method"] == "lmi" and data["solver_status"] in STATUSES
    assert data["status"] == res.status.value and data["status"] in ("solved",
                                                                     "solved_inaccurate")
    assert "gamma achieved" in res.table() and "lmi path" in res.table()
    assert data["gamma_riccati"] is None  # the LMI path alone
    k = control.ss(np.array(data["A"]), np.array(data["B"]), np.array(data["C"]),
                   np.array(data["D"]))
    g = _verified_norm(plant, k, ny, nu)
    assert g == pytest.approx(data["gamma_achieved"], rel=2e-3)
    assert data["gamma_lmi"] == res.gamma_lmi
    # the module's own closed loop is the same system as the lft of plant and controller
    assert control.linfnorm(res.closed_loop)[0] == pytest.approx(
        control.linfnorm(_closed_loop(plant, k, ny, nu))[0], rel=1e-8)
