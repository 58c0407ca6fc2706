"""Issue 17, the file-encoding class: a Latin-1 character in a CSV header or a TOML
comment, and binary garbage given as CSV, TOML, scenario, pulley spec or controller file,
end in one line naming the file, the first offending byte and its offset, a non-zero exit
(1 for a log, as every log error; 2 for a parameter, scenario, spec or controller file),
no traceback and nothing written; a UTF-8 byte-order mark is accepted."""

from __future__ import annotations

import pytest

from cdhr_design.cli import main
from cdhr_design.identification import bench
from cdhr_design.identification.logs import write_log
from cdhr_design.params import dumps, load_robot

GARBAGE = bytes(range(128, 256)) * 4 + b"\x00\x01\x02"


def _run(capsys, argv):
    code = main(argv)
    err = capsys.readouterr().err.strip()
    return code, err


@pytest.fixture(scope="module")
def harmonic_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("logs") / "harmonic.csv"
    write_log(path, bench.harmonic_bench(seed=1, dwell=1.0).columns)
    return path


def test_latin1_csv_header_and_binary_csv_refused_in_one_line(tmp_path, capsys,
                                                              harmonic_csv):
    text = harmonic_csv.read_text(encoding="utf-8")
    head, rest = text.split("\n", 1)
    bad = tmp_path / "latin1.csv"
    bad.write_bytes((head + ",angle_\N{DEGREE SIGN}\n").encode("latin-1") + rest.encode())
    code, err = _run(capsys, ["identify", "harmonic", str(bad), "--json",
                              str(tmp_path / "fit.json")])
    offset = len(head) + len(",angle_")
    assert code == 2                       # a bad log is bad input
    assert err == (f"cdhr: error: {bad}: not UTF-8 CSV: byte 0xb0 at offset {offset} "
                   "(save the file as UTF-8)")
    garbage = tmp_path / "garbage.csv"
    garbage.write_bytes(GARBAGE)
    code, err = _run(capsys, ["identify", "harmonic", str(garbage)])
    assert code == 2 and "garbage.csv: not UTF-8 CSV: byte 0x80 at offset 0" in err
    assert "\n" not in err and not (tmp_path / "fit.json").exists()


def test_bom_is_accepted(tmp_path, capsys, harmonic_csv):
    bom = tmp_path / "bom.csv"
    bom.write_bytes(b"\xef\xbb\xbf" + harmonic_csv.read_bytes())
    assert main(["identify", "harmonic", str(bom)]) == 0
    toml = tmp_path / "rig.toml"
    toml.write_bytes(b"\xef\xbb\xbf" + dumps(load_robot("two_link_rig")).encode())
    assert load_robot(str(toml)).name == "two_link_rig"
    capsys.readouterr()


@pytest.mark.parametrize("argv, what", [
    (["params", "show", "{f}"], "TOML"),
    (["plan", "{f}"], "TOML"),
    (["pulley", "design", "{f}"], "TOML"),
    (["validate", "--controllers", "{f}"], "JSON"),
    (["synth", "arm", "--poses", "{f}"], "CSV"),
])
def test_binary_input_files_refused_naming_the_offset(tmp_path, capsys, argv, what):
    f = tmp_path / "input.bin"
    f.write_bytes(GARBAGE)
    code, err = _run(capsys, [a.format(f=f) for a in argv])
    assert code == 2, err
    assert f"{f}: not UTF-8 {what}: byte 0x80 at offset 0" in err
    assert "\n" not in err and "Traceback" not in err


def test_latin1_toml_comment_names_the_byte(tmp_path, capsys):
    text = dumps(load_robot("two_link_rig"))
    f = tmp_path / "rig.toml"
    f.write_bytes(("# cable at 20 \N{DEGREE SIGN}C\n" + text).encode("latin-1"))
    code, err = _run(capsys, ["params", "show", str(f)])
    assert code == 2
    assert err == (f"cdhr: error: {f}: not UTF-8 TOML: byte 0xb0 at offset 14 "
                   "(save the file as UTF-8)")
