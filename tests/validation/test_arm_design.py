"""The whole-arm design on the default robot (planar6_ansaldo, manhole scenario): it meets
Table 3.1 on every joint and the coupled targets at every design model, the validator's
own period map confirms it, it holds at poses the design never saw, and the known-bad
designs (the per-joint one as is, gains x 10) fail naming the requirement.

One design for the whole module (about 1.5 min): every test reads it."""

from __future__ import annotations

import numpy as np
import pytest

from cdhr_design.trajectory import load_scenario, plan_kinematic
from cdhr_design.validation.arm import (
    DAMPING_RANGE,
    arm_design,
    coupled_verification,
    design_poses,
)
from cdhr_design.validation.coupled import coupled_models
from cdhr_design.validation.stability import inner_gain_margin

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def setting():
    scenario = load_scenario("manhole_inspection")
    plan = plan_kinematic(scenario, "planar6_ansaldo")
    path = plan.poses(11)
    poses = design_poses(path, scenario.q_min, scenario.q_max, 8)
    return scenario, path, arm_design("planar6_ansaldo", poses)


def test_design_meets_table_3_1_and_coupled_targets(setting):
    """Every Table 3.1 line of every joint on its held-joint plant, and at each of the 38
    models (19 poses x tau_d 5e-4 and 1e-2 s) least damping >= 0.01 and the common inner
    gain stable from below 1 to at least 1.5 (measured: 0.012, 0.08-2.7)."""
    _, _, res = setting
    assert res.passed, res.table()
    for v in res.synthesis.verification:
        assert v.stable and all(c.achieved <= c.required for c in v.checks)
    assert res.coupled.damping.min() >= 0.01
    lo, hi = res.margin.interval
    assert lo < 1.0 and hi >= 1.5
    assert len(res.labels) == 2 * len(res.poses)


def test_period_map_confirms_along_the_path(setting):
    """The validator's own linearisation (RODAS3 period map, an independent derivation)
    at the 11 path poses and tau_d = 5e-4 s (the low, critical end of the range): stable
    as designed, least damping >= 0.01, the common inner-gain scale stable to >= 1.5."""
    _, path, res = setting
    margin = inner_gain_margin(res.design, path, cable_damping_time=DAMPING_RANGE[0])
    lo, hi = margin.interval
    assert margin.stable_as_designed and hi >= 1.5
    assert margin.damping.min() >= 0.01


def test_holds_at_random_poses_within_the_limits(setting):
    """Eight poses drawn here (not design poses), uniformly within the scenario's joint
    limits, at both ends of the damping range: least damping >= 0.01 and stable inner
    gain scales reaching 1.5."""
    scenario, _, res = setting
    rng = np.random.default_rng(2026)
    poses = rng.uniform(scenario.q_min, scenario.q_max, (8, 6))
    models = coupled_models(res.design, poses, cable_damping_times=DAMPING_RANGE)
    check = coupled_verification(res.design, models)
    assert check.passed, check.failing
    assert check.damping.min() >= 0.01


def test_known_bad_designs_fail_naming_the_requirement(setting):
    """The per-joint design as is (unstable together: the issue's finding) and the arm
    design with its gains x 10 fail the coupled check, naming what is not met."""
    _, path, res = setting
    models = coupled_models(res.design, path[::2], cable_damping_times=(DAMPING_RANGE[0],))
    per_joint = coupled_verification(res.per_joint, models)
    assert not per_joint.passed
    assert any("coupled damping" in f for f in per_joint.failing)
    assert per_joint.damping.min() < 0
    tenfold = res.design.with_(inner=tuple(c.scaled(10.0) for c in res.design.inner))
    bad = coupled_verification(tenfold, models)
    assert not bad.passed
    assert any("inner-gain scale" in f or "coupled damping" in f for f in bad.failing)
    assert "per_joint_start" in res.to_dict()["verification"]
