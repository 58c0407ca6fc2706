"""The Riccati path: full-order H-infinity synthesis by the Glover-Doyle formulas (SLICOT
``SB10FD``), certified by a bisection in which a level counts only if its closed loop is
stable and its norm, computed independently (:func:`~.closed_loop.hinf_norm`), does not
exceed it; the Glover-Doyle assumptions checked, and (A4) removed by a small input
disturbance where that is the only one that fails."""

from __future__ import annotations

import time
import warnings

import control
import numpy as np

from ...errors import InputError
from .closed_loop import closed_loop, hinf_norm
from .controller import balance_controller, remove_d22
from .partition import partition
from .result import OPTIMAL, HinfResult, SynthesisError, level_status

__all__ = ["hinf_riccati", "riccati_assumptions"]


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
    return _riccati_failures(partition(plant, nmeas, ncon))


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
        return remove_d22(ak, bk, ck, dk, D22)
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
            cl = closed_loop(parts, *k)
        except SynthesisError:
            return None
        if not np.all(np.linalg.eigvals(cl[0]).real < 0.0):
            return None
        norm = hinf_norm(*cl)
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
    cl = closed_loop(verify_parts, *k)
    poles = np.linalg.eigvals(cl[0])
    if not np.all(poles.real < 0.0):
        return None
    return hinf_norm(*cl), k, cl, poles, hi, steps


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
        ``method="riccati"``, ``status=Status.SOLVED``, ``solver_status=OPTIMAL``,
        ``gamma_lmi = nan``, ``gamma_riccati = gamma_achieved`` (closed-loop norm on
        ``plant``).

    Raises
    ------
    InputError
        On bad channel counts, a plant that is not a continuous-time state-space system or
        ``rtol`` outside (0, 1).
    SynthesisError
        If the plant fails the Glover-Doyle assumptions (other than an (A4) failure that
        the regularisation removes; the message lists them), or no level up to ``1e12``
        gives a verified controller.
    """
    t_start = time.perf_counter()
    if not (np.isfinite(rtol) and 0 < rtol < 1):
        raise InputError(f"rtol must be in (0, 1), got {rtol}")
    parts = partition(plant, nmeas, ncon)
    fails = _riccati_failures(parts)
    candidates = [(None, parts)]
    if fails:
        regs = [(d, _input_disturbance(parts, d)) for d in regularisation if d > 0]
        if not (all(f.startswith("A4") for f in fails) and regs
                and not _riccati_failures(regs[0][1])):
            raise SynthesisError("the plant is not regular for the Riccati synthesis: "
                                 + "; ".join(fails), status="not_regular",
                                 requirement="Glover-Doyle assumptions")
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
                             + "; ".join(tried) + ")", status="no_verified_level",
                             requirement="stabilising controller")
    (norm, k, cl, poles, _g, _n), _delta = best
    k = balance_controller(*k)
    return HinfResult(
        controller=control.ss(*k), gamma_lmi=float("nan"), gamma_achieved=float(norm),
        stable=True, closed_loop=control.ss(*cl), closed_loop_poles=poles,
        status=level_status(OPTIMAL), solver_status=OPTIMAL,
        time_s=time.perf_counter() - t_start, method="riccati", gamma_riccati=float(norm),
        detail="Riccati bisection (SB10FD, each level verified): " + "; ".join(tried),
    )

