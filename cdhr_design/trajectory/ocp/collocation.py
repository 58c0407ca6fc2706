"""Direct collocation: the states at the collocation points of every interval are NLP
variables, the model equations at those points are equality constraints (defects). The
intervals are mapped over the grid with their Jacobian assembled from each interval's own
(:mod:`.blockjac`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...errors import InputError
from .blockjac import BlockMap
from .stage import Stage
from .transcription import Transcribed, Transcription

__all__ = ["Collocation", "collocation_interval"]


def collocation_interval(stage: Stage, sx: np.ndarray, degree: int, scheme: str):
    """(x0, xc, u0, u1, h, rd) -> (scaled defects (nx, d), end state, path residuals (r, d)
    weighted by the square roots of the quadrature weights); the input is
    (1 - tau) u0 + tau u1 on the interval."""
    sys_ = stage.system
    nx, nu = sys_.nx, sys_.nu
    tau = ca.collocation_points(degree, scheme)
    cmat, dvec, bvec = (np.asarray(m, float) for m in ca.collocation_coeff(tau))
    bvec, dvec = bvec.ravel(), dvec.ravel()
    if np.any(bvec <= 0):
        raise InputError(f"{scheme} collocation of degree {degree} has a non-positive "
                         "quadrature weight")
    x0 = ca.SX.sym("x0", nx)
    xc = ca.SX.sym("xc", nx, degree)
    u0, u1 = ca.SX.sym("u0", nu), ca.SX.sym("u1", nu)
    h = ca.SX.sym("h")
    rd = ca.SX.sym("rd", stage.n_ref)
    z = [x0] + [xc[:, j] for j in range(degree)]
    inv = ca.DM(1.0 / sx)
    defects, res = [], []
    for j in range(degree):
        slope = sum(z[r] * cmat[r, j] for r in range(degree + 1))
        uj = (1 - tau[j]) * u0 + tau[j] * u1
        defects.append(inv * (slope - h * sys_.f(xc[:, j], uj)))
        res.append(math.sqrt(bvec[j]) * stage.residual(xc[:, j], tau[j], rd))
    xend = sum(z[r] * dvec[r] for r in range(degree + 1))
    return ca.Function("interval", [x0, xc, u0, u1, h, rd],
                       [ca.horzcat(*defects), xend, ca.horzcat(*res)]), tau


@dataclass(frozen=True)
class Collocation(Transcription):
    """Direct collocation of degree ``degree`` at the ``scheme`` points (``"radau"``:
    Radau IIA, L-stable; ``"legendre"``: Gauss-Legendre); the input linear on each
    interval between its two end values."""

    degree: int = 3
    scheme: str = "radau"
    method = "collocation"

    def transcribe(self, opti, stage, sx, xm, u_start, u_end, hrow, refdata, threads
                   ) -> Transcribed:
        """Add the collocation states and defects to ``opti`` (see
        :meth:`Transcription.transcribe`)."""
        nx = stage.system.nx
        n = xm.shape[1] - 1
        fint, tau = collocation_interval(stage, sx, self.degree, self.scheme)
        xc_var = opti.variable(nx, n * self.degree)
        xcm = ca.repmat(ca.DM(sx), 1, n * self.degree) * xc_var
        intervals = BlockMap("collocation_intervals", fint, n, [ca.DM(refdata)], threads)
        defects, xend, path_res = intervals(xm[:, :-1], xcm, u_start, u_end, hrow)
        opti.subject_to(ca.vec(defects) == 0)
        tau = np.asarray(tau, float)

        def initialise(opti_, interp, nodes, h_ref):
            guess = np.hstack([interp(nodes[k] + tau * h_ref) for k in range(n)])
            opti_.set_initial(xc_var, guess / sx[:, None])

        return Transcribed(x_end=xend, path_residuals=path_res,
                           defects=[("collocation", defects, self.degree)],
                           initialise=initialise, owned=[intervals],
                           label=f"collocation ({self.scheme}, degree {self.degree})")
