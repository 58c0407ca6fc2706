"""The OCP's time grids: the fine grid of the inverse dynamics (:func:`dense_grid`), the
inputs between grid points (:func:`hold_function`, zero-order hold or linear) and
interval means of sampled inputs (:func:`interval_means`)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["dense_grid", "hold_function", "interval_means"]


def hold_function(nodes: np.ndarray, u: np.ndarray, hold: str):
    """t [s] -> input: ``u`` (N+1 or N rows at ``nodes``) held or linearly interpolated."""
    u = np.asarray(u, float)

    def fun(t):
        if hold == "linear":
            return np.array([np.interp(t, nodes, u[:, i]) for i in range(u.shape[1])])
        k = int(np.clip(np.searchsorted(nodes, t + 1e-9 * nodes[-1], side="right") - 1,
                        0, len(nodes) - 2))
        return u[k]

    return fun


def interval_means(t: np.ndarray, u: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """(nu, N) time averages of the sampled inputs u(t) (trapezoidal) over each interval."""
    from scipy.integrate import cumulative_trapezoid

    cum = cumulative_trapezoid(u, t, axis=0, initial=0.0)
    at = np.array([np.interp(nodes, t, cum[:, i]) for i in range(u.shape[1])])
    return np.diff(at, axis=1) / np.diff(nodes)[None, :]


def dense_grid(ref, intervals: int) -> np.ndarray:
    """Fine uniform grid for the inverse dynamics: the reference's own sample spacing,
    at least 16 points per OCP interval."""
    spacing = min(float(np.min(np.diff(ref.t))), ref.duration / (16 * intervals))
    return np.linspace(0.0, ref.duration, math.ceil(ref.duration / spacing) + 1)
