"""`cdhr synth arm` input errors, the arm-design file read by `cdhr validate
--controllers` (its outer gains used), and `validate --modes --poses` writing the
linearised closed loop per pose under "linearised"."""

from __future__ import annotations

import json

import control
import numpy as np
import pytest

from cdhr_design.cli import main
from cdhr_design.params import ParameterError, load_robot
from cdhr_design.synthesis.export import state_space_json
from cdhr_design.validation.arm import read_poses
from cdhr_design.validation.design import (
    load_inner_controllers,
    load_outer_gains,
)


@pytest.mark.parametrize("argv, message", [
    (["--scenario", "manhole_inspection", "--poses", "p.csv"], "not both"),
    (["--robot", "two_link_rig", "--poses", "p.csv"], "header 'q1,q2,q3,q4,q5,q6'; expected q1,q2"),
    (["--poses", "p.csv", "--damping-range", "1e-2", "1e-3"], "expected 0 <= LOW <= HIGH"),
])
def test_synth_arm_refuses_bad_arguments_in_one_line(tmp_path, capsys, monkeypatch, argv,
                                                      message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.csv").write_text("q1,q2,q3,q4,q5,q6\n" + ",".join(["0"] * 6) + "\n")
    assert main(["synth", "arm", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert list(tmp_path.iterdir()) == [tmp_path / "p.csv"]


def test_pose_files_checked_by_row_and_column(tmp_path):
    p = tmp_path / "p.csv"
    p.write_text("q1,q2\n0.1,0.2\n-0.3,0.4\n")
    np.testing.assert_allclose(read_poses(p, 2), [[0.1, 0.2], [-0.3, 0.4]])
    for text, msg in (("a,b\n1,2\n", r"header 'a,b'; expected q1,q2"),
                      ("q1,q2\n1\n", "row 2 has 1 values, expected 2"),
                      ("q1,q2\n1,x\n", "row 2: expected numbers"),
                      ("q1,q2\n1,nan\n", "row 2, column q2: expected a finite angle"),
                      ("q1,q2\n", "no poses after the header"),
                      ("", "empty")):
        p.write_text(text)
        with pytest.raises(ParameterError, match=msg):
            read_poses(p, 2)
    p.write_bytes(b"q1,q2\n\xff\xfe,1\n")
    with pytest.raises(ParameterError, match=r"not UTF-8 CSV: byte 0xff at offset 6"):
        read_poses(p, 2)


@pytest.fixture(scope="module")
def arm_file(tmp_path_factory, rig_design_riccati):
    """A file in the 'synth arm --out' layout holding the rig's per-joint design with
    outer gains 400 and 30 (not the B.13 defaults)."""
    d = rig_design_riccati      # synthesised_design("two_link_rig", synthesis="riccati")
    path = tmp_path_factory.mktemp("arm") / "arm.json"
    inner = [{"joint": c.joint,
              "discrete": state_space_json(control.ss(c.A, c.B, c.C, c.D, c.dt))}
             for c in d.inner]
    path.write_text(json.dumps({"kind": "cdhr arm design", "robot": "two_link_rig",
                                "inner": inner,
                                "outer": {"reading": "cable", "K_P": (400 * np.eye(2)).tolist(),
                                          "K_D": (30 * np.eye(2)).tolist()}}))
    return path, d


def test_arm_file_loads_controllers_and_outer_gains(arm_file, tmp_path):
    path, d = arm_file
    robot = load_robot("two_link_rig")
    inner = load_inner_controllers([path], robot)
    assert [c.joint for c in inner] == [5, 6]
    np.testing.assert_array_equal(inner[0].A, d.inner[0].A)
    gains, reading = load_outer_gains(path, robot)
    assert reading == "cable" and gains.K_P[0, 0] == 400.0 and gains.K_D[1, 1] == 30.0
    doc = json.loads(path.read_text())
    doc["outer"]["K_P"] = [[1.0]]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(ParameterError, match=r"bad.json: outer K_P \(1, 1\).*needs 2 x 2"):
        load_outer_gains(bad, robot)
    doc = json.loads(path.read_text())
    doc["inner"][1]["joint"] = 5
    bad.write_text(json.dumps(doc))
    with pytest.raises(ParameterError, match="a second controller for joint 5"):
        load_inner_controllers([bad], robot)


def test_validate_linearises_at_the_given_poses(arm_file, tmp_path, capsys):
    """--modes 2 --poses FILE: 2 poses along the move and the file's 2; per pose the
    least damping and the stable scales, and the file's outer gains in the run."""
    path, _ = arm_file
    poses = tmp_path / "poses.csv"
    poses.write_text("q1,q2\n0.3,0.1\n-0.2,0.4\n")
    out = tmp_path / "v.json"
    code = main(["validate", "--robot", "two_link_rig", "--controllers", str(path),
                 "--modes", "2", "--poses", str(poses), "--json", str(out)])
    assert code in (0, 3)
    doc = json.loads(out.read_text())
    assert any("K_P diag [400, 400], K_D diag [30, 30]" in n for n in doc["notes"])
    lin = doc["linearised"]
    assert lin["poses"] == 4 and len(lin["per_pose"]) == 4
    assert lin["per_pose"][2]["q_rad"] == [0.3, 0.1]
    for row in lin["per_pose"]:
        lo, hi = row["stable_inner_gain_scales"]
        assert lo < hi and -1.0 <= row["least_damping"] <= 1.0
    assert lin["least_damping"] == min(r["least_damping"] for r in lin["per_pose"])
    assert "least damping ratio over the poses" in capsys.readouterr().out
