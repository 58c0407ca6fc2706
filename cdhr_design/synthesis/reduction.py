"""Reduction of an inner-loop controller: its fast modes residualised ("the simplification
of the high-frequency poles" of appendix B), balanced truncation to the least order that
still meets Table 3.1, and the integrator that W1's near-integrator stands for restored."""

from __future__ import annotations

import warnings

import control
import numpy as np

from .requirements import Requirements
from .verification import verify

__all__ = ["least_order", "near_integrator", "reduce_fast_modes", "restore_integrator"]


def _separate(a, b, c, first):
    """Split (a, b, c) into two decoupled parts, the modes where ``first(re, im)`` holds
    and the others (ordered real Schur form, block-diagonalised by a Sylvester equation):
    ((a1, b1, c1), (a2, b2, c2)) with the transfer function the sum of the two."""
    from scipy import linalg

    t, z, n1 = linalg.schur(a, output="real", sort=first)
    b1, c1 = z.T @ b, c @ z
    t11, t12, t22 = t[:n1, :n1], t[:n1, n1:], t[n1:, n1:]
    x = linalg.solve_sylvester(t11, -t22, -t12)
    return ((t11, b1[:n1] - x @ b1[n1:], c1[:, :n1]),
            (t22, b1[n1:], c1[:, :n1] @ x + c1[:, n1:]))


def reduce_fast_modes(controller: control.StateSpace, cutoff: float = 500.0
                      ) -> control.StateSpace:
    """Residualise the modes faster than ``cutoff`` [rad/s] (DC gain kept).

    "The simplification of the high-frequency poles" of appendix B: ordered real Schur
    form (slow block first), block-diagonalised by a Sylvester equation, then the fast
    block replaced by its static gain.
    """
    k = control.ss(controller)
    a, b, c, d = (np.atleast_2d(np.asarray(m, float)) for m in (k.A, k.B, k.C, k.D))
    mag = np.abs(np.linalg.eigvals(a))
    if np.all(mag < cutoff) or np.all(mag >= cutoff):
        return k
    thr = mag[mag < cutoff].max()
    (a1, b1, c1), (a2, b2, c2) = _separate(
        a, b, c, lambda re, im: np.hypot(re, im) <= thr * (1 + 1e-9))
    return control.ss(a1, b1, c1, d - c2 @ np.linalg.solve(a2, b2))


def near_integrator(controller: control.StateSpace, eps: float) -> complex | None:
    """The real controller pole within a factor two of ``eps`` [rad/s] (W1's
    near-integrator), the closest one; None when there is none."""
    poles = control.ss(controller).poles()
    real = [p for p in poles if abs(p.imag) < 1e-12 and p.real < 0
            and 0.5 * eps <= abs(p.real) <= 2 * eps]
    return min(real, key=lambda v: abs(abs(v.real) - eps)) if real else None


def restore_integrator(controller: control.StateSpace, eps: float
                       ) -> tuple[control.StateSpace, str]:
    """Move the controller pole that W1's near-integrator leaves at about ``eps`` [rad/s]
    to the origin: K(s) (s + p) / s.

    The near-integrator (eps = a / 100) is a numerical device of the synthesis (an exact
    integrator in W1 is unstabilisable in the generalised plant); the controller inherits
    it as a real pole near eps, which caps its gain below eps (0.5 at DC instead of the
    4.85 of eq. (B.11) for joint 5).  Above about 10 eps the controller is unchanged; the
    cascade on the nonlinear rig then rejects the slow friction and gravity disturbances
    (constant-velocity force error 7.5 N -> 3.3 N, measured).  The caller re-verifies.
    Unchanged (with the reason) when no real pole lies within a factor two of eps.
    """
    k = control.ss(controller)
    p = near_integrator(k, eps)
    if p is None:
        return k, (f"no integrator restored (no real pole near eps = {eps:.3g} rad/s)")
    s = control.tf("s")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        k_int = control.minreal(control.tf(k) * (s - p.real) / s, verbose=False)
    return control.ss(k_int), (f"pole at {p.real:.3g} rad/s (W1's near-integrator) moved to "
                               "the origin")


def least_order(controller: control.StateSpace, plant, req: Requirements,
                min_order: int = 1, eps: float | None = None
                ) -> tuple[control.StateSpace, str]:
    """Balanced truncation (DC gain matched) of a stable ``controller`` to the least order,
    from ``min_order`` up, whose loop with ``plant`` still meets every Table 3.1 line; the
    controller itself if no lower order does (B.11/B.12 are third order).

    With ``eps`` [rad/s] the near-integrator (:func:`near_integrator`) is kept exactly:
    the controller is split into that mode and the rest (block-diagonal, the transfer
    function their sum), only the rest truncated -- balanced truncation of the whole
    would weigh the slow mode by its Hankel singular value and may move it (a pole at
    -1.5e-3 rad/s went to -0.13 rad/s on one joint), leaving no integrator to restore.
    """
    k = control.ss(controller)
    if k.nstates <= min_order or np.any(np.real(k.poles()) >= 0):
        return k, f"kept at {k.nstates} states"
    slow = None if eps is None else near_integrator(k, eps)
    if slow is None or k.nstates == 1:
        candidates = ((o, lambda o=o: control.balred(k, o, method="matchdc"))
                      for o in range(min_order, k.nstates))
        kept = ""
    else:
        a, b, c, d = (np.atleast_2d(np.asarray(m, float)) for m in (k.A, k.B, k.C, k.D))
        (a1, b1, c1), (a2, b2, c2) = _separate(
            a, b, c, lambda re, im: abs(complex(re, im) - slow) <= 1e-9 * max(1.0, abs(slow)))
        mode, rest = control.ss(a1, b1, c1, 0.0), control.ss(a2, b2, c2, d)

        def truncated(order):
            if order == 0:
                return mode + control.ss([], [], [], rest.dcgain())
            return mode + control.balred(rest, order, method="matchdc")

        candidates = ((o, lambda o=o: truncated(o - 1)) for o in range(max(min_order, 1),
                                                                      k.nstates))
        kept = f", the near-integrator at {slow.real:.3g} rad/s kept"
    for order, make in candidates:
        try:
            cand = make()
        except (ValueError, np.linalg.LinAlgError, control.ControlArgument):
            continue
        if verify(cand, plant, req).passed:
            return control.ss(cand), (f"balanced truncation {k.nstates} -> {order} states"
                                      f"{kept}, the least order meeting every requirement")
    return k, f"kept at {k.nstates} states (no lower order meets every requirement)"
