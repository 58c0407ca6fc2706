"""Studies run as tests (fast mode) and their published values hold."""

from __future__ import annotations

import pytest


def test_ch3_plants_reproduce_table_b1(tmp_path, capsys, load_study):
    """Every entry of Tables B.1a/B.1b within 0.5 % (three printed digits), except the
    flagged ones, which stay within their stated discrepancy."""
    study = load_study("ch3_plants")
    ours = study.run(tmp_path)
    assert (tmp_path / "ch3_cable_bode.png").stat().st_size > 0
    for joint, entries in study.PUBLISHED.items():
        for key, pub in entries.items():
            if (joint, key) in study.FLAGGED:
                continue
            assert ours[joint][key] == pytest.approx(pub, rel=study.TOLERANCE), (joint, key)
    # the flagged gains: 2 c2 / l_c, 0.6 % above the print
    assert ours[5]["K_pdc"] == pytest.approx(2 * 5.78e9 / 2.9, rel=1e-9)
    assert ours[5]["K_pdc"] == pytest.approx(3.96e9, rel=1e-2)
    assert ours[6]["K_pn"] == pytest.approx(1.65e5, rel=1e-2)
    assert "published" in capsys.readouterr().out


def test_ch4_pulley_acceptance(tmp_path, capsys, load_study):
    """Chapter 4 acceptance (issue tolerances): analytic generic infeasible (curvature
    zero at 0.54 +- 0.01 rad on one pulley, non-regular point at 0.91 +- 0.02 rad on the
    other); analytic pendulum feasible with ~0 error; convex feasible in both; d_off 79.6
    and 86.4 (Tables 4.1, 4.3); refined below convex and below the published convex
    maxima 2.2 and 6.4 N m."""
    study = load_study("ch4_pulley")
    out = study.run(tmp_path)
    assert any(tmp_path.iterdir())
    assert out["pendulum"]["d_off_Nm"] == pytest.approx(79.6, abs=0.05)
    assert out["generic"]["d_off_Nm"] == pytest.approx(86.4, abs=0.05)
    pend, gen = out["pendulum"], out["generic"]
    assert pend["analytic"]["feasible"] and pend["analytic"]["max_abs_error_Nm"] < 1e-3
    assert not gen["analytic"]["feasible"]
    kinds = {(k, round(d, 3)) for _p, k, _a, d in gen["analytic"]["failures"]}
    assert any(k == "curvature" and abs(d - 0.54) <= 0.01 for k, d in kinds)
    assert any(k == "non_regular" and abs(d - 0.91) <= 0.02 for k, d in kinds)
    for ex, published in ((pend, 2.2), (gen, 6.4)):
        assert ex["convex"]["feasible"] and ex["refined"]["feasible"]
        assert ex["refined"]["max_abs_error_Nm"] < ex["convex"]["max_abs_error_Nm"]
        assert ex["refined"]["max_abs_error_Nm"] < published
    assert "Table 4.2" in capsys.readouterr().out


def test_ch3_inner_loop_reproduces_table_b3(capsys, shared_results, load_study):
    """The paper's controllers B.11/B.12 on our real plant give Table B.3 within the
    stated tolerances, and meet every Table 3.1 requirement."""
    study = load_study("ch3_inner_loop")
    ours = study.run()
    for joint, col in ((5, 0), (6, 1)):
        assert ours[joint]["_passed"]
        for name, published in study.PUBLISHED.items():
            tol = study.TOLERANCE[name][0]
            assert ours[joint][name] == pytest.approx(published[col], rel=tol), (joint, name)
    assert "Table B.3" in capsys.readouterr().out


def test_ch3_inner_loop_synthesis_beside_the_paper(capsys, shared_results, load_study):
    """The synthesised controllers meet Table 3.1 (full, reduced, parameter box); on the
    printed weights our level is within 1 % of python-control's Riccati hinfsyn on the
    regularised plant and not above the paper's controllers' (the SDP alone, whose level
    depends on Clarabel's version, is printed, not pinned)."""
    study = load_study("ch3_inner_loop")
    res = study.run_synthesis(None)
    for joint in (5, 6):
        d, lev = res[joint]["design"], res[joint]["levels"]
        syn = res[joint]["paper_weights"].synthesis
        assert d.passed
        assert d.reduced.nstates <= 4
        ours = lev[f"ours ({syn.method})"]
        assert ours == pytest.approx(lev["Riccati (regularised)"], rel=0.01)
        assert ours <= lev["paper B.11/B.12"]
        assert res[joint]["paper_weights"].verification_reduced.passed
    assert "Printed weights: ours" in capsys.readouterr().out


def test_ch3_cascade_table_3_2_side_by_side(capsys, shared_results, load_study):
    """Table 3.2 beside ours on the nonlinear rig: the loop is bounded and settles, and the
    study's explanation holds: at constant velocity the position error is the force error
    through the outer stiffness K_P (3.16 as printed, 225 N/rad), within a factor 1.5.
    The entries outside the factor two the published data support are listed, not hidden."""
    study = load_study("ch3_cascade")
    res = study.run(None)
    rep = res["report"]
    for j in ("J5", "J6"):
        assert rep.value(f"residual vibration {j}") < 1e-4
        e_q, e_f = res["ours"][f"e_q {j}"][1], res["ours"][f"e_dF {j}"][1]
        assert 1 / 1.5 <= e_q / (e_f / 225.0) <= 1.5
    out = capsys.readouterr().out
    assert "Table 3.2" in out and "outside a factor of two" in out
    for entry in res["outside"]:
        assert entry in out
    assert res["arm_report"].passed and "experiment" in out and "PASSED" in out


def test_ch4_pulley_in_the_loop(capsys, load_study):
    """With the pair the J5 cables stop carrying the gravity load; the quasi-static current
    budget used for the gear-ratio scan reproduces the simulated RMS current within 5 %;
    the pair allows a lower reduction for the same rated current."""
    study = load_study("ch4_pulley_in_loop")
    out = study.run(None)
    without, with_ = out["without pulleys"], out["with the J5 pair"]
    assert abs(with_["mean_dF_N"]) < 0.1 * abs(without["mean_dF_N"])
    for o in (without, with_):
        assert o["budget_rms_A"] == pytest.approx(o["rms_A"], rel=0.05)
    assert with_["rms_A"] < without["rms_A"]
    assert out["speed_gain"] > 1.0
    assert "least N_g within i_n" in capsys.readouterr().out


def test_ch2_cable_damping_decides_the_per_joint_verdict(shared_results, load_study):
    """studies/ch2_cable_damping.py: the per-joint design (B.13) on the coupled arm at
    four manhole poses is unstable at tau_d = 5e-4 s (stable scales end below 1; the
    issue measured 0.62) and stable with margin at 2e-3 s (the issue: up to 2.72); and a
    cyclic test at large amplitude pins the Bouc-Wen stiffness at least 3 x better than
    one at small amplitude (rate-independent loss grows from a^3)."""
    from cdhr_design.params import load, load_robot
    from cdhr_design.trajectory import load_scenario, plan_kinematic

    ch2 = load_study("ch2_cable_damping")
    robot = load_robot("planar6_ansaldo")
    poses = plan_kinematic(load_scenario("manhole_inspection"), robot).poses(4)
    table = ch2.stability_table({"per joint": ch2.per_joint_design(robot)}, poses,
                                taus=(5e-4, 2e-3))["per joint"]
    low, high = table
    assert not low["stable_as_designed"] and low["stable_scales"][1] < 1.0
    assert high["stable_as_designed"] and high["stable_scales"][1] >= 2.0
    assert low["least_damping"] < 0 < high["least_damping"]
    mat = load("zylon_pbo")
    small = ch2._widths("small", ch2.db.cyclic_bench(seed=5, amplitudes=(1e-4,),
                                                     frequencies=(2.0, 10.0)), mat)
    large = ch2._widths("large", ch2.db.cyclic_bench(seed=5, amplitudes=(1e-3,),
                                                     frequencies=(2.0, 10.0)), mat)
    assert small["k_h"] > 3 * large["k_h"]
