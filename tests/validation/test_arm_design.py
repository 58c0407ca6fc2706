"""The whole-arm design on the default robot (planar6_ansaldo, manhole scenario): it meets
Table 3.1 on every joint and the coupled targets at every design model, the validator's
own period map confirms it, it holds at poses the design never saw, and the known-bad
designs (the per-joint one as is, gains x 10) fail naming the requirement.

One design for the whole module (about 1.5 min): every test reads it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cdhr_design.cli import main
from cdhr_design.params import load_robot
from cdhr_design.synthesis.outer import PDGravity
from cdhr_design.trajectory import load_scenario, plan_kinematic
from cdhr_design.validation.arm import (
    arm_design,
    coupled_verification,
    design_poses,
)
from cdhr_design.validation.coupled import coupled_models
from cdhr_design.validation.design import B13
from cdhr_design.validation.stability import inner_gain_margin

pytestmark = pytest.mark.slow

#: the cable damping interval of the built-in Zylon set (assumed 5e-4..1e-2 s)
DAMPING_RANGE = load_robot("planar6_ansaldo").cable_material.damping_interval


@pytest.fixture(scope="module")
def setting():
    scenario = load_scenario("manhole_inspection")
    plan = plan_kinematic(scenario, "planar6_ansaldo")
    path = plan.poses(11)
    poses = design_poses(path, scenario.q_min, scenario.q_max, 8)
    return scenario, path, arm_design("planar6_ansaldo", poses,
                                      q_limits=(scenario.q_min, scenario.q_max))


def test_manhole_plan_followed_with_the_arm_design(setting, tmp_path, capsys):
    """`cdhr plan --example manhole_inspection --optimise --closed-loop --controllers
    arm.json`: end-effector deviation <= 10 mm RMS along the path and <= 5 mm at the
    target and after the rest (measured 0.3, 0.9, 1.1 mm), every validator metric met
    (no current or voltage saturation, currents within i_max), stable along the path."""
    _, _, res = setting
    arm = tmp_path / "arm.json"
    arm.write_text(json.dumps(res.to_dict()))
    js = tmp_path / "p.json"
    rc = main(["plan", "--example", "manhole_inspection", "--optimise", "--closed-loop",
               "--controllers", str(arm), "--json", str(js)])
    assert rc == 0
    cl = json.loads(js.read_text())["closed_loop"]
    assert cl["rms_deviation_m"] <= 10e-3
    assert cl["target_deviation_m"] <= 5e-3 and cl["final_deviation_m"] <= 5e-3
    metrics = cl["validation"]["metrics"]
    assert cl["validation"]["passed"], cl["validation"]["failing"]
    for name, m in metrics.items():
        if name.startswith(("saturation time", "peak current")):
            assert m["pass"], name
    assert cl["linearised"]["stable_as_designed"]
    assert cl["force_feedforward"] and "planned cable forces fed forward" in cl["source"]
    assert "the cascade of" in capsys.readouterr().out


def test_design_meets_table_3_1_and_coupled_targets(setting):
    """Every Table 3.1 line of every joint on its held-joint plant, and at each of the 38
    models (19 poses x tau_d 5e-4 and 1e-2 s) least damping >= 0.01 and the common inner
    gain stable from below 1 to at least 1.5."""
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
    """The per-joint design as is (B.13 outer gains: unstable together, the issue's
    finding) and the arm design with its gains x 10 fail the coupled check, naming what is
    not met; models linearised for another outer law are refused."""
    _, path, res = setting
    as_is = res.per_joint.with_(outer=PDGravity.diagonal(*B13, 6))
    models = coupled_models(as_is, path[::2], cable_damping_times=(DAMPING_RANGE[0],))
    per_joint = coupled_verification(as_is, models)
    assert not per_joint.passed
    assert any("coupled damping" in f for f in per_joint.failing)
    assert per_joint.damping.min() < 0
    with pytest.raises(ValueError, match="linearised for another outer law"):
        coupled_verification(res.design, models)
    models = coupled_models(res.design, path[::2], cable_damping_times=(DAMPING_RANGE[0],))
    tenfold = res.design.with_(inner=tuple(c.scaled(10.0) for c in res.design.inner))
    bad = coupled_verification(tenfold, models)
    assert not bad.passed
    assert any("inner-gain scale" in f or "coupled damping" in f for f in bad.failing)
    quick = coupled_verification(tenfold, models, gain_margin=False)
    assert quick.margin is None and quick.stable_fraction < 1.0
    np.testing.assert_array_equal(quick.damping, bad.damping)
    assert "per_joint_start" in res.to_dict()["verification"]


def test_rig_meets_table_3_2_with_the_arm_design(shared_results):
    """Two-link rig, Table 3.2 move, the arm-designed cascade (inner loops tuned on the
    coupled rig, outer stiffness from the requirements): the validator's default
    requirements (Table 3.2's experiment column rounded up) all pass (measured: e_q 6.0e-4
    rad accelerating against the experiment's 4.9e-3, 3.9e-4 at constant velocity against
    1.4e-3); B.13 as printed leaves 1.2e-2 rad (studies/ch3_cascade.py keeps that reading)."""
    from cdhr_design.validation.trajectory import JointTrajectory

    # the design and its run are those of studies/ch3_cascade.py (tests/conftest.py)
    arm_design, validate = shared_results.arm_design, shared_results.validate
    move = JointTrajectory.table_3_2(2)
    along = move.samples(move.hold + np.linspace(0.0, move.move_time, 6))[:, :2]
    lo, hi = move.q_range
    res = arm_design("two_link_rig", design_poses(along, lo - 0.5, hi + 0.5, 4),
                     q_limits=(lo - 0.5, hi + 0.5))
    assert res.passed, res.table()
    report = validate(res.design, move)
    assert report.passed, report.table()
    assert report.value("e_q J5 (acceleration)") <= 4.9e-3
    assert report.value("e_q J6 (constant velocity)") <= 1.4e-3
