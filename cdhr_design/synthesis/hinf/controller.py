"""The controller from a solution: reconstruction from the change-of-variables LMI
variables, the loop transformation that puts ``D22`` back, and a balanced realisation."""

from __future__ import annotations

import numpy as np

from .result import SynthesisError
from .scaling import balance_states

__all__ = ["balance_controller", "reconstruct", "remove_d22"]


def reconstruct(data, X, Y, Ah, Bh, Ch, Dh) -> tuple[np.ndarray, ...]:
    """Controller matrices from the change-of-variables solution (``D22 = 0``).

    ``M N^T = I - X Y`` from the SVD ``U diag(s) V^T`` with ``M = U s^1/2``,
    ``N = V s^1/2``; then ``D_K = Dhat``, ``C_K = (Chat - D_K C2 X) M^-T``,
    ``B_K = N^-1 (Bhat - Y B2 D_K)`` and
    ``A_K = N^-1 (Ahat - N B_K C2 X - Y B2 C_K M^T - Y (A + B2 D_K C2) X) M^-T``
    (Scherer, Gahinet and Chilali 1997).

    Raises
    ------
    SynthesisError
        If ``I - X Y`` is singular.
    """
    A, B1, B2, C1, C2, D11, D12, D21 = data
    U, s, Vt = np.linalg.svd(np.eye(X.shape[0]) - X @ Y)
    if not np.all(np.isfinite(s)) or s[-1] <= 1e-13 * s[0]:
        raise SynthesisError("I - X Y is singular: the controller cannot be reconstructed",
                             status="reconstruction_failed")
    r = np.sqrt(s)
    M, N = U * r, Vt.T * r
    m_inv_t = U / r  # M^-T
    n_inv = Vt / r[:, None]  # N^-1
    dk = Dh
    ck = (Ch - dk @ C2 @ X) @ m_inv_t
    bk = n_inv @ (Bh - Y @ B2 @ dk)
    ak = n_inv @ (Ah - N @ bk @ C2 @ X - Y @ B2 @ ck @ M.T - Y @ (A + B2 @ dk @ C2) @ X) @ m_inv_t
    return ak, bk, ck, dk


def remove_d22(ak, bk, ck, dk, D22) -> tuple[np.ndarray, ...]:
    """Controller for the plant with ``D22``: ``K = K0 (I + D22 K0)^-1``.

    Raises
    ------
    SynthesisError
        If the loop transformation is ill-posed (``I + D_K D22`` singular).
    """
    if not np.any(D22):
        return ak, bk, ck, dk
    q_inv = np.eye(dk.shape[0]) + dk @ D22
    if np.linalg.cond(q_inv) > 1e12:
        raise SynthesisError("the loop transformation for D22 != 0 is ill-posed "
                             "(I + D_K D22 singular)", status="ill_posed")
    q = np.linalg.inv(q_inv)
    return (ak - bk @ D22 @ q @ ck, bk @ (np.eye(D22.shape[0]) - D22 @ q @ dk), q @ ck, q @ dk)


def balance_controller(ak, bk, ck, dk) -> tuple[np.ndarray, ...]:
    """Diagonal (power-of-two) similarity transformation balancing the controller
    realisation; the transfer function is unchanged."""
    t = balance_states(ak, bk, ck)
    return ak * t[None, :] / t[:, None], bk / t[:, None], ck * t[None, :], dk
