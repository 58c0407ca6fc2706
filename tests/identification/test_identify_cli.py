"""cdhr simulate-bench / identify: outputs, column mapping, and one-line errors on bad logs
with nothing written."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from cdhr_design.cli import main
from cdhr_design.identification import bench
from cdhr_design.identification.logs import write_log


def _process(*args):
    """The command as its own process: (exit code, stdout, stderr)."""
    proc = subprocess.run([sys.executable, "-m", "cdhr_design.cli", *args],
                          capture_output=True, text=True)
    return proc.returncode, proc.stdout, proc.stderr


@pytest.fixture
def run(capsys):
    """The command in this process, as the console script calls it (``main``; argparse's
    exit read as the exit code): (exit code, stdout, stderr) -- a second of interpreter
    start and imports less than :func:`_process` per call."""
    def call(*args):
        capsys.readouterr()
        try:
            rc = main(list(args))
        except SystemExit as exc:
            rc = exc.code
        out, err = capsys.readouterr()
        return rc, out, err

    return call


@pytest.fixture(scope="module")
def harmonic_csv(tmp_path_factory):
    d = tmp_path_factory.mktemp("h")
    path = d / "harmonic.csv"
    write_log(path, bench.harmonic_bench(seed=4, dwell=1.0).columns)
    return path


def test_simulate_and_identify_harmonic(tmp_path, capsys):
    log = tmp_path / "h.csv"
    assert main(["simulate-bench", "harmonic", "--out", str(log), "--seed", "7"]) == 0
    truth = json.loads(log.with_suffix(".truth.json").read_text())["truth"]
    out = tmp_path / "bench.toml"
    js = tmp_path / "fit.json"
    png = tmp_path / "fit.png"
    assert main(["identify", "harmonic", str(log), "--out", str(out), "--json", str(js),
                 "--plot", str(png)]) == 0
    printed = capsys.readouterr().out
    assert "Coefficient" in printed and "mNm" in printed
    fit = json.loads(js.read_text())["parameters"]
    for name in ("alpha", "beta"):
        lo, hi = fit[name]["ci95"]
        assert lo <= truth[name] <= hi
        assert fit[name]["unit"] in ("N m", "s/rad")
    assert out.stat().st_size > 0 and png.stat().st_size > 0


def test_column_mapping(tmp_path, harmonic_csv, run):
    text = harmonic_csv.read_text().replace("speed_rad_s", "omega [rad/s]", 1)
    log = tmp_path / "renamed.csv"
    log.write_text(text)
    rc, _out, err = _process("identify", "harmonic", str(log))      # the real command
    assert rc == 2 and "speed_rad_s" in err and "--column" in err
    assert len(err.strip().splitlines()) == 1, err
    rc, out, err = run("identify", "harmonic", str(log), "--column",
                        "speed_rad_s=omega [rad/s]")
    assert rc == 0, err
    assert "alpha" in out


def _bad(tmp_path, harmonic_csv, edit):
    lines = harmonic_csv.read_text().splitlines()
    lines = edit(lines)
    path = tmp_path / "bad.csv"
    path.write_text("\n".join(lines) + "\n")
    return path


CASES = {
    "missing column": (lambda ls: [ls[0].replace("torque_Nm", "torque")] + ls[1:],
                       ["torque_Nm", "missing"]),
    "non-numeric": (lambda ls: ls[:50] + [ls[50].split(",")[0] + ",abc," +
                                          ls[50].split(",")[2]] + ls[51:],
                    ["speed_rad_s", "row 51", "not a number"]),
    "empty cell": (lambda ls: ls[:50] + [ls[50].split(",")[0] + ",," + ls[50].split(",")[2]]
                   + ls[51:], ["speed_rad_s", "row 51", "empty"]),
    "nan cell": (lambda ls: ls[:30] + [",".join(ls[30].split(",")[:2] + ["nan"])] + ls[31:],
                 ["torque_Nm", "row 31", "NaN"]),
    "time not increasing": (lambda ls: ls[:40] + [ls[39]] + ls[41:],
                            ["time_s", "row 41", "not strictly increasing"]),
    "too short": (lambda ls: ls[:6], ["5 data rows"]),
    "single set point": (lambda ls: ls[:150], ["set point", "at least 3"]),
    # silently wrong before: '#' read as a comment (5#7 -> 5), the first of two columns
    "hash in a cell": (lambda ls: ls[:20] + [ls[20].split(",")[0] + ",5#7," +
                                             ls[20].split(",")[2]] + ls[21:],
                       ["speed_rad_s", "row 21", "not a number", "5#7"]),
    "duplicated header": (lambda ls: [ls[0] + ",torque_Nm"] +
                          [line + "," + line.split(",")[2] for line in ls[1:]],
                          ["torque_Nm", "appears 2 times", "columns 3, 4"]),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_logs_one_line_and_nothing_written(tmp_path, harmonic_csv, case, run):
    edit, words = CASES[case]
    path = _bad(tmp_path, harmonic_csv, edit)
    out, js, png = tmp_path / "o.toml", tmp_path / "o.json", tmp_path / "o.png"
    rc, _stdout, err = run("identify", "harmonic", str(path), "--out", str(out),
                            "--json", str(js), "--plot", str(png))
    assert rc != 0
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert str(path) in lines[0]
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert not out.exists() and not js.exists() and not png.exists()


def test_bushing_motion_in_one_direction_is_refused(tmp_path, run):
    b = bench.bushing_bench(seed=1, setpoints=(0.9,))
    path = tmp_path / "one_way.csv"
    write_log(path, b.columns)
    rc, _out, err = run("identify", "bushing", str(path))
    assert rc != 0
    assert "cannot be identified" in err and "cable1.a2" in err and str(path) in err


def test_cable_needs_lengths_and_identifies(tmp_path, capsys, run):
    logs = bench.cable_bench(seed=3, lengths=(1.27, 1.65), hold=60.0)
    paths = []
    for i, b in enumerate(logs):
        p = tmp_path / f"c{i}.csv"
        write_log(p, b.columns)
        paths.append(str(p))
    rc, _out, err = run("identify", "cable", *paths)
    assert rc != 0 and "--length" in err
    assert main(["identify", "cable", *paths, "--length", "1.27", "1.65"]) == 0
    assert "e%" in capsys.readouterr().out


def test_large_log_reads(tmp_path):
    """10^5 rows read correctly (the 10^6-row timing is in benchmarks/)."""
    from cdhr_design.identification.logs import read_log
    n = 100_000
    t = np.arange(n) * 2e-4
    path = tmp_path / "big.csv"
    write_log(path, {"time_s": t, "speed_rad_s": np.sin(t), "torque_Nm": np.cos(t)})
    log = read_log(path, {"time_s": "", "speed_rad_s": "", "torque_Nm": ""})
    assert log.n_rows == n
    np.testing.assert_allclose(log["torque_Nm"], np.cos(t), rtol=1e-8, atol=1e-9)
