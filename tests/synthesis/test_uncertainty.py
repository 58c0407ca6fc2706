"""Uncertainty weight W_u (3.13): bounds the relative model error over the Table A.2
parameter box and the neglected dynamics; compared with B.5."""

from __future__ import annotations

import control
import numpy as np
import pytest

from cdhr_design.synthesis.uncertainty import relative_error_envelope, uncertainty_weight


@pytest.fixture(scope="module")
def wu5():
    return uncertainty_weight("planar6_ansaldo", 5)


def test_weight_bounds_the_envelope_and_is_stable_min_phase(wu5):
    assert wu5.margin >= 1.0 - 1e-9
    assert np.all(wu5.magnitude() >= wu5.envelope * (1 - 1e-9))
    assert np.all(np.real(control.poles(wu5.weight)) < 0)
    assert np.all(np.real(control.zeros(wu5.weight)) < 0)
    # also on a finer grid than the one it was fitted on (3 % slack between points)
    w = np.logspace(-7, 5, 1001)
    env, _ = relative_error_envelope("planar6_ansaldo", 5, w)
    assert np.all(wu5.magnitude(w) >= 0.97 * env)


def test_weight_has_the_shape_of_b5(wu5):
    """B.5: W_u5 = (s + 6.36e-4)(s + 720) / ((s + 5.6e-5)(s + 7200)): unit uncertainty at
    DC (the creep pole replaced by an integrator) and at high frequency (the neglected
    current loop), about 0.1 in between. Ours: same structure; the corner frequencies
    within a factor 2 of B.5's and the mid-band level between 0.05 and 0.1 (B.5 keeps
    more margin above the parameter spread)."""
    zeros = np.sort(-np.real(control.zeros(wu5.weight)))
    poles = np.sort(-np.real(control.poles(wu5.weight)))
    for ours, paper in zip(np.concatenate([zeros, poles]), [6.36e-4, 720, 5.6e-5, 7200],
                           strict=True):
        assert paper / 2 <= ours <= paper * 2
    mid = wu5.magnitude([1.0])[0]
    assert 0.05 <= mid <= 0.1
    assert wu5.magnitude([1e-7])[0] == pytest.approx(1.0, abs=0.15)
    assert wu5.magnitude([1e5])[0] == pytest.approx(1.0, abs=0.05)
