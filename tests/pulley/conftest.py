"""Shared designs for the pulley tests (each computed once per session)."""

from __future__ import annotations

import pytest

from cdhr_design.pulley import design_pulleys, load_spec


@pytest.fixture(scope="session")
def pendulum_report():
    """All three methods on the inverted-pendulum example (Table 4.1)."""
    return design_pulleys(load_spec("pendulum"))


@pytest.fixture(scope="session")
def generic_report():
    """All three methods on the generic-torque example (Table 4.3)."""
    return design_pulleys(load_spec("generic"))
