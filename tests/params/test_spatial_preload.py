"""The spatial concept's assumed preloads hold the arm: at rest anywhere in the joint range
every cable keeps at least 20 % of its preload (the sizing rule in spatial5_concept.toml)."""

from __future__ import annotations

import itertools

import numpy as np
from scipy.optimize import minimize

from cdhr_design.analysis.spatial_gravity import LIMIT_RAD, chain_of
from cdhr_design.params import load_robot


def test_spatial_preloads_keep_every_cable_taut_at_rest():
    robot = load_robot("spatial5_concept")
    chain = chain_of(robot)
    tp = np.asarray(robot.cables.preload, float)

    def half_difference(q):
        # static pair: tau_g = J_l^T dF (eq. (5.8)), F_1,2 = T_p -+ dF / 2
        return np.linalg.solve(robot.routing.jacobian(q).T, chain.gravity_torque(q)) / 2

    grid = np.linspace(-LIMIT_RAD, LIMIT_RAD, 5)
    poses = [np.array(q) for q in itertools.product(grid, repeat=robot.n_joints)]
    half = np.array([half_difference(q) for q in poses])
    worst = np.abs(half).max(axis=0)
    bounds = [(-LIMIT_RAD, LIMIT_RAD)] * robot.n_joints
    for i in range(robot.n_joints):                 # refine from the worst grid poses
        for k in np.argsort(-np.abs(half[:, i]))[:3]:
            res = minimize(lambda q, i=i: -abs(half_difference(q)[i]), poses[k],
                           bounds=bounds)
            worst[i] = max(worst[i], -res.fun)
    least = tp - worst                              # the slacker cable of each pair [N]
    assert np.all(least >= 0.2 * tp - 1e-9), (
        f"least cable force {least.round(1).tolist()} N against 20 % of T_p "
        f"{(0.2 * tp).tolist()} N")
    # the rule is not loose either: J1 and J2 end within 10 N of the 20 % line
    assert np.all(least[:2] <= 0.2 * tp[:2] + 10.0)
