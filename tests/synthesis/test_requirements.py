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
    against the printed 3.53 is the largest difference)."""
    ours, paper = weights(Requirements(), pole), paper_weights(joint)
    for name in ("W1", "W2", "W_T"):
        np.testing.assert_allclose(_mag(getattr(ours, name)), _mag(getattr(paper, name)),
                                   rtol=0.05, err_msg=name)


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
