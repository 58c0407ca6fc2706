"""The cdhr command: params, report, and one-line errors on bad parameter files."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys

import pytest

from cdhr_design import params
from cdhr_design.cli import main


def test_params_list_and_show(capsys):
    assert main(["params", "list"]) == 0
    out = capsys.readouterr().out
    for name in params.builtin_names():
        assert name in out
    assert main(["params", "show", "planar6_ansaldo"]) == 0
    out = capsys.readouterr().out
    assert "Table A.4" in out and "inductance" in out


def test_params_dump_round_trips(tmp_path, capsys):
    assert main(["params", "dump", "spatial5_concept"]) == 0
    path = tmp_path / "my_robot.toml"
    path.write_text(capsys.readouterr().out)
    assert params.equal(params.load(path), params.load("spatial5_concept"))


BAD = {
    "missing key": ("resistance_ohm = [4.198, 2.434, 2.397, 2.325, 2.546, 2.497]\n", "",
                    "resistance_ohm"),
    "negative mass": ("mass_kg = [2.16,", "mass_kg = [-2.16,", "mass_kg"),
    "non-numeric": ("voltage_max_V = 48", 'voltage_max_V = "48 V"', "voltage_max_V"),
    "unknown field": ("pitch_mm_rev = 3", "pitch_mm_rev = 3\nlead_mm = 3", "lead_mm"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_parameter_file_exits_with_one_line(tmp_path, case):
    old, new, key = BAD[case]
    text = params.resolve("planar6_ansaldo").read_text()
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    for cmd in (["params", "show", str(path)], ["report", "--robot", str(path), "--out",
                                                str(tmp_path / "r")]):
        proc = subprocess.run([sys.executable, "-m", "cdhr_design.cli", *cmd],
                              capture_output=True, text=True)
        assert proc.returncode != 0
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1, proc.stderr
        assert str(path) in lines[0] and key in lines[0]
        assert not (tmp_path / "r").exists()        # nothing half-written


@pytest.fixture(scope="module")
def report_cache(tmp_path_factory):
    """One cache directory for the reports of this module: the sections that do not
    depend on the robot (identification, cable damping) are computed by the first report
    and read back by the next, as a user's second report would."""
    return tmp_path_factory.mktemp("report-cache")


@pytest.mark.parametrize("robot, n_modes", [("two_link_rig", 2), ("gear_joint_bench", 2)])
def test_report_fast_writes_everything(tmp_path, capsys, monkeypatch, report_cache, robot,
                                       n_modes):
    monkeypatch.setenv("CDHR_CACHE_DIR", str(report_cache))
    monkeypatch.setenv("CDHR_RESULT_CACHE", "1")
    out = tmp_path / "rep"
    assert main(["report", "--robot", robot, "--out", str(out), "--fast"]) == 0
    printed = capsys.readouterr().out
    assert "  step simulation: " in printed                     # progress per section
    if robot == "gear_joint_bench":                              # the second report
        assert "identification: " in printed and "from the result cache" in printed
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o777 & ~mask        # not mkdtemp's 0700
    for f in ("index.html", "summary.json", "step_response.png", "modes.png",
              "energy_audit.png", ".cdhr-report"):
        assert (out / f).stat().st_size > 0
        assert stat.S_IMODE((out / f).stat().st_mode) == 0o666 & ~mask
    summary = json.loads((out / "summary.json").read_text())
    assert summary["robot"] == robot
    assert all(v["passed_1e-9"] for v in summary["power_balance"])
    assert summary["step"]["energy_audit_relative_error"] < 1e-5
    assert len([m for m in summary["modes"] if abs(m["eigenvalue"][1]) > 0]) == n_modes
