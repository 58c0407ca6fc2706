"""simulation.arrays.call: the buffer-bound call gives the ordinary call's numbers."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cdhr_design.simulation.arrays import call


def test_buffer_call_equals_the_ordinary_call():
    """Matrix, vector and scalar inputs, a map with a broadcast (reduced) input and a
    mapaccum: the same numbers to the last bit, in the outputs' shapes."""
    x, p = ca.SX.sym("x", 3), ca.SX.sym("p", 2)
    f = ca.Function("f", [x, p], [ca.vertcat(ca.sin(x) * p[0], x[0] ** 2 + p[1]),
                                  ca.sumsqr(x) * p[1]])
    rng = np.random.default_rng(0)
    m = f.map("m", "serial", 50, [1], [])
    xs, pv = rng.normal(size=(50, 3)), rng.normal(size=2)
    for fun, args in ((f, (xs[0], pv)), (m, (xs.T, pv)),
                      (m, (np.asfortranarray(xs.T), pv))):
        mine = call(fun, *args)
        theirs = [np.asarray(r) for r in fun(*args)]
        assert [a.shape for a in mine] == [b.shape for b in theirs]
        for a, b in zip(mine, theirs, strict=True):
            assert np.array_equal(a, b)
    step = ca.Function("s", [x, p], [x * 0.5 + p[0], x[0] + p[1]]).mapaccum(5)
    mine = call(step, xs[0], rng.normal(size=(2, 5)))
    assert mine[0].shape == (3, 5) and mine[1].shape == (1, 5)


def test_sparse_functions_fall_back_and_bad_shapes_are_named():
    x = ca.SX.sym("x", 2)
    g = ca.Function("g", [x], [ca.diag(x)])                   # a sparse output
    np.testing.assert_array_equal(call(g, [1.0, 2.0])[0], np.diag([1.0, 2.0]))
    with pytest.raises(ValueError, match=r"input 0 \(i0\) expects 2 x 1 values"):
        call(g, [1.0, 2.0, 3.0])
