"""studies/ch6_gripper.py in its fast form (the two-link rig): it prints the parameters
with their assumptions, the grasp against its static balance and the power balance, and
writes its figure; the numbers it returns meet the study's tolerances."""

from __future__ import annotations

import pytest


def test_ch6_gripper_fast(tmp_path, capsys, load_study):
    out = load_study("ch6_gripper").run(tmp_path, fast=True)
    assert (tmp_path / "ch6_gripper.png").stat().st_size > 0
    assert out["passed"] and out["robot"] == "two_link_rig"
    # the held force is the static balance p A - k_s (gap + delta) to 0.1 %; the
    # leak-free p_s A - spring lies above it by the valve/leakage divider (0.17 %)
    assert out["held_force_N"] == pytest.approx(out["static_force_N"], rel=1e-3)
    assert out["simple_static_force_N"] > out["static_force_N"]
    assert out["energy_audit_relative_error"] <= 1e-9
    assert out["pointwise_relative_error"] <= 1e-9
    assert min(out["joint_excursion_rad"]) > 5e-3           # the arm moved
    text = capsys.readouterr().out
    for needle in ("assumed:", "MPa", "static grasp p A - spring", "energy audit",
                   "simplifications", "bore"):
        assert needle in text
