"""Atomic writes: the permissions a user expects, and all files or none."""

from __future__ import annotations

import os
import stat
from contextlib import contextmanager

import pytest

from cdhr_design.fileio import atomic_write, atomic_write_bytes, atomic_write_text, new_directory


@contextmanager
def _umask(mask):
    old = os.umask(mask)
    try:
        yield
    finally:
        os.umask(old)


def _mode(path):
    return stat.S_IMODE(os.stat(path).st_mode)


@pytest.mark.parametrize("mask, file_mode, dir_mode", [(0o022, 0o644, 0o755),
                                                       (0o077, 0o600, 0o700),
                                                       (0o002, 0o664, 0o775)])
def test_new_files_get_0666_minus_umask(tmp_path, mask, file_mode, dir_mode):
    with _umask(mask):
        atomic_write_text(tmp_path / "a.json", "{}")
        atomic_write_bytes(tmp_path / "b.stl", b"solid")
        atomic_write({tmp_path / "c.dxf": "0\nEOF\n", tmp_path / "d.npz": b"PK"})
        made = new_directory(tmp_path, ".report-")
    for name in ("a.json", "b.stl", "c.dxf", "d.npz"):
        assert _mode(tmp_path / name) == file_mode, name
    assert _mode(made) == dir_mode
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == [made.name]


def test_an_existing_file_keeps_its_mode(tmp_path):
    path = tmp_path / "script.sh"
    path.write_text("old")
    path.chmod(0o750)
    with _umask(0o022):
        atomic_write_text(path, "new")
    assert path.read_text() == "new" and _mode(path) == 0o750


def test_several_files_all_or_nothing(tmp_path):
    (tmp_path / "keep.txt").write_text("before")
    with pytest.raises(OSError):        # the third file's folder is a file: cannot be made
        atomic_write({tmp_path / "keep.txt": "after", tmp_path / "new.txt": "x",
                      tmp_path / "keep.txt" / "bad.txt": "y"})
    assert (tmp_path / "keep.txt").read_text() == "before"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]     # no temp left
    paths = atomic_write({tmp_path / "sub" / "a.txt": "é", tmp_path / "b.bin": b"\x00\x01"})
    assert [p.read_bytes() for p in paths] == ["é".encode(), b"\x00\x01"]


def test_docstring_examples():
    import doctest

    from cdhr_design import fileio

    assert doctest.testmod(fileio).failed == 0


def test_check_output_refuses_each_bad_target_in_one_line(tmp_path):
    import os

    from cdhr_design.errors import InputError
    from cdhr_design.fileio import FIGURE_SUFFIXES, check_output

    assert check_output(tmp_path / "a.json", "--json") == tmp_path / "a.json"
    assert check_output(tmp_path / "new_dir", "--plot", kind="dir") == tmp_path / "new_dir"
    cases = [
        (tmp_path / "missing" / "a.json", {}, "--json", "folder"),
        (tmp_path, {}, "--json", "is a directory"),
        (tmp_path / "x.xyz", {"suffixes": FIGURE_SUFFIXES}, "--plot", ".png, .pdf, .svg"),
        (tmp_path / "missing" / "deeper", {"kind": "dir"}, "--out", "does not exist"),
        ("", {}, "--json", "empty"),
    ]
    f = tmp_path / "file.txt"
    f.write_text("keep")
    cases.append((f, {"kind": "dir"}, "--out", "is a file"))
    if os.geteuid() != 0:                                   # root may write anywhere
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        cases.append((ro / "a.json", {}, "--json", "not writable"))
    for path, kw, flag, message in cases:
        with pytest.raises(InputError) as info:
            check_output(path, flag, **kw)
        text = str(info.value)
        assert text.startswith(flag) and message in text and "\n" not in text, text
    assert f.read_text() == "keep"
