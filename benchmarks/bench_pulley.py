"""Benchmark: convex pulley design (4.36) solve time against grid size and polynomial order.

For the generic-torque example (Table 4.3, pulley 2) the convex program is built and solved
(cvxpy + Clarabel) on grids of n = 300 ... 1e5 design angles and orders m = 5, 10, 20,
with both strategies of :func:`cdhr_design.pulley.convex_moment_arm`:

* ``full``: every grid constraint handed to Clarabel at once;
* ``cutting_plane``: solve on a subset, add the violated grid points, repeat (the default
  ``auto`` uses it above 1000 angles; same optimum).

Printed per case: wall time of build + solve (best of several runs), Clarabel's own time,
interior-point iterations, cutting-plane rounds and constrained points, and the ratio to
the n = 300 time of the same strategy and order measured in this run, next to the ratio
n / 300 that linear growth would give. Targets: n = 300 under 50 ms, growth close to
linear. Timings on a shared machine vary by up to 2x between runs.

Run: python benchmarks/bench_pulley.py [--quick]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from cdhr_design.pulley import convex_moment_arm, load_spec, split_torque

GRIDS = (300, 1_000, 3_000, 10_000, 30_000, 100_000)
ORDERS = (5, 10, 20)


def _case(spec, sub, n: int, order: int, strategy: str, repeat: int):
    th = np.linspace(spec.theta_i, spec.theta_f, n)
    tau = sub(th)
    best, info_best = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        _, info = convex_moment_arm(th, tau, stiffness=spec.stiffness,
                                    initial_elongation=spec.initial_elongation,
                                    insertion_length=spec.insertion_length, order=order,
                                    min_moment_arm=spec.moment_arm_floor, strategy=strategy)
        dt = time.perf_counter() - t0
        if dt < best:
            best, info_best = dt, info
    return best, info_best


def main() -> None:
    """Print the timing table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="grids up to 1e4 only")
    args = ap.parse_args()
    grids = tuple(n for n in GRIDS if not args.quick or n <= 10_000)
    spec = load_spec("generic")
    sub = split_torque(spec).subs[1]
    _case(spec, sub, 300, 5, "full", 2)                      # warm up cvxpy / Clarabel
    print(f"{'strategy':>13s} {'order':>5s} {'n':>7s} {'wall [ms]':>10s} {'Clarabel [ms]':>13s} "
          f"{'iter':>5s} {'rounds':>6s} {'points':>7s} {'ratio':>7s} {'n/300':>7s}")
    for strategy, orders in (("full", (5,)), ("cutting_plane", ORDERS)):
        for order in orders:
            base = None
            for n in grids:
                repeat = 7 if n <= 3_000 else 3 if n <= 30_000 else 1
                wall, info = _case(spec, sub, n, order, strategy, repeat)
                base = wall if base is None else base
                print(f"{strategy:>13s} {order:5d} {n:7d} {1e3 * wall:10.1f} "
                      f"{1e3 * info.solver_time_s:13.1f} {info.iterations:5d} {info.rounds:6d} "
                      f"{info.constrained_points:7d} {wall / base:7.2f} {n / 300:7.1f}")
    wall300, _ = _case(spec, sub, 300, 5, "auto", 7)
    print(f"default (auto), n = 300, m = 5: {1e3 * wall300:.1f} ms (target < 50 ms: "
          f"{'met' if wall300 < 0.05 else 'NOT met'})")


if __name__ == "__main__":
    main()
