"""`cdhr plan`: the built-in inspection plan, its optimal-control refinement, and bad
scenarios refused in one line with nothing written."""

from __future__ import annotations

import json

from cdhr_design.cli import main


def test_plan_example_with_optimise(tmp_path, capsys):
    """The optimal plan, re-simulated open loop (the closed-loop replay of the manhole
    plan with the arm design is tests/validation/test_arm_design.py's)."""
    out, js = tmp_path / "plan.csv", tmp_path / "plan.json"
    rc = main(["plan", "--example", "manhole_inspection", "--dt", "0.02", "--optimise",
               "--intervals", "20", "--out", str(out), "--json", str(js)])
    assert rc == 0
    doc = json.loads(js.read_text())
    assert set(doc) == {"kinematic", "optimal"}
    assert out.stat().st_size > 0
    text = capsys.readouterr().out
    assert "all checks passed: yes" in text and "Solve_Succeeded" in text
    assert "open loop on the full model" in text


def test_plan_unreachable_checkpoint_is_one_line_and_writes_nothing(tmp_path, capsys):
    from importlib import resources

    src = resources.files("cdhr_design.trajectory") / "data" / "manhole_inspection.toml"
    text = src.read_text()
    bad = tmp_path / "far.toml"
    bad.write_text(text.replace("[2.45, 0.0, 0.75]", "[9.0, 0.0, 0.75]", 1))
    assert bad.read_text() != text, "the test needs checkpoint E of the built-in scenario"
    out = tmp_path / "plan.csv"
    assert main(["plan", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(bad) in err and "reach" in err
    assert not out.exists()


def test_plan_that_misses_a_checkpoint_exits_3_and_says_what(tmp_path, capsys):
    """A repulsive sphere 0.11 m above checkpoint D (0.10 m with its safety distance): the
    plan keeps the activation distance from it and misses D; the command
    exits 3 and one stderr line names what was not met with its value and requirement."""
    from importlib import resources

    src = resources.files("cdhr_design.trajectory") / "data" / "manhole_inspection.toml"
    blocked = tmp_path / "blocked.toml"
    blocked.write_text(src.read_text() + '\n[[obstacles]]\nname = "blocker"\n'
                       'kind = "repulsive"\ncentre_m = [2.0, 0.0, 1.06]\nradius_m = 0.08\n'
                       "safety_m = 0.02\n")
    assert main(["plan", str(blocked), "--dt", "0.02"]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("plan: not met:") and " D" in err[0]
