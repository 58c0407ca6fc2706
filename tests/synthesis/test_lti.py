"""The vectorised step and ramp responses equal python-control's simulation."""

import control
import numpy as np
import pytest

from cdhr_design.synthesis.lti import ramp_response_at, step_response_samples


def _stable(seed: int, n: int, outputs: int = 1) -> control.StateSpace:
    s = control.rss(n, outputs, 1, strictly_proper=False)
    rng = np.random.default_rng(seed)
    a = np.asarray(s.A) - (0.2 + rng.uniform()) * np.eye(n)
    return control.ss(a, s.B, s.C, s.D)


@pytest.mark.parametrize("n,outputs,points", [(1, 1, 7), (6, 2, 1000), (12, 1, 20001)])
def test_step_response_equals_forced_response(n, outputs, points) -> None:
    np.random.seed(n)
    s = _stable(n, n, outputs)
    t = np.linspace(0.0, 25.0, points)
    ref = np.asarray(control.step_response(s, T=t).outputs).reshape(outputs, -1)
    ours = step_response_samples(s, t)
    assert ours.shape == ref.shape
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


def test_ramp_value_equals_forced_response() -> None:
    np.random.seed(3)
    s = _stable(3, 8)
    t = np.linspace(0.0, 30.0, 30001)
    ref = float(np.ravel(control.forced_response(s, T=t, U=0.7 * t).outputs)[-1])
    assert ramp_response_at(s, 30.0, 0.7)[0] == pytest.approx(ref, rel=1e-9)


def test_first_order_closed_forms() -> None:
    """1/(tau s + 1): step 1 - exp(-t/tau), ramp t - tau (1 - exp(-t/tau))."""
    tau = 0.3
    g = control.tf([1.0], [tau, 1.0])
    t = np.linspace(0.0, 2.0, 401)
    np.testing.assert_allclose(step_response_samples(g, t)[0], 1 - np.exp(-t / tau),
                               atol=1e-12)
    assert ramp_response_at(g, 2.0)[0] == pytest.approx(2.0 - tau * (1 - np.exp(-2.0 / tau)),
                                                       rel=1e-12)


def test_bad_grid_is_refused() -> None:
    with pytest.raises(ValueError, match="uniformly spaced"):
        step_response_samples(control.tf([1], [1, 1]), np.array([0.0, 0.1, 0.3]))
