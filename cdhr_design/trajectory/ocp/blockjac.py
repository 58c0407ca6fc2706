"""An interval function mapped over the grid whose Jacobian is assembled from the interval's
own SX Jacobian (block diagonal over the intervals), for the collocation transcription.

CasADi differentiates a mapped function inside the NLP's expression graph by forward or
reverse sweeps with seed directions from a colouring of the constraint Jacobian. The
continuity rows couple neighbouring nodes, so the colouring needs about twice an
interval's inputs as directions (about 220 for the five-joint spatial robot), and every
direction sweeps all intervals: on that robot 0.8-0.9 s per constraint Jacobian at
N = 100, against 0.09 s for the same Jacobian from each interval's own SX Jacobian (one
evaluation per interval, with its sparsity and shared subexpressions). :class:`BlockMap`
is a Callback whose Jacobian is the second: the interval's Jacobian blocks mapped over the
grid and placed on the block diagonal. Both are kept per point (:mod:`.kept`). Higher
derivatives (the exact Hessian) are CasADi's symbolic ones of that assembly.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca

from .kept import Kept, KeptJacobian

__all__ = ["BlockMap"]


class BlockMap(Kept):
    """``fint`` over ``n`` intervals: inputs (the variable ones) side by side, one interval
    per block of columns; the constant inputs (``constants``, (rows, n cols) each) fixed.

    Parameters
    ----------
    name : str
    fint : casadi.Function (SX)
        One interval: its first ``len(fint.sx_in()) - len(constants)`` inputs are the
        variables, the rest constant data of the interval.
    n : int
        Number of intervals.
    constants : sequence of casadi.DM
        The constant inputs of all intervals, each (rows, n x its columns).
    threads : int
        Threads evaluating the intervals (CasADi's thread map); 1: serial.
    """

    def __init__(self, name: str, fint: ca.Function, n: int, constants: Sequence,
                 threads: int = 1):
        n = int(n)
        n_var = fint.n_in() - len(constants)
        sx_in = fint.sx_in()
        outs = fint.call(sx_in)
        blocks = [ca.jacobian(ca.vec(o), ca.vec(v)) for o in outs for v in sx_in[:n_var]]
        fjac = ca.Function(f"{fint.name()}_blocks", sx_in, blocks)

        def mapped(f):
            return f.map(n, "thread", int(threads)) if threads > 1 else f.map(n)

        args = [ca.MX.sym(fint.name_in(i), fint.size1_in(i), n * fint.size2_in(i))
                for i in range(n_var)]
        consts = [ca.DM(c) for c in constants]
        fun = ca.Function(name, args, mapped(fint)(*args, *consts),
                          [fint.name_in(i) for i in range(n_var)],
                          [fint.name_out(i) for i in range(fint.n_out())])
        self._n = n
        self._jac_args = (args, consts, mapped(fjac), n_var)
        counts = {"function": 0, "function_kept": 0, "jacobian": 0, "jacobian_kept": 0}
        super().__init__(name, fun, counts, "function")

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        args, consts, fjac, n_var = self._jac_args
        fun, n = self.fun, self._n
        nominal = [ca.MX.sym(f"out_{o}", fun.sparsity_out(o)) for o in range(fun.n_out())]
        per = fjac(*args, *consts)
        per = list(per) if isinstance(per, list | tuple) else [per]
        jacs = []
        for o in range(fun.n_out()):
            for i in range(n_var):
                block = per[o * n_var + i]                  # (rows, n x cols) side by side
                whole = ca.diagcat(*ca.horzsplit(block, block.size2() // n))
                jacs.append(ca.project(whole, fun.jac_sparsity(o, i)))
        jf = ca.Function(name, args + nominal, jacs, inames, onames, opts)
        kept = KeptJacobian(name, jf, n_var, self.counts)
        self._children.append(kept)   # CasADi holds a reference only to the C++ side
        return kept
