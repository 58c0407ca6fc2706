"""The closed loop of a generalized plant and a controller, and its H-infinity norm
computed independently of the synthesis solvers (SLICOT ``AB13DD``).

Every level a synthesis reports is this norm of this closed loop on the plant as given,
never the solver's own figure.
"""

from __future__ import annotations

import control
import numpy as np

from .result import SynthesisError

__all__ = ["closed_loop", "hinf_norm"]


def closed_loop(parts, ak, bk, ck, dk) -> tuple[np.ndarray, ...]:
    """State-space matrices ``(A, B, C, D)`` of ``T_zw`` for ``u = K y`` (general ``D22``).

    Parameters
    ----------
    parts : PlantParts or tuple
        ``A, B1, B2, C1, C2, D11, D12, D21, D22`` of the generalized plant.
    ak, bk, ck, dk : numpy.ndarray
        Controller matrices (``u = K y``, positive feedback).

    Returns
    -------
    tuple of numpy.ndarray
        Closed-loop matrices; states: plant then controller.

    Raises
    ------
    SynthesisError
        If the loop is ill-posed (``I - D_K D22`` singular).
    """
    A, B1, B2, C1, C2, D11, D12, D21, D22 = parts
    n, nk = A.shape[0], ak.shape[0]
    q_inv = np.eye(dk.shape[0]) - dk @ D22
    if np.linalg.cond(q_inv) > 1e12:
        raise SynthesisError("closed loop is ill-posed (I - D_K D22 singular)",
                             status="ill_posed", requirement="well-posed closed loop")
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


def hinf_norm(a, b, c, d) -> float:
    """H-infinity norm of a stable system (units of its gain), SLICOT ``AB13DD``
    (``control.linfnorm``, relative tolerance 1e-10).

    Raises
    ------
    SynthesisError
        If slycot (SLICOT) is not available.
    """
    try:
        return float(control.linfnorm(control.ss(a, b, c, d), tol=1e-10)[0])
    except (control.ControlSlycot, ImportError) as err:
        raise SynthesisError("the closed-loop norm needs slycot (SLICOT AB13DD): "
                             f"{err}", status="slycot_missing") from err
