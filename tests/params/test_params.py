"""Parameter sets: built-in values against the dissertation tables, validation, round trip."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cdhr_design import params
from cdhr_design.params import ParameterError


@pytest.mark.parametrize("name", params.builtin_names())
def test_builtin_round_trip(name, tmp_path):
    obj = params.load(name)
    path = tmp_path / f"{name}.toml"
    params.dump(obj, path)
    again = params.load(path)
    assert params.equal(obj, again)


def test_planar6_table_values_in_si():
    r = params.load_robot("planar6_ansaldo")
    assert r.n_joints == 6 and r.n_rows == 6
    # Table A.4: L_m of joint 5 = 0.690 mH, K_i of joint 5 = 18.789 V/(mA s)
    assert r.motor.inductance[4] == pytest.approx(0.690e-3, rel=1e-12)
    assert r.driver.ki[4] == pytest.approx(18789.0, rel=1e-12)
    # c_m joint 1 = 5.6280 uNms/rad, J_m = 72.85 g cm^2, omega_n = 6118 rpm
    assert r.motor.damping[0] == pytest.approx(5.628e-6, rel=1e-12)
    assert r.motor.inertia[0] == pytest.approx(72.85e-7, rel=1e-12)
    assert r.motor.nominal_speed[0] == pytest.approx(6118 * 2 * math.pi / 60, rel=1e-12)
    # N_t = p / (2 pi N_g) with p = 3 mm/rev and N_g = 212.34 (Table A.4)
    assert r.transmission_ratio[0] == pytest.approx(3e-3 / (2 * math.pi * 212.34), rel=1e-12)
    # cable: Table A.2 K1 = 2.933e5 N; Table A.4 l_c, T_p
    assert r.cable_material.K1 == pytest.approx(2.933e5)
    assert r.cables.length.tolist() == [1.0, 1.5, 2.0, 2.5, 2.9, 3.4]
    assert r.cables.preload.tolist() == [990, 825, 610, 400, 210, 150]
    np.testing.assert_allclose(np.diag(r.cable_jacobian_matrix()), 0.055)


def test_lead_angle_matches_pitch_and_diameter():
    """Table A.4 is self-consistent: tan(alpha) = p / (pi d) to 1 %."""
    r = params.load_robot("planar6_ansaldo")
    tan_alpha = r.screw.pitch[0] / (math.pi * r.screw.mean_diameter[0])
    assert math.tan(r.screw.lead_angle[0]) == pytest.approx(tan_alpha, rel=0.01)


def test_spatial_coupled_jacobian_is_lower_triangular_with_cosines():
    r = params.load_robot("spatial5_concept")
    q = np.array([0.1, -0.2, 0.3, -0.4, 0.5])
    jl = r.cable_jacobian_matrix(q)
    assert np.allclose(np.triu(jl, 1), 0.0)
    assert jl[3, 1] == pytest.approx(0.040 * math.cos(-0.2))
    assert jl[2, 2] == pytest.approx(0.065 * math.cos(0.3))


def test_gear_bench_friction_tables():
    r = params.load_robot("gear_joint_bench")
    assert r.harmonic_friction.alpha[0] == pytest.approx(77.7e-3)   # Table 5.2
    assert r.harmonic_friction.beta[0] == pytest.approx(20e-3)
    assert r.bushing_friction.b11.tolist() == [-0.7088, -1.411]      # Table 5.3
    assert r.bushing_friction.c2[0] == pytest.approx(-0.04185)


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return path


def _planar_text() -> str:
    return params.resolve("planar6_ansaldo").read_text()


@pytest.mark.parametrize("edit, key", [
    (("resistance_ohm = [4.198, 2.434, 2.397, 2.325, 2.546, 2.497]\n", ""), "resistance_ohm"),
    (("mass_kg = [2.16,", "mass_kg = [-2.16,"), "mass_kg"),
    (("voltage_max_V = 48", 'voltage_max_V = "forty-eight"'), "voltage_max_V"),
    (("pitch_mm_rev = 3", "pitch_mm_rev = 3\npitch_typo_mm = 4"), "pitch_typo_mm"),
    (("preload_N = [990, 825, 610, 400, 210, 150]", "preload_N = [990, 825]"), "preload_N"),
])
def test_bad_input_names_file_and_key(tmp_path, edit, key):
    text = _planar_text()
    assert edit[0] in text
    path = _write(tmp_path, text.replace(edit[0], edit[1], 1))
    with pytest.raises(ParameterError) as err:
        params.load(path)
    msg = str(err.value)
    assert str(path) in msg and key in msg and "\n" not in msg


def test_unit_suffix_alternatives_are_equivalent(tmp_path):
    text = _planar_text().replace("inductance_mH = [1.139, 0.691, 0.682, 0.694, 0.690, 0.679]",
                                  "inductance_H = [1.139e-3, 0.691e-3, 0.682e-3, 0.694e-3, "
                                  "0.690e-3, 0.679e-3]")
    r = params.load(_write(tmp_path, text))
    assert params.equal(r, params.load("planar6_ansaldo"))


def test_unknown_name_is_reported():
    with pytest.raises(ParameterError, match="not a built-in set"):
        params.load("no_such_robot")


@pytest.mark.parametrize("edit, key, message", [
    # finite as written, inf after the mA -> A conversion
    (("ki_V_mAs = ", "ki_V_mAs = 1e306 #"), "ki_V_mAs", "expected a finite number"),
    (("mass_kg = [2.16,", "mass_kg = [1e300,"), "mass_kg", "outside the range"),
    (("mass_kg = [2.16,", "mass_kg = [1e-300,"), "mass_kg", "outside the range"),
])
def test_values_out_of_physical_range_after_conversion(tmp_path, edit, key, message):
    text = _planar_text()
    assert edit[0] in text
    path = _write(tmp_path, text.replace(edit[0], edit[1], 1))
    with pytest.raises(ParameterError) as err:
        params.load(path)
    msg = str(err.value)
    assert str(path) in msg and key in msg and message in msg and "\n" not in msg


def test_a_material_reference_to_the_file_itself_is_refused_not_followed(tmp_path):
    path = tmp_path / "robot.toml"
    text = _planar_text()
    old = next(line for line in text.splitlines() if line.startswith("cable_material"))
    path.write_text(text.replace(old, f'cable_material = "{path}"', 1))
    with pytest.raises(ParameterError, match="names this robot file itself"):
        params.load(path)
    other = tmp_path / "other.toml"
    other.write_text(text)
    path.write_text(text.replace(old, f'cable_material = "{other}"', 1))
    with pytest.raises(ParameterError, match="is not a cable material set"):
        params.load(path)


def test_absurd_nesting_is_refused_in_one_line(tmp_path):
    deep = tmp_path / "deep.toml"
    deep.write_text("x = " + "[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(ParameterError) as err:
        params.load(deep)
    assert str(deep) in str(err.value) and "nested" in str(err.value)
    tables = tmp_path / "tables.toml"
    tables.write_text("[" + ".".join(f"t{k}" for k in range(20)) + "]\nx = 1\n")
    with pytest.raises(ParameterError, match="nested more than 8 deep"):
        params.load(tables)
