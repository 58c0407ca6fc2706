"""cdhr report never deletes what it did not write: an existing --out is replaced only if
it is empty or an earlier report (its marker file); anything else is refused in one line,
before any work, and left as it was."""

from __future__ import annotations

import subprocess
import sys

import pytest

from cdhr_design.report.html import MARKER, ReportTargetError, check_target


def _report(out) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cdhr_design.cli", "report", "--fast",
                           "--out", str(out)], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("kind", ["directory with a user's file", "a file"])
def test_foreign_target_is_refused_and_kept(tmp_path, kind):
    if kind == "a file":
        out = tmp_path / "notes.txt"
        out.write_text("mine")
        keep = out
    else:
        out = tmp_path / "mydata"
        out.mkdir()
        keep = out / "thesis.tex"
        keep.write_text("mine")
    proc = _report(out)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(out) in lines[0] and "--out" in lines[0]
    assert keep.read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name]   # nothing else written


def test_own_or_empty_targets_are_accepted(tmp_path):
    assert check_target(tmp_path / "new") == tmp_path / "new"
    (tmp_path / "empty").mkdir()
    assert check_target(tmp_path / "empty") == tmp_path / "empty"
    old = tmp_path / "old_report"
    old.mkdir()
    (old / MARKER).write_text("written by cdhr report")
    (old / "index.html").write_text("<html></html>")
    assert check_target(old) == old
    (old / MARKER).unlink()
    with pytest.raises(ReportTargetError, match="refusing to replace"):
        check_target(old)
