"""CasADi Functions called on numpy arrays without converting through DM.

``np.asarray(f(x))`` passes every value through CasADi's DM type and a Python list on
the way back: for the outputs of a long run (40 x 6841 values) that is 18 ms of
conversion around 4 ms of evaluation.  :func:`call` binds the arrays' memory to the
Function instead (CasADi's ``Function.buffer``: the inputs read and the outputs written
in place, column-major), and falls back to the ordinary call where that does not apply
(a sparse input or output).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["call"]


def call(fun: ca.Function, *args) -> tuple[np.ndarray, ...]:
    """The outputs of ``fun`` at ``args`` as dense (size1, size2) numpy arrays.

    Parameters
    ----------
    fun : casadi.Function with dense inputs and outputs (else the ordinary call is used)
    args : one array-like per input, of the input's shape (a scalar or a vector may be
        given flat)

    Returns
    -------
    tuple of numpy.ndarray, one per output, of the output's shape
    """
    if len(args) != fun.n_in():
        raise ValueError(f"{fun.name()}: {fun.n_in()} inputs expected, got {len(args)}")
    arrays = [np.asarray(a, dtype=float) for a in args]
    for i, arr in enumerate(arrays):
        r1, r2 = fun.size_in(i)
        if arr.size != r1 * r2:
            raise ValueError(f"{fun.name()}: input {i} ({fun.name_in(i)}) expects "
                             f"{r1} x {r2} values, got shape {arr.shape}")
    dense = all(fun.sparsity_in(i).is_dense() for i in range(fun.n_in())) and \
        all(fun.sparsity_out(i).is_dense() for i in range(fun.n_out()))
    if not dense:
        out = fun(*[a.reshape(fun.size_in(i), order="C" if a.ndim == 2 else "F")
                    for i, a in enumerate(arrays)])
        return tuple(np.asarray(r, float).reshape(fun.size_out(i))
                     for i, r in enumerate(_as_list(out)))
    buf, evaluate = fun.buffer()
    keep = []                       # the bound arrays live until the evaluation is done
    for i, arr in enumerate(arrays):
        shape = fun.size_in(i)
        # column-major: the transpose of a C-ordered (size2, size1) array
        col = np.ascontiguousarray(arr.reshape(shape).T) if arr.ndim == 2 else \
            np.ascontiguousarray(arr.reshape(-1))
        keep.append(col)
        if col.size:
            buf.set_arg(i, memoryview(col.reshape(-1)))
    outs = []
    for i in range(fun.n_out()):
        r1, r2 = fun.size_out(i)
        res = np.empty((r2, r1))
        outs.append(res)
        if res.size:
            buf.set_res(i, memoryview(res.reshape(-1)))
    evaluate()
    return tuple(r.T for r in outs)


def _as_list(out):
    return list(out) if isinstance(out, (tuple, list)) else [out]
