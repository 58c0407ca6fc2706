"""The semidefinite programs of the LMI path: the minimum-level SDPs (elimination and
change-of-variables forms) and the well-conditioned solution at a fixed level, assembled in
Clarabel's conic form (:mod:`.conic`) and solved with every Clarabel setting that decides the
answer pinned.

One :class:`SdpContext` holds the (scaled) data of one synthesis in one set of state
coordinates; :meth:`SdpContext.optimal_level` gives the levels (:class:`Level`),
:meth:`SdpContext.conditioned_solution` the LMI variables the controller is reconstructed
from (:func:`~.controller.reconstruct`).  The forms and the procedure are described in
the package docstring (:mod:`cdhr_design.synthesis.hinf`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .conic import Affine, Sdp, bmat, eye_times
from .result import SynthesisError
from .scaling import pow2

__all__ = ["CLARABEL_SETTINGS", "INFEASIBLE_STATUSES", "OK_STATUSES", "Level", "SdpContext"]

_EPS_REL = 1e-9  # strictness margin of the LMIs, relative to the largest plant-data entry
_BETA_FACTOR = 2.0  # conditioning SDP: X, Y <= _BETA_FACTOR * (least feasible bound)
#: Statuses (cvxpy's words for Clarabel's, :data:`.conic.STATUS`) whose solution is used.
OK_STATUSES = ("optimal", "optimal_inaccurate")
#: Statuses that mean the SDP has no solution.
INFEASIBLE_STATUSES = ("infeasible", "infeasible_inaccurate")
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


class Level(NamedTuple):
    """A level of a minimum-level SDP, with its bound, status text, context and ``R, S``."""

    gamma: float
    bound: float
    text: str
    ctx: SdpContext
    R: np.ndarray
    S: np.ndarray
    solver_status: str = "optimal"  # status of the SDP that gave the level
    limited: bool = False  # the level was still falling at the largest bound


class _CovLmi:
    """Change-of-variables LMI: variables ``X, Y, Ahat, Bhat, Chat, Dhat`` and the scalar
    ``s`` of the SDP's objective (the level itself, or the conditioning bound).

    ``F(gamma) < 0`` is the bounded-real inequality of the closed loop after the
    congruence with ``[[X, I], [M^T, 0]]`` (Scherer, Gahinet, Chilali 1997, ``D22 = 0``) and
    ``Z = [[X, I], [I, Y]] > 0`` the positivity of the closed-loop Lyapunov matrix;
    ``gamma`` is a number, or ``None`` for the level ``s``.
    """

    def __init__(self, data, dims, gamma: float | None):
        A, B1, B2, C1, C2, D11, D12, D21 = data
        n, nw, nu, nz, ny = dims
        self.sdp = Sdp()
        self.s, X, Y, Ah, Bh, Ch, Dh = self.sdp.variables(
            ("scalar",), ("sym", n), ("sym", n), ("full", n, n), ("full", n, ny),
            ("full", nu, n), ("full", nu, ny))
        self.X, self.Y, self.Ah, self.Bh, self.Ch, self.Dh = X, Y, Ah, Bh, Ch, Dh
        g = self.s if gamma is None else gamma
        ax = A @ X + B2 @ Ch
        ya = Y @ A + Bh @ C2
        f21 = Ah + (A + B2 @ Dh @ C2).T
        f31 = (B1 + B2 @ Dh @ D21).T
        f32 = (Y @ B1 + Bh @ D21).T
        f41 = C1 @ X + D12 @ Ch
        f42 = C1 + D12 @ Dh @ C2
        f43 = D11 + D12 @ Dh @ D21
        nvar = self.sdp.nvar
        self.F = bmat([
            [ax + ax.T, f21.T, f31.T, f41.T],
            [f21, ya + ya.T, f32.T, f42.T],
            [f31, f32, -eye_times(g, nw), f43.T],
            [f41, f42, f43, -eye_times(g, nz)],
        ], nvar)
        eye = np.eye(n)
        self.Z = bmat([[X, eye], [eye, Y]], nvar)
        self.eye_f = np.eye(2 * n + nw + nz)
        self.eye_n = eye

    def values(self, x: np.ndarray):
        """Numerical ``X, Y, Ahat, Bhat, Chat, Dhat`` at the solution ``x``."""
        return tuple(v.value(x) for v in (self.X, self.Y, self.Ah, self.Bh, self.Ch, self.Dh))


class SdpContext:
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

    def _solve(self, sdp: Sdp, what: str, **opts) -> tuple[str, np.ndarray | None]:
        """Solve; the status (cvxpy's words) and the solution (``None`` without one).

        Clarabel gets every setting that decides its answer explicitly
        (:data:`CLARABEL_SETTINGS`, overridden by ``opts``), so that a change of its defaults
        between versions does not change the synthesis.  A solver failure (Clarabel's
        numerical error or insufficient progress, an exception) raises
        :class:`SynthesisError`.
        """
        clarabel = self.solver.upper() == "CLARABEL"
        try:
            if clarabel:
                sol = sdp.solve({**CLARABEL_SETTINGS, **opts}, verbose=self.verbose)
            else:
                sol = sdp.solve_cvxpy(self.solver, verbose=self.verbose)
        except (ValueError, KeyError, TypeError, RuntimeError, AttributeError) as err:
            raise SynthesisError(f"solver {self.solver!r} could not be used in {what}: "
                                 f"{err}", status="solver_error") from err
        if sol.status == "solver_error":
            raise SynthesisError(f"solver failure ({self.solver}: {sol.solver_status}) in "
                                 f"{what}", status="solver_error")
        return sol.status, sol.x

    # -- stage 1: optimal level ----------------------------------------------------------

    def _level_elimination(self, bound: float) -> Level | str:
        """Minimise gamma in the Gahinet-Apkarian elimination form (``R``, ``S`` only)."""
        A, B1, B2, C1, C2, D11, D12, D21 = self.data
        n, nw, nu, nz, ny = self.dims
        sdp = Sdp()
        gamma, R, S = sdp.variables(("scalar",), ("sym", n), ("sym", n))
        nvar = sdp.nvar
        mr = bmat([[A @ R + R @ A.T, R @ C1.T, B1],
                   [C1 @ R, -eye_times(gamma, nz), D11],
                   [B1.T, D11.T, -eye_times(gamma, nw)]], nvar)
        ms = bmat([[A.T @ S + S @ A, S @ B1, C1.T],
                   [B1.T @ S, -eye_times(gamma, nw), D11.T],
                   [C1, D11, -eye_times(gamma, nz)]], nvar)
        tr, ts = self._tr, self._ts
        eye = np.eye(n)
        eps = _EPS_REL * self.scale
        sdp.psd(-eps * np.eye(tr.shape[1]) - tr.T @ mr @ tr)
        sdp.psd(-eps * np.eye(ts.shape[1]) - ts.T @ ms @ ts)
        sdp.psd(bmat([[R, eye], [eye, S]], nvar) - eps * np.eye(2 * n))
        sdp.psd(bound * eye - R)
        sdp.psd(bound * eye - S)
        sdp.minimize(gamma)
        # Clarabel without equilibration is markedly more accurate here (AC4: 0.5575 against
        # 0.5586), but fails on some realisations where the default succeeds
        lev = self._level_sdp(sdp, gamma, R, S, bound, "elimination", equilibrate_enable=False)
        if isinstance(lev, str) and lev not in INFEASIBLE_STATUSES:
            lev = self._level_sdp(sdp, gamma, R, S, bound, "elimination")
        return lev

    def _level_cov(self, bound: float) -> Level | str:
        """Minimise gamma in the change-of-variables form."""
        v = _CovLmi(self.data, self.dims, None)
        eps = _EPS_REL * self.scale
        v.sdp.psd(-eps * v.eye_f - v.F)
        v.sdp.psd(v.Z - eps * np.eye(2 * self.dims[0]))
        v.sdp.psd(bound * v.eye_n - v.X)
        v.sdp.psd(bound * v.eye_n - v.Y)
        v.sdp.minimize(v.s)
        return self._level_sdp(v.sdp, v.s, v.X, v.Y, bound, "change-of-variables")

    def _level_sdp(self, sdp: Sdp, gamma: Affine, R: Affine, S: Affine, bound: float,
                   form: str, **opts) -> Level | str:
        """Solve a minimum-level SDP: the :class:`Level`, or the status text on failure."""
        try:
            status, x = self._solve(sdp, f"the {form} SDP", **opts)
        except SynthesisError:
            return "solver_error"
        g = None if x is None else float(gamma.value(x)[0, 0])
        if status in OK_STATUSES and g is not None and np.isfinite(g) and g > 0:
            text = f"{form} SDP (bound {bound:g}): {status}"
            return Level(g, bound, text, self, R.value(x), S.value(x), str(status))
        return status

    def optimal_level(self) -> list[Level]:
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
        found: list[Level] = []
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
                    (infeasible if {st, lev} & set(INFEASIBLE_STATUSES) else failed).append(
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
                    + "; ".join(infeasible + failed) + self.pbh_diagnosis(),
                    status="infeasible", requirement="stabilising controller"
                )
            raise SynthesisError(
                "solver failure computing the optimal level: " + "; ".join(failed),
                status="solver_error", requirement="optimal H-infinity level"
            )
        return sorted(found, key=lambda f: f.gamma)

    def rebalanced(self, level: Level) -> SdpContext:
        """Context in state coordinates where ``diag(R)`` and ``diag(S)`` of ``level`` agree.

        With ``x = diag(t) x'`` the variables become ``R' = T^-1 R T^-1``,
        ``S' = T S T``; ``t = (R_ii / S_ii)^(1/4)`` (powers of two) makes both diagonals
        ``sqrt(R_ii S_ii)``, so the same bound on ``||R||, ||S||`` reaches further.
        """
        r = np.maximum(np.abs(np.diag(level.R)), 1e-300)
        q = np.maximum(np.abs(np.diag(level.S)), 1e-300)
        t = np.clip(pow2((r / q) ** 0.25), 2.0**-40, 2.0**40)
        A, B1, B2, C1, C2, D11, D12, D21 = self.data
        data = (A * t[None, :] / t[:, None], B1 / t[:, None], B2 / t[:, None], C1 * t, C2 * t,
                D11, D12, D21)
        return SdpContext(data, self.dims, self.bound, self.solver, self.verbose)

    def rebalanced_full(self, level: Level) -> SdpContext | None:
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
        return SdpContext(data, self.dims, self.bound, self.solver, self.verbose)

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

        v = _CovLmi(self.data, self.dims, gamma)               # s: the bound beta
        v.sdp.psd(-margin - v.F)
        v.sdp.psd(v.Z - 1e-6 * eye_2n)
        v.sdp.psd(eye_times(v.s, n) - v.X)
        v.sdp.psd(eye_times(v.s, n) - v.Y)
        v.sdp.minimize(v.s)
        try:
            status_a, x = self._solve(v.sdp, "the norm-bound SDP")
        except SynthesisError:
            status_a, x = "solver_error", None
        first = None
        if status_a in OK_STATUSES and x is not None:
            first = v.values(x)
            beta_max = _BETA_FACTOR * float(v.s.value(x)[0, 0])
        else:
            beta_max = bound

        v = _CovLmi(self.data, self.dims, gamma)               # s: the separation t
        v.sdp.psd(-margin - v.F)
        v.sdp.psd(v.Z - eye_times(v.s, 2 * n))
        v.sdp.psd(beta_max * v.eye_n - v.X)
        v.sdp.psd(beta_max * v.eye_n - v.Y)
        v.sdp.maximize(v.s)
        try:
            status_b, x = self._solve(v.sdp, "the conditioning SDP")
        except SynthesisError:
            status_b, x = "solver_error", None
        status = f"{status_a}/{status_b}"
        if status_b in OK_STATUSES and x is not None and float(v.s.value(x)[0, 0]) > 0:
            return v.values(x), status
        if first is not None:
            return first, status
        raise SynthesisError(f"LMI at gamma = {gamma:.6g} not solved (solver status: {status})",
                             status=status, requirement=f"H-infinity level {gamma:.6g}")
