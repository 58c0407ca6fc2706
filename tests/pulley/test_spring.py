"""Spring sizing, eqs. 4.39-4.42 (section 4.4.1)."""

from __future__ import annotations

import math

import pytest

from cdhr_design.pulley import (
    choose_spring,
    initial_elongation_for_radius,
    stiffness_for_radius,
)

RANGE = 2 * math.pi / 3            # theta_f - theta_i of Table 4.1


def test_stiffness_estimates_of_section_4_4_1():
    """45 mm -> about 30e3 N/m, 90 mm -> about 8e3 N/m (printed to one digit: +-500 N/m)."""
    assert stiffness_for_radius(147.1, 0.045, 0.015, RANGE) == pytest.approx(30e3, abs=500)
    assert stiffness_for_radius(147.1, 0.090, 0.015, RANGE) == pytest.approx(8e3, abs=500)


def test_4_42_inverts_4_41():
    k = stiffness_for_radius(147.1, 0.05, 0.02, RANGE)
    assert initial_elongation_for_radius(147.1, 0.05, k, RANGE) == pytest.approx(0.02)


def test_choose_from_catalogue():
    cat = [5e3, 10e3, 25e3, 32e3, 50e3]
    choice = choose_spring(147.1, 0.045, 0.015, RANGE, cat)
    assert choice.stiffness == 32e3
    assert choice.initial_elongation == pytest.approx(
        147.1 / (32e3 * 0.045) - RANGE * 0.045)
    assert choice.initial_elongation > 0
    with pytest.raises(ValueError, match="no catalogue spring"):
        choose_spring(147.1, 0.045, 0.015, RANGE, [1e7])
    with pytest.raises(ValueError, match="radius"):
        stiffness_for_radius(147.1, 0.0, 0.015, RANGE)
