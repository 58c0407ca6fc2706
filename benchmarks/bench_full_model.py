"""Benchmark: the full six-joint model 2.40 of planar6_ansaldo simulated for 10 s.

Four-element cables, full DC motors, screw-nut friction (Karnopp form of 2.22, the form
the simulator uses), voltage steps on two actuators from the rest pose. Prints the
real-time factor (simulated / wall time) of CVODES on the interpreted CasADi model and
on the C-compiled model (integrators cached: the first run builds and compiles them, its
time is shown separately), and of scipy's BDF on the same model as the baseline measured
in the same run. Target: >= 300x real time.

Run: python benchmarks/bench_full_model.py
"""

from __future__ import annotations

import time

import numpy as np

from cdhr_design.models import robots
from cdhr_design.report.compute import rest_state
from cdhr_design.simulation import simulate

T_FINAL = 10.0
TARGET = 300.0
REPEATS = 5          # best of: the machine is shared, single timings vary by 2x


def _inputs(t: float) -> np.ndarray:
    u = np.zeros(6)
    if t >= 0.5:
        u[5] = 12.0
        u[0] = -6.0
    if t >= 6.0:
        u[5] = 0.0
    return u


def main() -> None:
    sys_ = robots.build("planar6_ansaldo", friction_law="karnopp")
    x0 = rest_state(sys_, [-np.pi / 2, 0, 0, 0, 0, 0])
    print(f"planar6_ansaldo full model: {sys_.nx} states, {T_FINAL:g} s simulated, "
          "200 Hz zero-order hold, rtol 1e-6")
    rows = []
    for label, kw in (("cvodes, interpreted", dict(method="cvodes")),
                      ("cvodes, compiled C", dict(method="cvodes", compile_c=True))):
        t0 = time.perf_counter()
        simulate(sys_, T_FINAL, x0=x0, inputs=_inputs, rtol=1e-6, atol=1e-9, **kw)  # set-up
        setup = time.perf_counter() - t0
        runs = [simulate(sys_, T_FINAL, x0=x0, inputs=_inputs, rtol=1e-6, atol=1e-9, **kw)
                for _ in range(REPEATS)]
        r = min(runs, key=lambda run: run.wall_time)
        rows.append((label, r.wall_time, setup, r))
    t0 = time.perf_counter()
    base = simulate(sys_, 2.0, x0=x0, inputs=_inputs, method="bdf", rtol=1e-6, atol=1e-9)
    base_wall = (time.perf_counter() - t0) * T_FINAL / 2.0
    print(f"best of {REPEATS} runs")
    print(f"{'method':24s} {'integration [s]':>16s} {'first run [s]':>16s} "
          f"{'x real time':>12s} {'x scipy BDF':>12s} {'vs target':>10s}")
    for label, wall, total, _r in rows:
        rtf = T_FINAL / wall
        print(f"{label:24s} {wall:16.4f} {total:16.4f} {rtf:12.1f} {base_wall / wall:12.1f} "
              f"{rtf / TARGET:10.2f}")
    print(f"{'scipy BDF (2 s, scaled)':24s} {base_wall:16.4f} {'':>16s} "
          f"{T_FINAL / base_wall:12.1f} {1.0:12.1f}")
    q_ref = rows[0][3].output("chain.q")[400]
    dq = np.abs(base.output("chain.q")[400] - q_ref).max()
    print(f"agreement at t = 2 s, cvodes vs scipy BDF: max |dq| = {dq:.2e} rad")


if __name__ == "__main__":
    main()
