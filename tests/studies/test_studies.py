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


def test_ch2_cable_pair_reproduces_table_b1a(tmp_path, capsys):
    study = _load("ch2_cable_pair")
    results = study.run(tmp_path)
    assert (tmp_path / "ch2_cable_pair_bode.png").stat().st_size > 0
    for joint, ours in results.items():
        for key, pub in study.PUBLISHED[joint].items():
            assert ours[key] == pytest.approx(pub, rel=study.TOLERANCE[key]), (joint, key)
    assert "published" in capsys.readouterr().out
