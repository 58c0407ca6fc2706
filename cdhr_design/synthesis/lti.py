"""Exact responses of continuous LTI systems to steps and ramps, vectorised.

python-control's ``forced_response`` steps the discretised system through every sample in
a Python loop (about 0.3 s for the 20,001-sample step responses of the Table 3.1 checks,
which the inner-loop design evaluates dozens of times).  The same zero-order-hold
recursion ``x_k+1 = A_d x_k + B_d`` (exact for a step input) is evaluated here in blocks:
the block starts by the recursion with ``A_d^L``, the outputs inside every block at once
with the stored rows ``C A_d^j``.  The result equals ``forced_response``'s to round-off
(tested); a ramp's value at one instant needs no time grid at all (Van Loan's augmented
matrix exponential).
"""

from __future__ import annotations

import control
import numpy as np
from scipy import linalg

from ..errors import InputError

__all__ = ["ramp_response_at", "ramp_response_matrices", "siso_matrices",
           "step_response_matrices", "step_response_samples"]

_BLOCK = 128


def siso_matrices(system) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) as 2-D float arrays of a continuous-time single-input system
    (a python-control StateSpace is read as it is, anything else converted by
    ``control.ss``).

    Raises
    ------
    InputError
        If the system is discrete-time or has more than one input.
    """
    s = system if isinstance(system, control.StateSpace) else control.ss(system)
    if not s.isctime():
        raise InputError("a continuous-time system is required (dt = 0)")
    if s.ninputs != 1:
        raise InputError(f"a single-input system is required, got {s.ninputs} inputs")
    return tuple(np.atleast_2d(np.asarray(m, dtype=float)) for m in (s.A, s.B, s.C, s.D))


def step_response_samples(system, t: np.ndarray) -> np.ndarray:
    """Outputs of ``system`` (one input) at the uniform instants ``t`` [s] for a unit step
    applied at ``t[0]`` from the zero state.

    Parameters
    ----------
    system : control.StateSpace or control.TransferFunction
        Continuous-time, one input, any number of outputs.
    t : ndarray, shape (N,)
        Uniformly spaced, increasing instants [s].

    Returns
    -------
    ndarray, shape (noutputs, N)
        The outputs (units of the system's outputs per unit input).
    """
    return step_response_matrices(*siso_matrices(system), t)


def step_response_matrices(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray,
                           t: np.ndarray) -> np.ndarray:
    """:func:`step_response_samples` of the continuous system ``(a, b, c, d)`` (2-D arrays,
    one input), without python-control.

    Only the outputs are formed: with the zero-order-hold recursion's block starts
    ``s_k`` (the state every ``L`` samples), the sample ``j`` of block ``k`` is ``C A_d^j
    s_k + C g_j + D`` (``g_j = sum_{i<j} A_d^i B_d``), the rows ``C A_d^j`` computed once
    -- a fraction of the work of forming every state."""
    a, b, c, d = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (a, b, c, d))
    t = np.asarray(t, dtype=float)
    n_t, n = t.size, a.shape[0]
    if n_t < 2:
        raise InputError("at least two instants are required")
    h = float(t[1] - t[0])
    if not h > 0 or not np.allclose(np.diff(t), h, rtol=1e-9, atol=0.0):
        raise InputError("t must be uniformly spaced and increasing")
    if n == 0:
        return np.repeat(d, n_t, axis=1)
    m = np.zeros((n + 1, n + 1))
    m[:n, :n], m[:n, n:] = a * h, b * h
    e = linalg.expm(m)
    ad, bd = e[:n, :n], e[:n, n]
    block = min(_BLOCK, n_t)
    rows = np.empty((block, c.shape[0], n))         # C A_d^j
    gains = np.empty((block + 1, n))                 # g_j: j steps from the zero state
    rows[0], gains[0], gains[1] = c, 0.0, bd
    power, done = ad, 1                              # A_d^done; rows and gains known < done
    while done < block:                              # doubling: j + done from j
        m = min(done, block - done)
        rows[done:done + m] = rows[:m] @ power
        gains[done + 1:done + m + 1] = gains[done] + gains[1:m + 1] @ power.T
        power = power @ power if done + m < block else power
        done += m
    ad_l = np.linalg.matrix_power(ad, block)
    g_l = gains[block]
    gains = gains[:block]
    n_blocks = -(-n_t // block)
    starts = np.empty((n_blocks, n))
    starts[0] = 0.0
    for k in range(1, n_blocks):
        starts[k] = ad_l @ starts[k - 1] + g_l
    y = np.einsum("jpa,ka->pkj", rows, starts) + (gains @ c.T).T[:, None, :]
    return y.reshape(c.shape[0], n_blocks * block)[:, :n_t] + d


def ramp_response_at(system, t_end: float, slope: float = 1.0) -> np.ndarray:
    """Outputs of ``system`` (one input) at ``t_end`` [s] for the input ``u = slope t``
    from the zero state, by the exponential of the augmented matrix (Van Loan 1978).

    Returns
    -------
    ndarray, shape (noutputs,)
    """
    return ramp_response_matrices(*siso_matrices(system), t_end, slope)


def ramp_response_matrices(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray,
                           t_end: float, slope: float = 1.0) -> np.ndarray:
    """:func:`ramp_response_at` of the continuous system ``(a, b, c, d)`` (2-D arrays,
    one input) [output units at ``t_end`` s]."""
    a, b, c, d = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (a, b, c, d))
    n = a.shape[0]
    m = np.zeros((n + 2, n + 2))
    m[:n, :n], m[:n, n] = a, b[:, 0]
    m[n, n + 1] = 1.0                                  # d(u)/dt = 1
    z = linalg.expm(m * float(t_end))[:, n + 1]        # state from [x; u; 1] = [0; 0; 1]
    x, u = z[:n], z[n]
    return slope * (c @ x + d[:, 0] * u)
