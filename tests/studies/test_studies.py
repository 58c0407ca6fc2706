"""Studies run as tests (fast mode) and their published values hold."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

STUDIES = Path(__file__).resolve().parents[2] / "studies"


def _load(name):
    spec = importlib.util.spec_from_file_location(name, STUDIES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_ch3_plants_reproduce_table_b1(tmp_path, capsys):
    """Every entry of Tables B.1a/B.1b within 0.5 % (three printed digits), except the
    flagged ones, which stay within their stated discrepancy."""
    study = _load("ch3_plants")
    ours = study.run(tmp_path)
    assert (tmp_path / "ch3_cable_bode.png").stat().st_size > 0
    for joint, entries in study.PUBLISHED.items():
        for key, pub in entries.items():
            if (joint, key) in study.FLAGGED:
                continue
            assert ours[joint][key] == pytest.approx(pub, rel=study.TOLERANCE), (joint, key)
    # the flagged gains: 2 c2 / l_c, 0.6 % above the print
    assert ours[5]["K_pdc"] == pytest.approx(2 * 5.78e9 / 2.9, rel=1e-9)
    assert ours[5]["K_pdc"] == pytest.approx(3.96e9, rel=1e-2)
    assert ours[6]["K_pn"] == pytest.approx(1.65e5, rel=1e-2)
    assert "published" in capsys.readouterr().out
