"""verify (Table 3.1 on a loop) against python-control computing the same figures with its
own system objects: feedback(series(K, G)), step_info, forced_response and
frequency_response."""

from __future__ import annotations

import control
import numpy as np
import pytest

from cdhr_design.synthesis.plant import joint_plants
from cdhr_design.synthesis.requirements import Requirements
from cdhr_design.synthesis.verification import _loops, verify

S = control.tf("s")
#: eq. (B.11), the paper's joint-5 controller
B11 = 880.85 * (S + 1.6) * (S + 0.682) / ((S + 0.144) * (S**2 + 52.55 * S + 1376))


@pytest.fixture(scope="module")
def loop():
    return control.ss(B11), control.ss(joint_plants("planar6_ansaldo", 5).loop)


def test_closed_loops_equal_python_controls(loop):
    """T and S as arrays equal python-control's feedback(series(K, G)) to round-off:
    same state ordering, so the matrices themselves agree, not only the responses."""
    k, g = loop
    t_cl, s_cl = _loops(k, g)
    ref_t = control.feedback(control.series(k, g), 1)
    ref_s = control.feedback(control.ss([], [], [], [[1.0]]), control.series(k, g))
    for mine, ref in ((t_cl, ref_t), (s_cl, ref_s)):
        for m, r in zip(mine, (ref.A, ref.B, ref.C, ref.D), strict=True):
            np.testing.assert_allclose(m, r, rtol=1e-13, atol=1e-13 * np.abs(r).max())


def test_figures_equal_python_controls(loop):
    """Every Table 3.1 figure of verify against python-control's: step_info's rise and
    settling times (10-90 %, 2 %) within two of its samples (it reads the first sample
    past each level, verify interpolates between samples), its overshoot within 0.1 %,
    the ramp error by forced_response within 1e-6 relative, |S(j w_p)| and |T(j w_s)|
    within 1e-10."""
    k, g = loop
    req = Requirements()
    v = verify(k, g, req)
    got = {c.name: c.achieved for c in v.checks}
    t_cl = control.feedback(control.series(k, g), 1)
    s_cl = control.feedback(control.ss([], [], [], [[1.0]]), control.series(k, g))
    t = np.linspace(0.0, max(20 * req.settling_time_s, 10.0), 40001)
    info = control.step_info(t_cl, T=t, SettlingTimeThreshold=0.02)
    assert got["t_r"] == pytest.approx(info["RiseTime"], abs=2 * t[1])
    assert got["t_s,2%"] == pytest.approx(info["SettlingTime"], abs=2 * t[1])
    assert got["overshoot"] == pytest.approx(info["Overshoot"], rel=1e-3)
    tr = np.linspace(0.0, 30.0, 30001)
    ramp = control.forced_response(s_cl, T=tr, U=req.r0_N_s * tr).outputs[-1]
    assert got["e_dFc (ramp)"] == pytest.approx(abs(ramp), rel=1e-6)
    dp = req.dp0_N * abs(control.frequency_response(s_cl, [req.wp_rad_s]).complex.ravel()[0])
    ds = req.ds0_N * abs(control.frequency_response(t_cl, [req.ws_rad_s]).complex.ravel()[0])
    assert got["dFc_dp"] == pytest.approx(dp, rel=1e-10)
    assert got["dFc_ds"] == pytest.approx(ds, rel=1e-10)


def test_an_unstable_loop_is_reported_unstable(loop):
    """Ten times the gain destabilises the B.11 loop (python-control's poles say so too)."""
    k, g = loop
    ref = control.feedback(control.series(10 * k, g), 1)
    assert np.max(ref.poles().real) > 0
    v = verify(10 * k, g, Requirements())
    assert not v.stable and not v.passed and v.checks == ()
