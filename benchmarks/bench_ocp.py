"""Benchmark: the OCP of the six-joint planar6_ansaldo on the manhole task, N = 100.

The kinematic plan of the built-in ``manhole_inspection`` scenario (Fig. 1.2) slowed down
to what the drive can follow (``drive_time_scale``: 7.3 x, 146 s), planned on the elastic
model (four-element cables, reduced DC motor, tanh friction: 30 states, 6 voltages) with
both transcriptions (the intervals on all cores, then on one thread), and with the
cheaper spring cables (24 states) for comparison.
Prints, per run, IPOPT's iterations, the wall time of the solve and of building the NLP
(warm start included), the ratio of the solve time to the baseline measured in the same
run (the collocation transcription), the predicted deviation and the deviation of the
plan executed on the full model; then the agreement of the two transcriptions.
Then the five-joint spatial5_concept on the built-in 3-D task ``manhole_inspection_3d``
(issue 19: N = 100 solved in <= 15 s on 2 cores), collocation, with its ratio to the
planar baseline.
Target: solve < 10 s on 2 cores (planar), <= 15 s (spatial).

Run: python benchmarks/bench_ocp.py
"""

from __future__ import annotations

import time

import numpy as np

from cdhr_design.trajectory import load_scenario, ocp, plan_kinematic

N = 100
TARGET_S = 10.0
SPATIAL_TARGET_S = 15.0


def main() -> None:
    scenario = load_scenario("manhole_inspection")
    plan = plan_kinematic(scenario)
    ref = ocp.tracking_reference(scenario, plan)
    scale = ocp.drive_time_scale(ref)
    ref = ref.time_scaled(scale)
    print(f"manhole_inspection, planar6_ansaldo: {ref.duration:.1f} s ({scale:.2f} x the "
          f"kinematic plan), N = {N} intervals")
    runs = [("collocation", {"method": "collocation"}),
            ("multiple-shooting", {"method": "multiple-shooting"}),
            ("collocation, 1 thread", {"method": "collocation", "threads": 1}),
            ("multiple-shooting, 1 thread", {"method": "multiple-shooting", "threads": 1}),
            ("collocation, spring cables", {"method": "collocation", "cable": "spring"})]
    rows = []
    for label, kw in runs:
        t0 = time.perf_counter()
        try:
            res = ocp.plan_optimal(ref, intervals=N, **kw)
        except ocp.OcpError as exc:
            print(f"{label}: {exc.status} after {time.perf_counter() - t0:.1f} s")
            continue
        rows.append((label, res, res.resimulate()))
    base = rows[0][1]
    print(f"{'run':28s} {'iter':>5s} {'solve [s]':>10s} {'build [s]':>10s} {'x base':>7s} "
          f"{'pred RMS [mm]':>14s} {'full RMS [mm]':>14s} {'target [mm]':>12s} "
          f"{'/ 10 s':>7s}")
    for label, res, full in rows:
        print(f"{label:28s} {res.iterations:5d} {res.time_s:10.2f} {res.build_time_s:10.2f} "
              f"{res.time_s / base.time_s:7.2f} {1e3 * res.rms_deviation:14.3f} "
              f"{1e3 * full.rms_deviation:14.3f} {1e3 * full.target_deviation:12.3f} "
              f"{res.time_s / TARGET_S:7.2f}")
    scenario3 = load_scenario("manhole_inspection_3d")
    plan3 = plan_kinematic(scenario3, "spatial5_concept")
    t0 = time.perf_counter()
    sp = ocp.plan_optimal(scenario3, plan=plan3, intervals=N)
    total = time.perf_counter() - t0
    full = sp.resimulate()
    print(f"spatial5_concept, manhole_inspection_3d ({sp.reference.duration:.1f} s), "
          f"collocation: {sp.iterations} iterations, solve {sp.time_s:.2f} s, build "
          f"{sp.build_time_s:.2f} s, all {total:.2f} s; x planar baseline "
          f"{sp.time_s / base.time_s:.2f}; / {SPATIAL_TARGET_S:.0f} s target "
          f"{sp.time_s / SPATIAL_TARGET_S:.2f}; predicted RMS {1e3 * sp.rms_deviation:.3f} mm,"
          f" on the full model RMS {1e3 * full.rms_deviation:.3f} mm")
    a, b = rows[0][1], rows[1][1]
    print(f"agreement of the transcriptions: objective {a.objective:.6g} vs {b.objective:.6g}"
          f" (rel. {abs(a.objective - b.objective) / a.objective:.1e}), max |dV| = "
          f"{np.max(np.abs(a.u - b.u)):.2e} V, max |d ee| = {np.max(np.abs(a.ee - b.ee)):.2e} m")


if __name__ == "__main__":
    main()
