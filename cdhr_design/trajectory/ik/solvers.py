"""The linear algebra of the task-priority IK: the damped least-squares pseudo-inverse with
Chiaverini's variable damping, the exact recursive task priority with the obstacle rows as
lower bounds (primal active set), and eq. (1.1) as printed."""

from __future__ import annotations

import numpy as np

from .settings import IKGains

__all__ = ["damped_pinv", "solve_eq11", "solve_recursive"]


def damped_pinv(mat: np.ndarray, eps: float, lambda_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Damped pseudo-inverse (variable damping) and the undamped row-space projector.

    ``lambda^2 = 0`` if ``sigma_min >= eps``, else ``lambda_max^2 (1 - (sigma_min /
    eps)^2)`` (``eps``, ``lambda_max`` in m/rad); singular values below ``1e-9 sigma_max``
    count as zero. Returns the (n, m) inverse and the (n, n) projector.
    """
    u, sv, vt = np.linalg.svd(mat, full_matrices=False)
    if sv.size == 0 or sv[0] <= 0.0:
        n = mat.shape[1]
        return np.zeros((n, mat.shape[0])), np.zeros((n, n))
    keep = sv > 1e-9 * sv[0]
    u, sv, vt = u[:, keep], sv[keep], vt[keep]
    smin = float(sv[-1])
    lam2 = 0.0 if smin >= eps else lambda_max**2 * (1.0 - (smin / eps) ** 2)
    inv = (vt.T * (sv / (sv**2 + lam2))) @ u.T
    return inv, vt.T @ vt


def solve_recursive(h: np.ndarray, v1: np.ndarray, j2: np.ndarray, v2: np.ndarray,
                     j3: np.ndarray, v3: np.ndarray, posture: np.ndarray | None,
                     gains: IKGains, warm: np.ndarray | None = None,
                     task4: tuple[np.ndarray, np.ndarray] | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Exact task priority with the obstacle rows as lower bounds (primal active set).

    A candidate row of J_2 is enforced (``n_o^T J qd = v_2``) only where the solution
    without it would move that point towards the obstacle faster than ``v_2`` allows
    (``n_o^T J qd < v_2``). Starting from ``warm`` (the rows enforced at the previous
    step), violated rows are added, then an enforced row is released when the solution
    without it satisfies it anyway. Keeping the set from step to step avoids chattering.
    ``task4 = (J_4, v_4)``, optional, is a fourth task below the tracking task (the
    approach direction), ``qd += (J_4 N_123)^# (v_4 - J_4 qd)`` with ``N_123`` the null
    space of limits, enforced rows and tracking; the posture task then acts in what is
    left. Returns the joint velocity (rad/s) and the enforced-row mask.
    """
    n = h.shape[0]
    qd1 = h * v1
    n1 = np.eye(n) - np.diag(h)

    def solve(active: np.ndarray) -> np.ndarray:
        qd, n12 = qd1, n1
        if active.any():
            ja, va = j2[active], v2[active]
            inv2, proj2 = damped_pinv(ja @ n1, gains.eps, gains.lambda_max)
            qd = qd + inv2 @ (va - ja @ qd)
            n12 = n1 - proj2
        inv3, proj3 = damped_pinv(j3 @ n12, gains.eps, gains.lambda_max)
        qd = qd + inv3 @ (v3 - j3 @ qd)
        n123 = n12 - proj3
        if task4 is not None:
            j4, v4 = task4
            inv4, proj4 = damped_pinv(j4 @ n123, gains.eps, gains.lambda_max)
            qd = qd + inv4 @ (v4 - j4 @ qd)
            n123 = n123 - proj4
        if posture is not None:
            qd = qd + n123 @ posture
        return qd

    m = v2.shape[0]
    active = np.zeros(m, dtype=bool) if warm is None else warm.copy()
    qd = solve(active)
    if m == 0:
        return qd, active
    for _ in range(2 * m + 2):
        short = (j2 @ qd < v2 - 1e-9) & ~active
        if short.any():
            active[int(np.argmin(np.where(short, j2 @ qd - v2, np.inf)))] = True
            qd = solve(active)
            continue
        released = False
        for i in np.flatnonzero(active):
            trial = active.copy()
            trial[i] = False
            qd_t = solve(trial)
            free = ~trial
            if (np.all(j2[free] @ qd_t >= v2[free] - 1e-9)
                    and j2[i] @ qd_t >= v2[i] + 1e-9):
                active, qd, released = trial, qd_t, True
                break
        if not released:
            break
    return qd, active


def solve_eq11(h: np.ndarray, v1: np.ndarray, j2: np.ndarray, v2: np.ndarray,
                j3: np.ndarray, v3: np.ndarray, posture: np.ndarray | None,
                gains: IKGains) -> np.ndarray:
    """eq. (1.1) as printed, every candidate row of J_2 enforced. Returns qd (rad/s)."""
    n = h.shape[0]
    eye = np.eye(n)
    n1 = eye - np.diag(h)
    qd = h * v1
    n2 = eye
    if v2.shape[0]:
        inv2, proj2 = damped_pinv(j2, gains.eps, gains.lambda_max)
        qd = qd + n1 @ (inv2 @ v2)
        n2 = eye - proj2
    inv3, proj3 = damped_pinv(j3, gains.eps, gains.lambda_max)
    qd = qd + n1 @ (n2 @ (inv3 @ v3))
    if posture is not None:
        qd = qd + n1 @ (n2 @ ((eye - proj3) @ posture))
    return qd

