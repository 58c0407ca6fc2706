"""Simulator: methods agree, sample-and-hold controller loop, energy audit, friction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cdhr_design.models import robots
from cdhr_design.report.compute import rest_state
from cdhr_design.results import Result, Status
from cdhr_design.simulation import (
    METHODS,
    SimulationError,
    SimulationInputError,
    modal_analysis,
    power_balance_check,
    simulate,
)
from cdhr_design.simulation.energy import energy_audit


@pytest.fixture(scope="module")
def rig():
    s = robots.build("two_link_rig", friction_law="tanh", friction_band=1.0)
    return s, rest_state(s, [-math.pi / 2, 0.0])


def _step(t):
    return [24.0 if t >= 0.02 else 0.0, -12.0 if t >= 0.05 else 0.0]


def test_all_methods_agree(rig):
    s, x0 = rig
    finals = {}
    for m in METHODS:
        # the fixed-step method's accuracy is set by its step (1/4 ms here)
        r = simulate(s, 0.15, x0=x0, inputs=_step, method=m, rate=200, rtol=1e-9,
                     atol=1e-12, substeps=20)
        finals[m] = r.output("chain.q")[-1]
    ref = finals["cvodes"]
    moved = np.abs(ref - x0[s.component_states["chain"]][:2]).max()
    assert moved > 1e-5
    for m, q in finals.items():
        np.testing.assert_allclose(q, ref, atol=1e-4 * moved, err_msg=m)


class _CountingPD:
    """Discrete PD on joint angles -> voltages, recording its call times."""

    measurements = ("chain.q", "chain.qdot")

    def __init__(self, kp, kd):
        self.kp, self.kd, self.calls, self.returned = kp, kd, [], []

    def reset(self):
        self.calls, self.returned = [], []

    def step(self, t, y, r):
        self.calls.append(t)
        q, qd = y[:2], y[2:]
        u = np.clip(self.kp * (r - q) - self.kd * qd, -48, 48)
        self.returned.append(u)
        return u


def test_controller_runs_at_the_sample_rate_with_hold(rig):
    s, x0 = rig
    pd = _CountingPD(kp=4000.0, kd=0.0)
    q0 = x0[s.component_states["chain"]][:2]
    target = q0 + np.array([0.004, -0.003])
    r = simulate(s, 1.0, x0=x0, controller=pd, reference=lambda t: target, rate=200.0)
    np.testing.assert_allclose(np.diff(pd.calls), 1 / 200.0, rtol=1e-9)
    assert len(pd.calls) == 200
    # the hold: the recorded input is what the controller returned at each sample
    assert r.u.shape == (201, 2)
    np.testing.assert_array_equal(r.u[:-1], np.array(pd.returned))
    # and it acts: after 0.3 s the error has shrunk (a plain P loop through elastic cables
    # is not a good controller -- the cascade of chapter 3 is -- so no more is asserted)
    err0 = np.abs(target - q0)
    err = np.abs(r.output("chain.q")[60] - target)
    assert np.all(err < 0.7 * err0)


def test_energy_audit_closes(rig):
    s, x0 = rig
    r = simulate(s, 0.3, x0=x0, inputs=_step, rate=500, rtol=1e-10, atol=1e-13)
    audit = energy_audit(r)
    assert audit.supplied[-1] > 0.1            # joules really flow
    assert audit.relative_error < 1e-6
    # the tolerance is the result's: the default 1e-5 passes, one below the residual fails
    assert audit.passed and audit.status is Status.PASSED
    strict = energy_audit(r, tol=0.5 * audit.relative_error)
    assert not strict.passed and strict.status is Status.FAILED
    assert strict.check.required == 0.5 * audit.relative_error
    assert "energy audit (relative)" in strict.table() and "NO" in strict.table()


def test_non_back_drivable_drive_holds_a_load():
    """Arm stretched horizontally, motors unpowered: with the screw-nut friction (Karnopp
    form of 2.22) gravity cannot turn the motors -- the drive sticks exactly; without the
    friction the cable load back-drives them (slowly: J_m / N_t^2 is 1.7e6 kg at the nut)."""
    held = robots.build("two_link_rig", friction_law="karnopp")
    free = robots.build("two_link_rig", friction=False)
    speed = {}
    for tag, s in (("held", held), ("free", free)):
        x0 = robots.state_at(s, q=[0.0, 0.0])
        r = simulate(s, 1.0, x0=x0, rate=200, rtol=1e-8, atol=1e-11)
        speed[tag] = np.abs(r.output("actuator.speed")).max()
        assert np.abs(r.output("cables.dF")[-1, 0]) > 20.0     # the cables carry gravity
    assert speed["held"] < 1e-9
    assert speed["free"] > 0.1


def test_bad_arguments_are_reported(rig):
    s, x0 = rig
    with pytest.raises(SimulationInputError, match="method"):
        simulate(s, 0.1, x0=x0, method="euler")
    with pytest.raises(SimulationInputError, match="x0 has"):
        simulate(s, 0.1, x0=np.zeros(3))
    with pytest.raises(SimulationInputError, match="inputs has"):
        simulate(s, 0.1, x0=x0, inputs=[1.0])
    with pytest.raises(SimulationInputError, match="t_final and rate must be positive"):
        simulate(s, 0.0, x0=x0)
    assert issubclass(SimulationInputError, ValueError)      # an input error (exit 2)


def test_integrator_failure_is_a_simulation_error():
    s = robots.build("two_link_rig")                 # exact sign: chatters at rest
    x0 = robots.state_at(s, q=[0.0, 0.0])
    with pytest.raises(SimulationError, match="cvodes"):
        simulate(s, 1.0, x0=x0, rate=50, rtol=1e-8, atol=1e-12)


def test_result_plot_forwards_to_plotting(rig, tmp_path):
    s, x0 = rig
    r = simulate(s, 0.05, x0=x0, inputs=_step)
    fig = r.plot(tmp_path / "f.png", outputs=["chain.q", "cables.dF"])
    assert len(fig.axes) == 2 and (tmp_path / "f.png").stat().st_size > 0
    with pytest.raises(KeyError, match="not recorded"):
        r.output("nope")


def test_equilibrium_failure_names_the_state():
    from cdhr_design.models.system import EquilibriumError
    s = robots.build("two_link_rig", friction=False)
    # with the momenta held at p = (1, 0), dq_0/dt = (M^-1 p)_0 > 0 for every q (M^-1 is
    # positive definite): solving for q_0 alone has no solution
    x0 = robots.state_at(s, q=[0.0, 0.0])
    x0[s.state_index("chain.p[0]")] = 1.0
    with pytest.raises(EquilibriumError, match=r"largest in d/dt chain.q\[0\]"):
        s.equilibrium(x0, None, free=["chain.q[0]"])


def test_results_speak_the_protocol(rig, tmp_path):
    """SimulationResult, PowerBalanceCheck and ModalAnalysis: status, passed, table(),
    to_dict(), to_json(path) -> str (the same text as the file)."""
    import json

    s, x0 = rig
    r = simulate(s, 0.05, x0=x0, inputs=_step, outputs=["chain.q"])
    assert isinstance(r, Result) and r.status is Status.SOLVED and r.passed
    assert "simulation of" in r.table() and "cvodes" in r.table()
    text = r.to_json(tmp_path / "run.json")
    doc = json.loads(text)
    assert (tmp_path / "run.json").read_text() == text
    assert doc["status"] == "solved" and doc["rate_Hz"] == 200.0
    assert len(doc["t_s"]) == len(r.t) and np.allclose(doc["outputs"]["chain.q"],
                                                       r.outputs["chain.q"])
    xs, us = r.x[::5], r.u[::5]
    pb = power_balance_check(s, xs, us)
    assert pb.passed and pb.tolerance == 1e-9 and pb.status is Status.PASSED
    assert json.loads(pb.to_json())["passed"] is True
    failing = power_balance_check(s, xs, us, tol=-1.0)     # a tolerance nothing meets
    assert not failing.passed and failing.to_dict()["status"] == "failed"
    modes = modal_analysis(s, x0)
    assert modes.status is Status.SOLVED and modes.passed
    mdoc = json.loads(modes.to_json())
    assert len(mdoc["modes"]) == len(modes.modes)
    assert mdoc["modes"][0]["dominant_states"] == list(modes.modes[0].dominant_states)
