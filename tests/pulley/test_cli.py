"""cdhr pulley design: examples, exports and refusal to export an infeasible design."""

from __future__ import annotations

import json
import os
import stat

import pytest
import trimesh

from cdhr_design.cli import main


def test_pendulum_example_exports_a_watertight_pair(tmp_path, capsys):
    stl, js = tmp_path / "p.stl", tmp_path / "p.json"
    assert main(["pulley", "design", "--example", "pendulum", "--stl", str(stl),
                 "--json", str(js)]) == 0
    for k in (1, 2):
        mesh = trimesh.load(tmp_path / f"p_{k}.stl")
        assert mesh.is_watertight and mesh.volume > 0
    doc = json.loads(js.read_text())
    assert js.stat().st_size < 100_000                  # was 2.2 MB of point lists
    mask = os.umask(0)
    os.umask(mask)
    for path in (js, tmp_path / "p_1.stl", tmp_path / "p_2.stl"):
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask     # not 0600
    assert doc["designs"]["analytic"]["feasible"] is True
    assert doc["designs"]["analytic"]["max_abs_error_Nm"] < 1e-3      # round-off (4.4.1)
    assert doc["designs"]["refined"]["max_abs_error_Nm"] < 2.2         # published convex max
    assert "refined" in capsys.readouterr().out


def test_infeasible_analytic_generic_writes_nothing(tmp_path):
    stl = tmp_path / "g.stl"
    rc = main(["pulley", "design", "--example", "generic", "--method", "analytic",
               "--stl", str(stl)])
    assert rc != 0
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("pose", ["0,0", "a,b,c,d,e,f"])
def test_bad_pose_is_one_line(pose, capsys):
    rc = main(["pulley", "design", "--robot", "planar6_ansaldo", "--joint", "2",
               "--pose", pose])
    assert rc != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--pose" in err[0]
