"""Figures are written through the atomic writer: complete files, usual permissions."""

from __future__ import annotations

import os
import stat

from matplotlib.figure import Figure

from cdhr_design.plotting.save import save_figure


def test_figure_file_is_complete_in_its_format_with_mode_0644(tmp_path):
    fig = Figure()                      # no pyplot: no backend, no display
    fig.add_subplot().plot([0, 1], [0, 1])
    old = os.umask(0o022)
    try:
        png = save_figure(fig, tmp_path / "sub" / "f.png", dpi=50)
        svg = save_figure(fig, tmp_path / "f.svg")
    finally:
        os.umask(old)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in svg.read_bytes()[:1000]
    for p in (png, svg):
        assert stat.S_IMODE(p.stat().st_mode) == 0o644
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["f.png", "f.svg", "sub"]
