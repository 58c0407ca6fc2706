"""Exact responses of continuous LTI systems to steps and ramps, vectorised.

python-control's ``forced_response`` steps the discretised system through every sample in
a Python loop (about 0.3 s for the 20,001-sample step responses of the Table 3.1 checks,
which the inner-loop design evaluates dozens of times).  The same zero-order-hold
recursion ``x_k+1 = A_d x_k + B_d`` (exact for a step input) is evaluated here in blocks:
the block starts by the recursion with ``A_d^L``, the samples inside every block at once
with the stored powers ``A_d^j``.  The result equals ``forced_response``'s to round-off
(tested); a ramp's value at one instant needs no time grid at all (Van Loan's augmented
matrix exponential).
"""

from __future__ import annotations

import control
import numpy as np
from scipy import linalg

from ..errors import InputError

__all__ = ["ramp_response_at", "step_response_samples"]

_BLOCK = 128


def _matrices(system) -> tuple[np.ndarray, ...]:
    s = control.ss(system)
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
    a, b, c, d = _matrices(system)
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
    powers = np.empty((block, n, n))                 # A_d^j
    gains = np.empty((block, n))                     # sum_{i<j} A_d^i B_d: j steps from 0
    powers[0], gains[0] = np.eye(n), 0.0
    for j in range(1, block):
        powers[j] = ad @ powers[j - 1]
        gains[j] = ad @ gains[j - 1] + bd
    ad_l = ad @ powers[-1]
    g_l = ad @ gains[-1] + bd
    n_blocks = -(-n_t // block)
    starts = np.empty((n_blocks, n))
    starts[0] = 0.0
    for k in range(1, n_blocks):
        starts[k] = ad_l @ starts[k - 1] + g_l
    x = np.einsum("jab,kb->kja", powers, starts) + gains[None, :, :]
    x = x.reshape(n_blocks * block, n)[:n_t]
    return c @ x.T + d


def ramp_response_at(system, t_end: float, slope: float = 1.0) -> np.ndarray:
    """Outputs of ``system`` (one input) at ``t_end`` [s] for the input ``u = slope t``
    from the zero state, by the exponential of the augmented matrix (Van Loan 1978).

    Returns
    -------
    ndarray, shape (noutputs,)
    """
    a, b, c, d = _matrices(system)
    n = a.shape[0]
    m = np.zeros((n + 2, n + 2))
    m[:n, :n], m[:n, n] = a, b[:, 0]
    m[n, n + 1] = 1.0                                  # d(u)/dt = 1
    z = linalg.expm(m * float(t_end))[:, n + 1]        # state from [x; u; 1] = [0; 0; 1]
    x, u = z[:n], z[n]
    return slope * (c @ x + d[:, 0] * u)
