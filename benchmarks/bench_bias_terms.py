"""Benchmark: Coriolis/centrifugal term C(q, qd) qd by recursive Newton-Euler vs by
differentiating the Lagrangian, for the planar prototype and the spatial concept.

Lagrangian route: C qd = Mdot qd - 1/2 d(qd^T M qd)/dq, with M from the CRBA and both
derivatives by CasADi AD. Prints SX instruction counts, time per call (Function.buffer,
best of several) and the ratio Lagrangian / RNEA measured in the same run.

Run: python benchmarks/bench_bias_terms.py
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from cdhr_design.models.robots import chain_of
from cdhr_design.params import load_robot


def _time_per_call(fun: ca.Function, args, repeat: int = 20000) -> float:
    buf, trigger = fun.buffer()
    for i, a in enumerate(args):
        buf.set_arg(i, memoryview(np.ascontiguousarray(a, dtype=float)))
    out = np.zeros(fun.size1_out(0) * fun.size2_out(0))
    buf.set_res(0, memoryview(out))
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(repeat):
            trigger()
        best = min(best, (time.perf_counter() - t0) / repeat)
    return best


def main() -> None:
    print(f"{'robot':18s} {'route':22s} {'SX instr.':>10s} {'us/call':>9s} {'ratio':>7s}  "
          "max |difference|")
    for name in ("planar6_ansaldo", "spatial5_concept"):
        chain = chain_of(load_robot(name))
        n = chain.n_q
        q, qd, w = (ca.SX.sym(s, n) for s in ("q", "qd", "w"))
        m = chain.mass_matrix_fn(q)
        mdot_qd = ca.substitute(ca.jtimes(m @ w, q, qd), w, qd)
        lag = mdot_qd - 0.5 * ca.gradient(ca.dot(qd, m @ qd), q)
        f_lag = ca.Function("c_lag", [q, qd], [lag])
        f_rnea = chain.coriolis_fn
        rng = np.random.default_rng(0)
        args = (rng.uniform(-1, 1, n), rng.uniform(-1, 1, n))
        diff = float(np.abs(np.asarray(f_lag(*args)) - np.asarray(f_rnea(*args))).max())
        t_rnea = _time_per_call(f_rnea, args)
        t_lag = _time_per_call(f_lag, args)
        print(f"{name:18s} {'RNEA (coriolis_fn)':22s} {f_rnea.n_instructions():10d} "
              f"{1e6 * t_rnea:9.2f} {1.0:7.2f}")
        print(f"{'':18s} {'Lagrangian by AD':22s} {f_lag.n_instructions():10d} "
              f"{1e6 * t_lag:9.2f} {t_lag / t_rnea:7.2f}  {diff:.1e}")


if __name__ == "__main__":
    main()
