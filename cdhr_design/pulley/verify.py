"""Torque verification from the realised profile points alone.

Independent of the design formulas (eqs. (4.1)-(4.5), (4.36)): given the closed outline that would
be manufactured (a polygon of points), the insertion length L and the spring, the check

1. decides from the points whether the outline is a regular convex curve: along the
   outline the tangent *line* must keep turning one way (a sign change is a loss of
   convexity: the curvature condition 4.6) and the point must not reverse along it (a
   reversal is a cusp: a non-regular point); the outline must coincide with its convex
   hull. Each failure is reported with the joint angle whose cable line is the tangent
   line at the failing point;
2. for a feasible outline, for each joint angle: finds the cable line from the insertion
   point ``R = L (cos theta, sin theta)`` tangent to the outline (the extreme vertex seen
   from R on the wrapping side), the cable length (wrapped polygon length from the anchor
   + free segment), the spring elongation ``u = u0 + l(theta) - l(theta_ref)``, the force
   ``k u`` along the cable and the torque ``R x F`` on the joint.

The errors of the design tables are computed with this check.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull

from ..results import Result, Status
from .errors import PulleySpecError

__all__ = ["Failure", "PulleyGeometry", "TorqueVerification", "shape_failures",
           "verify_torque"]

_TURN_TOL = 1e-9       # rad: line turning below this is treated as straight
_REVERSAL = np.pi / 2  # rad: a turn larger than this between two edges is a reversal
_HULL_TOL = 1e-9       # m: distance of a vertex inside the hull counted as a concavity


@dataclass(frozen=True, eq=False)
class PulleyGeometry:
    """A realised pulley as it would be manufactured, in the joint's frame.

    Parameters
    ----------
    outline : numpy.ndarray
        (M, 2) closed outline (first point not repeated), m, ordered in the direction the
        cable wraps, starting at the cable anchor.
    insertion_length : float
        L, m.
    stiffness : float
        Spring stiffness k, N/m.
    initial_elongation : float
        Spring elongation u0 at ``theta_ref``, m.
    theta_ref : float
        Joint angle at which the elongation is u0, rad.
    wrap : int
        Sense in which the cable wraps the pulley from the anchor: +1 counter-clockwise,
        -1 clockwise (part of the assembly; the outline must run the same way).
    arc_stop : int
        Outline points ``[0, arc_stop)`` are the designed arc (only used to restrict
        the local failure search to it; 0 = whole outline).
    """

    outline: np.ndarray
    insertion_length: float
    stiffness: float
    initial_elongation: float
    theta_ref: float
    wrap: int = 1
    arc_stop: int = 0

    @property
    def area(self) -> float:
        """Area enclosed by the outline, m^2."""
        return abs(_signed_area(self.outline))


@dataclass(frozen=True)
class Failure:
    """A point where a realised profile is infeasible.

    Parameters
    ----------
    pulley : int
        Pulley number (1-based).
    kind : {"curvature", "non_regular", "collision", "slack"}
        ``curvature``: convexity lost eq. (4.6); ``non_regular``: cusp (eqs. (4.19)-(4.30));
        ``collision``: insertion point inside the pulley; ``slack``: spring elongation
        not positive.
    angle_rad : float
        Joint angle whose cable line touches the failing point, rad (NaN if none does).
    design_angle_rad : float
        The same angle in the pulley's design frame, rad.
    x_m, y_m : float
        The failing outline point, m.
    """

    pulley: int
    kind: str
    angle_rad: float
    design_angle_rad: float
    x_m: float
    y_m: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping."""
        return {"pulley": self.pulley, "kind": self.kind, "angle_rad": _num(self.angle_rad),
                "design_angle_rad": _num(self.design_angle_rad),
                "point_m": [_num(self.x_m), _num(self.y_m)]}


@dataclass(frozen=True, eq=False)
class TorqueVerification(Result):
    """Torque realised by a set of pulleys over the range of motion.

    ``status`` is ``passed`` when every pulley is a convex regular outline that produces
    a torque (``feasible``), ``failed`` otherwise (``failures`` says where).

    Parameters
    ----------
    theta : numpy.ndarray
        Joint angles, rad.
    desired : numpy.ndarray
        Desired torque tau_d, N m.
    torque : numpy.ndarray
        (n_pulleys, n) torque of each pulley on the joint, N m (NaN if infeasible).
    elongation : numpy.ndarray
        (n_pulleys, n) spring elongations, m.
    moment_arm : numpy.ndarray
        (n_pulleys, n) distance of each cable line from the joint axis, m.
    failures : tuple of Failure
        Every failure found (empty if feasible).
    """

    theta: np.ndarray
    desired: np.ndarray
    torque: np.ndarray
    elongation: np.ndarray
    moment_arm: np.ndarray
    failures: tuple[Failure, ...]

    @property
    def feasible(self) -> bool:
        """True if every pulley is convex, regular and produces a torque."""
        return not self.failures

    @property
    def status(self) -> Status:
        """``passed`` if feasible, else ``failed``."""
        return Status.PASSED if self.feasible else Status.FAILED

    @property
    def net(self) -> np.ndarray:
        """Net torque of all pulleys on the joint, N m."""
        return self.torque.sum(axis=0)

    @property
    def error(self) -> np.ndarray:
        """``tau_d - tau`` (sign of eq. (4.38)), N m."""
        return self.desired - self.net

    @property
    def max_abs_error(self) -> float | None:
        """Largest absolute error over the range, N m; None when infeasible."""
        return float(np.max(np.abs(self.error))) if self.feasible else None

    @property
    def percent_error(self) -> np.ndarray:
        """Relative percent difference 4.38, in [-200, 200] %."""
        tau = self.net
        with np.errstate(invalid="ignore", divide="ignore"):
            e = 200.0 * (self.desired - tau) / (np.abs(self.desired) + np.abs(tau))
        return np.nan_to_num(e)

    def error_at(self, angles: Any) -> dict[float, float | None]:
        """Verified error at given angles (must be among ``theta``), N m.

        Parameters
        ----------
        angles : array_like
            Joint angles, rad.

        Returns
        -------
        dict
            angle (rad) -> error (N m), None when infeasible.
        """
        out: dict[float, float | None] = {}
        for a in np.atleast_1d(angles):
            i = int(np.argmin(np.abs(self.theta - a)))
            if abs(self.theta[i] - a) > 1e-9:
                raise PulleySpecError(f"angle {a:g} rad was not verified (verified: "
                                      f"{self.theta.size} angles in [{self.theta[0]:g}, "
                                      f"{self.theta[-1]:g}] rad)")
            out[float(a)] = float(self.error[i]) if self.feasible else None
        return out

    def table(self) -> str:
        """Feasibility, the verified max error [N m] and the failures, one line each."""
        rows = [f"torque of {self.torque.shape[0]} pulley(s) verified at {self.theta.size} "
                f"angles in [{self.theta[0]:.4g}, {self.theta[-1]:.4g}] rad: "
                + (f"max |tau_d - tau| = {self.max_abs_error:.4g} N m" if self.feasible
                   else "infeasible")]
        rows += [f"  pulley {f.pulley}: {f.kind} at theta = {f.angle_rad:.4f} rad (design "
                 f"angle {f.design_angle_rad:.4f} rad)" for f in self.failures]
        return "\n".join(rows)

    def to_dict(self) -> dict[str, Any]:
        """``{status, feasible, max_abs_error_Nm, failures, theta_rad, desired_Nm,
        torque_Nm (per pulley), net_Nm, error_Nm, elongation_m, moment_arm_m}`` (NaN as
        ``null``)."""
        return {"status": self.status.value, "feasible": self.feasible,
                "max_abs_error_Nm": self.max_abs_error,
                "failures": [f.to_dict() for f in self.failures],
                "theta_rad": self.theta, "desired_Nm": self.desired,
                "torque_Nm": self.torque, "net_Nm": self.net, "error_Nm": self.error,
                "elongation_m": self.elongation, "moment_arm_m": self.moment_arm}

    def plot(self, path: str | Path | None = None) -> Any:
        """Desired and verified torque and the error (see
        :func:`cdhr_design.plotting.pulley.plot_verification`)."""
        from ..plotting.pulley import plot_verification

        return plot_verification(self, path=path)


def verify_torque(pulleys: Sequence[PulleyGeometry], theta: Any, desired: Any = None,
                  design_angle: Callable[[int, float], float] | None = None
                  ) -> TorqueVerification:
    """Recompute the torque of realised pulleys from their outline points.

    Parameters
    ----------
    pulleys : sequence of PulleyGeometry
        The pulleys acting on the joint.
    theta : array_like
        Joint angles, rad.
    desired : array_like, optional
        Desired torque at ``theta``, N m (zeros if omitted).
    design_angle : callable, optional
        ``design_angle(pulley_index, joint_angle) -> design-frame angle`` used to label
        failures (identity if omitted).

    Returns
    -------
    TorqueVerification

    Examples
    --------
    A circular pulley of radius 0.05 m gives ``tau = -k u r`` with ``u = u0 + r (theta -
    theta_ref)``:

    >>> a = np.linspace(0, 2 * np.pi, 4000, endpoint=False)
    >>> circle = 0.05 * np.column_stack([np.cos(a), np.sin(a)])
    >>> g = PulleyGeometry(circle, 0.25, 1000.0, 0.01, 0.0)
    >>> res = verify_torque([g], [0.0, 1.0])
    >>> bool(np.allclose(res.torque[0], [-1000 * 0.01 * 0.05, -1000 * 0.06 * 0.05], rtol=1e-5))
    True
    """
    th = np.atleast_1d(np.asarray(theta, dtype=float))
    want = np.zeros_like(th) if desired is None else np.broadcast_to(
        np.asarray(desired, dtype=float), th.shape).copy()
    label = design_angle if design_angle is not None else (lambda _i, a: a)
    n = len(pulleys)
    torque = np.full((n, th.size), np.nan)
    elong = np.full((n, th.size), np.nan)
    arm = np.full((n, th.size), np.nan)
    failures: list[Failure] = []
    for j, geom in enumerate(pulleys, start=1):
        shape = shape_failures(geom)
        for idx, kind in shape:
            ang = _vertex_joint_angle(geom, idx, kind)
            pt = geom.outline[idx]
            failures.append(Failure(j, kind, ang, float(label(j, ang)), float(pt[0]),
                                    float(pt[1])))
        if shape:
            continue
        tq, u, rm, bad = _torque(geom, th)
        for kind, mask in bad.items():
            if np.any(mask):
                i = int(np.argmax(mask))
                failures.append(Failure(j, kind, float(th[i]), float(label(j, th[i])),
                                        float(geom.insertion_length * np.cos(th[i])),
                                        float(geom.insertion_length * np.sin(th[i]))))
        if not any(np.any(m) for m in bad.values()):
            torque[j - 1], elong[j - 1], arm[j - 1] = tq, u, rm
    return TorqueVerification(th, want, torque, elong, arm, tuple(failures))


def shape_failures(geom: PulleyGeometry, window: int = 3) -> list[tuple[int, str]]:
    """Local and global shape failures of an outline, from its points alone.

    Along the designed arc the net turn of the edge headings over a window of
    ``2 window + 1`` vertices is split into the rotation of the tangent *line* (modulo pi)
    and a travel reversal (a net turn near pi). The line must rotate in the wrapping sense
    everywhere: where its rotation changes sign the profile loses convexity (``curvature``,
    4.6; at such points the profile runs through infinity, with two reversals that cancel).
    A single reversal while the line keeps rotating forward is a cusp (``non_regular``).
    Finally the outline must be its own convex hull and wind once in the wrapping sense.

    Parameters
    ----------
    geom : PulleyGeometry
    window : int
        Half-width of the window, vertices.

    Returns
    -------
    list of (int, str)
        (outline vertex index, kind) with kind ``curvature`` or ``non_regular``.
    """
    p = np.asarray(geom.outline, dtype=float)
    if not np.all(np.isfinite(p)):
        bad = int(np.argmax(~np.all(np.isfinite(p), axis=1)))
        return [(bad, "curvature")]
    wrap = geom.wrap
    edge = np.roll(p, -1, axis=0) - p
    heading = np.arctan2(edge[:, 1], edge[:, 0])
    turn = _wrap(heading - np.roll(heading, 1))            # turn at vertex j
    stop = geom.arc_stop if geom.arc_stop else p.shape[0]
    out: list[tuple[int, str]] = []
    centres = np.arange(window + 1, stop - window - 1)
    if centres.size:
        csum = np.concatenate([[0.0], np.cumsum(turn)])
        net = _wrap(csum[centres + window + 1] - csum[centres - window])
        line = wrap * _wrap(2.0 * net) / 2.0                # forward line rotation
        reversed_ = np.abs(net) > _REVERSAL
        trend = np.where(line > _TURN_TOL, 1, np.where(line < -_TURN_TOL, -1, 0))
        # curvature: the tangent line changes its sense of rotation
        keep = np.nonzero((trend != 0) & ~reversed_)[0]
        flips = keep[1:][trend[keep[1:]] != trend[keep[:-1]]]
        prev = keep[:-1][trend[keep[1:]] != trend[keep[:-1]]]
        curv: list[int] = []
        for a, b in zip(prev, flips, strict=True):
            seg = np.arange(centres[a], centres[b] + 1)
            off = np.abs(turn[seg] - np.round(turn[seg] / np.pi) * np.pi)
            curv.append(int(seg[np.argmin(off)]))
        if np.all(trend[~reversed_] < 0) and np.any(trend < 0):
            curv.append(int(centres[0]))                     # turns against the wrap
        out += [(i, "curvature") for i in curv]
        # non-regular: one travel reversal (a cusp) where the line keeps turning forward
        runs = _runs(reversed_)
        for a, b in runs:
            seg = np.arange(centres[a] - window, centres[b - 1] + window + 1)
            i = int(seg[np.argmax(np.abs(turn[seg]))])
            if all(abs(i - c) > 2 * window + 1 for c in curv):
                out.append((i, "non_regular"))
    if out:
        return sorted(out)
    if wrap * _signed_area(p) <= 0:
        return [(0, "curvature")]
    # global: a locally fine outline must also be its own convex hull, turned once
    hull = ConvexHull(p)
    off_hull = np.setdiff1d(np.arange(p.shape[0]), hull.vertices)
    if off_hull.size:
        dist = np.max(hull.equations[:, :2] @ p[off_hull].T + hull.equations[:, 2:3], axis=0)
        inside = off_hull[dist < -_HULL_TOL * max(1.0, float(np.max(np.abs(p))))]
        if inside.size:
            return [(int(inside[0]), "curvature")]
    if abs(float(np.sum(turn)) - wrap * 2 * np.pi) > 1e-6:
        return [(0, "curvature")]
    return []


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) of the runs of True in a boolean array."""
    d = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.nonzero(d == 1)[0], np.nonzero(d == -1)[0], strict=True))


def _torque(geom: PulleyGeometry, theta: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    p = np.asarray(geom.outline, dtype=float)
    sense = geom.wrap
    L = geom.insertion_length
    edge = np.roll(p, -1, axis=0) - p
    chord = np.hypot(edge[:, 0], edge[:, 1])
    s = np.concatenate([[0.0], np.cumsum(chord)[:-1]])
    perimeter = float(np.sum(chord))
    # wrapped length from the anchor in the wrapping sense; a tangent vertex just behind
    # the anchor (round-off at theta_ref) counts as a tiny negative wrap
    s = np.where(s <= 0.99 * perimeter, s, s - perimeter)

    m = p.shape[0]
    stride = max(1, m // 256)

    def extreme(r: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """Index (into p) of the vertex seen at the extreme angle from each R."""
        rel = p[idx] - r[:, None, :]                      # (nt, K, 2)
        toward = -r / np.linalg.norm(r, axis=1, keepdims=True)
        cr = toward[:, None, 0] * rel[..., 1] - toward[:, None, 1] * rel[..., 0]
        dt = toward[:, None, 0] * rel[..., 0] + toward[:, None, 1] * rel[..., 1]
        ang = sense * np.arctan2(cr, dt)
        best = np.argmax(ang, axis=1)
        return idx[best] if idx.ndim == 1 else idx[np.arange(idx.shape[0]), best]

    def cable(th: np.ndarray):
        r = L * np.column_stack([np.cos(th), np.sin(th)])
        # coarse search on every stride-th vertex, then exact search around it (the
        # outline is convex, so the angle seen from R is unimodal along it)
        j0 = extreme(r, np.arange(0, m, stride))
        win = (j0[:, None] + np.arange(-2 * stride, 2 * stride + 1)[None, :]) % m
        j = extreme(r, win)
        tp = p[j]
        free = tp - r
        length = np.linalg.norm(free, axis=1)
        d = free / length[:, None]
        # insertion point inside the outline: every edge sees it on its inner side
        side = sense * (edge[None, :, 0] * (r[:, None, 1] - p[None, :, 1])
                        - edge[None, :, 1] * (r[:, None, 0] - p[None, :, 0]))
        inside = np.all(side > 0, axis=1)
        lever = r[:, 0] * d[:, 1] - r[:, 1] * d[:, 0]
        return s[j] + length, lever, inside

    chunks = [theta[i:i + 256] for i in range(0, theta.size, 256)]
    parts = [cable(c) for c in chunks]
    ell = np.concatenate([q[0] for q in parts])
    lever = np.concatenate([q[1] for q in parts])
    inside = np.concatenate([q[2] for q in parts])
    ell_ref = cable(np.array([geom.theta_ref]))[0][0]
    u = geom.initial_elongation + ell - ell_ref
    slack = u <= 0
    force = geom.stiffness * np.where(slack, 0.0, u)
    return force * lever, u, np.abs(lever), {"collision": inside, "slack": slack}


def _vertex_joint_angle(geom: PulleyGeometry, i: int, kind: str) -> float:
    """Joint angle whose cable line is the tangent line of the outline at vertex i."""
    p = np.asarray(geom.outline, dtype=float)
    m = p.shape[0]
    if kind == "non_regular":
        # the chords next to a cusp straddle it: take the mean of the tangent-line angles
        # of the clean vertices on either side
        return 0.5 * (_vertex_joint_angle(geom, (i - 2) % m, "curvature")
                      + _vertex_joint_angle(geom, (i + 1) % m, "curvature"))
    x = p[i]
    if not np.all(np.isfinite(x)):
        return float("nan")
    e_in = x - p[(i - 1) % m]
    e_out = p[(i + 1) % m] - x
    e_in = e_in / np.linalg.norm(e_in)
    e_out = e_out / np.linalg.norm(e_out)
    d = e_in if e_in @ e_out < 0 else e_in + e_out
    d = d / np.linalg.norm(d)
    nrm = np.array([d[1], -d[0]])
    if nrm @ x < 0:
        nrm = -nrm
    dist = float(nrm @ x)
    L = geom.insertion_length
    if dist >= L:
        return float("nan")
    t = geom.wrap * np.array([-nrm[1], nrm[0]])
    r = dist * nrm + np.sqrt(L**2 - dist**2) * t
    ang = float(np.arctan2(r[1], r[0]))
    return ang + 2 * np.pi * round((geom.theta_ref - ang) / (2 * np.pi))


def _signed_area(p: np.ndarray) -> float:
    q = np.roll(p, -1, axis=0)
    return 0.5 * float(np.sum(p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]))


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def _num(x: float) -> float | None:
    return None if not np.isfinite(x) else float(x)
