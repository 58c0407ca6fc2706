"""Design specs: built-in examples, TOML round trip, one-line errors for bad input."""

from __future__ import annotations

import math

import pytest

from cdhr_design.pulley import (
    PulleySpecError,
    builtin_spec_names,
    dumps_spec,
    load_spec,
)
from cdhr_design.pulley.examples import BUILTIN_SPECS


def test_builtin_examples_match_tables_4_1_and_4_3():
    """Table 4.1 / 4.3 values (printed to 4 digits)."""
    assert builtin_spec_names() == ("generic", "pendulum")
    p = load_spec("pendulum")
    assert p.torque.tau_max == pytest.approx(147.1, abs=0.05)          # Table 4.1
    assert (p.stiffness, p.initial_elongation, p.insertion_length) == (30e3, 0.015, 0.25)
    assert p.theta_i == pytest.approx(math.pi / 6) and p.theta_f == pytest.approx(5 * math.pi / 6)
    assert p.order == 5 and p.d_alpha == pytest.approx(8.378e-3, abs=5e-7)
    g = load_spec("generic")
    assert (g.torque.a, g.torque.c) == (147.1, 84.4)                     # Table 4.3
    assert g.split_lambda == 0.5


def test_round_trip(tmp_path):
    for name in builtin_spec_names():
        spec = load_spec(name)
        path = tmp_path / f"{name}.toml"
        path.write_text(dumps_spec(spec))
        again = load_spec(path)
        assert again == spec


def test_units_are_converted(tmp_path):
    text = BUILTIN_SPECS["pendulum"].replace("insertion_length_m = 0.25",
                                             "insertion_length_mm = 250")
    text = text.replace("theta_i_rad = 0.5235987755982988", "theta_i_deg = 30")
    path = tmp_path / "mm.toml"
    path.write_text(text)
    spec = load_spec(path)
    assert spec.insertion_length == pytest.approx(0.25)
    assert spec.theta_i == pytest.approx(math.pi / 6)


def _bad(tmp_path, old: str, new: str):
    text = BUILTIN_SPECS["generic"]
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new))
    with pytest.raises(PulleySpecError) as err:
        load_spec(path)
    msg = str(err.value)
    assert "\n" not in msg
    assert str(path) in msg
    return msg


@pytest.mark.parametrize(("old", "new", "field"), [
    ("theta_f_rad = 2.6179938779914944", "theta_f_rad = 0.5", "theta_f_rad"),
    ("theta_f_rad = 2.6179938779914944", "theta_f_rad = 0.5235987755982988", "theta_f_rad"),
    ("insertion_length_m = 0.25", "insertion_length_m = 0.0", "insertion_length_m"),
    ("insertion_length_m = 0.25", "insertion_length_m = -0.1", "insertion_length_m"),
    ("antagonistic = true", "antagonistic = false", "antagonistic"),
    ("stiffness_N_m = 30e3", "stiffness_N_m = 3e3", "stiffness_N_m"),
    ("stiffness_N_m = 30e3", "stiffness_N_m = -3e3", "stiffness_N_m"),
    ("initial_elongation_m = 0.015", "initial_elongation_m = 0.0", "initial_elongation_m"),
    ("lambda = 0.5", "lambda = 1.5", "lambda"),
    ("d_off_margin = 0.25", "d_off_Nm = 20.0", "d_off_Nm"),
    ("order = 5", "order = 0", "order"),
    ("order = 5", "order = 'five'", "order"),
    ("n_grid = 251", "n_grid = 5", "n_grid"),
    ("n_grid = 251", "n_grid = 2000000", "at most 5001 grid points"),   # before allocating
    ("stiffness_N_m = 30e3", "stiffness_N_m = 1e306", "outside the range"),   # overflow
    ("insertion_length_m = 0.25", "insertion_length_m = 1e200", "outside the range"),
    ("a_Nm = 147.1", "a_Nm = 'big'", "a_Nm"),
    ("a_Nm = 147.1", "a_N = 147.1", "a_N"),
    ("c_Nm = 84.4", "", "c_Nm"),
    ('kind = "generic"', 'kind = "cubic"', "kind"),
])
def test_bad_input_is_one_line_naming_the_field(tmp_path, old, new, field):
    assert field in _bad(tmp_path, old, new)


def test_sign_change_without_split_says_so(tmp_path):
    msg = _bad(tmp_path, "antagonistic = true", "antagonistic = false")
    assert "changes sign" in msg


def test_weak_spring_says_so(tmp_path):
    msg = _bad(tmp_path, "stiffness_N_m = 30e3", "stiffness_N_m = 3e3")
    assert "too weak" in msg and "pulley" in msg


def test_unknown_section_missing_section_bad_toml_missing_file(tmp_path):
    assert "[springs]: unknown section" in _bad(tmp_path, "[spring]", "[springs]")
    path = tmp_path / "broken.toml"
    path.write_text("name = \n")
    with pytest.raises(PulleySpecError, match="not valid TOML"):
        load_spec(path)
    with pytest.raises(PulleySpecError, match="no such spec file"):
        load_spec(tmp_path / "nope.toml")


def test_with_revalidates():
    spec = load_spec("pendulum")
    with pytest.raises(PulleySpecError, match="insertion_length_m"):
        spec.with_(insertion_length=-1.0)
    assert spec.with_(stiffness=40e3).stiffness == 40e3
