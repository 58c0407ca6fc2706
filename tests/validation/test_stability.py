"""Modes of the sampled closed loop (cdhr_design.validation.stability), checked against the
closed loop itself: a small perturbation of the equilibrium simulated with the validator's
engine grows or decays at the rate and frequency the eigenvalues predict."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cdhr_design.simulation.sampled import simulate_sampled
from cdhr_design.validation.design import ValidationError
from cdhr_design.validation.stability import (
    Linearisation,
    closed_loop_modes,
    inner_gain_margin,
    modes_along,
)

POSE = np.array([0.3, 0.1])


@pytest.fixture(scope="module")
def design(rig_design):
    """The rig's synthesised cascade (built once per session: tests/conftest.py)."""
    return rig_design


def perturbed_run(lin: Linearisation, q, duration: float, kick: float = 1e-4):
    """The frictionless closed loop from its equilibrium at ``q`` with the first link's
    momentum kicked by ``kick`` [kg m^2/s]: (t, joint deviation (K, n) [rad])."""
    x0, z0, rw = lin.equilibrium(q)
    x1 = x0.copy()
    x1[list(lin.system.state_names).index("chain.p[0]")] += kick
    steps = int(round(duration * lin.design.rate))
    n = lin.plant.n_joints
    run = simulate_sampled(lin.system, lin.ctrl.function, duration, x0=x1, z0=z0,
                           references=np.tile(rw[:3 * n], (steps, 1)),
                           exogenous=np.zeros((steps, 2 * n)),
                           measurements=lin.ctrl.measurements, rate=lin.design.rate,
                           substeps=3, outputs=["chain.q"])
    return run.result.t, run.result.outputs["chain.q"] - np.asarray(q)


def test_unstable_mode_grows_as_predicted(design):
    """Three times the synthesised inner gains destabilise the rig: the linearisation
    predicts the growth rate and frequency of the mode, and the perturbed closed loop
    (RODAS3, the validator's engine) grows at that rate within 5 % and oscillates at that
    frequency within 3 % (measured: 1.47 against 1.44 1/s)."""
    bad = design.with_(inner=tuple(c.scaled(3.0) for c in design.inner))
    lin = Linearisation(bad, None, 3)
    modes = lin.at(POSE)
    assert not modes.stable
    assert modes.residual < 1e-6                    # (x*, z*) is a fixed point
    top = modes.modes[0]
    assert top.growth_rate == pytest.approx(modes.growth_rate, rel=1e-9)
    t, dev = perturbed_run(lin, POSE, 5.0)
    amp = np.abs(dev).max(axis=1)
    early, late = (t > 1) & (t < 2), (t > 4) & (t < 5)
    growth = np.log(amp[late].max() / amp[early].max()) / 3.0
    assert growth == pytest.approx(top.growth_rate, rel=0.05)
    sig = dev[late][:, ("J5", "J6").index(top.joints[0][0])]
    spec = np.abs(np.fft.rfft(sig - sig.mean()))
    freq = np.fft.rfftfreq(sig.size, t[1] - t[0])
    assert freq[np.argmax(spec)] == pytest.approx(top.frequency_hz, rel=0.03)


def test_synthesised_design_is_stable_and_a_kick_rings_down(design):
    """The synthesised design on the rig: every eigenvalue inside the unit circle at two
    poses (the slowest, |lambda| ~ 1 - 6e-7, is the cables' creep); a kick rings down at
    the frequency of the least damped oscillatory mode (5.38 Hz predicted, 5.33 Hz
    simulated: within 3 %) and its amplitude falls."""
    for modes in modes_along(design, [POSE, [np.pi / 6, 0.0]]):
        assert modes.stable and modes.residual < 1e-6
        assert "-> stable" in modes.table()
        assert modes.passed and modes.status == "passed"
        doc = json.loads(modes.to_json())
        assert doc["stable"] and doc["spectral_radius"] == modes.spectral_radius
        assert len(doc["modes"]) == len(modes.modes)
    lin = Linearisation(design, None, 3)
    ringing = [m for m in lin.at(POSE).modes if m.frequency_hz > 1.0][0]
    t, dev = perturbed_run(lin, POSE, 4.0)
    amp = np.abs(dev).max(axis=1)
    assert amp[t >= 3].max() < 0.6 * amp[t < 1].max()
    sig = dev[t > 1, 0]
    spec = np.abs(np.fft.rfft(sig - sig.mean()))
    freq = np.fft.rfftfreq(sig.size, t[1] - t[0])
    assert freq[np.argmax(spec)] == pytest.approx(ringing.frequency_hz, rel=0.03)
    with pytest.raises(ValidationError, match="angles"):
        closed_loop_modes(design, [0.1, 0.2, 0.3])


def test_inner_gain_margin_brackets_the_loss_of_stability(design, tmp_path):
    """The affine gain scan agrees with direct linearisations of rescaled designs: just
    inside its upper limit the loop is stable, just outside it grows (measured limit
    1.26 on the rig: the 3x design of the first test lies beyond it)."""
    gm = inner_gain_margin(design, [POSE], times=[0.0])
    assert gm.stable_as_designed and "stable as designed" in gm.describe()
    lo, hi = gm.interval
    assert 1.05 < hi < 3.0 and lo < 0.5
    for factor, stable in ((0.99, True), (1.01, False)):
        scaled = design.with_(inner=tuple(c.scaled(factor * hi) for c in design.inner))
        assert closed_loop_modes(scaled, POSE).stable is stable
    gm.plot(tmp_path / "margin.png")
    assert (tmp_path / "margin.png").stat().st_size > 0
    assert gm.passed and gm.status == "passed" and gm.describe() in gm.table()
    assert json.loads(gm.to_json()) == gm.to_dict()
    modes = closed_loop_modes(design, POSE)
    modes.plot(tmp_path / "modes.png")
    assert (tmp_path / "modes.png").stat().st_size > 0
