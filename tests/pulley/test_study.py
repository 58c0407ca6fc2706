"""The chapter-4 study runs (as in the test suite of every study) and its figures exist."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

STUDY = Path(__file__).resolve().parents[2] / "studies" / "ch4_pulley.py"


def _load():
    spec = importlib.util.spec_from_file_location("ch4_pulley", STUDY)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_study_prints_tables_and_saves_figures(tmp_path, capsys):
    study = _load()
    out = study.run(tmp_path)
    text = capsys.readouterr().out
    assert "Table 4.2" in text and "Table 4.4" in text and "published" in text
    for name in ("pendulum_profiles", "pendulum_torque", "radius", "generic_profiles",
                 "generic_torque", "generic_constraints"):
        assert (tmp_path / f"ch4_{name}.png").stat().st_size > 10_000
    assert out["pendulum"]["d_off_Nm"] == pytest.approx(79.6, abs=0.05)
    assert out["generic"]["d_off_Nm"] == pytest.approx(86.4, abs=0.05)
    assert out["generic"]["analytic"]["feasible"] is False
    assert out["spring"]["k_45mm_N_m"] == pytest.approx(30e3, abs=500)
    assert out["spring"]["k_90mm_N_m"] == pytest.approx(8e3, abs=500)
    assert out["spring"]["mean_radius_90_m"] == pytest.approx(0.090, abs=0.005)
    for name, pub in (("pendulum", 2.2), ("generic", 6.4)):
        assert out[name]["refined"]["max_abs_error_Nm"] < pub
