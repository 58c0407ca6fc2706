"""The cascade's sliding-cable feed-forward of eq. (5.13) (section 6.2) and the validator's
plant with the bushing friction: the term is the friction the plant's bushings take at the
reference motion (checked against a numpy evaluation of 5.13 on the routing of eq. (5.8)
written out here), the passive reading dissipates, bad input is one line."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cdhr_design.models import robots
from cdhr_design.models.friction import bushing_force
from cdhr_design.params import load_robot
from cdhr_design.synthesis.outer import PDGravity
from cdhr_design.validation.cascade import CascadeController
from cdhr_design.validation.design import CascadeDesign, InnerController, ValidationError

COEFFS = ("a1", "a2", "b11", "b12", "b21", "b22", "c1", "c2")


def _static_design(robot, **kw) -> CascadeDesign:
    """A design with static unit inner gains (the feed-forward does not depend on them)."""
    n = robot.n_joints
    inner = tuple(InnerController(j, np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)),
                                  np.ones((1, 1)), 0.005) for j in range(1, n + 1))
    return CascadeDesign(robot, inner, PDGravity.diagonal(1000.0, 100.0, n), **kw)


def _friction_numpy(robot, q, qdot, f1, f2, band):
    """F_a1 - F_a2 per joint [N]: v = J_l(q) qdot with J_l[i, j] = r_ji cos(q_j) (eq. (5.8),
    lower triangular), cable 1 sliding with v_i and cable 2 with -v_i, each force
    tanh(v / band) |5.13 of its direction| (the passive reading)."""
    r = np.asarray(robot.routing.coupling, float)
    jl = np.tril(r) * np.cos(q)[None, :]
    v = jl @ qdot
    bf = robot.bushing_friction

    def passive(F, qi, vs, cable):
        c = {k: float(np.asarray(getattr(bf, k), float)[cable]) for k in COEFFS}
        s = np.tanh(vs / band)
        pos = abs(float(bushing_force(F, qi, 1.0, **c)))    # the v > 0 branch of 5.13
        neg = abs(float(bushing_force(F, qi, -1.0, **c)))
        return s * ((1 + s) / 2 * pos + (1 - s) / 2 * neg)

    out = [passive(f1[i], q[i], v[i], 0) - passive(f2[i], q[i], -v[i], 1)
           for i in range(len(q))]
    return np.array(out)


def test_feedforward_is_the_friction_of_eq_5_13_at_the_reference():
    """At random reference angles, velocities and tensions the controller's term equals
    5.13 evaluated on the coupled routing here (1e-9 relative), for one band and per-joint
    bands; it is zero at rest."""
    robot = load_robot("spatial5_concept")
    n = robot.n_joints
    rng = np.random.default_rng(5)
    for band in (5e-4, (1e-4, 2e-4, 3e-4, 4e-4, 5e-4)):
        ctrl = CascadeController(_static_design(robot, bushing_feedforward=True,
                                                bushing_band=band))
        q, qd, f1, f2 = (ca.SX.sym(s, n) for s in ("q", "qd", "F1", "F2"))
        fn = ca.Function("ff", [q, qd, f1, f2], [ctrl.bushing_feedforward_expr(q, qd, f1, f2)])
        widths = np.broadcast_to(np.asarray(band, float), (n,))
        for _ in range(20):
            qv = rng.uniform(-1.0, 1.0, n)
            qdv = rng.uniform(-0.05, 0.05, n)
            F1, F2 = rng.uniform(100, 1500, n), rng.uniform(100, 1500, n)
            got = np.asarray(fn(qv, qdv, F1, F2)).ravel()
            want = np.array([_friction_numpy(robot, qv, qdv, F1, F2, w)[i]
                             for i, w in enumerate(widths)])
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
        assert np.allclose(np.asarray(fn(qv, np.zeros(n), F1, F2)).ravel(), 0.0)
    off = CascadeController(_static_design(robot))
    assert off.bushing_feedforward_expr(ca.SX.sym("q", n), ca.SX.sym("v", n),
                                        ca.SX.sym("a", n), ca.SX.sym("b", n)).is_zero()


def test_passive_plant_dissipates_and_balances_its_power():
    """The passive bushing element of the spatial robot: its friction power (F_a1 - F_a2)
    v_j >= 0 at random angles, velocities and tensions; the assembled model with it closes
    its power balance (1e-9 relative) at random states."""
    from cdhr_design.models.friction import bushing_friction
    from cdhr_design.report.compute import random_states
    from cdhr_design.simulation.energy import power_balance_check

    robot = load_robot("spatial5_concept")
    s = robots.build(robot, actuator="torque_mode", bushing=True, bushing_law="passive",
                     bushing_smoothing=1e-4)
    xs, us = random_states(s, 6, seed=2)
    assert power_balance_check(s, xs, us).max_relative_error <= 1e-9
    bush = bushing_friction(5, params=robot.bushing_friction, smoothing=1e-4, law="passive")
    syms = ca.symvar(bush.dissipation)
    diss = ca.Function("d", syms, [bush.dissipation])
    rng = np.random.default_rng(1)
    scale = {"vj": 3e-3, "q": 1.0}
    for _ in range(200):
        args = []
        for x in syms:
            kind = next((k for k in ("vj", "F1", "F2", "q") if k in x.name()), "other")
            args.append(rng.uniform(100, 1500) if kind in ("F1", "F2")
                        else rng.uniform(-1, 1) * scale.get(kind, 1.0))
        assert float(diss(*args)) >= -1e-12


def test_bad_input_names_the_missing_section():
    """No [bushing_friction]: the design with the feed-forward and the validator's plant
    with the friction are refused naming the section; a band must be positive."""
    from cdhr_design.validation.validator import plant_model

    planar = load_robot("planar6_ansaldo")
    with pytest.raises(ValidationError, match=r"\[bushing_friction\]"):
        _static_design(planar, bushing_feedforward=True)
    with pytest.raises(ValidationError, match=r"\[bushing_friction\]"):
        plant_model(planar, voltage_limit=False, cable_damping_time=0.0, pulleys=None,
                    bushing=True)
    with pytest.raises(ValidationError, match="bushing_band"):
        _static_design(load_robot("spatial5_concept"), bushing_band=-1e-4)


def test_sliding_band_is_a_fraction_of_the_peak_sliding_speed():
    """sliding_band: 15 % of each cable pair's peak |J_l(q_d) qdot_d| over the move, with
    J_l of eq. (5.8) written out here, on a dense time grid (0.5 %)."""
    from cdhr_design.validation.cascade import sliding_band
    from cdhr_design.validation.trajectory import JointTrajectory

    robot = load_robot("spatial5_concept")
    traj = JointTrajectory(np.full(5, -0.2), np.full(5, 0.3), 0.02, 0.01)
    r = np.tril(np.asarray(robot.routing.coupling, float))
    ref = traj.samples(np.linspace(0.0, traj.duration, 5000))
    v = np.array([(r * np.cos(x[:5])[None, :]) @ x[5:10] for x in ref])
    np.testing.assert_allclose(sliding_band(robot, traj), 0.15 * np.abs(v).max(axis=0),
                               rtol=5e-3)
