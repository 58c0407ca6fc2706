"""Benchmark: the default robot eq. (2.40) from bond graphs against the hand-written build.

Issue 18's targets: building ``planar6_ansaldo`` with
:func:`~cdhr_design.models.bondgraph.robot.robot_from_bond_graphs` costs no more than 2x
``robots.build`` (the baseline, measured in the same run), and the generated equations
evaluate as fast (CasADi instructions of f(x, u) and the time of one interpreted call,
and of its state Jacobian). Each figure is the best of REPEATS runs of LOOPS builds or
calls (CPU time of this process: the machine is shared, wall times vary by 2x). The chain
of rigid bodies is cached by both builds alike (``robots.chain_of``).

Run: python benchmarks/bench_bondgraph.py
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from cdhr_design import params
from cdhr_design.models import robots
from cdhr_design.models.bondgraph.robot import robot_from_bond_graphs

ROBOT = "planar6_ansaldo"
BUILD_TARGET = 2.0         # bond-graph build / hand-written build
EVAL_TARGET = 1.1          # bond-graph evaluation / hand-written evaluation
REPEATS, LOOPS, CALLS = 5, 10, 5000


def _best(fn, loops: int) -> float:
    """Best over REPEATS of the mean CPU time of ``loops`` calls of ``fn`` [s]."""
    times = []
    for _ in range(REPEATS):
        t0 = time.process_time()
        for _ in range(loops):
            fn()
        times.append((time.process_time() - t0) / loops)
    return min(times)


def main() -> None:
    robot = params.load_robot(ROBOT)
    hand, graph = robots.build(robot), robot_from_bond_graphs(robot)   # warm the caches
    print(f"{ROBOT}: {hand.nx} states, {hand.nu} inputs; best of {REPEATS} x {LOOPS} "
          "builds, CPU time")
    t_hand = _best(lambda: robots.build(robot), LOOPS)
    t_graph = _best(lambda: robot_from_bond_graphs(robot), LOOPS)
    print(f"{'build':28s} {'hand-written [ms]':>18s} {'bond graphs [ms]':>17s} "
          f"{'ratio':>7s} {'target':>7s}")
    print(f"{'model (robots.build)':28s} {t_hand * 1e3:18.1f} {t_graph * 1e3:17.1f} "
          f"{t_graph / t_hand:7.2f} {BUILD_TARGET:7.1f}")
    x = robots.state_at(hand) + np.random.default_rng(0).normal(size=hand.nx) * 1e-4
    u = np.full(hand.nu, 3.0)
    print(f"\n{'evaluation':28s} {'hand-written':>18s} {'bond graphs':>17s} "
          f"{'ratio':>7s} {'target':>7s}")
    for label, make in (
            ("f(x, u)", lambda s: ca.Function("f", [s.x, s.u], [s.xdot])),
            ("df/dx", lambda s: ca.Function("A", [s.x, s.u],
                                            [ca.jacobian(s.xdot, s.x)]))):
        fh, fg = make(hand), make(graph)
        n_h, n_g = fh.n_instructions(), fg.n_instructions()
        e_h = _best(lambda f=fh: f(x, u), CALLS)
        e_g = _best(lambda f=fg: f(x, u), CALLS)
        print(f"{label + ' instructions':28s} {n_h:18d} {n_g:17d} {n_g / n_h:7.2f} "
              f"{EVAL_TARGET:7.1f}")
        print(f"{label + ' call [us]':28s} {e_h * 1e6:18.1f} {e_g * 1e6:17.1f} "
              f"{e_g / e_h:7.2f} {EVAL_TARGET:7.1f}")
    dev = np.max(np.abs(np.asarray(graph.rhs(x, u)) - np.asarray(hand.rhs(x, u))))
    print(f"\nsame model: max |f_graph - f_hand| = {dev:.1e} at a random state (same state "
          "order, tests/models/test_bondgraph_robot.py)")


if __name__ == "__main__":
    main()
