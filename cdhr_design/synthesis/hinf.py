"""Full-order continuous-time output-feedback H-infinity synthesis: LMIs, and Riccati where
the plant allows it.

The generalized plant ``P`` has inputs ``[w; u]`` and outputs ``[z; y]``::

    xdot = A x  + B1 w  + B2 u
    z    = C1 x + D11 w + D12 u
    y    = C2 x + D21 w + D22 u

and the controller ``u = K y`` (positive feedback, the sign convention of python-control's
``hinfsyn``) is of the same order as the plant.  :func:`hinf_lmi` minimises the closed-loop
H-infinity norm ``||T_zw||_inf`` with the bounded-real lemma written as linear matrix
inequalities and solved by cvxpy + Clarabel.  Unlike the Riccati (Glover-Doyle) synthesis it
needs none of the regularity assumptions: ``D12``/``D21`` may be rank deficient, ``D11`` may be
non-zero and the plant may have poles on (or very near) the imaginary axis, provided it is
stabilisable from ``u`` and detectable from ``y``.

Two paths, and which one is taken
---------------------------------
:func:`hinf_syn` (``method="auto"``) is the entry point.  The LMI path (:func:`hinf_lmi`,
below) works on every stabilisable and detectable plant, but an interior-point SDP solver
stops where its double-precision arithmetic runs out: on ill-conditioned problems (the
inner-loop plant of chapter 3 with the printed weights B.5-B.10: a plant integrator, a
weight pole at 2.5e-5 rad/s and weight poles at 2e3 rad/s) Clarabel ends ``AlmostSolved``
with a zero step length, at a level that depends on its version (J5: 1.40 with Clarabel
0.9.0, 1.20 with 0.11.1, against the optimum 1.10).  Where the plant meets the Glover-Doyle
assumptions, :func:`hinf_riccati` gives a level that is certified rather than trusted: a
bisection on SLICOT ``SB10FD``'s central controller in which a level counts only if the
closed loop is stable and its norm, computed by SLICOT ``AB13DD``, does not exceed it.  A
plant with an imaginary-axis mode that the disturbances do not reach (A4; the integrator
of B.4) is regularised by a small input disturbance, which can only raise every
controller's norm.  The LMI controller is kept when its verified norm is below the
Riccati one or within 1 % of it (``lmi_tolerance``; the LMI controller is better
conditioned), else the Riccati controller; :attr:`HinfResult.method` says which, and
:attr:`HinfResult.status` is one of the constants :data:`STATUSES`.  Singular plants
(``D21 = 0`` in AC2, REA1, DIS2) have the LMI path only.  Every Clarabel setting that
decides the answer is pinned (:data:`CLARABEL_SETTINGS`).

Choice of LMI form
------------------
Both standard forms are used, each where it was found to work better (tried on the five
COMPleib plants of the tests, AC2, AC4, HE5, REA1, DIS2):

* the *optimal level* comes from the Gahinet-Apkarian **elimination** form (variables
  ``R, S`` and ``gamma`` only, projected on the null spaces of ``[B2^T D12^T]`` and
  ``[C2 D21]``).  Near the optimum of singular problems (``D21 = 0`` in AC2, REA1, DIS2; the
  nearly singular AC4 whose Riccati optimal controller has a pole at -4e8 rad/s) the
  controller variables of the change-of-variables form diverge, and Clarabel then stops
  0.2-1 % above the optimum (AC4: 0.5612-0.5645 depending on the bound, against 0.55729
  verified); the elimination SDP has no controller variables and gives 0.55749 (AC4) and
  0.94742 (DIS2, 0.9488-0.9499 by change of variables).  Where Clarabel fails on it (HE5,
  large bounds) the change-of-variables SDP supplies the level instead.
* the *controller* comes from the **change-of-variables** form of Scherer, Gahinet and
  Chilali (1997) / Masubuchi et al. (1998) (variables ``X, Y`` and ``Ahat, Bhat, Chat,
  Dhat``) solved at the backed-off level: it handles ``D11 != 0`` and rank-deficient
  ``D12``/``D21`` without special cases, admits the conditioning constraints directly and
  yields the controller by *linear* equations, whereas the elimination form would need a
  further LMI in the controller matrices with the closed-loop Lyapunov matrix fixed, the
  step that is ill conditioned at the optimum.

Numerical procedure (what the literature recommends for a usable controller)
--------------------------------------------------------------------------
1. *Scaling*: ``D22`` is removed by the loop transformation ``K = K0 (I + D22 K0)^-1``;
   the control and measurement channels are normalised and the state coordinates are
   diagonally balanced (Osborne iteration on ``[[A, B], [C, 0]]`` with power-of-two factors,
   so the scaling itself is exact).
2. *Optimal level*: one SDP minimises ``gamma`` with strict margins (the LMIs are imposed
   ``<= -eps I``, ``eps = 1e-9`` times the largest data entry, since an interior-point
   solver returns points on the boundary) and a bound on ``||R||, ||S||``.  The optimum of
   singular problems (and of problems whose optimal controller is very fast or cancels
   plant poles on the axis) is only approached as these diverge, so the bound is raised
   ``1e2, 1e4, 1e6`` until the level stops improving.  If it does not converge, the search
   is repeated in state coordinates rescaled so that ``diag(R) = diag(S)`` (the same bound
   then reaches much further: a lightly damped mixed-sensitivity example went from 0.871
   to the Riccati optimum 0.510), then in the coordinates where the best ``R`` and ``S`` are
   the same diagonal matrix (the inner-loop plant of chapter 3: 1.168 -> 1.126 against the
   Riccati optimum 1.12 of the regularised plant), and, where the solver fails or the level is still
   falling by more than 1 %, in the unbalanced coordinates.  The status text says
   "bound-limited" when the level was still falling at the largest bound.
3. *Well-conditioned re-solve*: with ``gamma`` fixed at ``backoff * gamma_opt`` the
   change-of-variables LMI is solved with a performance margin of a quarter of the backoff
   (certifying ``||T_zw|| <= (1 + 0.75 (backoff - 1)) gamma_opt``, i.e. 0.75 % above the
   optimum by default), first for the least ``beta`` with ``X, Y <= beta I``, then
   maximising ``t`` in ``[[X, I], [I, Y]] >= t I`` with ``X, Y <= 2 beta I``: bounded,
   well-separated ``X`` and ``Y`` keep ``I - X Y`` well conditioned and the controller
   bandwidth moderate (a factor 10 instead of 2 gave 3.5 times faster controller poles on
   REA1 and DIS2 for about the same level).
4. *Reconstruction*: ``M N^T = I - X Y`` from an SVD ``U S V^T`` with ``M = U S^1/2``,
   ``N = V S^1/2`` (balanced; the inverses are ``S^-1/2 U^T`` etc.), then the linear
   equations for ``A_K, B_K, C_K, D_K``; the controller realisation is balanced.
5. *Verification*: the closed loop is formed from the original (unscaled) plant, its poles
   are checked to be in the open left half plane and ``||T_zw||_inf`` is computed
   independently (python-control ``linfnorm``, i.e. SLICOT ``AB13DD``).  If the
   controller does not stabilise or misses the level, the re-solve is repeated with larger
   backoffs (1.02, 1.05, 1.2) and at the levels found with smaller bounds before a
   :class:`SynthesisError` is raised.

Caveats: the LMIs certify stability but no decay rate; like any H-infinity optimal design
the controller may (nearly) cancel plant poles, leaving closed-loop modes as slow as the
cancelled ones (e.g. a plant integrator cancelled by a controller zero at -2e-6 rad/s):
inspect ``closed_loop_poles``.  The SDP solver works to about 1e-8 relative accuracy, so
problems whose near-optimal Lyapunov matrices span many decades (weights with poles
decades apart, nearly singular cheap-control designs) give a bound-limited level a few
percent above the Riccati optimum and take longer (several seconds at 10 states).

References
----------
P. Gahinet and P. Apkarian, "A linear matrix inequality approach to H-infinity control",
Int. J. Robust Nonlinear Control 4, 1994.  C. Scherer, P. Gahinet and M. Chilali,
"Multiobjective output-feedback control via LMI optimization", IEEE TAC 42(7), 1997.
I. Masubuchi, A. Ohara and N. Suda, "LMI-based controller synthesis: a unified formulation
and solution", Int. J. Robust Nonlinear Control 8, 1998.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, replace
from typing import NamedTuple

import control
import cvxpy as cp
import numpy as np

from ..errors import SolverError

__all__ = ["BOUND_LIMITED", "CLARABEL_SETTINGS", "METHODS", "OPTIMAL", "OPTIMAL_INACCURATE",
           "STATUSES", "HinfResult", "SynthesisError", "generalized_plant", "hinf_lmi",
           "hinf_riccati", "hinf_syn", "riccati_assumptions"]

_BACKOFF_RETRIES = (1.02, 1.05, 1.2)
_EPS_REL = 1e-9  # strictness margin of the LMIs, relative to the largest plant-data entry
_BETA_FACTOR = 2.0  # conditioning SDP: X, Y <= _BETA_FACTOR * (least feasible bound)
_OK_STATUSES = (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
#: Clarabel settings used by every SDP here, pinned rather than left to the version's
#: defaults: the defaults of Clarabel 0.9-0.11 where they agree; of the two that differ,
#: ``reduced_tol_infeas_abs`` as in 0.11 (0.9: 5e-5) and the direct solver QDLDL (0.11:
#: "auto").
CLARABEL_SETTINGS = {
    "max_iter": 200,
    "tol_gap_abs": 1e-8,
    "tol_gap_rel": 1e-8,
    "tol_feas": 1e-8,
    "tol_infeas_abs": 1e-8,
    "tol_infeas_rel": 1e-8,
    "tol_ktratio": 1e-6,
    "reduced_tol_gap_abs": 5e-5,
    "reduced_tol_gap_rel": 5e-5,
    "reduced_tol_feas": 1e-4,
    "reduced_tol_infeas_abs": 5e-12,
    "reduced_tol_infeas_rel": 5e-5,
    "reduced_tol_ktratio": 1e-4,
    "equilibrate_enable": True,
    "equilibrate_max_iter": 10,
    "equilibrate_min_scaling": 1e-4,
    "equilibrate_max_scaling": 1e4,
    "static_regularization_enable": True,
    "static_regularization_constant": 1e-8,
    "dynamic_regularization_enable": True,
    "dynamic_regularization_eps": 1e-13,
    "dynamic_regularization_delta": 2e-7,
    "iterative_refinement_enable": True,
    "presolve_enable": True,
    "chordal_decomposition_enable": True,
    "max_step_fraction": 0.99,
    "direct_solve_method": "qdldl",
}
_INFEASIBLE_STATUSES = (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE)


#: The level is the optimum to the solver's accuracy: the LMI level converged as the bound on
#: the Lyapunov variables was raised (solver status optimal), or the Riccati bisection
#: converged to its relative tolerance.
OPTIMAL = "optimal"
#: As :data:`OPTIMAL`, but the SDP that gave the level ended ``optimal_inaccurate``.
OPTIMAL_INACCURATE = "optimal_inaccurate"
#: The LMI level was still falling at the largest bound on the Lyapunov variables: the
#: optimum lies lower (it needs larger, worse conditioned Lyapunov matrices).
BOUND_LIMITED = "bound_limited"
#: Every status a :class:`HinfResult` can carry.
STATUSES = (OPTIMAL, OPTIMAL_INACCURATE, BOUND_LIMITED)
#: The solution paths: ``"lmi"`` (:func:`hinf_lmi`) and ``"riccati"`` (:func:`hinf_riccati`).
METHODS = ("lmi", "riccati")


class SynthesisError(SolverError, ValueError):
    """The synthesis could not be carried out (bad input, infeasible LMI, solver failure).

    Still also a ValueError until bad input is raised as :class:`InputError` apart."""


@dataclass(frozen=True, eq=False)
class HinfResult:
    """Result of :func:`hinf_syn`, :func:`hinf_lmi` or :func:`hinf_riccati`.

    Attributes
    ----------
    controller : control.StateSpace
        Full-order controller, ``u = K y`` (python-control ``hinfsyn`` sign convention).
    gamma_lmi : float
        Optimal H-infinity level returned by the SDP (before the backoff); ``nan`` when the
        LMI path was not run.
    gamma_achieved : float
        ``||T_zw||_inf`` of the closed loop with ``controller`` on the plant as given,
        computed independently of the solvers (SLICOT ``AB13DD`` via ``control.linfnorm``;
        ``inf`` if the loop is unstable).
    stable : bool
        All closed-loop poles in the open left half plane.
    closed_loop : control.StateSpace
        ``T_zw`` with the controller in the loop (states: plant then controller).
    closed_loop_poles : numpy.ndarray
        Poles of ``closed_loop``, rad/s.
    status : str
        Machine-readable quality of the level, one of :data:`STATUSES`.
    time_s : float
        Wall time of the whole synthesis, s.
    method : str
        The path that produced ``controller``, one of :data:`METHODS`.
    gamma_riccati : float
        Verified closed-loop level of the Riccati path on the plant as given (``nan`` when
        it was not run: a singular plant, or ``method="lmi"``).
    detail : str
        Human-readable account: solver statuses of the SDPs, the backoff used, the
        regularisation of the Riccati path and why the result was chosen.
    """

    controller: control.StateSpace
    gamma_lmi: float
    gamma_achieved: float
    stable: bool
    closed_loop: control.StateSpace
    closed_loop_poles: np.ndarray
    status: str
    time_s: float
    method: str = "lmi"
    gamma_riccati: float = float("nan")
    detail: str = ""

    def to_json(self) -> dict:
        """Return a JSON-serialisable summary with the controller matrices.

        Returns
        -------
        dict
            Keys ``"A", "B", "C", "D"`` (controller matrices as lists of rows),
            ``"gamma_achieved", "gamma_lmi", "gamma_riccati"`` (``None`` for ``nan``),
            ``"method", "status", "detail", "stable", "time_s"``.
        """
        k = self.controller

        def num(x):
            return float(x) if np.isfinite(x) else None

        return {
            "A": np.asarray(k.A, dtype=float).tolist(),
            "B": np.asarray(k.B, dtype=float).tolist(),
            "C": np.asarray(k.C, dtype=float).tolist(),
            "D": np.asarray(k.D, dtype=float).tolist(),
            "gamma_achieved": num(self.gamma_achieved),
            "gamma_lmi": num(self.gamma_lmi),
            "gamma_riccati": num(self.gamma_riccati),
            "method": self.method,
            "status": self.status,
            "detail": self.detail,
            "stable": bool(self.stable),
            "time_s": float(self.time_s),
        }


def generalized_plant(A, B1, B2, C1, C2, D11, D12, D21, D22=None) -> control.StateSpace:
    """Assemble the generalized plant with inputs ``[w; u]`` and outputs ``[z; y]``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix.
    B1, B2 : array_like, shape (n, nw), (n, nu)
        Disturbance and control input matrices.
    C1, C2 : array_like, shape (nz, n), (ny, n)
        Performance and measurement output matrices.
    D11, D12, D21 : array_like, shapes (nz, nw), (nz, nu), (ny, nw)
        Feedthrough matrices.
    D22 : array_like, shape (ny, nu), optional
        Feedthrough from ``u`` to ``y``; zero if omitted.

    Returns
    -------
    control.StateSpace
        ``P`` with ``B = [B1 B2]``, ``C = [C1; C2]``, ``D = [[D11, D12], [D21, D22]]``.

    Raises
    ------
    SynthesisError
        If the block dimensions are inconsistent.
    """
    A = _mat(A, "A")
    n = A.shape[0]
    if A.shape != (n, n):
        raise SynthesisError(f"A must be square, got shape {A.shape}")
    B1, B2 = _mat(B1, "B1", rows=n), _mat(B2, "B2", rows=n)
    C1, C2 = _mat(C1, "C1", cols=n), _mat(C2, "C2", cols=n)
    nw, nu, nz, ny = B1.shape[1], B2.shape[1], C1.shape[0], C2.shape[0]
    D11 = _mat(D11, "D11", rows=nz, cols=nw)
    D12 = _mat(D12, "D12", rows=nz, cols=nu)
    D21 = _mat(D21, "D21", rows=ny, cols=nw)
    D22 = np.zeros((ny, nu)) if D22 is None else _mat(D22, "D22", rows=ny, cols=nu)
    return control.ss(
        A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.block([[D11, D12], [D21, D22]])
    )


def hinf_lmi(
    plant: control.StateSpace,
    nmeas: int,
    ncon: int,
    *,
    backoff: float = 1.01,
    bound: float | None = None,
    solver: str = "CLARABEL",
    verbose: bool = False,
) -> HinfResult:
    """Full-order H-infinity output-feedback synthesis by LMIs.

    Parameters
    ----------
    plant : control.StateSpace
        Continuous-time generalized plant, inputs ``[w; u]``, outputs ``[z; y]``; the last
        ``ncon`` inputs and the last ``nmeas`` outputs are the control channels (as in
        ``control.hinfsyn(P, nmeas, ncon)``).
    nmeas : int
        Number of measurements ``y`` (controller inputs).
    ncon : int
        Number of controls ``u`` (controller outputs).
    backoff : float, optional
        The controller is computed at the level ``backoff * gamma_opt`` (> 1) with
        well-conditioned Lyapunov variables; the LMI is imposed with a performance margin
        of a quarter of the backoff, which certifies ``||T_zw||_inf <= (1 + 0.75 (backoff -
        1)) gamma_opt``.  If the reconstruction fails at this level, the backoffs 1.02,
        1.05, 1.2 and the levels found with smaller bounds are tried.
    bound : float, optional
        Largest bound on ``||X||_2`` and ``||Y||_2`` (the Lyapunov variables, in the
        balanced coordinates) in the SDPs that compute ``gamma_opt``, which raise the bound
        ``1e2, 1e4, bound`` while the level improves; default ``1e6``.  For singular problems
        the optimum is approached only as these diverge: a smaller bound gives a slightly
        larger, better conditioned level.
    solver : str, optional
        cvxpy SDP solver name (default ``"CLARABEL"``).
    verbose : bool, optional
        Print the solver output and the progress of the synthesis.

    Returns
    -------
    HinfResult
        Controller, levels, closed loop and its independent verification.

    Raises
    ------
    SynthesisError
        On inconsistent dimensions, an infeasible LMI (no stabilising controller: the plant
        is not stabilisable from ``u`` and/or not detectable from ``y``), a solver failure,
        or a reconstructed controller that does not stabilise the plant.
    """
    t_start = time.perf_counter()
    if not np.isfinite(backoff) or not backoff > 1.0:
        raise SynthesisError(f"backoff must be a finite number > 1, got {backoff}")
    if bound is not None and not (np.isfinite(bound) and bound > 0):
        raise SynthesisError(f"bound must be a finite number > 0, got {bound}")
    if not isinstance(solver, str) or solver.upper() not in cp.installed_solvers():
        raise SynthesisError(f"solver {solver!r} is not an installed cvxpy solver "
                             f"({', '.join(cp.installed_solvers())})")
    parts = _partition(plant, nmeas, ncon)
    scaled = _scale(*parts[:8])
    dims = (parts[0].shape[0], parts[1].shape[1], parts[2].shape[1], parts[3].shape[0],
            parts[4].shape[0])
    levels = _optimal_levels(scaled, dims, 1e6 if bound is None else float(bound), solver,
                             verbose)
    gamma_opt, status1 = levels[0].gamma, levels[0].text
    if verbose:
        print(f"hinf_lmi: gamma_opt = {gamma_opt:.7g} ({status1})")

    best = None
    failures: list[str] = []
    for gamma2, margin, lev, label in _attempts(levels, backoff):
        try:
            sol, status2 = lev.ctx.conditioned_solution(gamma2, margin, lev.bound)
            k = _remove_d22(*scaled.unscale_controller(*_reconstruct(lev.ctx.data, *sol)),
                            parts[8])
            k = _balance_controller(*k)
            cl = _closed_loop(parts, *k)
        except SynthesisError as err:
            failures.append(f"{label}: {err}")
            if verbose:
                print(f"hinf_lmi: {label}: {err}")
            continue
        poles = np.linalg.eigvals(cl[0])
        stable = bool(np.all(poles.real < 0.0))
        gamma_ach = _hinf_norm(*cl) if stable else float("inf")
        if verbose:
            print(f"hinf_lmi: {label}: stable={stable}, gamma_achieved={gamma_ach:.7g} "
                  f"({status2})")
        if stable and (best is None or gamma_ach < best[0]):
            best = (gamma_ach, k, cl, poles, f"{status1}; re-solve at {label}: {status2}")
        if stable and gamma_ach <= gamma2 * (1.0 + 1e-4):
            break
        failures.append(f"{label}: " + (f"closed-loop level {gamma_ach:.6g} above {gamma2:.6g}"
                                        if stable else "controller does not stabilise"))
    if best is None:
        what = ("the reconstructed controller does not stabilise the plant"
                if any(f.endswith("does not stabilise") for f in failures)
                else "the re-solve at the backed-off level failed")
        raise SynthesisError(
            f"{what} at every level tried (gamma_opt = {gamma_opt:.6g}, {status1}); "
            "tried " + "; ".join(failures)
        )
    gamma_ach, k, cl, poles, detail = best
    lev0 = levels[0]
    status = (BOUND_LIMITED if lev0.limited else
              OPTIMAL_INACCURATE if lev0.solver_status == cp.OPTIMAL_INACCURATE else OPTIMAL)
    return HinfResult(
        controller=control.ss(*k),
        gamma_lmi=float(gamma_opt),
        gamma_achieved=float(gamma_ach),
        stable=True,
        closed_loop=control.ss(*cl),
        closed_loop_poles=poles,
        status=status,
        time_s=time.perf_counter() - t_start,
        method="lmi",
        detail=detail,
    )


# ---------------------------------------------------------------------------------------
# Riccati (Glover-Doyle) path and the choice between the two
# ---------------------------------------------------------------------------------------


def riccati_assumptions(plant: control.StateSpace, nmeas: int, ncon: int) -> tuple[str, ...]:
    """The Glover-Doyle assumptions the generalized plant fails (empty: it is regular).

    Checked: (A2) ``D12`` full column rank and ``D21`` full row rank; (A3)
    ``[[A - jw I, B2], [C1, D12]]`` full column rank and (A4) ``[[A - jw I, B1], [C2, D21]]``
    full row rank for every real ``w``.  With (A2), (A3) is the absence of unobservable
    imaginary-axis modes of ``(C1', A - B2 D12^+ C1)``, ``C1' = (I - D12 D12^+) C1``, and (A4)
    the absence of uncontrollable ones of ``(A - B1 D21^+ C2, B1 (I - D21^+ D21))``
    (PBH test at the eigenvalues within ``1e-9 |lambda|`` of the axis, relative rank
    tolerance ``1e-9``).  Stabilisability and detectability (A1) are not checked here; the
    synthesis verifies the closed loop.

    Parameters
    ----------
    plant : control.StateSpace
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas, ncon : int
        Number of measurements and of controls.

    Returns
    -------
    tuple of str
        ``"A2: D12 ..."``, ``"A3: ..."``, ``"A4: ..."`` for each assumption that fails.
    """
    return _riccati_failures(_partition(plant, nmeas, ncon))


def _riccati_failures(parts) -> tuple[str, ...]:
    A, B1, B2, C1, C2, D11, D12, D21, _ = parts
    out = []

    def full_rank(m):
        sv = np.linalg.svd(m, compute_uv=False)
        return sv.size == min(m.shape) and sv.size > 0 and sv[-1] > 1e-9 * max(sv[0], 1e-300)

    if not full_rank(D12) or D12.shape[0] < D12.shape[1]:
        out.append("A2: D12 is not of full column rank")
    if not full_rank(D21) or D21.shape[1] < D21.shape[0]:
        out.append("A2: D21 is not of full row rank")
    if out:
        return tuple(out)
    p12, p21 = np.linalg.pinv(D12), np.linalg.pinv(D21)
    if _axis_modes(A - B2 @ p12 @ C1, ((np.eye(D12.shape[0]) - D12 @ p12) @ C1).T, dual=True):
        out.append("A3: [A - jw I, B2; C1, D12] loses column rank on the imaginary axis")
    if _axis_modes(A - B1 @ p21 @ C2, B1 @ (np.eye(D21.shape[1]) - p21 @ D21)):
        out.append("A4: [A - jw I, B1; C2, D21] loses row rank on the imaginary axis "
                   "(a mode on the axis not reached by the disturbances)")
    return tuple(out)


def _axis_modes(a: np.ndarray, b: np.ndarray, dual: bool = False) -> list[complex]:
    """Eigenvalues of ``a`` on the imaginary axis that are uncontrollable from ``b``
    (``dual``: unobservable through ``b^T``): ``|v^H b| <= 1e-9 ||b||`` for the unit left
    eigenvector ``v``.  The eigenvector test, unlike the rank of ``[a - lambda I, b]``, is
    not masked by fast, strongly coupled modes elsewhere in ``a``."""
    from scipy import linalg

    if dual:
        a = a.T
    lam, vl = linalg.eig(a, left=True, right=False)
    bnorm = float(np.linalg.norm(b)) if b.size else 0.0
    scale = max(1.0, float(np.max(np.abs(a))))
    modes = []
    for k, mu in enumerate(lam):
        if abs(mu.real) > 1e-9 * max(abs(mu), scale):
            continue
        v = vl[:, k] / np.linalg.norm(vl[:, k])
        if bnorm == 0.0 or np.linalg.norm(v.conj() @ b) <= 1e-9 * bnorm:
            modes.append(complex(mu))
    return modes


def _input_disturbance(parts, delta: float):
    """Plant with the extra disturbance ``delta * s * u``-channel (``s`` matches the sizes of
    the ``w`` and ``u`` columns): ``B1' = [B1, d B2]``, ``D11' = [D11, d D12]``,
    ``D21' = [D21, d D22]``.  Any controller's closed-loop norm on the plant is at most its
    norm on this one."""
    A, B1, B2, C1, C2, D11, D12, D21, D22 = parts
    wmax = float(np.max(np.abs(np.vstack([B1, D11, D21])), initial=0.0))
    umax = float(np.max(np.abs(np.vstack([B2, D12, D22])), initial=0.0))
    d = delta * (wmax / umax if wmax > 0 and umax > 0 else 1.0)
    return (A, np.hstack([B1, d * B2]), B2, C1, C2, np.hstack([D11, d * D12]), D12,
            np.hstack([D21, d * D22]), D22)


def _riccati_controller(parts, gamma: float):
    """Central Glover-Doyle controller at the level ``gamma`` (SLICOT ``SB10FD``), for the
    plant with ``D22`` (loop transformation); ``None`` where ``SB10FD`` reports that no
    admissible controller exists at ``gamma`` or fails."""
    from slycot import sb10fd
    from slycot.exceptions import SlycotError

    A, B1, B2, C1, C2, D11, D12, D21, D22 = parts
    B, C = np.hstack([B1, B2]), np.vstack([C1, C2])
    D = np.block([[D11, D12], [D21, np.zeros_like(D22)]])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ak, bk, ck, dk, _ = sb10fd(A.shape[0], B.shape[1], C.shape[0], B2.shape[1],
                                       C2.shape[0], gamma, A, B, C, D)
    except (SlycotError, ValueError, ArithmeticError):
        return None
    try:
        return _remove_d22(ak, bk, ck, dk, D22)
    except SynthesisError:
        return None


def _riccati_bisection(parts, verify_parts, rtol: float):
    """Least level (to ``rtol``) at which the central controller is verified: closed loop on
    ``parts`` stable with ``||T_zw||_inf <= gamma``; returns the best verified controller
    ``(norm on verify_parts, k, closed loop, poles, gamma, steps)`` or ``None``."""
    steps = 0

    def attempt(g):
        nonlocal steps
        steps += 1
        k = _riccati_controller(parts, g)
        if k is None or not all(np.all(np.isfinite(m)) for m in k):
            return None
        try:
            cl = _closed_loop(parts, *k)
        except SynthesisError:
            return None
        if not np.all(np.linalg.eigvals(cl[0]).real < 0.0):
            return None
        norm = _hinf_norm(*cl)
        return (norm, k) if norm <= g * (1.0 + 1e-9) else None

    hi, lo, ok = 1.0, 0.0, attempt(1.0)
    while ok is None and hi < 1e12:
        lo, hi = hi, 4.0 * hi
        ok = attempt(hi)
    if ok is None:
        return None
    best = ok
    if lo == 0.0:
        lo = hi
        while lo > 1e-12:
            lo = 0.25 * lo
            got = attempt(lo)
            if got is None:
                break
            hi, best = lo, min(best, got, key=lambda r: r[0])
        else:
            lo = 0.0
    while lo > 0.0 and hi > lo * (1.0 + rtol):
        mid = np.sqrt(lo * hi)
        got = attempt(mid)
        if got is None:
            lo = mid
        else:
            hi, best = mid, min(best, got, key=lambda r: r[0])
    k = best[1]
    cl = _closed_loop(verify_parts, *k)
    poles = np.linalg.eigvals(cl[0])
    if not np.all(poles.real < 0.0):
        return None
    return _hinf_norm(*cl), k, cl, poles, hi, steps


def hinf_riccati(
    plant: control.StateSpace,
    nmeas: int,
    ncon: int,
    *,
    rtol: float = 1e-4,
    regularisation: tuple[float, ...] = (1e-1, 1e-2, 1e-3),
    verbose: bool = False,
) -> HinfResult:
    """Full-order H-infinity synthesis by the Riccati (Glover-Doyle) formulas, certified.

    The level is found by bisection: at each trial ``gamma`` the central controller of
    SLICOT ``SB10FD`` (the fixed-level routine of python-control's ``hinfsyn``) is formed
    and *accepted only if verified*: the closed loop is stable and its H-infinity norm,
    computed independently (SLICOT ``AB13DD``), is at most ``gamma``.  The bisection stops
    when the accepted and rejected levels are within ``rtol``; the result is the best
    verified controller, so it does not depend on ``SB10AD``'s own gamma iteration (which
    returned a destabilising controller on the inner-loop plant of chapter 3).

    A plant whose only failed assumption is (A4) (an imaginary-axis mode, such as the
    integrator of the nominal joint plant B.4, that the disturbances do not reach) is
    regularised by a small disturbance at the plant input, ``w' = [w; d]``, ``d`` entering
    like ``u`` scaled by ``delta`` times the ratio of the largest ``w`` and ``u`` column
    entries.  Every controller's norm on the plant is at most its norm on the regularised
    plant, so ``gamma_opt(P) <= gamma_opt(P_delta)``; a small ``delta`` is closer to the
    plant but the Riccati solutions grow like ``1/delta``.  Each ``delta`` of
    ``regularisation`` is tried and the controller with the least verified norm on the
    plant as given is kept.

    The controller is the central one within ``rtol`` of the optimum, with no backoff: it
    is faster than the LMI controller computed at ``backoff * gamma_opt`` (COMPleib AC4:
    fastest pole 4.7e4 rad/s against 435 rad/s, level 0.55733 against 0.56018; HE5: 2.2e3
    against 113 rad/s); a design that is reduced afterwards (the inner loop) does not mind.

    Parameters
    ----------
    plant : control.StateSpace
        Continuous-time generalized plant, inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas, ncon : int
        Number of measurements ``y`` and of controls ``u`` (the last outputs / inputs).
    rtol : float, optional
        Relative width of the final bisection bracket, -.
    regularisation : tuple of float, optional
        Relative sizes ``delta`` of the input disturbance tried where (A4) fails, -.
    verbose : bool, optional
        Print the levels found.

    Returns
    -------
    HinfResult
        ``method="riccati"``, ``status=OPTIMAL``, ``gamma_lmi = nan``, ``gamma_riccati =
        gamma_achieved`` (closed-loop norm on ``plant``).

    Raises
    ------
    SynthesisError
        If the plant fails the Glover-Doyle assumptions (other than an (A4) failure that
        the regularisation removes; the message lists them), or no level up to ``1e12``
        gives a verified controller.
    """
    t_start = time.perf_counter()
    if not (np.isfinite(rtol) and 0 < rtol < 1):
        raise SynthesisError(f"rtol must be in (0, 1), got {rtol}")
    parts = _partition(plant, nmeas, ncon)
    fails = _riccati_failures(parts)
    candidates = [(None, parts)]
    if fails:
        regs = [(d, _input_disturbance(parts, d)) for d in regularisation if d > 0]
        if not (all(f.startswith("A4") for f in fails) and regs
                and not _riccati_failures(regs[0][1])):
            raise SynthesisError("the plant is not regular for the Riccati synthesis: "
                                 + "; ".join(fails))
        candidates = regs
    best, tried = None, []
    for delta, cand in candidates:
        got = _riccati_bisection(cand, parts, rtol)
        label = "plant as given" if delta is None else f"input disturbance delta = {delta:g}"
        tried.append(f"{label}: " + (f"level {got[4]:.7g} ({got[5]} SB10FD solves), "
                                     f"{got[0]:.7g} on the plant" if got else "no verified "
                                     "controller"))
        if verbose:
            print(f"hinf_riccati: {tried[-1]}")
        if got is not None and (best is None or got[0] < best[0][0]):
            best = (got, delta)
    if best is None:
        raise SynthesisError("no verified Riccati controller at any level up to 1e12 ("
                             + "; ".join(tried) + ")")
    (norm, k, cl, poles, _g, _n), _delta = best
    k = _balance_controller(*k)
    return HinfResult(
        controller=control.ss(*k), gamma_lmi=float("nan"), gamma_achieved=float(norm),
        stable=True, closed_loop=control.ss(*cl), closed_loop_poles=poles, status=OPTIMAL,
        time_s=time.perf_counter() - t_start, method="riccati", gamma_riccati=float(norm),
        detail="Riccati bisection (SB10FD, each level verified): " + "; ".join(tried),
    )


def hinf_syn(
    plant: control.StateSpace,
    nmeas: int,
    ncon: int,
    *,
    method: str = "auto",
    backoff: float = 1.01,
    bound: float | None = None,
    solver: str = "CLARABEL",
    rtol: float = 1e-4,
    regularisation: tuple[float, ...] = (1e-1, 1e-2, 1e-3),
    lmi_tolerance: float = 0.01,
    verbose: bool = False,
) -> HinfResult:
    """Full-order H-infinity synthesis by the LMI path, the Riccati path, or both.

    ``method="auto"`` runs :func:`hinf_riccati` where the plant is regular (possibly after
    its input-disturbance regularisation) and :func:`hinf_lmi` in every case; the LMI
    controller is taken only when its verified closed-loop norm is within ``lmi_tolerance``
    of (or below) the Riccati one, else the Riccati controller (``method`` of the result
    says which).  The tolerance prefers the LMI controller, computed at the backed-off
    level with bounded Lyapunov variables, where it costs little: the Riccati central
    controller near the optimum is much faster (COMPleib AC4: 4.7e4 against 435 rad/s for
    a level 0.5 % lower).  An SDP
    solver that stalls above the optimum on an ill-conditioned problem (the inner-loop
    plant of chapter 3: 1.22 against 1.10 with Clarabel 0.11) therefore cannot change the
    result, which is then set by SLICOT alone.  Singular plants (``D21 = 0``, rank-deficient
    ``D12``, zeros on the axis) have the LMI path only.

    Parameters
    ----------
    plant : control.StateSpace
        Continuous-time generalized plant, inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas, ncon : int
        Number of measurements and of controls.
    method : {"auto", "lmi", "riccati"}, optional
        Solution path.
    backoff, bound, solver
        Of :func:`hinf_lmi`.
    rtol, regularisation
        Of :func:`hinf_riccati`.
    lmi_tolerance : float, optional
        Relative excess of the LMI's verified level over the Riccati one up to which the
        LMI controller is kept, -.
    verbose : bool, optional
        Print the progress.

    Returns
    -------
    HinfResult
        The chosen controller; ``gamma_lmi`` and ``gamma_riccati`` report both paths.

    Raises
    ------
    SynthesisError
        If ``method`` is unknown or the requested path(s) fail.

    Examples
    --------
    >>> import control
    >>> s = control.tf("s")
    >>> P = control.augw(1 / (s + 1) ** 2, (s + 10) / (10 * s + 1), control.tf(0.1, 1))
    >>> res = hinf_syn(P, 1, 1)  # doctest: +SKIP
    >>> res.method, res.status  # doctest: +SKIP
    ('riccati', 'optimal')
    """
    if method not in ("auto", *METHODS):
        raise SynthesisError(f"method must be 'auto', 'lmi' or 'riccati', got {method!r}")
    if not (np.isfinite(lmi_tolerance) and lmi_tolerance >= 0):
        raise SynthesisError(f"lmi_tolerance must be a finite number >= 0, got {lmi_tolerance}")
    lmi_kw = {"backoff": backoff, "bound": bound, "solver": solver, "verbose": verbose}
    if method == "lmi":
        return hinf_lmi(plant, nmeas, ncon, **lmi_kw)
    if method == "riccati":
        return hinf_riccati(plant, nmeas, ncon, rtol=rtol, regularisation=regularisation,
                            verbose=verbose)
    t_start = time.perf_counter()
    ric, why = None, ""
    try:
        ric = hinf_riccati(plant, nmeas, ncon, rtol=rtol, regularisation=regularisation,
                           verbose=verbose)
    except SynthesisError as err:
        if "rtol" in str(err) or "nmeas" in str(err) or "ncon" in str(err):
            raise
        why = f"Riccati path not used: {err}"
    try:
        lmi = hinf_lmi(plant, nmeas, ncon, **lmi_kw)
    except SynthesisError as err:
        if ric is None:
            raise
        return replace(ric, time_s=time.perf_counter() - t_start,
                       detail=f"{ric.detail}; LMI path failed: {err}")
    if ric is None:
        return replace(lmi, time_s=time.perf_counter() - t_start, detail=f"{lmi.detail}; {why}")
    g_ric = ric.gamma_achieved
    if lmi.gamma_achieved <= (1.0 + lmi_tolerance) * g_ric:
        return replace(lmi, gamma_riccati=g_ric, time_s=time.perf_counter() - t_start,
                       detail=(f"LMI closed-loop level {lmi.gamma_achieved:.7g} within "
                               f"{lmi_tolerance:.3g} of the Riccati one {g_ric:.7g}: LMI "
                               f"controller. LMI: {lmi.detail}; {ric.detail}"))
    return replace(ric, gamma_lmi=lmi.gamma_lmi, time_s=time.perf_counter() - t_start,
                   detail=(f"LMI closed-loop level {lmi.gamma_achieved:.7g} ({lmi.status}) "
                           f"more than {lmi_tolerance:.3g} above the Riccati one "
                           f"{g_ric:.7g}: Riccati controller. {ric.detail}; LMI: "
                           f"{lmi.detail}"))


def _optimal_levels(scaled: _Scaled, dims, bound: float, solver: str, verbose: bool):
    """Minimum levels, best first, searched in up to three state coordinate systems.

    The balanced coordinates first; where the solver fails there or the level is still
    falling by more than 1 % at the largest bound, also the unbalanced ones; then, unless
    the level converged in the bound, the coordinates rebalanced from the best solution
    (``diag(R) = diag(S)``), then those in which the best ``R`` and ``S`` are the same diagonal
    matrix.  Infeasibility in the balanced coordinates is final.
    """
    levels: list[_Level] = []
    errors: list[str] = []
    converged = False
    for data in (scaled.data, scaled.data_unbalanced):
        ctx = _Context(data, dims, bound, solver, verbose)
        try:
            levels += ctx.optimal_level()
        except SynthesisError as err:
            if str(err).startswith("infeasible") and not levels:
                raise
            errors.append(str(err))
        converged = ctx.converged
        if levels and (converged or ctx.last_gain <= 1e-2):
            break  # the unbalanced coordinates only for failures and bound-limited levels
    if not levels:
        raise SynthesisError("; without state balancing: ".join(errors))
    levels.sort(key=lambda lev: lev.gamma)
    if not converged:
        for rebalance in (_Context.rebalanced, _Context.rebalanced_full):
            ctx = rebalance(levels[0].ctx, levels[0])
            if ctx is None:
                continue
            try:
                levels += ctx.optimal_level()
            except SynthesisError:
                pass
            levels.sort(key=lambda lev: lev.gamma)
    return levels


def _attempts(levels: list[_Level], backoff: float):
    """Re-solve levels ``(gamma, margin, level, label)`` in increasing order.

    ``backoff * gamma_opt`` first, then the larger backoffs 1.02, 1.05, 1.2 and the backed-off
    levels found with smaller bounds on ``X, Y`` (better conditioned, for problems whose
    optimum is only approached by diverging Lyapunov variables).
    """
    best = levels[0]
    out = [(f * best.gamma, f - 1.0, best, f"backoff {f:g}")
           for f in [backoff, *[b for b in _BACKOFF_RETRIES if b > backoff]]]
    out += [(backoff * lev.gamma, backoff - 1.0, lev, f"backoff {backoff:g} on the level "
             f"{lev.gamma:.6g} ({lev.text})") for lev in levels[1:]
            if lev.gamma > best.gamma * (1.0 + 1e-6)]
    return sorted(out, key=lambda a: a[0])


# ---------------------------------------------------------------------------------------
# input handling and scaling
# ---------------------------------------------------------------------------------------


def _mat(x, name: str, rows: int | None = None, cols: int | None = None) -> np.ndarray:
    """Return ``x`` as a 2-D float array, checking its shape."""
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        a = a.reshape(1, 1)
    if a.ndim != 2:
        raise SynthesisError(f"{name} must be a matrix, got an array of shape {a.shape}")
    if a.size == 0:
        a = a.reshape(rows if rows is not None else a.shape[0],
                      cols if cols is not None else a.shape[1])
    if (rows is not None and a.shape[0] != rows) or (cols is not None and a.shape[1] != cols):
        raise SynthesisError(
            f"{name} has shape {a.shape}, expected ({rows if rows is not None else '*'}, "
            f"{cols if cols is not None else '*'})"
        )
    if not np.all(np.isfinite(a)):
        raise SynthesisError(f"{name} has non-finite entries")
    return a


def _partition(plant, nmeas: int, ncon: int) -> tuple[np.ndarray, ...]:
    """Split the plant into ``A, B1, B2, C1, C2, D11, D12, D21, D22`` with checks."""
    if not isinstance(plant, control.StateSpace):
        try:
            plant = control.ss(plant)
        except Exception as err:  # noqa: BLE001 - any conversion failure is bad input
            raise SynthesisError(f"plant is not a state-space system: {err}") from err
    if not plant.isctime():
        raise SynthesisError("only continuous-time plants are supported (plant.dt != 0)")
    for name, val in (("nmeas", nmeas), ("ncon", ncon)):
        if isinstance(val, bool) or not isinstance(val, int | np.integer) or val < 1:
            raise SynthesisError(f"{name} must be a positive integer, got {val!r}")
    A = np.asarray(plant.A, dtype=float)
    B = np.asarray(plant.B, dtype=float)
    C = np.asarray(plant.C, dtype=float)
    D = np.asarray(plant.D, dtype=float)
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    if ncon >= m:
        raise SynthesisError(
            f"ncon = {ncon} but the plant has {m} inputs: need ncon < ninputs (at least one "
            "disturbance input w)"
        )
    if nmeas >= p:
        raise SynthesisError(
            f"nmeas = {nmeas} but the plant has {p} outputs: need nmeas < noutputs (at least "
            "one performance output z)"
        )
    if n == 0:
        raise SynthesisError("the plant has no states; full-order synthesis needs n >= 1")
    for name, mtx in (("A", A), ("B", B), ("C", C), ("D", D)):
        if not np.all(np.isfinite(mtx)):
            raise SynthesisError(f"plant matrix {name} has non-finite entries")
    nw, nz = m - ncon, p - nmeas
    return (A, B[:, :nw], B[:, nw:], C[:nz], C[nz:], D[:nz, :nw], D[:nz, nw:], D[nz:, :nw],
            D[nz:, nw:])


def _pow2(x: np.ndarray) -> np.ndarray:
    """Round positive factors to the nearest power of two (exact scaling)."""
    return np.exp2(np.round(np.log2(x)))


def _channel_scale(blocks: list[np.ndarray]) -> np.ndarray:
    """Power-of-two factors giving unit max-norm to each column of vertically stacked blocks."""
    mag = np.max(np.abs(np.vstack(blocks)), axis=0)
    mag = np.where(mag > 0.0, mag, 1.0)
    return _pow2(1.0 / mag)


def _balance_states(A: np.ndarray, B: np.ndarray, C: np.ndarray, sweeps: int = 20) -> np.ndarray:
    """Diagonal state scaling ``x = diag(t) x_s`` balancing ``[[A, B], [C, 0]]``.

    Osborne iteration on row/column 2-norms of the state part (diagonal of ``A`` excluded),
    with power-of-two factors clipped to ``[2^-30, 2^30]``.
    """
    n = A.shape[0]
    t = np.ones(n)
    off = A - np.diag(np.diag(A))
    for _ in range(sweeps):
        changed = False
        for i in range(n):
            col = np.sqrt(np.sum((off[:, i] * t[i] / t) ** 2) + np.sum((C[:, i] * t[i]) ** 2))
            row = np.sqrt(np.sum((off[i, :] * t / t[i]) ** 2) + np.sum((B[i, :] / t[i]) ** 2))
            if col == 0.0 or row == 0.0:
                continue
            f = float(_pow2(np.sqrt(row / col)))
            if f != 1.0 and 2.0**-30 <= t[i] * f <= 2.0**30:
                # only accept if it reduces col^2 + row^2 noticeably (Osborne criterion)
                if (col * f) ** 2 + (row / f) ** 2 < 0.95 * (col**2 + row**2):
                    t[i] *= f
                    changed = True
        if not changed:
            break
    return t


@dataclass(frozen=True)
class _Scaled:
    """Scaled synthesis data and the factors to undo the scaling of the controller."""

    data: tuple[np.ndarray, ...]  # A, B1, B2, C1, C2, D11, D12, D21 (scaled, D22 = 0)
    data_unbalanced: tuple[np.ndarray, ...]  # the same with u, y scaled only
    su: np.ndarray  # u = diag(su) u_s
    sy: np.ndarray  # y_s = diag(1/sy) y

    def unscale_controller(self, ak, bk, ck, dk):
        """Controller for the unscaled channels: ``u = diag(su) K_s diag(1/sy) y``."""
        return ak, bk / self.sy[None, :], self.su[:, None] * ck, self.su[:, None] * dk / self.sy


def _scale(A, B1, B2, C1, C2, D11, D12, D21) -> _Scaled:
    """Normalise the u / y channels and balance the state coordinates."""
    su = _channel_scale([B2, D12])  # columns of [B2; D12]
    sy = 1.0 / _channel_scale([C2.T, D21.T])  # rows of [C2 D21]
    B2s, D12s = B2 * su, D12 * su
    C2s, D21s = C2 / sy[:, None], D21 / sy[:, None]
    t = _balance_states(A, np.hstack([B1, B2s]), np.vstack([C1, C2s]))
    As = A * t[None, :] / t[:, None]
    data = (As, B1 / t[:, None], B2s / t[:, None], C1 * t, C2s * t, D11, D12s, D21s)
    return _Scaled(data=data, data_unbalanced=(A, B1, B2s, C1, C2s, D11, D12s, D21s), su=su,
                   sy=sy)


# ---------------------------------------------------------------------------------------
# LMIs
# ---------------------------------------------------------------------------------------


def _blkdiag(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Block-diagonal matrix (works with empty blocks)."""
    out = np.zeros((a.shape[0] + b.shape[0], a.shape[1] + b.shape[1]))
    out[: a.shape[0], : a.shape[1]] = a
    out[a.shape[0]:, a.shape[1]:] = b
    return out


def _null_basis(M: np.ndarray, rtol: float = 1e-9) -> np.ndarray:
    """Orthonormal basis (columns) of the null space of ``M`` (SVD, relative rank test)."""
    if M.shape[0] == 0:
        return np.eye(M.shape[1])
    _, s, vt = np.linalg.svd(M)
    rank = int(np.sum(s > rtol * max(M.shape) * s[0])) if s.size and s[0] > 0 else 0
    return vt[rank:].T


def _data_scale(data) -> float:
    """Magnitude of the (scaled) plant data, for relative strictness margins."""
    return max(1.0, max(float(np.max(np.abs(m))) if m.size else 0.0 for m in data))


class _Level(NamedTuple):
    """A level of a minimum-level SDP, with its bound, status text, context and ``R, S``."""

    gamma: float
    bound: float
    text: str
    ctx: _Context
    R: np.ndarray
    S: np.ndarray
    solver_status: str = cp.OPTIMAL  # cvxpy status of the SDP that gave the level
    limited: bool = False  # the level was still falling at the largest bound


class _CovLmi:
    """Change-of-variables LMI: variables ``X, Y, Ahat, Bhat, Chat, Dhat``.

    ``F(gamma) < 0`` is the bounded-real inequality of the closed loop after the
    congruence with ``[[X, I], [M^T, 0]]`` (Scherer, Gahinet, Chilali 1997, ``D22 = 0``) and
    ``Z = [[X, I], [I, Y]] > 0`` the positivity of the closed-loop Lyapunov matrix.
    """

    def __init__(self, data, dims, gamma):
        A, B1, B2, C1, C2, D11, D12, D21 = data
        n, nw, nu, nz, ny = dims
        self.X = cp.Variable((n, n), symmetric=True, name="X")
        self.Y = cp.Variable((n, n), symmetric=True, name="Y")
        self.Ah = cp.Variable((n, n), name="Ahat")
        self.Bh = cp.Variable((n, ny), name="Bhat")
        self.Ch = cp.Variable((nu, n), name="Chat")
        self.Dh = cp.Variable((nu, ny), name="Dhat")
        X, Y, Ah, Bh, Ch, Dh = self.X, self.Y, self.Ah, self.Bh, self.Ch, self.Dh
        ax = A @ X + B2 @ Ch
        ya = Y @ A + Bh @ C2
        f21 = Ah + (A + B2 @ Dh @ C2).T
        f31 = (B1 + B2 @ Dh @ D21).T
        f32 = (Y @ B1 + Bh @ D21).T
        f41 = C1 @ X + D12 @ Ch
        f42 = C1 + D12 @ Dh @ C2
        f43 = D11 + D12 @ Dh @ D21
        self.F = cp.bmat([
            [ax + ax.T, f21.T, f31.T, f41.T],
            [f21, ya + ya.T, f32.T, f42.T],
            [f31, f32, -gamma * np.eye(nw), f43.T],
            [f41, f42, f43, -gamma * np.eye(nz)],
        ])
        eye = np.eye(n)
        self.Z = cp.bmat([[X, eye], [eye, Y]])
        self.eye_f = np.eye(2 * n + nw + nz)
        self.eye_n = eye

    def values(self):
        """Numerical ``X, Y, Ahat, Bhat, Chat, Dhat`` (``X``, ``Y`` symmetrised)."""
        X, Y = self.X.value, self.Y.value
        return (0.5 * (X + X.T), 0.5 * (Y + Y.T), self.Ah.value, self.Bh.value,
                self.Ch.value, self.Dh.value)


class _Context:
    """The SDPs of one synthesis (scaled data, dimensions, bound and solver settings)."""

    def __init__(self, data, dims, bound: float, solver: str, verbose: bool):
        self.data, self.dims, self.bound = data, dims, bound
        self.solver, self.verbose = solver, verbose
        self.scale = _data_scale(data)
        A, B1, B2, C1, C2, D11, D12, D21 = data
        _, nw, _, nz, _ = dims
        self._tr = _blkdiag(_null_basis(np.hstack([B2.T, D12.T])), np.eye(nw))
        self._ts = _blkdiag(_null_basis(np.hstack([C2, D21])), np.eye(nz))
        self.converged = False
        self.last_gain = np.inf  # relative improvement of the level at the last bound

    # -- solving -------------------------------------------------------------------------

    def _solve(self, prob: cp.Problem, what: str, **opts) -> str:
        """Solve; map exceptions to :class:`SynthesisError`; return the status.

        Clarabel gets every setting that decides its answer explicitly
        (:data:`CLARABEL_SETTINGS`, overridden by ``opts``), so that a change of its defaults
        between versions does not change the synthesis.
        """
        kwargs = {**CLARABEL_SETTINGS, **opts} if self.solver.upper() == "CLARABEL" else {}
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                prob.solve(solver=self.solver, verbose=self.verbose, **kwargs)
        except cp.error.SolverError as err:
            raise SynthesisError(f"solver failure ({self.solver}) in {what}: {err}") from err
        except (ValueError, KeyError, TypeError) as err:
            raise SynthesisError(f"solver {self.solver!r} could not be used: {err}") from err
        return str(prob.status)

    # -- stage 1: optimal level ----------------------------------------------------------

    def _level_elimination(self, bound: float) -> _Level | str:
        """Minimise gamma in the Gahinet-Apkarian elimination form (``R``, ``S`` only)."""
        A, B1, B2, C1, C2, D11, D12, D21 = self.data
        n, nw, nu, nz, ny = self.dims
        gamma = cp.Variable(name="gamma")
        R = cp.Variable((n, n), symmetric=True, name="R")
        S = cp.Variable((n, n), symmetric=True, name="S")
        mr = cp.bmat([[A @ R + R @ A.T, R @ C1.T, B1],
                      [C1 @ R, -gamma * np.eye(nz), D11],
                      [B1.T, D11.T, -gamma * np.eye(nw)]])
        ms = cp.bmat([[A.T @ S + S @ A, S @ B1, C1.T],
                      [B1.T @ S, -gamma * np.eye(nw), D11.T],
                      [C1, D11, -gamma * np.eye(nz)]])
        tr, ts = self._tr, self._ts
        eye = np.eye(n)
        eps = _EPS_REL * self.scale
        cons = [
            tr.T @ mr @ tr << -eps * np.eye(tr.shape[1]),
            ts.T @ ms @ ts << -eps * np.eye(ts.shape[1]),
            cp.bmat([[R, eye], [eye, S]]) >> eps * np.eye(2 * n),
            R << bound * eye,
            S << bound * eye,
        ]
        prob = cp.Problem(cp.Minimize(gamma), cons)
        # Clarabel without equilibration is markedly more accurate here (AC4: 0.5575 against
        # 0.5586), but fails on some realisations where the default succeeds
        lev = self._level_sdp(prob, gamma, R, S, bound, "elimination", equilibrate_enable=False)
        if isinstance(lev, str) and lev not in _INFEASIBLE_STATUSES:
            lev = self._level_sdp(prob, gamma, R, S, bound, "elimination")
        return lev

    def _level_cov(self, bound: float) -> _Level | str:
        """Minimise gamma in the change-of-variables form."""
        gamma = cp.Variable(name="gamma")
        v = _CovLmi(self.data, self.dims, gamma)
        eps = _EPS_REL * self.scale
        cons = [v.F << -eps * v.eye_f, v.Z >> eps * np.eye(2 * self.dims[0]),
                v.X << bound * v.eye_n, v.Y << bound * v.eye_n]
        return self._level_sdp(cp.Problem(cp.Minimize(gamma), cons), gamma, v.X, v.Y, bound,
                               "change-of-variables")

    def _level_sdp(self, prob, gamma, R, S, bound: float, form: str, **opts) -> _Level | str:
        """Solve a minimum-level SDP: the :class:`_Level`, or the status text on failure."""
        try:
            status = self._solve(prob, f"the {form} SDP", **opts)
        except SynthesisError:
            return "solver_error"
        g = gamma.value
        if (status in _OK_STATUSES and g is not None and np.isfinite(g) and g > 0
                and R.value is not None and S.value is not None):
            text = f"{form} SDP (bound {bound:g}): {status}"
            return _Level(float(g), bound, text, self, R.value, S.value, str(status))
        return status

    def optimal_level(self) -> list[_Level]:
        """Levels of the minimum-level SDPs, best first.

        The elimination form (no controller variables, which diverge towards the optimum of
        singular problems) is markedly more accurate and is tried first; where its solver
        fails, the change-of-variables form is used.  The bound on ``X, Y`` is raised in
        steps (``1e2, 1e4, ..., bound``) until the level stops improving (relative change
        below ``1e-4``; ``self.converged``) or the solver fails: large bounds are needed
        near singular optima but make the SDP harder.  The levels found with the smaller
        bounds are kept as better-conditioned fallbacks for the re-solve.
        """
        bounds = [b for b in (1e2, 1e4) if b < self.bound] + [self.bound]
        found: list[_Level] = []
        gain = np.inf
        infeasible: list[str] = []
        failed: list[str] = []
        for b in bounds:
            lev = self._level_elimination(b)
            if isinstance(lev, str):
                st = lev
                lev = self._level_cov(b)
                if isinstance(lev, str):
                    text = (f"change-of-variables SDP (bound {b:g}): {lev}; elimination: {st}")
                    (infeasible if {st, lev} & set(_INFEASIBLE_STATUSES) else failed).append(
                        text)
                    if found:
                        break
                    continue
                lev = lev._replace(text=f"{lev.text}; elimination: {st}")
            if self.verbose:
                print(f"hinf_lmi: level {lev.gamma:.7g} from {lev.text}")
            gain = (min(f.gamma for f in found) - lev.gamma) / lev.gamma if found else np.inf
            self.last_gain = gain
            found.append(lev)
            if gain <= 1e-4:
                self.converged = True
                break
        else:
            if found and np.isfinite(gain) and gain > 1e-2 and found[-1].bound == bounds[-1]:
                found[-1] = found[-1]._replace(limited=True, text=found[-1].text + (
                    " (level still falling at the largest bound: bound-limited, the Lyapunov "
                    "variables would need larger norms)"))
        if not found:
            if infeasible:
                raise SynthesisError(
                    "infeasible: no stabilising controller: the plant is not stabilisable "
                    "from u and/or not detectable from y (or the Lyapunov variables would "
                    f"need norms above the bound {self.bound:g}); solver status: "
                    + "; ".join(infeasible + failed) + self.pbh_diagnosis()
                )
            raise SynthesisError(
                "solver failure computing the optimal level: " + "; ".join(failed)
            )
        return sorted(found, key=lambda f: f.gamma)

    def rebalanced(self, level: _Level) -> _Context:
        """Context in state coordinates where ``diag(R)`` and ``diag(S)`` of ``level`` agree.

        With ``x = diag(t) x'`` the variables become ``R' = T^-1 R T^-1``,
        ``S' = T S T``; ``t = (R_ii / S_ii)^(1/4)`` (powers of two) makes both diagonals
        ``sqrt(R_ii S_ii)``, so the same bound on ``||R||, ||S||`` reaches further.
        """
        r = np.maximum(np.abs(np.diag(level.R)), 1e-300)
        q = np.maximum(np.abs(np.diag(level.S)), 1e-300)
        t = np.clip(_pow2((r / q) ** 0.25), 2.0**-40, 2.0**40)
        A, B1, B2, C1, C2, D11, D12, D21 = self.data
        data = (A * t[None, :] / t[:, None], B1 / t[:, None], B2 / t[:, None], C1 * t, C2 * t,
                D11, D12, D21)
        return _Context(data, self.dims, self.bound, self.solver, self.verbose)

    def rebalanced_full(self, level: _Level) -> _Context | None:
        """Context in state coordinates where ``R`` and ``S`` of ``level`` are both the same
        diagonal matrix (``Sigma = sqrt(eig(R S))``), the balancing of ``R`` and ``S`` as if
        they were Gramians.

        ``R = Lr Lr^T``, ``S = Ls Ls^T``, ``Ls^T Lr = U Sigma V^T``; with
        ``x = T x'``, ``T = Lr V Sigma^-1/2``, ``T^-1 = Sigma^-1/2 U^T Ls^T`` the variables
        become ``T^-1 R T^-T = T^T S T = Sigma``.  ``eig(R S)`` does not depend on the
        coordinates, so this is the realisation in which a common bound on ``||R||`` and
        ``||S||`` reaches furthest; where the diagonal rebalancing of :meth:`rebalanced`
        stalls (the inner-loop plant of chapter 3, whose near-optimal ``R, S`` are large
        along the same slow directions), this one lowered the level from 1.17 to 1.13.
        ``None`` if ``R`` or ``S`` is not numerically positive definite.
        """
        from scipy import linalg

        try:
            lr = linalg.cholesky(0.5 * (level.R + level.R.T), lower=True)
            ls = linalg.cholesky(0.5 * (level.S + level.S.T), lower=True)
        except linalg.LinAlgError:
            return None
        u, sig, vt = linalg.svd(ls.T @ lr)
        if not np.all(np.isfinite(sig)) or sig[-1] <= 0:
            return None
        t = lr @ vt.T / np.sqrt(sig)[None, :]
        ti = (u / np.sqrt(sig)[None, :]).T @ ls.T
        A, B1, B2, C1, C2, D11, D12, D21 = self.data
        data = (ti @ A @ t, ti @ B1, ti @ B2, C1 @ t, C2 @ t, D11, D12, D21)
        return _Context(data, self.dims, self.bound, self.solver, self.verbose)

    def pbh_diagnosis(self) -> str:
        """Text naming closed-right-half-plane modes that fail the PBH rank test."""
        A, B1, B2, C1, C2, *_ = self.data
        n = A.shape[0]
        notes = []
        for lam in np.linalg.eigvals(A):
            if lam.real < -1e-9 * max(1.0, abs(lam)):
                continue
            shifted = A - lam * np.eye(n)
            for name, mat in (("stabilisable from u", np.hstack([shifted, B2])),
                              ("detectable from y", np.vstack([shifted, C2]))):
                sv = np.linalg.svd(mat, compute_uv=False)
                if sv[-1] <= 1e-8 * max(sv[0], 1.0):
                    notes.append(f"mode {lam:.4g} is not {name}")
        return ("; PBH test: " + ", ".join(notes)) if notes else ""

    # -- stage 2: well-conditioned solution at a fixed level -------------------------------

    def conditioned_solution(self, gamma: float, backoff_margin: float, bound: float):
        """LMI solution at the fixed level ``gamma`` with well-conditioned ``X, Y``.

        Strict margins: ``F(gamma) <= -diag(eps_s I, eps_p I)`` with a tiny ``eps_s`` on the
        Lyapunov blocks and ``eps_p = gamma * backoff_margin / 4`` on the performance
        blocks, which certifies ``||T_zw||_inf <= gamma - eps_p`` exactly (``gamma`` enters
        only through ``-gamma I`` there).  First the least ``beta`` with ``X, Y <= beta I``
        is found, then ``t`` is maximised in ``[[X, I], [I, Y]] >= t I`` with
        ``X, Y <= 2 beta I`` (with ``X, Y <= bound I`` if the first SDP fails; the first
        solution is used if the second fails).
        """
        n, nw, _, nz, _ = self.dims
        eps_s = _EPS_REL * self.scale
        eps_p = max(0.25 * backoff_margin * gamma, eps_s)
        margin = np.diag(np.r_[np.full(2 * n, eps_s), np.full(nw + nz, eps_p)])
        eye_2n = np.eye(2 * n)

        v = _CovLmi(self.data, self.dims, gamma)
        beta = cp.Variable(name="beta")
        cons = [v.F << -margin, v.Z >> 1e-6 * eye_2n,
                v.X << beta * v.eye_n, v.Y << beta * v.eye_n]
        try:
            status_a = self._solve(cp.Problem(cp.Minimize(beta), cons), "the norm-bound SDP")
        except SynthesisError:
            status_a = "solver_error"
        first = None
        if status_a in _OK_STATUSES and beta.value is not None and v.X.value is not None:
            first = v.values()
            beta_max = _BETA_FACTOR * float(beta.value)
        else:
            beta_max = bound

        v = _CovLmi(self.data, self.dims, gamma)
        t = cp.Variable(name="t")
        cons = [v.F << -margin, v.Z >> t * eye_2n,
                v.X << beta_max * v.eye_n, v.Y << beta_max * v.eye_n]
        try:
            status_b = self._solve(cp.Problem(cp.Maximize(t), cons), "the conditioning SDP")
        except SynthesisError:
            status_b = "solver_error"
        status = f"{status_a}/{status_b}"
        if status_b in _OK_STATUSES and v.X.value is not None and t.value is not None \
                and float(t.value) > 0:
            return v.values(), status
        if first is not None:
            return first, status
        raise SynthesisError(f"LMI at gamma = {gamma:.6g} not solved (solver status: {status})")


def _reconstruct(data, X, Y, Ah, Bh, Ch, Dh):
    """Controller matrices from the change-of-variables solution (``D22 = 0``).

    ``M N^T = I - X Y`` from the SVD ``U diag(s) V^T`` with ``M = U s^1/2``,
    ``N = V s^1/2``; then ``D_K = Dhat``, ``C_K = (Chat - D_K C2 X) M^-T``,
    ``B_K = N^-1 (Bhat - Y B2 D_K)`` and
    ``A_K = N^-1 (Ahat - N B_K C2 X - Y B2 C_K M^T - Y (A + B2 D_K C2) X) M^-T``.
    """
    A, B1, B2, C1, C2, D11, D12, D21 = data
    U, s, Vt = np.linalg.svd(np.eye(X.shape[0]) - X @ Y)
    if not np.all(np.isfinite(s)) or s[-1] <= 1e-13 * s[0]:
        raise SynthesisError("I - X Y is singular: the controller cannot be reconstructed")
    r = np.sqrt(s)
    M, N = U * r, Vt.T * r
    m_inv_t = U / r  # M^-T
    n_inv = Vt / r[:, None]  # N^-1
    dk = Dh
    ck = (Ch - dk @ C2 @ X) @ m_inv_t
    bk = n_inv @ (Bh - Y @ B2 @ dk)
    ak = n_inv @ (Ah - N @ bk @ C2 @ X - Y @ B2 @ ck @ M.T - Y @ (A + B2 @ dk @ C2) @ X) @ m_inv_t
    return ak, bk, ck, dk


def _remove_d22(ak, bk, ck, dk, D22):
    """Controller for the plant with ``D22``: ``K = K0 (I + D22 K0)^-1``."""
    if not np.any(D22):
        return ak, bk, ck, dk
    q_inv = np.eye(dk.shape[0]) + dk @ D22
    if np.linalg.cond(q_inv) > 1e12:
        raise SynthesisError("the loop transformation for D22 != 0 is ill-posed "
                             "(I + D_K D22 singular)")
    q = np.linalg.inv(q_inv)
    return (ak - bk @ D22 @ q @ ck, bk @ (np.eye(D22.shape[0]) - D22 @ q @ dk), q @ ck, q @ dk)


def _balance_controller(ak, bk, ck, dk):
    """Diagonal similarity transformation balancing the controller realisation."""
    t = _balance_states(ak, bk, ck)
    return ak * t[None, :] / t[:, None], bk / t[:, None], ck * t[None, :], dk


# ---------------------------------------------------------------------------------------
# verification
# ---------------------------------------------------------------------------------------


def _closed_loop(parts, ak, bk, ck, dk):
    """State-space matrices of ``T_zw`` for ``u = K y`` (general ``D22``)."""
    A, B1, B2, C1, C2, D11, D12, D21, D22 = parts
    n, nk = A.shape[0], ak.shape[0]
    q_inv = np.eye(dk.shape[0]) - dk @ D22
    if np.linalg.cond(q_inv) > 1e12:
        raise SynthesisError("closed loop is ill-posed (I - D_K D22 singular)")
    q = np.linalg.inv(q_inv)
    fu = q @ np.hstack([dk @ C2, ck])  # u = fu [x; xk] + gu w
    gu = q @ dk @ D21
    fy = np.hstack([C2, np.zeros((C2.shape[0], nk))]) + D22 @ fu
    gy = D21 + D22 @ gu
    b2e = np.vstack([B2, np.zeros((nk, B2.shape[1]))])
    bke = np.vstack([np.zeros((n, bk.shape[1])), bk])
    acl = np.block([[A, np.zeros((n, nk))], [np.zeros((nk, n)), ak]]) + b2e @ fu + bke @ fy
    bcl = np.vstack([B1, np.zeros((nk, B1.shape[1]))]) + b2e @ gu + bke @ gy
    ccl = np.hstack([C1, np.zeros((C1.shape[0], nk))]) + D12 @ fu
    dcl = D11 + D12 @ gu
    return acl, bcl, ccl, dcl


def _hinf_norm(a, b, c, d) -> float:
    """H-infinity norm of a stable system, SLICOT ``AB13DD`` (``control.linfnorm``)."""
    try:
        return float(control.linfnorm(control.ss(a, b, c, d), tol=1e-10)[0])
    except (control.ControlSlycot, ImportError) as err:
        raise SynthesisError("the closed-loop norm needs slycot (SLICOT AB13DD): "
                             f"{err}") from err


