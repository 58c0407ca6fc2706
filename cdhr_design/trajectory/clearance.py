"""The independent clearance check of a plan in 3-D (section 1.2.2, eq. (1.4)).

Every link (the segment between consecutive link end points of a plan,
:mod:`.geometry`) is sampled densely, at most ``spacing`` apart, and every sample's
clearance from every repulsive sphere (``|p - p_c| - r_o - safety``, eq. (1.4)), box and
plate opening (exact signed distance minus ``safety``, :mod:`.scenario.shapes`) and
plane (``n . (p - p_0) - safety``) is evaluated. The check shares no code with the IK's
closest-point search: it judges a plan by the shapes' distance functions alone, so a
plan that passes it keeps the safety distances up to the sampling error (at most
``spacing / 2`` along a link, and far less where a link passes a smooth surface).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError
from ..results import Check, Result, Status
from .scenario import Scenario

__all__ = ["ClearanceCheck", "link_clearance"]


@dataclass(frozen=True, eq=False)
class ClearanceCheck(Result):
    """Least clearances of a plan's links beyond the safety distances, from dense
    sampling (:func:`link_clearance`).

    Attributes
    ----------
    scenario : str
        Scenario name.
    spacing : float
        Largest distance between two samples of a link, m.
    n_samples : int
        Samples per configuration (all links).
    clearance : dict of str to numpy.ndarray
        Per sphere, solid and plane: (m,) least clearance over the samples of every link
        at each configuration, m (negative = inside the safety distance).
    """

    scenario: str
    spacing: float
    n_samples: int
    clearance: dict[str, np.ndarray]

    @property
    def min_clearance(self) -> dict[str, float]:
        """Least clearance over the plan per obstacle, m."""
        return {k: float(np.min(v)) for k, v in self.clearance.items()}

    def checks(self) -> tuple[Check, ...]:
        """One :class:`~cdhr_design.results.Check` per obstacle: least clearance >= 0 m."""
        return tuple(Check(f"clearance {k} (dense 3-D)", 0.0, v, "m", ">=")
                     for k, v in self.min_clearance.items())

    @property
    def status(self) -> Status:
        """``PASSED`` when every clearance is non-negative."""
        return Status.PASSED if all(c.passed for c in self.checks()) else Status.FAILED

    def table(self) -> str:
        """Least clearance per obstacle as text."""
        rows = [f"Independent clearance check (links sampled every "
                f"{1e3 * self.spacing:.1f} mm, {self.n_samples} points per pose)",
                f"{'obstacle':16s} {'min clearance [mm]':>18s}"]
        for name, value in self.min_clearance.items():
            rows.append(f"{name:16s} {1e3 * value:18.1f}  {'ok' if value >= 0 else 'VIOLATED'}")
        return "\n".join(rows)

    def to_dict(self) -> dict[str, Any]:
        """Summary, SI units."""
        return {"scenario": self.scenario, "spacing_m": self.spacing,
                "n_samples": self.n_samples, "min_clearance_m": self.min_clearance,
                "passed": self.passed}


def link_clearance(scenario: Scenario, points: np.ndarray, spacing: float = 0.005
                   ) -> ClearanceCheck:
    """Clearances of link polylines from everything a scenario keeps out, by dense sampling.

    Parameters
    ----------
    scenario : Scenario
        The task: its repulsive spheres (eq. (1.4)), solids and planes are checked
        (attractive spheres are a guide of the planner, not a keep-out zone).
    points : array_like
        (m, p, 3) link end points (base origin first, tool last) of m configurations,
        world frame, m (e.g. :attr:`KinematicPlan.points`).
    spacing : float
        Largest distance between two samples along a link, m (> 0).

    Returns
    -------
    ClearanceCheck
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim == 2:
        pts = pts[None]
    if pts.ndim != 3 or pts.shape[2] != 3 or pts.shape[1] < 2:
        raise InputError(f"link_clearance: points must be (m, p, 3) with p >= 2, got "
                         f"{pts.shape}")
    if not (math.isfinite(spacing) and spacing > 0):
        raise InputError(f"link_clearance: spacing must be a positive length in m, got "
                         f"{spacing!r}")
    lengths = np.linalg.norm(np.diff(pts, axis=1), axis=2).max(axis=0)   # (p - 1,)
    samples = []
    for i, length in enumerate(lengths):
        k = max(2, int(math.ceil(length / spacing)) + 1)
        s = np.linspace(0.0, 1.0, k)
        a, b = pts[:, i, :], pts[:, i + 1, :]
        samples.append(a[:, None, :] + s[None, :, None] * (b - a)[:, None, :])
    dense = np.concatenate(samples, axis=1)                               # (m, S, 3)
    out: dict[str, np.ndarray] = {}
    for ob in scenario.keep_out:
        out[ob.name] = ob.clearance(dense).min(axis=1)
    for pl in scenario.planes:
        out[pl.name] = pl.clearance(dense).min(axis=1)
    for arr in out.values():
        arr.setflags(write=False)
    return ClearanceCheck(scenario=scenario.name, spacing=float(spacing),
                          n_samples=int(dense.shape[1]), clearance=out)
