"""Wall time of the whole-arm design (issue 14: ``cdhr synth arm`` on the manhole scenario
in <= 2 min on 2 cores), split by stage, with the per-joint designs of chapter 3 (the
start, measured in the same run) as the baseline each stage is a ratio of.

    python benchmarks/bench_arm.py [--robot planar6_ansaldo] [--scenario manhole_inspection]

Nothing here is asserted by a test (no test asserts a wall-clock time).
"""

from __future__ import annotations

import argparse
import time

TARGET_S = 120.0


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="planar6_ansaldo")
    ap.add_argument("--scenario", default="manhole_inspection")
    args = ap.parse_args(argv)

    stamps: list[tuple[str, float]] = []
    t0 = time.perf_counter()

    def progress(msg: str) -> None:
        if "iteration" not in msg:
            stamps.append((msg, time.perf_counter() - t0))

    from cdhr_design.trajectory import load_scenario, plan_kinematic
    from cdhr_design.validation.arm import arm_design, design_poses

    scenario = load_scenario(args.scenario)
    plan = plan_kinematic(scenario, args.robot)
    poses = design_poses(plan.poses(11), scenario.q_min, scenario.q_max, 8)
    t_plan = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = arm_design(args.robot, poses, q_limits=(scenario.q_min, scenario.q_max),
                     progress=progress)
    total = time.perf_counter() - t0
    marks = [t for _, t in stamps] + [total]
    base = marks[1] - marks[0]                 # the per-joint designs (first stage)
    print(f"{args.robot}, {args.scenario}: {len(res.poses)} design poses, "
          f"{len(res.labels)} models; kinematic plan {t_plan:.1f} s (before)")
    print(f"{'stage (the message that starts it)':60s} {'time [s]':>9s} {'x per-joint':>12s}")
    for (msg, a), b in zip(stamps, marks[1:], strict=True):
        print(f"{msg.strip()[:60]:60s} {b - a:9.1f} {(b - a) / base:12.2f}")
    print(f"{'total (arm_design)':60s} {total:9.1f} {total / base:12.2f}")
    print(f"with the plan: {total + t_plan:.0f} s against the {TARGET_S:.0f} s target: "
          f"{'met' if total + t_plan <= TARGET_S else 'MISSED'}")
    print("design " + ("PASSED" if res.passed else "not met: " + "; ".join(res.failing)))


if __name__ == "__main__":
    main()
