"""The coupled sampled models (cdhr_design.validation.coupled) against the validator's own
period map (cdhr_design.validation.stability): two independent linearisations -- the
exact zero-order hold of the continuous plant composed with the control law's Jacobians,
and the CasADi Jacobian of the RODAS3 period map -- give the same closed loop."""

from __future__ import annotations

import numpy as np
import pytest

from cdhr_design.validation.arm import coupled_gain_margin
from cdhr_design.validation.coupled import coupled_models
from cdhr_design.validation.stability import Linearisation, inner_gain_margin

POSES = np.array([[0.3, 0.1], [-0.4, 0.6], [0.0, 0.0]])


@pytest.fixture(scope="module")
def design(rig_design_riccati):
    """synthesised_design("two_link_rig", synthesis="riccati"), built once per session."""
    return rig_design_riccati


def test_spectral_radius_matches_period_map(design):
    """At three poses, for the design and three times its gains, the spectral radius of
    the composed closed loop equals that of the period map's Jacobian within 1e-4 (the
    difference is RODAS3's error against the exact exponential over 5 ms); the
    eigenvalues of largest modulus agree within 1e-3."""
    models = coupled_models(design, POSES, cable_damping_times=(5e-4,))
    for gain in (1.0, 3.0):
        d = design.with_(inner=tuple(c.scaled(gain) for c in design.inner))
        lin = Linearisation(d, None, 3, 5e-4)
        for m, q in zip(models, POSES, strict=True):
            mine = np.linalg.eigvals(m.closed_loop(d.inner))
            theirs = np.linalg.eigvals(lin.jacobian(q))
            assert np.max(np.abs(mine)) == pytest.approx(np.max(np.abs(theirs)), abs=1e-4)
            top_m = np.sort_complex(mine[np.argsort(-np.abs(mine))][:6])
            top_t = np.sort_complex(theirs[np.argsort(-np.abs(theirs))][:6])
            assert np.max(np.abs(top_m - top_t)) < 1e-3


def test_gain_margin_matches_period_map(design):
    """The stable range of the common inner-gain scale from the coupled models equals the
    period map's (inner_gain_margin) within 1 %."""
    models = coupled_models(design, POSES[:2], cable_damping_times=(5e-4,))
    ours = coupled_gain_margin(models, design.inner)
    ref = inner_gain_margin(design, POSES[:2])
    np.testing.assert_allclose(ours.lower, ref.lower, rtol=1e-2)
    np.testing.assert_allclose(ours.upper, ref.upper, rtol=1e-2)


def test_coupled_verification_speaks_the_result_protocol(design, tmp_path):
    """A verification's status follows its failing list; table, to_dict, to_json and the
    figure report the same models."""
    import json

    from cdhr_design.validation.arm import coupled_verification

    models = coupled_models(design, POSES[:2], cable_damping_times=(5e-4,))
    check = coupled_verification(design, models, labels=("pose 1", "pose 2"))
    assert check.passed == (not check.failing) and check.status.ok == check.passed
    doc = json.loads(check.to_json())
    assert [m["model"] for m in doc["models"]] == ["pose 1", "pose 2"]
    assert doc["least_damping"] == pytest.approx(check.damping.min())
    assert doc["status"] == check.status.value and "pose 2" in check.table()
    check.plot(tmp_path / "coupled.png")
    assert (tmp_path / "coupled.png").stat().st_size > 0


def test_bad_input_named(design):
    with pytest.raises(ValueError, match="poses have 3 angles, the robot 2 joints"):
        coupled_models(design, np.zeros((1, 3)))
    models = coupled_models(design, POSES[:1])
    with pytest.raises(ValueError, match="1 inner controllers for 2 joints"):
        models.models[0].closed_loop(design.inner[:1])


def test_interaction_bound_limits(design):
    """The small-gain interaction bound on the rig: far below the loops' band the joint
    is held by the outer law, not by a fixture, so the coupled plant is finite where the
    held-joint plant integrates (the creep pole): E -> -1, rho(|E|) -> 1 within 2 %; near
    the link modes the coupling exceeds 1, the reason a per-joint small-gain design is
    infeasible (studies/ch3_arm_design.py)."""
    from cdhr_design.synthesis.plant import joint_plants
    from cdhr_design.validation.coupled import interaction_bound

    models = coupled_models(design, POSES[:1], cable_damping_times=(5e-4,))
    held = [joint_plants(design.robot, j).loop for j in (5, 6)]
    w = np.array([1e-4, 1e-3])
    np.testing.assert_allclose(interaction_bound(models, held, w), 1.0, atol=0.02)
    band = interaction_bound(models, held, np.linspace(2.0, 60.0, 200))
    assert band.max() > 1.5
