"""Pulley geometry: moment arm, profile (envelope of cable lines), feasibility tests.

**Profile without the singularity of eq. (4.5).** The cable line of joint angle theta is, in
eq. (4.5), ``y = S x + Y`` with slope ``S = tan(theta + phi)``; it breaks down where the line
is vertical (theta + phi = pi/2), which happens inside the range of both examples. Written
in normal form instead, the line is ``x cos(alpha) + y sin(alpha) = r_m`` with normal
angle ``alpha = psi - pi/2``, ``psi = theta + phi``: ``r_m`` is the support function of the
pulley. The envelope of the lines (the profile) is then

    P(theta) = r_m n(psi) + (r_m' / psi') t(psi),
    n = (sin psi, -cos psi),  t = (cos psi, sin psi),  psi' = 1 + phi',

identical to 4.5 wherever 4.5 is defined, and singular only where ``1 + phi' = 0`` - the
curvature condition 4.6, where the profile genuinely runs to infinity.

**Test functions.** ``dP/dtheta = (N / psi'^2) t`` with

    N = r'' + r_m ((1 + w)^3 - w^3) = r'' + r_m (1 + 3 w + 3 w^2),   w = r' / sqrt(L^2 - r^2),

which is exactly the left side of eq. (4.30); the radius of curvature is ``N / psi'^3``. A zero
of N is a non-regular point only if N changes sign there (the profile then reverses along
its tangent: a cusp); the geometric check in :mod:`cdhr_design.pulley.verify` decides it
from the points. ``r'' + r/4 > 0`` (4.33/4.35) is the paper's sufficient condition.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.polynomial import Polynomial
from numpy.polynomial import chebyshev as cheb

from .errors import PulleyProfileError

if TYPE_CHECKING:
    from .antagonistic import SubProfile

__all__ = [
    "MomentArm",
    "chebyshev_basis",
    "chebyshev_integral_basis",
    "closing_curve",
    "curvature_function",
    "curvature_radius",
    "profile_points",
    "reflect",
    "regularity_function",
    "sign_changes",
    "sufficient_regularity_function",
    "support_derivatives",
]


# ------------------------------------------------------------------ polynomial bases

def _mapped(theta: Any, theta_range: tuple[float, float]) -> np.ndarray:
    a, b = theta_range
    return (2.0 * np.asarray(theta, dtype=float) - a - b) / (b - a)


def chebyshev_basis(theta: Any, theta_range: tuple[float, float], order: int,
                    der: int = 0) -> np.ndarray:
    """Chebyshev basis of eq. (4.7) (H), 4.16 (H_d) or 4.34 (H_dd) on the mapped interval.

    The moment arm is ``r_m = H c`` with ``T_j(x)``, ``x = (2 theta - theta_i - theta_f) /
    (theta_f - theta_i)`` in [-1, 1]: the same polynomial space as the monomials of eq. (4.7), but
    well conditioned for high orders.

    Parameters
    ----------
    theta : array_like
        Angles, rad.
    theta_range : (float, float)
        Interval mapped to [-1, 1], rad.
    order : int
        Polynomial order m.
    der : int
        Derivative order with respect to theta.

    Returns
    -------
    numpy.ndarray
        (n, m + 1) matrix, 1/rad^der.
    """
    x = _mapped(theta, theta_range)
    if der == 0:
        return cheb.chebvander(x, order)
    if order - der < 0:
        return np.zeros((x.size, order + 1))
    scale = (2.0 / (theta_range[1] - theta_range[0])) ** der
    dmat = cheb.chebder(np.eye(order + 1), der)
    return cheb.chebvander(x, order - der) @ dmat * scale


def chebyshev_integral_basis(theta: Any, theta_range: tuple[float, float],
                             order: int) -> np.ndarray:
    """Matrix G with ``int_{theta_i}^{theta} r_m = G c`` (exact for the polynomial).

    Parameters
    ----------
    theta : array_like
        Angles, rad.
    theta_range : (float, float)
        Interval mapped to [-1, 1]; the integral starts at its left end, rad.
    order : int
        Polynomial order m.

    Returns
    -------
    numpy.ndarray
        (n, m + 1) matrix, rad.
    """
    x = _mapped(theta, theta_range)
    imat = cheb.chebint(np.eye(order + 1), lbnd=-1)
    return cheb.chebvander(x, order + 1) @ imat * (0.5 * (theta_range[1] - theta_range[0]))


# ------------------------------------------------------------------ moment arm

@dataclass(frozen=True)
class MomentArm:
    """Moment arm ``r_m(theta)`` of one pulley in its design frame.

    Parameters
    ----------
    kind : {"closed_form", "chebyshev"}
        ``closed_form``: eq. (4.1) of a sub-profile with spring ``k``, ``u0``;
        ``chebyshev``: polynomial of order m eq. (4.7) in the Chebyshev basis.
    theta_i, theta_f : float
        Design range, rad.
    coefficients : tuple of float
        Chebyshev coefficients on the mapped angle, m (``chebyshev`` only).
    sub : SubProfile or None
        Sub-profile of ``closed_form``.
    stiffness : float
        Spring stiffness of ``closed_form``, N/m.
    initial_elongation : float
        Spring elongation u0 of ``closed_form``, m.
    """

    kind: str
    theta_i: float
    theta_f: float
    coefficients: tuple[float, ...] = ()
    sub: SubProfile | None = None
    stiffness: float = 0.0
    initial_elongation: float = 0.0

    @property
    def order(self) -> int | None:
        """Polynomial order m (None for the closed form)."""
        return len(self.coefficients) - 1 if self.kind == "chebyshev" else None

    def __call__(self, theta: Any, der: int = 0) -> np.ndarray:
        """``d^der r_m / d theta^der`` at design-frame angles, m / rad^der."""
        th = np.atleast_1d(np.asarray(theta, dtype=float))
        if self.kind == "chebyshev":
            c = np.asarray(self.coefficients)
            return chebyshev_basis(th, (self.theta_i, self.theta_f), c.size - 1, der) @ c
        assert self.sub is not None
        k, u0 = self.stiffness, self.initial_elongation
        f = self.sub(th)
        v = np.sqrt(2.0 * k * self.sub.integral(th) + (k * u0) ** 2)
        if der == 0:
            return f / v
        f1 = self.sub(th, 1)
        if der == 1:
            return f1 / v - k * f**2 / v**3
        f2 = self.sub(th, 2)
        return f2 / v - 3.0 * k * f * f1 / v**3 + 3.0 * k**2 * f**3 / v**5

    def elongation(self, theta: Any) -> np.ndarray:
        """Spring elongation ``u0 + int r_m`` implied by the moment arm, m (polynomial only)."""
        if self.kind != "chebyshev":
            raise PulleyProfileError(f"elongation() is defined for the polynomial moment "
                                     f"arm, not a {self.kind!r} one")
        c = np.asarray(self.coefficients)
        gmat = chebyshev_integral_basis(np.atleast_1d(theta), (self.theta_i, self.theta_f),
                                        c.size - 1)
        return self.initial_elongation + gmat @ c

    def power_coefficients(self) -> np.ndarray:
        """Coefficients beta of eq. (4.7), ``r_m = sum_j beta_j theta^j`` (theta in rad), m/rad^j.

        Only for reporting: for high orders the monomial form is badly conditioned.
        """
        if self.kind != "chebyshev":
            return np.zeros(0)
        a = 2.0 / (self.theta_f - self.theta_i)
        b = -(self.theta_i + self.theta_f) / (self.theta_f - self.theta_i)
        in_x = Polynomial(cheb.cheb2poly(np.asarray(self.coefficients)))
        return in_x(Polynomial([b, a])).coef


# ------------------------------------------------------------------ profile and tests

def profile_points(theta: Any, r: Any, dr: Any, insertion_length: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Pulley profile points (envelope of the cable lines), singularity-free form of eq. (4.5).

    Parameters
    ----------
    theta : array_like
        Design-frame angles, rad.
    r, dr : array_like
        Moment arm, m, and its derivative, m/rad, at ``theta``.
    insertion_length : float
        L, m.

    Returns
    -------
    points : numpy.ndarray
        (n, 2) profile points in the design frame O_xy, m (infinite where 1 + phi' = 0).
    psi : numpy.ndarray
        Cable-line direction angle theta + phi, rad.
    """
    th, r, dr = (np.asarray(a, dtype=float) for a in (theta, r, dr))
    L = insertion_length
    psi = th + np.arcsin(r / L)
    dpsi = 1.0 + dr / np.sqrt(L**2 - r**2)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = dr / dpsi
    n = np.column_stack([np.sin(psi), -np.cos(psi)])
    t = np.column_stack([np.cos(psi), np.sin(psi)])
    return r[:, None] * n + s[:, None] * t, psi


def support_derivatives(r: Any, dr: Any, ddr: Any, insertion_length: float
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Support function ``p(alpha) = r_m`` and its alpha-derivatives along the arc.

    Parameters
    ----------
    r, dr, ddr : array_like
        Moment arm and derivatives, m, m/rad, m/rad^2.
    insertion_length : float
        L, m.

    Returns
    -------
    p, dp, ddp : numpy.ndarray
        ``p`` (m), ``dp/dalpha`` (m/rad), ``d2p/dalpha2`` (m/rad^2).
    """
    r, dr, ddr = (np.asarray(a, dtype=float) for a in (r, dr, ddr))
    L = insertion_length
    s = np.sqrt(L**2 - r**2)
    dpsi = 1.0 + dr / s
    ddpsi = ddr / s + r * dr**2 / s**3
    return r, dr / dpsi, (ddr * dpsi - dr * ddpsi) / dpsi**3


def curvature_function(r: Any, dr: Any, insertion_length: float) -> np.ndarray:
    """``1 + phi'`` of eq. (4.6) (must not change sign), dimensionless.

    Parameters
    ----------
    r, dr : array_like
        Moment arm, m, and derivative, m/rad.
    insertion_length : float
        L, m.
    """
    r, dr = np.asarray(r, dtype=float), np.asarray(dr, dtype=float)
    return 1.0 + dr / np.sqrt(insertion_length**2 - r**2)


def regularity_function(r: Any, dr: Any, ddr: Any, insertion_length: float) -> np.ndarray:
    """Left side N of eq. (4.30); the profile speed is ``|N| / psi'^2``, m/rad^2.

    Parameters
    ----------
    r, dr, ddr : array_like
        Moment arm and derivatives, m, m/rad, m/rad^2.
    insertion_length : float
        L, m.
    """
    r, dr, ddr = (np.asarray(a, dtype=float) for a in (r, dr, ddr))
    w = dr / np.sqrt(insertion_length**2 - r**2)
    return ddr + r * (1.0 + 3.0 * w + 3.0 * w**2)


def sufficient_regularity_function(r: Any, ddr: Any) -> np.ndarray:
    """``r'' + r/4`` of eqs. (4.33), (4.35) (positive is sufficient for regularity), m/rad^2."""
    return np.asarray(ddr, dtype=float) + 0.25 * np.asarray(r, dtype=float)


def curvature_radius(r: Any, dr: Any, ddr: Any, insertion_length: float) -> np.ndarray:
    """Radius of curvature of the profile ``N / psi'^3``, m (negative past a cusp)."""
    psi1 = curvature_function(r, dr, insertion_length)
    return regularity_function(r, dr, ddr, insertion_length) / psi1**3


def sign_changes(x: Any, f: Any) -> list[float]:
    """Abscissae where ``f`` changes sign, linearly interpolated.

    Parameters
    ----------
    x : array_like
        Increasing abscissae (e.g. rad).
    f : array_like
        Samples.

    Returns
    -------
    list of float
        One entry per sign change, in the units of ``x``.
    """
    x, f = np.asarray(x, dtype=float), np.asarray(f, dtype=float)
    sgn = np.sign(f)
    for i in range(1, sgn.size):          # zeros take the sign before them
        if sgn[i] == 0:
            sgn[i] = sgn[i - 1]
    idx = np.nonzero(sgn[:-1] * sgn[1:] < 0)[0]
    out = []
    for i in idx:
        f0, f1 = f[i], f[i + 1]
        out.append(float(x[i] + (x[i + 1] - x[i]) * f0 / (f0 - f1)))
    return out


def reflect(points: Any, axis_angle: float) -> np.ndarray:
    """Mirror points about the line through O at ``axis_angle``.

    Parameters
    ----------
    points : array_like
        (n, 2) points, m.
    axis_angle : float
        Direction of the mirror line, rad.

    Returns
    -------
    numpy.ndarray
        (n, 2) mirrored points, m.
    """
    c, s = np.cos(2.0 * axis_angle), np.sin(2.0 * axis_angle)
    return np.asarray(points, dtype=float) @ np.array([[c, s], [s, -c]]).T


def closing_curve(alpha_a: float, alpha_b: float, start: tuple[float, float, float],
                  end: tuple[float, float, float], *, p_min: float, rho_min: float,
                  n_points: int, degree: int = 15, smoothing: float = 0.05
                  ) -> np.ndarray | None:
    """Smooth convex curve closing a designed arc (the dashed curves of Figs. 4.4, 4.7).

    The closure is built as a support function ``p(alpha)`` on the normal angles the arc
    does not cover, ``[alpha_a, alpha_b]`` (``alpha_b = alpha_start + 2 pi``), matching
    ``p`` and ``dp/dalpha`` of the arc at both ends (same point and tangent: a smooth,
    G1 joint) with ``p >= p_min`` (the joint axis stays inside) and radius of curvature
    ``rho = p + p'' >= rho_min`` (convex). Among those it minimises ``int rho^2 + smoothing
    int rho'^2`` (compact and smooth; a small QP, cvxpy + Clarabel). The radius of
    curvature may jump at the joints: an arc end can be nearly straight (radius of
    metres), and matching it would force a huge closure.

    Parameters
    ----------
    alpha_a, alpha_b : float
        Normal angles at the end and (plus 2 pi) the start of the arc, rad.
    start, end : (float, float, float)
        ``(p, dp, ddp)`` at ``alpha_a`` and at ``alpha_b``: m, m/rad, m/rad^2 (``ddp`` is
        not matched).
    p_min : float
        Least distance of the closure's tangents from O, m.
    rho_min : float
        Least radius of curvature of the closure, m.
    n_points : int
        Number of interior closure points returned.
    degree : int
        Degree of the Chebyshev polynomial p(alpha).
    smoothing : float
        Weight of the radius-of-curvature variation, rad^2.

    Returns
    -------
    numpy.ndarray or None
        (n_points, 2) points strictly between the two arc ends, in order, m; None when no
        convex closure with these bounds exists.
    """
    import cvxpy as cp

    rng = (alpha_a, alpha_b)
    ends = np.array([alpha_a, alpha_b])
    grid = np.linspace(alpha_a, alpha_b, 400)
    scale = max(abs(start[0]), abs(end[0]))
    b = [chebyshev_basis(ends, rng, degree, d) for d in range(3)]
    g = [chebyshev_basis(grid, rng, degree, d) for d in range(4)]
    c = cp.Variable(degree + 1)
    cons = [b[d] @ c == np.array([start[d], end[d]]) / scale for d in range(2)]
    rho = (g[0] + g[2]) @ c
    cons += [g[0] @ c >= p_min / scale, rho >= rho_min / scale]
    objective = cp.sum_squares(rho) + smoothing * cp.sum_squares((g[1] + g[3]) @ c)
    prob = cp.Problem(cp.Minimize(objective), cons)
    try:
        prob.solve(solver="CLARABEL")
    except cp.error.SolverError:
        return None
    if prob.status != "optimal":
        return None
    coef = c.value * scale
    alpha = np.linspace(alpha_a, alpha_b, n_points + 2)[1:-1]
    p = chebyshev_basis(alpha, rng, degree, 0) @ coef
    dp = chebyshev_basis(alpha, rng, degree, 1) @ coef
    n = np.column_stack([np.cos(alpha), np.sin(alpha)])
    t = np.column_stack([-np.sin(alpha), np.cos(alpha)])
    return p[:, None] * n + dp[:, None] * t
