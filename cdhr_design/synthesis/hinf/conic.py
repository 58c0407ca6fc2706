"""Linear matrix inequalities written straight into Clarabel's conic form.

The SDPs of the LMI path (:mod:`.lmi_sdp`) are small (at most a few hundred scalar
variables) but many: the report solves about 190 of them.  Through cvxpy, canonicalising
each one took two to three times as long as Clarabel took to solve it (measured on the
COMPleib plants: 0.12 s for REA1, of which 0.034 s in Clarabel).  Their structure is fixed
(affine matrix functions of a few matrix variables, constrained semidefinite), so they are
assembled here directly: an :class:`Affine` is a matrix-valued affine function of the
variable vector held as a dense coefficient array, and :class:`Sdp` stacks the
constraints ``E(x) >= 0`` in Clarabel's ``b - A x`` in ``PSDTriangleConeT`` form.

The conventions are cvxpy's, so that the data are the ones cvxpy would pass to Clarabel
(the tests compare both, entry by entry): a symmetric ``n x n`` variable is its upper
triangle in row-major order, a general one its entries in column-major order, variables in
the order they are created; a semidefinite constraint is the upper triangle of ``E``
stacked by columns with the off-diagonal entries scaled by ``sqrt(2)``; a maximisation is
the minimisation of the negated objective.  Clarabel's statuses are mapped to cvxpy's
status strings (:data:`STATUS`), which the results carry.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse

__all__ = ["STATUS", "Affine", "Sdp", "SdpSolution", "bmat", "eye_times"]

#: Clarabel status -> the status string cvxpy reports for it (cvxpy's ``STATUS_MAP``).
STATUS = {
    "Solved": "optimal",
    "PrimalInfeasible": "infeasible",
    "DualInfeasible": "unbounded",
    "AlmostSolved": "optimal_inaccurate",
    "AlmostPrimalInfeasible": "infeasible_inaccurate",
    "AlmostDualInfeasible": "unbounded_inaccurate",
    "MaxIterations": "user_limit",
    "MaxTime": "user_limit",
    "NumericalError": "solver_error",
    "InsufficientProgress": "solver_error",
    "Unsolved": "solver_error",
}
_WITH_SOLUTION = ("optimal", "optimal_inaccurate")


class Affine:
    """A matrix-valued affine function ``E(x) = sum_k lin[:, :, k] x_k + const``.

    Supports ``+``, ``-``, multiplication by a scalar, by a constant matrix on either side
    (``@``) and ``.T``; :func:`bmat` assembles blocks.
    """

    __slots__ = ("const", "lin")
    __array_priority__ = 100  # ``ndarray @ Affine`` calls ``Affine.__rmatmul__``

    def __init__(self, lin: np.ndarray, const: np.ndarray):
        self.lin, self.const = lin, const

    @property
    def shape(self) -> tuple[int, int]:
        return self.const.shape

    @property
    def T(self) -> Affine:  # noqa: N802 - numpy's name
        return Affine(self.lin.transpose(1, 0, 2), self.const.T)

    def _other(self, other) -> Affine:
        if isinstance(other, Affine):
            return other
        c = np.broadcast_to(np.asarray(other, dtype=float), self.shape)
        return Affine(np.zeros(self.lin.shape), c)

    def __add__(self, other) -> Affine:
        o = self._other(other)
        return Affine(self.lin + o.lin, self.const + o.const)

    __radd__ = __add__

    def __sub__(self, other) -> Affine:
        o = self._other(other)
        return Affine(self.lin - o.lin, self.const - o.const)

    def __rsub__(self, other) -> Affine:
        return self._other(other) - self

    def __neg__(self) -> Affine:
        return Affine(-self.lin, -self.const)

    def __mul__(self, scalar: float) -> Affine:
        return Affine(self.lin * scalar, self.const * scalar)

    __rmul__ = __mul__

    def __matmul__(self, m) -> Affine:
        m = np.asarray(m, dtype=float)
        return Affine(np.einsum("ijk,jl->ilk", self.lin, m), self.const @ m)

    def __rmatmul__(self, m) -> Affine:
        m = np.asarray(m, dtype=float)
        return Affine(np.einsum("ij,jlk->ilk", m, self.lin), m @ self.const)

    def value(self, x: np.ndarray) -> np.ndarray:
        """``E(x)``."""
        return self.lin @ x + self.const


def bmat(blocks, nvar: int) -> Affine:
    """Block matrix of :class:`Affine` and constant blocks (``numpy.block``'s layout)."""
    lin = np.concatenate([np.concatenate([_lin(b, nvar) for b in row], axis=1)
                          for row in blocks], axis=0)
    const = np.block([[b.const if isinstance(b, Affine) else np.asarray(b, dtype=float)
                       for b in row] for row in blocks])
    return Affine(lin, const)


def eye_times(g, k: int):
    """``g I_k`` for a number ``g`` or a scalar (1 x 1) :class:`Affine` ``g``."""
    if isinstance(g, Affine):
        return Affine(np.eye(k)[:, :, None] * g.lin[0, 0][None, None, :],
                      g.const[0, 0] * np.eye(k))
    return g * np.eye(k)


def _lin(block, nvar: int) -> np.ndarray:
    if isinstance(block, Affine):
        return block.lin
    return np.zeros(np.shape(block) + (nvar,))


@dataclass(frozen=True)
class SdpSolution:
    """Clarabel's answer: cvxpy's status string, Clarabel's own, ``x`` (``None`` without a
    solution), iterations and solve time [s]."""

    status: str
    solver_status: str
    x: np.ndarray | None
    iterations: int
    solve_time: float


class Sdp:
    """An SDP ``min q^T x`` subject to ``E_i(x) >= 0`` (semidefinite), built variable by
    variable and constraint by constraint, solved by Clarabel.

    The number of variables must be fixed before the expressions are formed:
    :meth:`variables` declares them all at once.
    """

    def __init__(self):
        self.nvar = 0
        self._cones: list[Affine] = []
        self.q: np.ndarray | None = None

    def variables(self, *specs: tuple) -> list[Affine]:
        """Declare the variables, in order: ``("sym", n)`` a symmetric ``n x n`` matrix,
        ``("full", m, n)`` a general one, ``("scalar",)`` a scalar (as a 1 x 1 matrix)."""
        if self.nvar:
            raise ValueError("the variables of an Sdp are declared once, all together")
        sizes = []
        for spec in specs:
            kind = spec[0]
            if kind == "sym":
                sizes.append(spec[1] * (spec[1] + 1) // 2)
            elif kind == "full":
                sizes.append(spec[1] * spec[2])
            elif kind == "scalar":
                sizes.append(1)
            else:
                raise ValueError(f"unknown variable kind {kind!r}")
        self.nvar = total = int(sum(sizes))
        out, offset = [], 0
        for spec, size in zip(specs, sizes, strict=True):
            if spec[0] == "sym":
                n = spec[1]
                lin = np.zeros((n, n, total))
                rows, cols = np.triu_indices(n)
                k = offset + np.arange(size)
                lin[rows, cols, k] = 1.0
                lin[cols, rows, k] = 1.0
            else:
                m, n = (1, 1) if spec[0] == "scalar" else spec[1:]
                lin = np.zeros((m, n, total))
                i, j = np.divmod(np.arange(size), m)[::-1]       # column-major
                lin[i, j, offset + np.arange(size)] = 1.0
            shape = lin.shape[:2]
            out.append(Affine(lin, np.zeros(shape)))
            offset += size
        return out

    def psd(self, expr: Affine) -> None:
        """Constrain the (symmetric) ``expr`` to be positive semidefinite."""
        self._cones.append(expr)

    def minimize(self, expr: Affine) -> None:
        self.q = expr.lin[0, 0].copy()

    def maximize(self, expr: Affine) -> None:
        self.q = -expr.lin[0, 0]

    def data(self) -> tuple[sparse.csc_array, np.ndarray, list[int]]:
        """``A`` (CSC), ``b`` and the cone sizes: ``b - A x`` in the product of the
        semidefinite triangle cones."""
        rows_a, rows_b, dims = [], [], []
        for e in self._cones:
            n = e.shape[0]
            i, j = _triangle(n)
            w = np.where(i == j, 1.0, np.sqrt(2.0))
            rows_a.append(-e.lin[i, j] * w[:, None])
            rows_b.append(e.const[i, j] * w)
            dims.append(n)
        a = sparse.csc_array(np.concatenate(rows_a))
        return a, np.concatenate(rows_b), dims

    def solve(self, settings: dict, verbose: bool = False) -> SdpSolution:
        """Solve with Clarabel (``settings``: attribute names of ``clarabel.DefaultSettings``)."""
        import clarabel

        a, b, dims = self.data()
        opts = clarabel.DefaultSettings()
        opts.verbose = verbose
        for key, val in settings.items():
            setattr(opts, key, val)
        p = sparse.csc_array((self.nvar, self.nvar))
        cones = [clarabel.PSDTriangleConeT(n) for n in dims]
        sol = clarabel.DefaultSolver(p, self.q, a, b, cones, opts).solve()
        raw = str(sol.status)
        status = STATUS.get(raw, "solver_error")
        x = np.asarray(sol.x, dtype=float) if status in _WITH_SOLUTION else None
        return SdpSolution(status, raw, x, int(sol.iterations), float(sol.solve_time))

    def solve_cvxpy(self, solver: str, verbose: bool = False) -> SdpSolution:
        """Solve the same SDP with another solver through cvxpy (its default settings):
        each cone's ``b - A x`` equals the triangle of a symmetric semidefinite matrix."""
        import cvxpy as cp

        a, b, dims = self.data()
        x = cp.Variable(self.nvar)
        cons, row = [], 0
        for n in dims:
            i, j = _triangle(n)
            w = np.where(i == j, 1.0, np.sqrt(2.0))
            m = cp.Variable((n, n), symmetric=True)
            k = slice(row, row + i.size)
            cons += [cp.multiply(w, m[i, j]) == b[k] - a[k] @ x, m >> 0]
            row += i.size
        prob = cp.Problem(cp.Minimize(self.q @ x), cons)
        prob.solve(solver=solver, verbose=verbose)
        status = str(prob.status)
        ok = status in _WITH_SOLUTION and x.value is not None
        stats = prob.solver_stats
        return SdpSolution(status, status, np.asarray(x.value) if ok else None,
                           int(stats.num_iters or 0), float(stats.solve_time or 0.0))


def _triangle(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Row and column indices of the upper triangle stacked by columns (Clarabel's order)."""
    r, c = np.tril_indices(n)      # lower triangle by rows = the upper one by columns
    return c, r
