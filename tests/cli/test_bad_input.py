"""Bad command-line input of every command ends in one line, a non-zero exit, nothing
written: numeric flags (issue 17's "CLI values" class), output targets ("output
paths"), a closed pipe and a full disk ("streams"). Each case fails before any model is
built, so the suite is quick."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

from cdhr_design.cli import main

#: (argv, the flag the message must name): values no command can use
BAD_VALUES = [
    (["synth", "inner", "--joint", "0"], "--joint"),
    (["synth", "inner", "--joint", "-1"], "--joint"),
    (["synth", "inner", "--rate", "nan"], "--rate"),
    (["synth", "arm", "--max-iter", "0"], "--max-iter"),
    (["synth", "hinf", "p.npz", "--nmeas", "0"], "--nmeas"),
    (["pulley", "design", "--robot", "planar6_ansaldo", "--joint", "0"], "--joint"),
    (["plan", "--example", "manhole_inspection", "--dt", "0"], "--dt"),
    (["plan", "--example", "manhole_inspection", "--dt", "nan"], "--dt"),
    (["plan", "--example", "manhole_inspection", "--intervals", "0"], "--intervals"),
    (["validate", "--modes", "-3"], "--modes"),
    (["validate", "--seed", "-1"], "--seed"),
    (["validate", "--rate", "inf"], "--rate"),
    (["validate", "--inner-gain", "0"], "--inner-gain"),
    (["robustness", "--samples", "0"], "--samples"),
    (["robustness", "--workers", "0"], "--workers"),
    (["simulate-bench", "harmonic", "--out", "x.csv", "--noise", "nan"], "--noise"),
    (["identify", "cable", "log.csv", "--length", "-1"], "--length"),
]


def _tree(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("argv, flag", BAD_VALUES, ids=lambda v: " ".join(v)
                         if isinstance(v, list) else v)
def test_bad_flag_values_are_one_line_exit_2(argv, flag, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as info:
        main(argv)
    err = capsys.readouterr().err
    assert info.value.code == 2
    assert len(err.strip().splitlines()) == 1 and flag in err and "Traceback" not in err
    assert _tree(tmp_path) == {}


def test_output_targets_are_checked_before_any_work(tmp_path, capsys):
    keep = tmp_path / "earlier.json"
    keep.write_text('{"an": "earlier result"}')
    folder = tmp_path / "a_dir"
    folder.mkdir()
    before = _tree(tmp_path)
    cases = [
        (["validate", "--json", str(tmp_path / "missing" / "v.json")], "--json", "folder"),
        (["validate", "--json", str(folder)], "--json", "is a directory"),
        (["validate", "--plot", str(keep)], "--plot", "a folder or a figure file"),
        (["plan", "--example", "manhole_inspection", "--plot", str(tmp_path / "f.png")],
         "--plot", "several figures; give a folder"),
        (["identify", "harmonic", "x.csv", "--plot", str(tmp_path / "fit.xyz")], "--plot",
         ".png, .pdf, .svg"),
        (["pulley", "design", "--example", "pendulum", "--stl", str(tmp_path / "p.obj")],
         "--stl", ".stl"),
        (["plan", "--example", "manhole_inspection", "--out", str(folder)], "--out",
         "is a directory"),
        (["synth", "inner", "--c-header", str(tmp_path / "no" / "k.h")], "--c-header",
         "folder"),
    ]
    for argv, flag, message in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1, err
        assert flag in err and message in err, err
    assert _tree(tmp_path) == before


def test_plot_means_the_same_in_every_command():
    from cdhr_design.cli.values import figure_path

    assert figure_path("figs", "fit.png") == Path("figs") / "fit.png"
    assert figure_path("mine.PDF", "fit.png") == Path("mine.PDF")


def test_a_negative_first_angle_is_a_value_not_a_flag():
    from cdhr_design.cli.parser import build_parser
    from cdhr_design.cli.values import join_negative_values

    argv = ["pulley", "design", "--robot", "planar6_ansaldo", "--joint", "2", "--pose",
            "-1.5708,0,0,0,0,0"]
    args = build_parser().parse_args(join_negative_values(argv))
    assert args.pose == "-1.5708,0,0,0,0,0" and args.robot_joint == 2
    args = build_parser().parse_args(join_negative_values(
        ["validate", "--trajectory", "-0.1:0.1:0.02:0.01"]))
    assert args.trajectory == "-0.1:0.1:0.02:0.01"


def test_a_closed_pipe_is_not_a_traceback():
    proc = subprocess.run(f"{sys.executable} -m cdhr_design.cli params show planar6_ansaldo"
                          " | head -1", shell=True, capture_output=True, text=True)
    assert proc.stdout.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_a_full_disk_is_one_line_exit_1():
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "cdhr_design.cli", "params", "dump",
                               "two_link_rig"], stdout=full, stderr=subprocess.PIPE,
                              text=True)
    assert proc.returncode == 1
    assert proc.stderr.strip().splitlines() == [
        "cdhr: error: cannot write the output: No space left on device"]


@pytest.mark.parametrize("interrupt", [KeyboardInterrupt, RuntimeError])
def test_a_command_that_stops_half_way_writes_nothing(tmp_path, monkeypatch, capsys,
                                                      interrupt):
    """pulley design writes STL, then the figure, then JSON: stopped at the figure (Ctrl-C
    or a failure), neither the STL nor the JSON appears and an earlier JSON stays."""
    import cdhr_design.plotting.pulley as plotting_pulley

    earlier = tmp_path / "p.json"
    earlier.write_text("earlier good result")

    def stop(*_a, **_k):
        raise interrupt("stopped while drawing")

    monkeypatch.setattr(plotting_pulley, "plot_torque", stop)
    argv = ["pulley", "design", "--example", "pendulum", "--method", "analytic",
            "--stl", str(tmp_path / "p.stl"), "--plot", str(tmp_path / "p.png"),
            "--json", str(earlier)]
    if interrupt is KeyboardInterrupt:
        assert main(argv) == 130
        assert "interrupted" in capsys.readouterr().err
    else:
        with pytest.raises(RuntimeError):
            main(argv)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.json"]
    assert earlier.read_text() == "earlier good result"


def _bad_robot_files(folder: Path) -> dict[str, tuple[Path, str]]:
    """Robot files of the 'recursive', 'overflow', 'nesting' and 'encoding' classes:
    name -> (file, words the one-line message must hold)."""
    from cdhr_design import params

    text = params.resolve("two_link_rig").read_text(encoding="utf-8")
    material = next(line for line in text.splitlines() if line.startswith("cable_material"))
    files = {}
    rec = folder / "recursive.toml"
    rec.write_text(text.replace(material, f'cable_material = "{rec}"', 1), encoding="utf-8")
    files["recursive"] = (rec, "names this robot file itself")
    over = folder / "overflow.toml"
    over.write_text(text.replace("mass_kg = [", "mass_kg = [1e300, ", 1)
                    .replace("mass_kg = [1e300, ", "mass_kg = [1e300, 1.0] #", 1),
                    encoding="utf-8")
    files["overflow"] = (over, "mass_kg")
    deep = folder / "deep.toml"
    deep.write_text("x = " + "[" * 5000 + "]" * 5000 + "\n", encoding="utf-8")
    files["nesting"] = (deep, "nested")
    latin = folder / "latin1.toml"
    latin.write_bytes(("# K\N{DEGREE SIGN}\n" + text).encode("latin-1", errors="replace"))
    files["encoding"] = (latin, "not UTF-8")
    return files


#: every command that loads a robot parameter set, with the flag that names it
ROBOT_COMMANDS = [
    ["report", "--fast", "--robot"],
    ["synth", "inner", "--robot"],
    ["synth", "arm", "--robot"],
    ["validate", "--robot"],
    ["robustness", "--samples", "2", "--robot"],
    ["pulley", "design", "--joint", "2", "--robot"],
    ["simulate-bench", "bushing", "--out", "b.csv", "--robot"],
]


@pytest.mark.parametrize("kind", ["recursive", "overflow", "nesting", "encoding"])
@pytest.mark.parametrize("command", ROBOT_COMMANDS, ids=lambda c: " ".join(c[:2]))
def test_every_robot_command_refuses_each_bad_robot_file(command, kind, tmp_path,
                                                         monkeypatch, capsys):
    files = _bad_robot_files(tmp_path)
    path, words = files[kind]
    monkeypatch.chdir(tmp_path)
    before = _tree(tmp_path)
    argv = [*command, str(path)]
    if command[0] == "report":
        argv += ["--out", str(tmp_path / "report")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err and words in err, err
    assert _tree(tmp_path) == before


try:
    from hypothesis import given, settings
    from hypothesis import strategies as st
except ImportError:                                  # pragma: no cover - [test] has it
    given = None

if given is not None:
    from cdhr_design.cli.values import nonnegative_int, positive_float, positive_int

    @settings(max_examples=200, deadline=None)
    @given(st.floats(allow_nan=True, allow_infinity=True))
    def test_positive_float_flags_take_exactly_the_finite_positive_numbers(x):
        import argparse
        import math

        try:
            value = positive_float(repr(x))
        except argparse.ArgumentTypeError as exc:
            assert not (math.isfinite(x) and x > 0), exc
            assert "\n" not in str(exc)
        else:
            assert math.isfinite(x) and x > 0 and value == x

    @settings(max_examples=200, deadline=None)
    @given(st.one_of(st.integers(-10**6, 10**6), st.text(max_size=8)))
    def test_integer_flags_take_exactly_their_range(v):
        import argparse

        for parse, low in ((positive_int, 1), (nonnegative_int, 0)):
            try:
                value = parse(str(v))
            except argparse.ArgumentTypeError:
                ok = False
                try:
                    ok = int(str(v)) >= low
                except ValueError:
                    pass
                assert not ok
            else:
                assert value == int(str(v)) >= low


@pytest.mark.parametrize("argv, words", [
    (["pulley", "design", "--robot", "planar6_ansaldo", "--joint", "2", "--pose",
      "nan,0,0,0,0,0"], "finite joint angles"),
    (["validate", "--trajectory", "0:100:0.02:0.01"], "2 pi"),
    (["validate", "--trajectory", "0:0.5:0.0001:0.01"], "a validation run may take"),
])
def test_values_that_would_run_for_hours_or_crash_deep_inside(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err, err
