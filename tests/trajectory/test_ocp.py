"""Optimal control on the elastic robot (cdhr_design.trajectory.ocp) and the Fig. 1.3
comparison built on it (cdhr_design.analysis.elasticity).

The problems are small: the two-link rig (joints 5 and 6 of the prototype, section 3.3)
following a quintic joint move, 20 intervals. Every fact is checked against an
independent computation: clearances from ``Chain.frame_poses``, the prediction against a
CVODES run of the same voltages, the elastic-aware plan against the rigid-model plan on
the full model.
"""

from __future__ import annotations

import json
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from cdhr_design.analysis.elasticity import elasticity_comparison
from cdhr_design.models import robots
from cdhr_design.results import Status
from cdhr_design.trajectory import ocp
from cdhr_design.trajectory.ocp.shooting import CachedIntervals, shooting_intervals

ROBOT = "two_link_rig"
N = 40


def quintic(q0=(-0.3, 0.4), q1=(0.1, 0.0), duration=32.0, samples=401, **constraints):
    """Rest-to-rest quintic joint move and the forward kinematics of it as the path."""
    chain = robots.chain_of(robots.load_robot(ROBOT))
    t = np.linspace(0.0, duration, samples)
    s = t / duration
    pos = 10 * s**3 - 15 * s**4 + 6 * s**5
    vel = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    dq = np.subtract(q1, q0)
    q = np.asarray(q0) + np.outer(pos, dq)
    qd = np.outer(vel, dq)
    ee = np.array([chain.frame_poses(qk)[-1][:3, 3] for qk in q])
    eps = 1e-6
    ev = np.array([(chain.frame_poses(qk + eps * vk)[-1][:3, 3]
                    - chain.frame_poses(qk - eps * vk)[-1][:3, 3]) / (2 * eps)
                   for qk, vk in zip(q, qd, strict=True)])
    return ocp.TrackingReference(name="quintic", robot=robots.load_robot(ROBOT), t=t, q=q,
                                 qd=qd, ee=ee, ee_velocity=ev, **constraints)


def point_segment_distance(a, b, c):
    """Distance [m] of c from the segment a-b, by minimising over the segment parameter
    with a golden-section search (independent of the package's closed form)."""
    from scipy.optimize import minimize_scalar

    a, b, c = (np.asarray(v, float) for v in (a, b, c))
    best = minimize_scalar(lambda s: np.linalg.norm(a + s * (b - a) - c), bounds=(0.0, 1.0),
                           method="bounded", options={"xatol": 1e-12})
    return float(min(best.fun, np.linalg.norm(a - c), np.linalg.norm(b - c)))


def link_points(chain, q):
    frames = chain.frame_poses(q)
    return [np.zeros(3)] + [f[:3, 3] for f in frames]


def joint_angles(res):
    return res.x[:, [res.state_names.index(f"chain.q[{i}]") for i in range(2)]]


@pytest.fixture(scope="module")
def reference():
    return quintic()


@pytest.fixture(scope="module")
def solutions(reference):
    return {m: ocp.plan_optimal(reference, intervals=N, method=m) for m in ocp.METHODS}


@pytest.fixture(scope="module")
def linear(reference):
    """Collocation with piecewise-linear voltages (two tests below read it)."""
    return ocp.plan_optimal(reference, intervals=N, hold="linear")


def test_transcriptions_reach_the_same_optimum(solutions):
    """Collocation and multiple shooting with the same Radau IIA scheme (degree 3, one
    step per interval) discretise the same problem: one keeps the stage states as NLP
    variables, the other solves for them inside each interval. Their optima agree to the
    solver tolerance: objective within 1e-6 relative, voltages within 1 mV, joint angles
    within 1e-6 rad (measured 5e-8 rad, 2e-7 V)."""
    col, ms = solutions["collocation"], solutions["multiple-shooting"]
    for res in (col, ms):
        assert res.solver_status == "Solve_Succeeded" and res.status is Status.SOLVED
        assert res.passed
        assert res.iterations < 50
    assert ms.objective == pytest.approx(col.objective, rel=1e-6)
    assert np.max(np.abs(ms.u - col.u)) < 1e-3
    assert np.max(np.abs(joint_angles(ms) - joint_angles(col))) < 1e-6
    assert col.rms_deviation < 2e-4           # 0.2 mm predicted RMS deviation


def test_collocation_and_rk4_shooting_converge_to_the_same_optimum(reference, linear):
    """Two different discretisations of the same OCP with piecewise-linear voltages:
    Radau IIA collocation (degree 3, one step per 0.8 s interval) and multiple shooting
    with 100 explicit RK4 steps per interval (8 ms: inside RK4's stability region for the
    fastest eigenvalue, about 250 1/s). Measured: objectives 2.045e-4 and 2.017e-4 (1.4 %),
    voltages within 0.13 V, joints within 2.2e-5 rad, end effector within 1.5 um. With
    held voltages they do not agree: the steps excite cable-link modes that RK4 resolves
    and the coarse Radau step damps (see the resimulation test)."""
    col = linear
    rk4 = ocp.plan_optimal(reference, intervals=N, hold="linear", method="multiple-shooting",
                           integrator="rk4", substeps=100)
    assert rk4.solver_status == "Solve_Succeeded"
    assert rk4.objective == pytest.approx(col.objective, rel=0.05)
    assert np.max(np.abs(rk4.u - col.u)) < 0.5
    assert np.max(np.abs(joint_angles(rk4) - joint_angles(col))) < 1e-4
    assert np.max(np.abs(rk4.ee - col.ee)) < 1e-5


def test_resimulation_matches_the_prediction_on_the_planning_model(reference, solutions,
                                                                  linear):
    """The voltages run open loop (CVODES, 200 Hz samples) on the model planned with
    reproduce the predicted end effector: within 0.1 mm for the piecewise-linear voltage
    (measured 0.03 mm), within 0.5 mm for the held one (measured 0.3 mm: the voltage
    steps excite the cable-link modes, which the 0.8 s grid does not resolve)."""
    for res, tol in ((linear, 1e-4), (solutions["collocation"], 5e-4)):
        run = res.resimulate(res.model)
        k = np.searchsorted(run.t, res.t - 1e-9)
        assert np.max(np.linalg.norm(run.ee[k] - res.ee, axis=1)) < tol
        assert run.rms_deviation < res.rms_deviation + tol


def test_constraints_hold_at_the_solution():
    """An obstacle 1 cm inside the safety distance of the tool at mid-path, a floor
    plane, joint limits and the 48 V limit: the plan keeps every one, recomputed from
    Chain.frame_poses (obstacle active: clearance 0 to 1e-6 m; voltage at its limit)."""
    chain = robots.chain_of(robots.load_robot(ROBOT))
    pts = link_points(chain, np.array([-0.1, 0.2]))
    direction = (pts[3] - pts[2]) / np.linalg.norm(pts[3] - pts[2])
    radius, safety = 0.05, 0.01
    centre = pts[3] + direction * (radius + safety - 0.01)
    rock = SimpleNamespace(name="rock", centre=centre, radius=radius, safety=safety,
                           kind="repulsive")
    floor = SimpleNamespace(name="floor", point=np.array([0.0, 0.0, -0.2]),
                            normal=np.array([0.0, 0.0, 1.0]), safety=0.01)
    q_min, q_max = np.array([-0.35, -0.05]), np.array([0.12, 0.45])
    ref = quintic(obstacles=(rock,), planes=(floor,), q_min=q_min, q_max=q_max)
    res = ocp.plan_optimal(ref, intervals=N)
    q = joint_angles(res)
    clearance = []
    for qk in q:
        p = link_points(chain, qk)
        segs = [(p[i], p[i + 1]) for i in range(len(p) - 1)
                if np.linalg.norm(p[i + 1] - p[i]) > 1e-9]
        clearance.append(min(point_segment_distance(a, b, centre) for a, b in segs)
                         - radius - safety)
        assert min(pk[2] for pk in p) >= -0.2 + 0.01 - 1e-7
    clearance = np.array(clearance)
    planned = np.array([min(point_segment_distance(a, b, centre) for a, b in
                            zip(link_points(chain, qk)[1:-1], link_points(chain, qk)[2:],
                                strict=True)) for qk in ref.joints_at(res.t)[0]])
    assert planned.min() - radius - safety < -5e-3     # the kinematic plan would hit it
    assert clearance.min() > -1e-6                     # the OCP plan keeps clear
    assert clearance.min() < 1e-3                      # ... and is held there (active)
    assert np.all(q >= q_min - 1e-7) and np.all(q <= q_max + 1e-7)
    assert np.max(np.abs(res.u)) <= 48.0 + 1e-6
    assert np.max(np.abs(res.u)) > 47.9                # the limit is active
    current = np.array([res.model.output("actuator.current", x, u)
                        for x, u in zip(res.x[:-1], res.u[:-1], strict=True)])
    assert np.max(np.abs(current)) <= 8.32 + 1e-6


def test_elastic_aware_plan_beats_the_rigid_plan_on_the_elastic_robot(reference):
    """Fig. 1.3 on the two-link rig: both plans run open loop on the full model
    (four-element cables, full DC motor, Karnopp friction) from the same state. The
    elastic-aware plan deviates several times less along the path and at the target:
    measured 7.1 and 5.4 times with the piecewise-linear voltage (3.5 and 5.6 with the
    held one); 76 and 64 times on the six-joint manhole task (see the study ch1)."""
    cmp = elasticity_comparison(reference, intervals=N, hold="linear")
    print(cmp.table())
    assert cmp.time_scale == pytest.approx(1.0)    # 32 s is slow enough for the drive
    assert cmp.factor_path > 4.0
    assert cmp.factor_target > 4.0
    assert cmp.rigid.rms_deviation > 4e-4          # the rigid plan sags by ~0.6 mm
    assert "factor" in cmp.table()
    assert cmp.status is Status.PASSED and all(c.passed for c in cmp.checks())
    assert json.loads(cmp.to_json())["factor_path"] == pytest.approx(cmp.factor_path)


def test_unreachable_target_raises_naming_the_constraints(reference):
    """A hard target tolerance of 0.1 mm with a 2 V voltage limit (the move needs 34 V):
    IPOPT fails, the error names the missed target and the voltage limit the plan's
    inverse dynamics exceeds, and nothing is returned."""
    with pytest.raises(ocp.OcpError) as err:
        ocp.plan_optimal(reference, intervals=N, voltage_max=2.0, target_tolerance=1e-4,
                         max_iter=100)
    msg = str(err.value)
    assert err.value.status in ("Infeasible_Problem_Detected", "Maximum_Iterations_Exceeded",
                                "Restoration_Failed", "Converged_To_Locally_Infeasible_Point")
    assert "target tolerance" in msg
    assert "voltage limit on joint" in msg


def test_initial_state_inside_an_obstacle_raises_before_solving():
    """An obstacle on link 2 at t = 0: the fixed initial state already violates it."""
    chain = robots.chain_of(robots.load_robot(ROBOT))
    pts = link_points(chain, np.array([-0.3, 0.4]))
    rock = SimpleNamespace(name="rock", centre=(pts[2] + pts[3]) / 2, radius=0.02,
                           safety=0.0, kind="repulsive")
    with pytest.raises(ocp.OcpError) as err:
        ocp.plan_optimal(quintic(obstacles=(rock,)), intervals=N)
    assert err.value.status == "initial_state_infeasible"
    assert "obstacle 'rock' on link 2" in str(err.value)


def test_progress_callback_and_exports(tmp_path, reference):
    seen = []
    res = ocp.plan_optimal(reference, intervals=10,
                           progress=lambda i, f, inf: seen.append((i, f, inf)))
    assert [s[0] for s in seen] == list(range(len(seen)))
    assert len(seen) == res.iterations + 1
    assert seen[-1][2] < 1e-6
    data = json.loads(res.to_json(tmp_path / "plan.json"))
    assert data["status"] == res.status == "solved" and len(data["u_V"]) == 11
    assert data["solver_status"] == res.solver_status
    assert json.loads((tmp_path / "plan.json").read_text())["iterations"] == res.iterations
    text = res.to_csv(tmp_path / "plan.csv")
    rows = text.strip().splitlines()
    assert len(rows) == 12 and rows[0].startswith("t_s,actuator.p_m[0]")
    assert (tmp_path / "plan.csv").read_text() == text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.csv", "plan.json"]


def test_feedforward_reproduces_the_joint_plan(reference):
    """The inverse dynamics through the model's equations, run open loop at 200 Hz on the
    same model, follows the joint plan within 2e-4 rad (measured 1.2e-4 rad over 32 s open
    loop: the states integrate the central differences of the samples)."""
    from cdhr_design.simulation import simulate

    model = ocp.ocp_model(ROBOT)
    t = np.linspace(0.0, reference.duration, 3201)
    q, qd, _ = reference.joints_at(t)
    x, u = ocp.feedforward(model, t, q, qd)
    run = simulate(model, reference.duration, x0=x[0], rate=200.0,
                   inputs=lambda tt: u[min(int(round(tt / (t[1] - t[0]))), len(t) - 1)],
                   outputs=["chain.q"])
    q_run = run.output("chain.q")
    assert np.max(np.abs(q_run - reference.joints_at(run.t)[0])) < 2e-4


def test_rigid_cable_option_and_invalid_arguments(reference):
    res = ocp.plan_optimal(reference, intervals=10, cable="rigid")
    assert res.solver_status == "Solve_Succeeded"
    assert "actuator.p_m[0]" not in res.state_names
    with pytest.raises(ValueError, match="method"):
        ocp.plan_optimal(reference, method="pseudospectral")
    with pytest.raises(ValueError, match="hold"):
        ocp.plan_optimal(reference, hold="cubic")


def test_study_ch1_elasticity_fast(tmp_path, capsys):
    """The study on the manhole task (fast mode, 40 intervals): the rigid-model plan
    sags by more than 0.1 m RMS on the elastic robot; the elastic-aware plan is at least
    MIN_FACTOR (10) times closer (measured 30 and 34 times; 76 and 64 with N = 100)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "studies" / "ch1_elasticity.py"
    spec = importlib.util.spec_from_file_location("ch1_elasticity", path)
    study = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(study)
    data = study.run(tmp_path, fast=True)
    assert data["rigid"]["rms_deviation_m"] > 0.1
    assert data["factor_path"] > study.MIN_FACTOR
    assert data["factor_target"] > study.MIN_FACTOR
    assert (tmp_path / "ch1_elasticity.png").stat().st_size > 0
    assert "factor rigid / elastic-aware" in capsys.readouterr().out


# --- multiple shooting: the intervals evaluated once per point (trajectory.ocp.shooting) ---

N_SHOOT = 6


@pytest.fixture(scope="module")
def shooting_setup():
    ref = quintic()
    system = ocp.ocp_model(ref.robot)
    stage = ocp.Stage(system, ref, ocp.OcpWeights())
    rng = np.random.default_rng(3)
    x0, u0 = ocp.feedforward(system, ref.t[:3], ref.q[:3], ref.qd[:3])
    sx = np.maximum(np.abs(x0[0]), 1e-3)
    refdata = rng.normal(scale=1e-2, size=(stage.n_ref, N_SHOOT))
    xs = np.tile(x0[0][:, None], (1, N_SHOOT))
    us = np.tile(u0[0][:, None], (1, N_SHOOT))
    point = [xs * (1 + 1e-3 * rng.normal(size=xs.shape)),
             us + 0.1 * rng.normal(size=us.shape), us + 0.1 * rng.normal(size=us.shape),
             np.full((1, N_SHOOT), 0.8)]
    return stage, sx, refdata, point


def _symbols(fun):
    return [ca.MX.sym(fun.name_in(i), fun.sparsity_in(i)) for i in range(fun.n_in())]


def test_kept_intervals_agree_with_the_plain_map(shooting_setup):
    """Values, Jacobian (also against central differences, 1e-5 relative) and the Hessian
    of a scalar of the outputs (the exact-Hessian path, through CasADi's symbolic second
    derivatives) equal those of the plain mapped function; the Jacobian of one point is
    computed once however many Jacobian blocks are asked for."""
    stage, sx, refdata, point = shooting_setup
    kept = shooting_intervals(stage, sx, N_SHOOT, refdata, "radau", 1, 3, "radau", threads=2)
    plain = kept.fun
    args = _symbols(plain)
    xin = ca.vertcat(*[ca.vec(a) for a in args])
    flat = np.concatenate([np.ravel(p, order="F") for p in point])

    def derivatives(fun):
        xe, res = fun(*args)
        out = ca.vertcat(ca.vec(xe), ca.vec(res))
        scalar = ca.sumsqr(out)
        return ca.Function("d", args, [out, ca.jacobian(out, xin),
                                       ca.hessian(scalar, xin)[0]])

    got = [np.asarray(v) for v in derivatives(kept)(*point)]
    want = [np.asarray(v) for v in derivatives(plain)(*point)]
    for g, w in zip(got, want, strict=True):
        assert np.max(np.abs(g - w)) <= 1e-9 * (1 + np.max(np.abs(w)))

    out = ca.Function("o", args, [ca.vertcat(*[ca.vec(o) for o in plain(*args)])])
    unflat = ca.Function("u", [xin], args)
    k = np.argmax(np.abs(got[1]).sum(axis=0))            # the most influential input
    eps = 1e-6 * max(1.0, abs(flat[k]))
    step = np.zeros_like(flat)
    step[k] = eps
    fd = (np.asarray(out(*unflat(flat + step))) - np.asarray(out(*unflat(flat - step)))) \
        / (2 * eps)
    assert np.max(np.abs(fd.ravel() - got[1][:, k])) <= 1e-5 * np.max(np.abs(fd))

    # one evaluation per point: ask for the same point again, and for its Jacobian twice
    kept2 = shooting_intervals(stage, sx, N_SHOOT, refdata, "radau", 1, 3, "radau", threads=1)
    xe, res = kept2(*args)
    both = ca.Function("b", args, [xe, res, ca.jacobian(ca.vec(xe), xin),
                                   ca.jacobian(ca.vec(res), xin)])
    both(*point)
    both(*point)
    assert kept2.counts["function"] == 1 and kept2.counts["function_kept"] >= 1
    assert kept2.counts["jacobian"] == 1 and kept2.counts["jacobian_kept"] >= 1
    assert isinstance(kept2, CachedIntervals)


def test_the_solution_does_not_depend_on_the_threads():
    """Multiple shooting on the rig with one thread and with two: the same iterations and
    the same optimum to 1e-10 (the intervals are independent; only the order of the work
    differs)."""
    ref = quintic()
    one = ocp.plan_optimal(ref, intervals=20, method="multiple-shooting", threads=1)
    two = ocp.plan_optimal(ref, intervals=20, method="multiple-shooting", threads=2)
    assert one.solver_status == two.solver_status == "Solve_Succeeded"
    assert one.iterations == two.iterations
    assert two.objective == pytest.approx(one.objective, rel=1e-10)
    assert np.max(np.abs(two.u - one.u)) < 1e-8
    with pytest.raises(ValueError, match="threads"):
        ocp.plan_optimal(ref, intervals=20, threads=0)


def test_block_jacobian_map_agrees_with_the_plain_map(shooting_setup):
    """The collocation intervals with the Jacobian assembled from each interval's own
    (:class:`~cdhr_design.trajectory.ocp.blockjac.BlockMap`): values, the Jacobian of
    every output with respect to all inputs together (the continuity-like sum of two
    neighbouring blocks included) and the Hessian of a scalar equal those of CasADi's own
    derivatives of the plain map, to 1e-9 relative."""
    from cdhr_design.trajectory.ocp.blockjac import BlockMap
    from cdhr_design.trajectory.ocp.collocation import collocation_interval

    stage, sx, refdata, point = shooting_setup
    fint, _tau = collocation_interval(stage, sx, 3, "radau")
    n = N_SHOOT
    block = BlockMap("intervals", fint, n, [ca.DM(refdata)], threads=2)
    plain = block.fun
    rng = np.random.default_rng(5)
    xs, u0, u1, h = point
    xc = np.repeat(xs, 3, axis=1) * (1 + 1e-3 * rng.normal(size=(xs.shape[0], 3 * n)))
    values = [xs, xc, u0, u1, h]
    args = _symbols(plain)
    xin = ca.vertcat(*[ca.vec(a) for a in args])

    def derivatives(fun):
        d, xe, res = fun(*args)
        out = ca.vertcat(ca.vec(d), ca.vec(xe), ca.vec(res))
        coupled = ca.vec(xe[:, :-1] - args[0][:, 1:])          # continuity rows
        return ca.Function("d", args, [out, ca.jacobian(out, xin),
                                       ca.jacobian(coupled, xin),
                                       ca.hessian(ca.sumsqr(res), xin)[0]])

    got = [np.asarray(ca.densify(v)) for v in derivatives(block)(*values)]
    want = [np.asarray(ca.densify(v)) for v in derivatives(plain)(*values)]
    for g, w in zip(got, want, strict=True):
        assert g.shape == w.shape
        assert np.max(np.abs(g - w)) <= 1e-9 * (1 + np.max(np.abs(w)))
    assert np.count_nonzero(got[1]) > 0
