"""Requirements -> weights: the documented rules reproduce B.7-B.10 from Table 3.1/B.2."""

from __future__ import annotations

import control
import numpy as np
import pytest

from cdhr_design.synthesis.requirements import Requirements, paper_weights, weights

W = np.logspace(-4, 4, 81)


def _mag(tf):
    return np.abs(control.frequency_response(tf, W).complex).ravel()


@pytest.mark.parametrize("joint, pole", [(5, 0.6815), (6, 0.6581)])
def test_derived_weights_match_the_printed_ones(joint, pole):
    """|W| within 5 % of B.7 (W1), B.8 (W_T), B.9/B.10 (W2) at every frequency from 1e-4
    to 1e4 rad/s (the printed coefficients have 2-4 digits; our w_S = 1.8/t_r = 3.6 rad/s
    against the printed 3.53 is the largest difference).  The two free choices are given as
    B.7/B.8 make them: eps = 1e-4 a and the high-frequency gain 1000 of W_T."""
    ours = weights(Requirements(), pole, roll_off_gain=1000.0, near_integrator=1e-4)
    paper = paper_weights(joint)
    for name in ("W1", "W2", "W_T"):
        np.testing.assert_allclose(_mag(getattr(ours, name)), _mag(getattr(paper, name)),
                                   rtol=0.05, err_msg=name)


def test_default_weights_keep_the_requirement_asymptotes():
    """The derived defaults (eps = a / 100, HF gain d_s0 / dF_ds) keep W1 = K_v / s between
    10 eps and a / 10 (ramp requirement) and |W_T(j w_s)| = (d_s0 / dF_ds) / sqrt 2."""
    req = Requirements()
    w = weights(req, 0.6815)
    s_p, t_p = req.peaks
    k_v = req.r0_N_s / req.ramp_error_N
    a = (1.8 / req.rise_time_s) ** 2 / (s_p * k_v)
    band = np.logspace(np.log10(10 * a / 100), np.log10(a / 10), 9)
    mag = np.abs(control.frequency_response(w.W1, band).complex).ravel()
    np.testing.assert_allclose(mag, k_v / band, rtol=0.12)
    wt = abs(control.frequency_response(w.W_T, [req.ws_rad_s]).complex.ravel()[0])
    assert wt == pytest.approx(req.ds0_N / req.ds_response_N / np.sqrt(2), rel=0.01)


def test_prototype_numbers():
    r = Requirements()
    assert r.damping == pytest.approx(0.517, abs=1e-3)      # 15 % overshoot
    s_p, t_p = r.peaks
    assert 1 / s_p == pytest.approx(0.69, abs=0.005)         # B.7's gain
    assert 1 / t_p == pytest.approx(1000 * 3473 / 3.92e6, rel=0.01)   # B.8 at DC


def test_bad_requirements():
    with pytest.raises(ValueError, match="rise_time_s"):
        Requirements(rise_time_s=-1.0)
    with pytest.raises(ValueError, match="overshoot"):
        Requirements(overshoot=1.5)


def test_load_requirements_from_toml(tmp_path):
    from cdhr_design.params import ParameterError
    from cdhr_design.synthesis.requirements import load_requirements

    assert load_requirements(None) == Requirements()
    path = tmp_path / "req.toml"
    path.write_text("[requirements]\nrise_time_s = 0.4\novershoot = 0.1\n")
    req = load_requirements(path)
    assert (req.rise_time_s, req.overshoot) == (0.4, 0.1)
    assert req.settling_time_s == Requirements().settling_time_s        # default kept
    for body, key in (("rise_time = 0.4", "rise_time"), ("overshoot = 2.0", "overshoot"),
                      ('rise_time_s = "fast"', "rise_time_s")):
        path.write_text(f"[requirements]\n{body}\n")
        with pytest.raises(ParameterError, match=key) as err:
            load_requirements(path)
        assert str(path) in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(ParameterError, match="cannot read"):
        load_requirements(tmp_path / "missing.toml")


def test_docstring_examples():
    import doctest

    from cdhr_design.synthesis import requirements

    assert doctest.testmod(requirements).failed == 0
