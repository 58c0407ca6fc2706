"""Exact (power-of-two) scaling of the synthesis data: the control and measurement channels
normalised, the state coordinates diagonally balanced, and the factors to undo it on the
controller.

Every factor is a power of two, so scaling and unscaling are exact in floating point; the
scaling changes the conditioning of the SDPs, never the problem.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ScaledData", "balance_states", "channel_scale", "pow2", "scale_plant"]


def pow2(x: np.ndarray) -> np.ndarray:
    """Round positive factors to the nearest power of two (exact scaling)."""
    return np.exp2(np.round(np.log2(x)))


def channel_scale(blocks: list[np.ndarray]) -> np.ndarray:
    """Power-of-two factors giving unit max-norm to each column of vertically stacked blocks."""
    mag = np.max(np.abs(np.vstack(blocks)), axis=0)
    mag = np.where(mag > 0.0, mag, 1.0)
    return pow2(1.0 / mag)


def balance_states(A: np.ndarray, B: np.ndarray, C: np.ndarray, sweeps: int = 20) -> np.ndarray:
    """Diagonal state scaling ``x = diag(t) x_s`` balancing ``[[A, B], [C, 0]]``.

    Osborne iteration on row/column 2-norms of the state part (diagonal of ``A`` excluded),
    with power-of-two factors clipped to ``[2^-30, 2^30]``.  Returns ``t`` (dimensionless
    factors, one per state).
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
            f = float(pow2(np.sqrt(row / col)))
            if f != 1.0 and 2.0**-30 <= t[i] * f <= 2.0**30:
                # only accept if it reduces col^2 + row^2 noticeably (Osborne criterion)
                if (col * f) ** 2 + (row / f) ** 2 < 0.95 * (col**2 + row**2):
                    t[i] *= f
                    changed = True
        if not changed:
            break
    return t


@dataclass(frozen=True)
class ScaledData:
    """Scaled synthesis data and the factors to undo the scaling of the controller."""

    data: tuple[np.ndarray, ...]  # A, B1, B2, C1, C2, D11, D12, D21 (scaled, D22 = 0)
    data_unbalanced: tuple[np.ndarray, ...]  # the same with u, y scaled only
    su: np.ndarray  # u = diag(su) u_s
    sy: np.ndarray  # y_s = diag(1/sy) y

    def unscale_controller(self, ak, bk, ck, dk):
        """Controller for the unscaled channels: ``u = diag(su) K_s diag(1/sy) y``."""
        return ak, bk / self.sy[None, :], self.su[:, None] * ck, self.su[:, None] * dk / self.sy


def scale_plant(A, B1, B2, C1, C2, D11, D12, D21) -> ScaledData:
    """Normalise the u / y channels and balance the state coordinates (``D22 = 0``)."""
    su = channel_scale([B2, D12])  # columns of [B2; D12]
    sy = 1.0 / channel_scale([C2.T, D21.T])  # rows of [C2 D21]
    B2s, D12s = B2 * su, D12 * su
    C2s, D21s = C2 / sy[:, None], D21 / sy[:, None]
    t = balance_states(A, np.hstack([B1, B2s]), np.vstack([C1, C2s]))
    As = A * t[None, :] / t[:, None]
    data = (As, B1 / t[:, None], B2s / t[:, None], C1 * t, C2s * t, D11, D12s, D21s)
    return ScaledData(data=data, data_unbalanced=(A, B1, B2s, C1, C2s, D11, D12s, D21s),
                      su=su, sy=sy)
