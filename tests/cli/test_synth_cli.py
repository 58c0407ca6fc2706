"""`cdhr synth`: generic synthesis from an .npz plant (sign convention checked with
python-control), the inner-loop design's files, and one-line errors on bad input."""

from __future__ import annotations

import json

import control
import numpy as np
import pytest

from cdhr_design.cli import main


def _mixed_sensitivity_npz(path):
    s = control.tf("s")
    g = control.ss(1 / (s * (s + 2)))
    gen = control.augw(g, control.ss(0.5 * (s + 4) / (s + 0.01)),
                       control.ss([], [], [], [[0.1]]), control.ss((s + 1) / (0.01 * s + 10)))
    a, b, c, d = (np.asarray(m, float) for m in (gen.A, gen.B, gen.C, gen.D))
    np.savez(path, A=a, B1=b[:, :1], B2=b[:, 1:], C1=c[:-1], C2=c[-1:], D11=d[:-1, :1],
             D12=d[:-1, 1:], D21=d[-1:, :1])
    return gen


def test_synth_hinf_writes_a_controller_anyone_can_check(tmp_path, capsys):
    gen = _mixed_sensitivity_npz(tmp_path / "p.npz")
    out = tmp_path / "k.json"
    assert main(["synth", "hinf", str(tmp_path / "p.npz"), "--nmeas", "1", "--ncon", "1",
                 "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    k = control.ss(*(np.atleast_2d(np.array(doc[m], float)) for m in ("A", "B", "C", "D")))
    cl = gen.lft(k)                             # u = K y, python-control's convention
    assert np.all(cl.poles().real < 0) and doc["stable"]
    assert control.linfnorm(cl)[0] == pytest.approx(doc["gamma_achieved"], rel=1e-4)
    assert doc["method"] in ("lmi", "riccati") and doc["status"]
    if doc["method"] == "lmi":              # the backed-off LMI controller: not below the SDP
        assert doc["gamma_achieved"] >= doc["gamma_lmi"] * (1 - 1e-6)
    assert f"by the {doc['method']} path" in capsys.readouterr().out


def test_synth_hinf_unstabilisable_plant_says_which_mode(tmp_path, capsys):
    np.savez(tmp_path / "u.npz", A=np.array([[1.0, 0], [0, -1]]), B1=np.ones((2, 1)),
             B2=np.array([[0.0], [1]]), C1=np.ones((1, 2)), C2=np.ones((1, 2)),
             D11=np.zeros((1, 1)), D12=np.ones((1, 1)), D21=np.ones((1, 1)))
    out = tmp_path / "k.json"
    assert main(["synth", "hinf", str(tmp_path / "u.npz"), "--nmeas", "1", "--ncon", "1",
                 "--out", str(out)]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "infeasible" in err[0] and "mode 1 is not stabilisable" in err[0]
    assert not out.exists()


def test_synth_hinf_missing_key_names_it(tmp_path, capsys):
    np.savez(tmp_path / "b.npz", A=np.eye(2))
    assert main(["synth", "hinf", str(tmp_path / "b.npz"), "--nmeas", "1", "--ncon", "1"]) != 0
    err = capsys.readouterr().err.strip()
    assert "b.npz" in err and "B1" in err and "\n" not in err


@pytest.mark.parametrize("body, field", [("rise_time = 0.1", "rise_time"),
                                         ("rise_time_s = -1", "rise_time_s")])
def test_synth_inner_bad_requirements_file(tmp_path, capsys, body, field):
    req = tmp_path / "req.toml"
    req.write_text(f"[requirements]\n{body}\n")
    out = tmp_path / "c.json"
    assert main(["synth", "inner", "--joint", "5", "--requirements", str(req), "--out",
                 str(out)]) != 0
    err = capsys.readouterr().err.strip()
    assert str(req) in err and field in err and "\n" not in err
    assert not out.exists()


def test_synth_inner_unmeetable_requirements_exit_3_and_name_them(tmp_path, capsys):
    req = tmp_path / "req.toml"
    req.write_text("[requirements]\nrise_time_s = 0.001\n")
    assert main(["synth", "inner", "--joint", "5", "--requirements", str(req)]) == 3
    err = capsys.readouterr().err
    assert "requirements not met" in err and "t_r" in err
    assert "rise_time_s / ramp_error_N" in err     # the conflict the weight rules found


def test_synth_inner_default_design_files(tmp_path, capsys):
    out, hdr = tmp_path / "c.json", tmp_path / "c.h"
    assert main(["synth", "inner", "--joint", "6", "--out", str(out), "--c-header",
                 str(hdr)]) == 0
    doc = json.loads(out.read_text())
    assert doc["discrete"]["dt_s"] == pytest.approx(1 / 200)
    assert all(v["pass"] for v in doc["verification"].values())
    assert set(doc["verification"]) == {"e_dFc (ramp)", "dFc_dp", "dFc_ds", "t_r", "t_s,2%",
                                        "overshoot"}
    assert doc["gamma_achieved"] < 1.2
    assert "inner_j6" in hdr.read_text()


def test_validate_exits_nonzero_for_a_bad_design_and_names_the_requirement(tmp_path, capsys):
    """`cdhr validate` gates a design: the inner gain x10 goes into a voltage-limited
    limit cycle, exit 3, the JSON and stderr name the failed requirements. ``--modes``
    says why: the linearised loop is unstable, and stable only below a tenth of the
    synthesised design's own limit of 1.26 (tests/validation/test_stability.py)."""
    out = tmp_path / "v.json"
    rc = main(["validate", "--trajectory", "0:0.05:0.02:0.01", "--inner-gain", "10",
               "--modes", "3", "--json", str(out)])
    assert rc == 3
    doc = json.loads(out.read_text())
    lin = doc["linearised"]
    assert not lin["stable_as_designed"] and lin["poses"] == 3
    assert lin["stable_inner_gain_scales"][1] == pytest.approx(0.126, rel=0.02)
    cap = capsys.readouterr()
    assert "UNSTABLE as designed" in cap.out
    assert not doc["passed"] and "saturation time J5" in doc["failing"]
    assert doc["metrics"]["saturation time J5"]["value"] > 0.2
    assert "validation failed:" in cap.err and "saturation time J5" in cap.err


def test_robustness_cli_serial_two_samples(tmp_path, capsys):
    out = tmp_path / "r.json"
    assert main(["robustness", "--samples", "2", "--executor", "serial", "--trajectory",
                 "0:0.05:0.02:0.01", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["n"] == 2
    assert "pass rate" in capsys.readouterr().out


def test_synth_hinf_reads_python_controls_unpartitioned_layout(tmp_path, capsys):
    gen = _mixed_sensitivity_npz(tmp_path / "p.npz")
    np.savez(tmp_path / "abcd.npz", A=gen.A, B=gen.B, C=gen.C, D=gen.D)
    outs = []
    for name in ("p.npz", "abcd.npz"):
        out = tmp_path / f"{name}.json"
        assert main(["synth", "hinf", str(tmp_path / name), "--nmeas", "1", "--ncon", "1",
                     "--out", str(out)]) == 0
        outs.append(json.loads(out.read_text())["gamma_achieved"])
    assert outs[0] == pytest.approx(outs[1], rel=1e-9)     # the same plant, the same design


@pytest.mark.parametrize("make, message", [
    (lambda p: np.save(p.with_suffix(".npy"), np.eye(2)) or p.with_suffix(".npy"),
     "a single array (.npy)"),
    (lambda p: (p.write_bytes(b"PK\x03\x04 truncated"), p)[1], "cannot read as .npz"),
    (lambda p: (np.savez(p, A=np.array(["x"]), B=np.eye(1), C=np.eye(1), D=np.eye(1)), p)[1],
     "key A: of dtype"),
    (lambda p: (np.savez(p, A=np.eye(2) * 1j, B=np.ones((2, 2)), C=np.ones((2, 2)),
                         D=np.zeros((2, 2))), p)[1], "key A: complex"),
    (lambda p: (np.savez(p, A=np.array([[np.nan]]), B=np.ones((1, 2)), C=np.ones((2, 1)),
                         D=np.zeros((2, 2))), p)[1], "key A: expected finite"),
])
def test_synth_hinf_bad_plant_files_are_one_line(tmp_path, capsys, make, message):
    path = make(tmp_path / "bad.npz")
    assert main(["synth", "hinf", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert str(path) in err and message in err and "\n" not in err


def test_synth_hinf_refuses_the_inner_loop_flags(tmp_path, capsys):
    _mixed_sensitivity_npz(tmp_path / "p.npz")
    assert main(["synth", "hinf", str(tmp_path / "p.npz"), "--joint", "5"]) == 2
    assert "--joint" in capsys.readouterr().err


@pytest.mark.parametrize("flag", ["--sliding-friction", "--bushing-feedforward"])
def test_sliding_friction_flags_need_the_bushing_section(flag, capsys):
    """A robot without [bushing_friction] refuses the eq. (5.13) flags in one line, before
    anything is synthesised or written."""
    assert main(["validate", "--robot", "two_link_rig", flag]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and flag in err[0] and "[bushing_friction]" in err[0]
