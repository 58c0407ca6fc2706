"""Benchmark: forward dynamics of the planar prototype, CasADi ``aba_fn`` vs pinocchio ABA.

Run on demand (not part of the test suite)::

    /work/venv/bin/python benchmarks/bench_forward_dynamics.py

It times, per call and against ``pinocchio.aba`` measured in the same run:

* ``pinocchio.aba`` called from a Python loop,
* ``Chain.aba_fn`` called from Python (CasADi SX virtual machine),
* ``aba_fn`` generated to C, compiled with ``gcc -O3 -shared -fPIC`` and loaded with
  ``ca.external`` (called from Python),
* each CasADi call three ways: NumPy arguments (CasADi converts them, which dominates), ``DM``
  arguments converted beforehand, and ``Function.buffer`` (zero-copy on NumPy memory, the
  closest to the raw evaluation cost),
* batched evaluation over N configurations with ``Function.map`` (SX VM, compiled serial and
  compiled with threads) vs a pinocchio Python loop over the same N,
* CRBA + solve (``mass_matrix_fn`` and a symbolic LDL^T, and the NumPy route) vs ``aba_fn``.

Every time is the best of several repeats (``time.perf_counter``).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Callable

import casadi as ca
import numpy as np

try:
    import pinocchio as pin
except ImportError:
    raise SystemExit("bench_forward_dynamics needs pinocchio: pip install '.[test]' "
                     "(package pin)") from None

from cdhr_design.models.multibody import Chain, spd_solve
from cdhr_design.models.robots import chain_of
from cdhr_design.params import load_robot

N_BATCH = 10_000
REPEATS = 7


def _planar_prototype() -> Chain:
    """The chain of the built-in planar6_ansaldo parameter set (modified DH)."""
    return chain_of(load_robot("planar6_ansaldo"))


def _pinocchio_model(chain: Chain) -> pin.Model:
    """Equivalent pinocchio model of a modified-DH chain with identity joint map."""
    assert chain.convention == "modified" and chain.aba_is_articulated
    model = pin.Model()
    model.gravity.linear = chain.gravity
    parent = 0
    for i, (a, alpha, d, _) in enumerate(chain.dh):
        rot = pin.utils.rotate("x", alpha)
        placement = pin.SE3(rot, rot @ np.array([a, 0.0, 0.0]) + rot @ np.array([0.0, 0.0, d]))
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"j{i}")
        body = pin.Inertia(float(chain.mass[i]), chain.com[i], chain.inertia[i])
        model.appendBodyToJoint(jid, body, pin.SE3.Identity())
        parent = jid
    return model


def _best(fn: Callable[[], object], calls: int) -> float:
    """Best per-call time (s) of ``fn`` over ``REPEATS`` loops of ``calls`` calls."""
    best = np.inf
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - t0) / calls)
    return best


def _best_batch(fn: Callable[[], object], n: int, repeats: int = REPEATS) -> float:
    """Best per-configuration time (s) of one batched call ``fn`` over ``n`` configurations."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def _buffered(fn: ca.Function, *args: np.ndarray) -> Callable[[], object]:
    """Zero-copy evaluation of ``fn`` on fixed NumPy buffers (``Function.buffer``)."""
    buf, evaluate = fn.buffer()
    arrays = [np.ascontiguousarray(a, dtype=float) for a in args]
    out = np.zeros(fn.nnz_out(0))
    for k, a in enumerate(arrays):
        buf.set_arg(k, memoryview(a))
    buf.set_res(0, memoryview(out))
    evaluate()
    assert np.allclose(out, np.array(fn(*args)).ravel(), rtol=0.0, atol=1e-12)
    evaluate.keep = (buf, arrays, out)  # keep the buffers alive with the closure
    return evaluate


def _compile(fn: ca.Function, workdir: str) -> ca.Function:
    """Generate C for ``fn``, compile it with gcc -O3 and load it with ``ca.external``."""
    c_name = f"{fn.name()}.c"
    cwd = os.getcwd()
    try:
        os.chdir(workdir)
        fn.generate(c_name, {"with_header": False})
    finally:
        os.chdir(cwd)
    so_path = os.path.join(workdir, f"lib{fn.name()}.so")
    subprocess.run(
        ["gcc", "-O3", "-shared", "-fPIC", "-o", so_path, os.path.join(workdir, c_name), "-lm"],
        check=True,
    )
    return ca.external(fn.name(), so_path)


def main() -> None:
    """Run the benchmark and print the table."""
    t_build = time.perf_counter()
    chain = _planar_prototype()
    t_build = time.perf_counter() - t_build
    model = _pinocchio_model(chain)
    data = model.createData()
    n = chain.n_q
    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi, np.pi, n)
    qd = rng.uniform(-2.0, 2.0, n)
    tau = rng.uniform(-20.0, 20.0, n)
    qs = rng.uniform(-np.pi, np.pi, (N_BATCH, n))
    qds = rng.uniform(-2.0, 2.0, (N_BATCH, n))
    taus = rng.uniform(-20.0, 20.0, (N_BATCH, n))

    # CRBA + symbolic LDL^T in one SX Function (the route used for coupled joint maps)
    q_s, qd_s, tau_s = (ca.SX.sym(name, n) for name in ("q", "qd", "tau"))
    rhs = tau_s - chain.coriolis_fn(q_s, qd_s) - chain.gravity_fn(q_s)
    crba_ldl = ca.Function(
        "chain_crba_ldl",
        [q_s, qd_s, tau_s],
        [spd_solve(chain.mass_matrix_fn(q_s), rhs)],
        ["q", "qd", "tau"],
        ["qdd"],
    )

    ref = pin.aba(model, data, q, qd, tau).copy()
    err_aba = np.max(np.abs(np.array(chain.aba_fn(q, qd, tau)).ravel() - ref))
    err_ldl = np.max(np.abs(np.array(crba_ldl(q, qd, tau)).ravel() - ref))

    q_dm, qd_dm, tau_dm = ca.DM(q), ca.DM(qd), ca.DM(tau)
    rows: list[tuple[str, float]] = []
    calls = 20_000
    t_pin = _best(lambda: pin.aba(model, data, q, qd, tau), calls)
    rows.append(("pinocchio.aba, Python loop", t_pin))
    for tag, fn in (("aba_fn", chain.aba_fn), ("crba+LDL", crba_ldl)):
        rows.append((f"{tag} (SX VM), numpy args", _best(lambda f=fn: f(q, qd, tau), calls // 4)))
        rows.append(
            (f"{tag} (SX VM), DM args", _best(lambda f=fn: f(q_dm, qd_dm, tau_dm), calls // 4))
        )
        rows.append((f"{tag} (SX VM), Function.buffer", _best(_buffered(fn, q, qd, tau), calls)))

    def numpy_route() -> np.ndarray:
        m = np.array(chain.mass_matrix_fn(q))
        h = np.array(chain.coriolis_fn(q, qd) + chain.gravity_fn(q)).ravel()
        return np.linalg.solve(m, tau - h)

    rows.append(("mass_matrix_fn+C+g (VM) + np.solve", _best(numpy_route, calls // 4)))

    def pin_crba_route() -> np.ndarray:
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        return np.linalg.solve(m, tau - pin.nonLinearEffects(model, data, q, qd))

    rows.append(("pinocchio crba+nle + np.solve", _best(pin_crba_route, calls // 4)))

    workdir = tempfile.mkdtemp(prefix="cdhr_bench_")
    try:
        t_cc = time.perf_counter()
        aba_c = _compile(chain.aba_fn, workdir)
        ldl_c = _compile(crba_ldl, workdir)
        t_cc = time.perf_counter() - t_cc
        err_c = np.max(np.abs(np.array(aba_c(q, qd, tau)).ravel() - ref))
        for tag, fn in (("aba_fn", aba_c), ("crba+LDL", ldl_c)):
            rows.append(
                (f"{tag} compiled C, numpy args", _best(lambda f=fn: f(q, qd, tau), calls // 4))
            )
            rows.append(
                (f"{tag} compiled C, DM args", _best(lambda f=fn: f(q_dm, qd_dm, tau_dm), calls))
            )
            rows.append(
                (f"{tag} compiled C, Function.buffer", _best(_buffered(fn, q, qd, tau), calls))
            )

        # batched over N configurations
        def pin_loop() -> None:
            for k in range(N_BATCH):
                pin.aba(model, data, qs[k], qds[k], taus[k])

        t_pin_loop = _best_batch(pin_loop, N_BATCH, repeats=5)
        qs_t, qds_t, taus_t = (ca.DM(x.T) for x in (qs, qds, taus))
        batch = [
            ("pinocchio.aba, Python loop over N", t_pin_loop),
            ("aba_fn.map(N) (SX VM)", chain.aba_fn.map(N_BATCH)),
            ("aba_fn compiled .map(N) serial", aba_c.map(N_BATCH)),
            ("aba_fn compiled .map(N) thread x2", aba_c.map(N_BATCH, "thread", 2)),
            ("crba+LDL compiled .map(N) serial", ldl_c.map(N_BATCH)),
        ]
        batch_rows: list[tuple[str, float]] = [batch[0]]
        for label, fmap in batch[1:]:
            out = np.array(fmap(qs_t, qds_t, taus_t))
            check = pin.aba(model, data, qs[-1], qds[-1], taus[-1])
            assert np.max(np.abs(out[:, -1] - check)) < 1e-9
            batch_rows.append((label, _best_batch(lambda f=fmap: f(qs_t, qds_t, taus_t), N_BATCH)))
    finally:
        shutil.rmtree(workdir, ignore_errors=True)

    print(
        f"planar prototype: n_q = {n}, chain build {t_build * 1e3:.0f} ms, "
        f"gcc -O3 of two functions {t_cc:.1f} s"
    )
    print(
        f"SX instructions: aba_fn {chain.aba_fn.n_instructions()}, "
        f"crba+LDL {crba_ldl.n_instructions()}, mass_matrix_fn "
        f"{chain.mass_matrix_fn.n_instructions()}"
    )
    print(
        f"max |qdd - pinocchio.aba|: aba_fn {err_aba:.1e}, compiled {err_c:.1e}, "
        f"crba+LDL {err_ldl:.1e} rad/s^2"
    )
    print()
    header = f"{f'single call (best of {REPEATS})':<40} {'us/call':>10} {'x pin.aba':>10}"
    print(header)
    print("-" * len(header))
    for label, t in rows:
        print(f"{label:<40} {t * 1e6:>10.2f} {t / t_pin:>10.2f}")
    print()
    header = f"{f'batched, N = {N_BATCH}':<40} {'us/conf':>10} {'x pin loop':>10}"
    print(header)
    print("-" * len(header))
    for label, t in batch_rows:
        print(f"{label:<40} {t * 1e6:>10.3f} {t / t_pin_loop:>10.3f}")


if __name__ == "__main__":
    main()
