"""The LMI path: full-order H-infinity output-feedback synthesis by the bounded-real lemma
as linear matrix inequalities (Clarabel), procedure steps 1-5 of the package
docstring (:mod:`cdhr_design.synthesis.hinf`): scaling, optimal level in up to four state
coordinate systems, well-conditioned re-solve at a backed-off level, reconstruction and
independent verification."""

from __future__ import annotations

import time

import control
import numpy as np

from ...errors import InputError
from .closed_loop import closed_loop, hinf_norm
from .controller import balance_controller, reconstruct, remove_d22
from .lmi_sdp import Level, SdpContext
from .partition import partition
from .result import (
    BOUND_LIMITED,
    OPTIMAL,
    OPTIMAL_INACCURATE,
    HinfResult,
    SynthesisError,
    level_status,
)
from .scaling import ScaledData, scale_plant

__all__ = ["check_lmi_options", "hinf_lmi"]

_BACKOFF_RETRIES = (1.02, 1.05, 1.2)


def check_lmi_options(backoff: float, bound: float | None, solver: str) -> None:
    """Check the options of :func:`hinf_lmi` (described there).

    Raises
    ------
    InputError
        ``backoff`` not a finite number > 1, ``bound`` not a finite number > 0, or
        ``solver`` neither ``"CLARABEL"`` nor an installed cvxpy solver.
    """
    if not np.isfinite(backoff) or not backoff > 1.0:
        raise InputError(f"backoff must be a finite number > 1, got {backoff}")
    if bound is not None and not (np.isfinite(bound) and bound > 0):
        raise InputError(f"bound must be a finite number > 0, got {bound}")
    if not isinstance(solver, str):
        raise InputError(f"solver must be a solver name (a str), got {solver!r}")
    if solver.upper() == "CLARABEL":
        return                                 # called directly (.conic): no cvxpy needed
    import cvxpy as cp

    if solver.upper() not in cp.installed_solvers():
        raise InputError(f"solver {solver!r} is not an installed cvxpy solver "
                         f"({', '.join(cp.installed_solvers())})")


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
        SDP solver: ``"CLARABEL"`` (default; called directly with the pinned settings, the SDPs
        assembled by :mod:`.conic`) or another cvxpy solver name (through cvxpy, with its
        defaults).
    verbose : bool, optional
        Print the solver output and the progress of the synthesis.

    Returns
    -------
    HinfResult
        Controller, levels, closed loop and its independent verification.

    Raises
    ------
    InputError
        On inconsistent dimensions or channel counts, a discrete-time plant, a bad
        ``backoff``, ``bound`` or ``solver``.
    SynthesisError
        On an infeasible LMI (no stabilising controller: the plant is not stabilisable from
        ``u`` and/or not detectable from ``y``; ``status="infeasible"``), a solver failure,
        or a reconstructed controller that does not stabilise the plant.
    """
    t_start = time.perf_counter()
    check_lmi_options(backoff, bound, solver)
    parts = partition(plant, nmeas, ncon)
    scaled = scale_plant(*parts[:8])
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
            k = remove_d22(*scaled.unscale_controller(*reconstruct(lev.ctx.data, *sol)),
                           parts[8])
            k = balance_controller(*k)
            cl = closed_loop(parts, *k)
        except SynthesisError as err:
            failures.append(f"{label}: {err}")
            if verbose:
                print(f"hinf_lmi: {label}: {err}")
            continue
        poles = np.linalg.eigvals(cl[0])
        stable = bool(np.all(poles.real < 0.0))
        gamma_ach = hinf_norm(*cl) if stable else float("inf")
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
            "tried " + "; ".join(failures),
            status="not_stabilising" if what.endswith("plant") else "solver_error",
            requirement="stabilising controller"
        )
    gamma_ach, k, cl, poles, detail = best
    lev0 = levels[0]
    quality = (BOUND_LIMITED if lev0.limited else
               OPTIMAL_INACCURATE if lev0.solver_status == OPTIMAL_INACCURATE else OPTIMAL)
    return HinfResult(
        controller=control.ss(*k),
        gamma_lmi=float(gamma_opt),
        gamma_achieved=float(gamma_ach),
        stable=True,
        closed_loop=control.ss(*cl),
        closed_loop_poles=poles,
        status=level_status(quality),
        solver_status=quality,
        time_s=time.perf_counter() - t_start,
        method="lmi",
        detail=detail,
    )


def _optimal_levels(scaled: ScaledData, dims, bound: float, solver: str, verbose: bool):
    """Minimum levels, best first, searched in up to three state coordinate systems.

    The balanced coordinates first; where the solver fails there or the level is still
    falling by more than 1 % at the largest bound, also the unbalanced ones; then, unless
    the level converged in the bound, the coordinates rebalanced from the best solution
    (``diag(R) = diag(S)``), then those in which the best ``R`` and ``S`` are the same diagonal
    matrix.  Infeasibility in the balanced coordinates is final.
    """
    levels: list[Level] = []
    errors: list[str] = []
    converged = False
    for data in (scaled.data, scaled.data_unbalanced):
        ctx = SdpContext(data, dims, bound, solver, verbose)
        try:
            levels += ctx.optimal_level()
        except SynthesisError as err:
            if err.status == "infeasible" and not levels:
                raise
            errors.append(str(err))
        converged = ctx.converged
        if levels and (converged or ctx.last_gain <= 1e-2):
            break  # the unbalanced coordinates only for failures and bound-limited levels
    if not levels:
        raise SynthesisError("; without state balancing: ".join(errors), status="solver_error",
                             requirement="optimal H-infinity level")
    levels.sort(key=lambda lev: lev.gamma)
    if not converged:
        for rebalance in (SdpContext.rebalanced, SdpContext.rebalanced_full):
            ctx = rebalance(levels[0].ctx, levels[0])
            if ctx is None:
                continue
            try:
                levels += ctx.optimal_level()
            except SynthesisError:
                pass
            levels.sort(key=lambda lev: lev.gamma)
    return levels


def _attempts(levels: list[Level], backoff: float):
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

