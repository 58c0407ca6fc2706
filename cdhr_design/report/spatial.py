"""The report's section on the spatial robot of chapter 5 (issue 19): its model and modes,
the gear-joint bench's friction identified from its logs, the 3-D plan of the built-in
inspection task with its clearances, and (full report) the optimal plan on the elastic
model and its closed-loop replay by the whole-arm cascade designed along that path.

:func:`spatial_section` computes it; :mod:`cdhr_design.report.spatial_html` writes it.
Everything in :class:`SpatialSection` is plain data (numbers, arrays, result objects of
the parameter and planning layers), so the section runs in the report's side process and
its result is kept by the result cache.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: the spatial robot and its built-in 3-D task
ROBOT = "spatial5_concept"
SCENARIO = "manhole_inspection_3d"
#: poses along the path and across the limits of the whole-arm design (full report)
ARM_PATH_POSES, ARM_GRID_POSES = 11, 8


@dataclass(frozen=True, eq=False)
class SpatialSection:
    """What the spatial-robot section shows.

    Attributes
    ----------
    robot : the parameter set (:class:`~cdhr_design.params.Robot`)
    states : number of states of the full model (eq. (2.40))
    rest_q : (n,) rest pose [rad]
    modes : (frequency [Hz], damping ratio [-]) of the least damped oscillatory modes at rest
    bench : :class:`~cdhr_design.analysis.gear_joint.BenchComparison` (the bench of 5.2.2)
    feedforward : :class:`~cdhr_design.analysis.gear_joint_feedforward.FeedforwardComparison`
        or None (fast report)
    plan : the kinematic plan (:class:`~cdhr_design.trajectory.KinematicPlan`)
    clearance : its independent clearance check (:class:`~cdhr_design.trajectory.
        clearance.ClearanceCheck`)
    ocp : dict of the optimal plan's figures (iterations, solve time [s], deviations [m])
        or None
    replay_clearance : clearance check of the OCP plan executed open loop, or None
    closed_loop : the whole-arm cascade's replay (:class:`~cdhr_design.trajectory.
        closed_loop.ClosedLoopReplay`), or None
    arm : the whole-arm design's summary (``passed``, least damping, failing lines) or None
    timings : seconds per part
    fast : the quick form (no feed-forward sweep, no OCP, no closed loop)
    """

    robot: Any
    states: int
    rest_q: np.ndarray
    modes: tuple[tuple[float, float], ...]
    bench: Any
    plan: Any
    clearance: Any
    feedforward: Any = None
    ocp: dict | None = None
    replay_clearance: Any = None
    closed_loop: Any = None
    arm: dict | None = None
    timings: dict = field(default_factory=dict)
    fast: bool = True

    def to_dict(self) -> dict[str, Any]:
        """The section's figures for summary.json (SI units in the key names)."""
        b = self.bench
        out = {"robot": self.robot.name, "states": self.states,
               "rest_pose_rad": np.asarray(self.rest_q).tolist(),
               "modes": [{"frequency_Hz": f, "damping": z} for f, z in self.modes],
               "bench": {"force_rms_N": np.asarray(b.rms_error).tolist(),
                         "coverage_95": np.asarray(b.coverage).tolist(),
                         "t_shift_s": np.asarray(b.t_shift).tolist(),
                         "share_harmonic": float(b.share_harmonic),
                         "share_bushing": float(b.share_bushing)},
               "plan": {"passed": bool(self.plan.passed),
                        "checkpoint_distance_m": {c.name: float(c.distance)
                                                  for c in self.plan.checkpoints},
                        "independent_clearance_m": self.clearance.min_clearance},
               "timings_s": dict(self.timings), "fast": self.fast}
        if self.feedforward is not None:
            out["feedforward_ratio"] = float(self.feedforward.ratio)
        if self.ocp is not None:
            out["ocp"] = dict(self.ocp)
        if self.closed_loop is not None:
            out["closed_loop"] = self.closed_loop.to_dict()
        if self.arm is not None:
            out["arm_design"] = self.arm
        return out


def _modes(robot) -> tuple[np.ndarray, int, tuple[tuple[float, float], ...]]:
    from ..analysis.spatial import rest_pose

    rest = rest_pose(robot)
    osc = [m for m in rest.modes.modes if m.oscillatory and m.eigenvalue.imag > 0]
    osc.sort(key=lambda m: m.damping)
    modes = tuple((float(m.frequency_hz), float(m.damping)) for m in osc[:6])
    return np.asarray(rest.q, float), len(rest.state_names), modes


def spatial_section(fast: bool = True, progress=None) -> SpatialSection:
    """The spatial robot through the tools, for the report.

    Parameters
    ----------
    fast : the quick form: model, modes, the bench identification and simulation, the
        kinematic 3-D plan; otherwise also the feed-forward sweep (20 parameter sets), the
        OCP (N = 100) with its open-loop replay on the full model, the whole-arm design
        along the path (:func:`~cdhr_design.validation.arm.arm_design`) and the
        closed-loop replay of the OCP plan by it.
    progress : optional ``progress(message)`` callable

    Returns
    -------
    SpatialSection
    """
    from ..analysis.gear_joint import gear_joint_bench_study, identify_bench
    from ..params import load_robot
    from ..trajectory import load_scenario, plan_kinematic
    from ..trajectory.clearance import link_clearance

    say = progress or (lambda msg: None)
    timings: dict[str, float] = {}

    def timed(name, fn, *args, **kw):
        say(f"spatial: {name} ...")
        t0 = time.perf_counter()
        out = fn(*args, **kw)
        timings[name] = time.perf_counter() - t0
        return out

    robot = load_robot(ROBOT)
    rest_q, states, modes = timed("rest pose and modes", _modes, robot)
    pipe = timed("bench identification", identify_bench, "gear_joint_bench")
    bench = timed("bench simulation", gear_joint_bench_study, pipeline=pipe)
    ff = None
    if not fast:
        from ..analysis.gear_joint_feedforward import feedforward_comparison
        from ..compile_cache import have_compiler

        # compiled: the 24 runs share one plant step and one control law per reading
        # (26 s in the virtual machine, 10 s compiled, the same numbers)
        ff = timed("feed-forward sweep", feedforward_comparison, pipe, samples=20,
                   compile_c=have_compiler())
    scenario = load_scenario(SCENARIO)
    plan = timed("kinematic plan", plan_kinematic, scenario, robot)
    clearance = link_clearance(scenario, plan.points)
    section = dict(robot=robot, states=states, rest_q=rest_q, modes=modes, bench=bench,
                   plan=plan, clearance=clearance, feedforward=ff, fast=fast)
    if fast:
        return SpatialSection(**section, timings=timings)
    ocp, replay_clear, result = _optimal(scenario, plan, timed)
    closed, arm = _closed_loop(scenario, robot, plan, result, timed)
    return SpatialSection(**section, ocp=ocp, replay_clearance=replay_clear,
                          closed_loop=closed, arm=arm, timings=timings)


def _optimal(scenario, plan, timed):
    """The OCP on the elastic model and its open-loop replay on the full model."""
    from ..models.robots import chain_of
    from ..trajectory import OcpError, link_kinematics, plan_optimal
    from ..trajectory.clearance import link_clearance

    try:
        result = timed("optimal control", plan_optimal, scenario, plan=plan, intervals=100)
    except OcpError as exc:
        return {"error": str(exc), "status": exc.status}, None, None
    replay = timed("open-loop replay", result.resimulate)
    kin = link_kinematics(chain_of(plan.robot), scenario.base)
    stride = max(1, len(replay.q) // 2000)
    points = np.array([kin.points(qk) for qk in replay.q[::stride]])
    ocp = {"status": result.solver_status, "iterations": int(result.iterations),
           "solve_s": float(result.time_s), "build_s": float(result.build_time_s),
           "duration_s": float(result.final_time),
           "predicted_rms_m": float(result.rms_deviation),
           "open_loop_rms_m": float(replay.rms_deviation),
           "open_loop_max_m": float(replay.max_deviation),
           "open_loop_target_m": float(replay.target_deviation)}
    return ocp, link_clearance(scenario, points), result


def _closed_loop(scenario, robot, plan, result, timed):
    """The whole-arm design along the path, then the replay of the OCP plan by it."""
    from ..trajectory.closed_loop import closed_loop_replay
    from ..validation.arm import arm_design, damping_range_of, design_poses

    poses = design_poses(plan.poses(ARM_PATH_POSES), scenario.q_min, scenario.q_max,
                         ARM_GRID_POSES)
    arm = timed("whole-arm design", arm_design, robot, poses,
                damping_range=damping_range_of(robot),
                q_limits=(scenario.q_min, scenario.q_max))
    summary = {"passed": bool(arm.passed), "failing": list(arm.failing)}
    if result is None:
        return None, summary
    from ..compile_cache import have_compiler
    from ..validation.design import ValidationError

    try:
        closed = timed("closed-loop replay", closed_loop_replay, result, arm.design,
                       compile_c=have_compiler())
    except ValidationError as exc:           # the section says why; the report goes on
        summary["replay_error"] = str(exc)
        closed = None
    return closed, summary
