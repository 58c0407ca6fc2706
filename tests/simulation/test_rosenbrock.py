"""Fixed-step RODAS3: order, L-stability, energy balance, agreement with CVODES."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cdhr_design.models import robots
from cdhr_design.report.compute import rest_state
from cdhr_design.simulation import simulate
from cdhr_design.simulation.energy import energy_audit
from cdhr_design.simulation.rosenbrock import RODAS3, rosenbrock_step, stability_function


@pytest.fixture(scope="module")
def rig():
    s = robots.build("two_link_rig", friction_law="tanh", friction_band=1.0)
    return s, rest_state(s, [-math.pi / 2, 0.0])


def test_stability_function_is_l_stable_and_third_order():
    """R(z) -> 0 as z -> -inf (stiff modes are damped in one step), |R| <= 1 on the
    imaginary axis (A-stable), and the local error R(z) - e^z is O(z^4): halving z
    divides it by 16 (order 3)."""
    assert abs(stability_function(-1e8)) < 1e-6
    y = np.linspace(-200.0, 200.0, 4001)
    assert np.abs(stability_function(1j * y)).max() <= 1.0 + 1e-12
    for z in (0.1j, -0.1, 0.05 + 0.1j):
        e1 = abs(stability_function(z) - np.exp(z))
        e2 = abs(stability_function(z / 2) - np.exp(z / 2))
        assert 14.0 < e1 / e2 < 18.0
    assert RODAS3.stages == 4 and RODAS3.order == 3


def test_converges_at_third_order_to_cvodes(rig):
    """On the (smooth, tanh-friction) rig with the full DC motors: the state after one
    5 ms period from a moving state converges to CVODES at 1e-12 at order ~3."""
    s, x0 = rig
    u = np.array([24.0, -12.0])
    warm = simulate(s, 0.05, x0=x0, inputs=u, rtol=1e-12, atol=1e-14)
    xa = warm.x[-1]
    ref = simulate(s, 0.005, x0=xa, inputs=u, rtol=1e-12, atol=1e-14).x[-1]
    errs = []
    for m in (4, 8, 16):
        xf, _ = rosenbrock_step(s, 0.005, m)(xa, u)
        errs.append(np.abs(np.asarray(xf).ravel() - ref).max() / np.abs(ref).max())
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert errs[-1] < 1e-6
    assert rates.min() > 2.5, (errs, rates)


def test_energy_balance_converges_with_the_fixed_step(rig):
    """The supplied and dissipated energies, integrated by the same steps, balance the
    stored energy to the method's accuracy: the imbalance after voltage steps on the full
    DC motors falls at about third order with the step (measured 5.3e-3, 9.1e-5, 1.3e-6
    for 4, 16, 64 steps per 2 ms) against 5e-9 for CVODES at 1e-10."""
    s, x0 = rig
    steps = [24.0, -12.0]
    errs = []
    for m in (4, 16, 64):
        r = simulate(s, 0.3, x0=x0, inputs=lambda t: steps if t >= 0.02 else [0.0, 0.0],
                     rate=500, method="rodas3", substeps=m)
        audit = energy_audit(r)
        assert audit.supplied[-1] > 0.1
        errs.append(audit.relative_error)
    assert errs[1] < 1e-4 and errs[2] < 3e-6
    assert errs[0] / errs[1] > 30 and errs[1] / errs[2] > 30     # 4^3 = 64 at order 3


def test_bad_step_arguments(rig):
    s, _ = rig
    with pytest.raises(ValueError, match="substeps a positive integer"):
        rosenbrock_step(s, 0.005, 0)


def test_compiled_step_equals_the_flat_step_and_serves_every_step_size(tmp_path,
                                                                         monkeypatch):
    """The compiled step (model with Jacobian, factorisation, model alone and
    substitutions as four C functions, the step size an input) gives the flat SX step of
    the virtual machine to round-off, on the validator's rig model (Karnopp friction,
    symbolic cable material) at 3 and 12 steps per period -- from one library."""
    from cdhr_design import compile_cache as cc
    from cdhr_design.params import load_robot
    from cdhr_design.validation.validator import plant_model
    from cdhr_design.validation.validator import rest_state as held_rest

    if not cc.have_compiler():
        pytest.skip("no C compiler")
    from cdhr_design.simulation import rosenbrock

    monkeypatch.setenv("CDHR_CACHE_DIR", str(tmp_path / "cache"))
    # the model is shared with other tests (the validator's memo): its steps are not
    monkeypatch.setattr(rosenbrock, "_STEPS", rosenbrock.ModelMemo())
    monkeypatch.setattr(rosenbrock, "_INCREMENTS", rosenbrock.ModelMemo())
    robot = load_robot("two_link_rig")
    system, pv = plant_model(robot, voltage_limit=True, cable_damping_time=0.02,
                             pulleys=None)
    x0, _ = held_rest(system, robot, np.array([0.0, 0.3]))
    rng = np.random.default_rng(3)
    n = 64
    xs = x0[:, None] * (1.0 + 1e-3 * rng.standard_normal((system.nx, n)))
    us = rng.uniform(-0.5, 0.5, (system.nu, n))
    ps = np.tile(np.asarray(pv)[:, None], (1, n))
    for substeps in (3, 12):
        flat = rosenbrock_step(system, 0.005, substeps).map(n)(xs, us, ps)
        comp = rosenbrock_step(system, 0.005, substeps, compile_c=True).map(n)(xs, us, ps)
        assert np.abs(np.asarray(flat[0]) - xs).max() > 1e-9        # the states moved
        for a, b in zip(flat, comp, strict=True):
            np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=1e-12, atol=1e-15)
    assert cc.cache_info().entries == 1
