"""CasADi Callbacks that evaluate a function once per point: IPOPT asks at every point for
the constraints, then for their Jacobian (with the constraints again) and the Hessian, and
each would repeat the function's work. :class:`Kept` keeps the last point's result;
:class:`KeptJacobian` is the Jacobian of a kept function, itself kept. Used by both
transcriptions (:mod:`.shooting`, :mod:`.blockjac`)."""

from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["Kept", "KeptJacobian"]


def _key(args) -> bytes:
    return b"".join(np.asarray(a, float).tobytes() for a in args)


class Kept(ca.Callback):
    """A CasADi Callback evaluating ``fun`` and keeping the result of its last point."""

    def __init__(self, name: str, fun: ca.Function, counts: dict, tag: str):
        ca.Callback.__init__(self)
        self.fun = fun
        self.counts = counts
        self.tag = tag
        self._last: tuple[bytes, list] | None = None
        self._children: list = []
        self.construct(name, {})

    def get_n_in(self):
        return self.fun.n_in()

    def get_n_out(self):
        return self.fun.n_out()

    def get_sparsity_in(self, i):
        return self.fun.sparsity_in(i)

    def get_sparsity_out(self, i):
        return self.fun.sparsity_out(i)

    def get_name_in(self, i):
        return self.fun.name_in(i)

    def get_name_out(self, i):
        return self.fun.name_out(i)

    def eval(self, arg):
        key = _key(arg[: self._n_key()])
        if self._last is not None and self._last[0] == key:
            self.counts[self.tag + "_kept"] += 1
            return self._last[1]
        self.counts[self.tag] += 1
        out = self.fun.call(arg)
        self._last = (key, out)
        return out

    def _n_key(self) -> int:
        return self.fun.n_in()

    def has_jac_sparsity(self, oind, iind):
        return True

    def get_jac_sparsity(self, oind, iind, symmetric):
        return self.fun.jac_sparsity(oind, iind)


class KeptJacobian(Kept):
    """The Jacobian of a kept function, itself kept; keyed by the point only (its
    nominal-output inputs follow from the point)."""

    def __init__(self, name: str, fun: ca.Function, n_point: int, counts: dict):
        self.n_point = n_point
        super().__init__(name, fun, counts, "jacobian")

    def _n_key(self) -> int:
        return self.n_point

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        return self.fun.jacobian()
