"""Inner-loop pipeline on joint 5: generalised plant, LMI synthesis, reduction and
verification on the real plant."""

from __future__ import annotations

import control
import numpy as np
import pytest

from cdhr_design.synthesis.inner import design_inner_loop, reduce_fast_modes


def _close(gen, k):
    """Lower LFT of the augw plant (inputs [w; u], outputs [z; v], D22 = 0), u = K v."""
    a, b, c, d = (np.asarray(m, float) for m in (gen.A, gen.B, gen.C, gen.D))
    b1, b2, c1, c2 = b[:, :-1], b[:, -1:], c[:-1], c[-1:]
    d11, d12, d21 = d[:-1, :-1], d[:-1, -1:], d[-1:, :-1]
    ak, bk, ck, dk = (np.atleast_2d(np.asarray(m, float)) for m in (k.A, k.B, k.C, k.D))
    acl = np.block([[a + b2 @ dk @ c2, b2 @ ck], [bk @ c2, ak]])
    bcl = np.vstack([b1 + b2 @ dk @ d21, bk @ d21])
    ccl = np.hstack([c1 + d12 @ dk @ c2, d12 @ ck])
    return control.ss(acl, bcl, ccl, d11 + d12 @ dk @ d21)


def _paper_design(shared, joint):
    """Design on the printed weights B.5-B.10, shared by the tests of this module and
    studies/ch3_inner_loop.py's test (tests/conftest.py: computed once per process)."""
    return shared.design_inner_loop("planar6_ansaldo", joint, weights_kind="paper",
                                    robust=False)


def _riccati_reference(gen, delta=1e-3, rtol=1e-5):
    """Riccati optimum of the generalised plant ``gen`` (one measurement, one control),
    computed here independently of the library: python-control's ``hinfsyn`` needs the
    jw-axis integrator of B.4 regularised (a disturbance ``delta`` at the plant input, as in
    studies/ch3_inner_loop.py), and its own gamma iteration (SLICOT SB10AD) returns a
    destabilising controller on this plant (J5: level 1.1007, closed-loop pole at +1.04
    rad/s), so the level is bisected here on SB10AD's fixed-level sibling SB10FD, a level
    counting only when python-control's lft closed loop is stable and its linfnorm is at
    most the level. Returns the least verified norm on ``gen`` (an upper bound of the
    optimum of ``gen``: every controller's norm on ``gen`` is at most that on the
    regularised plant)."""
    from slycot import sb10fd

    a, b, c, d = (np.asarray(m, float) for m in (gen.A, gen.B, gen.C, gen.D))
    reg = control.ss(a, np.hstack([b[:, :1], delta * b[:, 1:], b[:, 1:]]), c,
                     np.hstack([d[:, :1], delta * d[:, 1:], d[:, 1:]]))
    best = np.inf

    def ok(g):
        nonlocal best
        try:
            k = control.ss(*sb10fd(a.shape[0], 3, c.shape[0], 1, 1, g, reg.A, reg.B, reg.C,
                                   reg.D)[:4])
        except Exception:  # noqa: BLE001 - SB10FD: no admissible controller at g
            return False
        cl = reg.lft(k)
        if np.max(np.linalg.eigvals(cl.A).real) >= 0 or control.linfnorm(cl)[0] > g:
            return False
        best = min(best, control.linfnorm(gen.lft(k))[0])
        return True

    lo, hi = 0.5, 4.0
    assert ok(hi) and not ok(lo)
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return best


@pytest.fixture(scope="module")
def design(shared):
    return _paper_design(shared, 5)


@pytest.mark.parametrize("joint", [5, 6])
def test_printed_weights_reach_the_riccati_optimum_and_table_3_1(joint, shared):
    """Issue 13: with B.5-B.10 as printed, the synthesised level is within 1 % of the
    Riccati optimum (measured 1.1020 vs 1.1034 (J5), 1.1224 vs 1.1194 (J6)) whatever the SDP
    solver's version, and the reduced controller meets every Table 3.1 line on the real
    plant; the result says which path produced it."""
    from cdhr_design.synthesis.hinf import METHODS, STATUSES
    from cdhr_design.synthesis.inner import mixed_sensitivity_plant

    des = _paper_design(shared, joint)
    syn = des.synthesis
    assert syn.method in METHODS and syn.solver_status in STATUSES and syn.passed
    gen, _ = mixed_sensitivity_plant(des.nominal, des.weights, None, paper=True)
    ours = control.linfnorm(gen.lft(des.full))[0]
    assert ours == pytest.approx(syn.gamma_achieved, rel=1e-6)
    assert np.max(np.linalg.eigvals(gen.lft(des.full).A).real) < 0
    assert ours == pytest.approx(_riccati_reference(gen), rel=0.01)
    assert des.verification_reduced.passed, des.verification_reduced.table()
    assert des.verification_full.passed, des.verification_full.table()


def test_synthesised_loop_is_stable_on_the_real_plant(design):
    assert design.synthesis.stable
    assert design.verification_full.stable and design.verification_reduced.stable
    # the reported level is the closed-loop H-infinity norm, checked here by a sweep
    from cdhr_design.synthesis.inner import mixed_sensitivity_plant
    gen, _w3 = mixed_sensitivity_plant(design.nominal, design.weights, None, paper=True)
    cl = _close(gen, design.full)
    w = np.logspace(-6, 6, 4000)
    resp = np.asarray(control.frequency_response(cl, w).complex)     # (nz, 1, nw)
    peak = np.sqrt((np.abs(resp) ** 2).sum(axis=0)).max()            # one input: column norm
    assert peak == pytest.approx(design.synthesis.gamma_achieved, rel=0.01)


def test_reduction_keeps_the_low_frequency_controller(design):
    full, red = design.full, design.reduced
    assert red.nstates < full.nstates
    assert np.all(np.abs(red.poles()) < 500.0)
    w = np.logspace(-3, 1.5, 20)                        # up to ~30 rad/s, below the cut
    f = control.frequency_response(full, w).complex.ravel()
    r = control.frequency_response(red, w).complex.ravel()
    np.testing.assert_allclose(np.abs(r), np.abs(f), rtol=0.02)


def test_reduce_fast_modes_is_exact_on_separated_dynamics():
    s = control.tf("s")
    slow = 5.0 * (s + 1.6) / ((s + 0.144) * (s**2 + 52.55 * s + 1376))
    k = control.ss(slow * 1 / (1 + s / 2e4))
    r = reduce_fast_modes(k, cutoff=500.0)
    assert r.nstates == 3
    np.testing.assert_allclose(np.sort_complex(r.poles()), np.sort_complex(
        control.ss(slow).poles()), rtol=1e-3)


@pytest.fixture(scope="module", params=[5, 6])
def derived(request, shared):
    """The derived-weights design (shared with the report section's and the study's tests)."""
    return shared.design_inner_loop("planar6_ansaldo", request.param)


def test_derived_design_meets_every_requirement_on_the_real_plant(derived):
    """Acceptance (issue): the synthesised and the reduced controllers meet every Table 3.1
    line on the real plant G_p G_a, and the reduced one on all 17 plants of the cable-
    parameter box (Table A.2 bounds)."""
    for ver in (derived.verification_full, derived.verification_reduced):
        assert ver.stable
        assert {c.name for c in ver.checks} == {"e_dFc (ramp)", "dFc_dp", "dFc_ds", "t_r",
                                                "t_s,2%", "overshoot"}
        assert ver.passed, ver.table()
    assert derived.robust.samples == 17 and derived.robust.passed, derived.robust.table()
    assert derived.passed
    assert derived.reduced.nstates < derived.full.nstates


def test_derived_design_is_near_the_riccati_optimum(derived):
    """The synthesised level is within 1 % of the Riccati optimum of the plant regularised
    by a disturbance delta = 1e-3 at the plant input (:func:`_riccati_reference`), evaluated
    on the unregularised generalised plant."""
    from cdhr_design.synthesis.inner import mixed_sensitivity_plant

    gen, _ = mixed_sensitivity_plant(derived.nominal, derived.weights, derived.uncertainty)
    ours = control.linfnorm(_close(gen, derived.full))[0]
    assert ours == pytest.approx(derived.synthesis.gamma_achieved, rel=1e-3)
    assert ours == pytest.approx(_riccati_reference(gen), rel=0.01)


def test_restore_integrator_changes_only_the_low_frequencies():
    """K (s + p) / s: a pole at the origin, the response above 10 eps within 1 %."""
    from cdhr_design.synthesis.inner import restore_integrator

    s = control.tf("s")
    k = control.ss(5.0 * (s + 1.6) * (s + 1e-4) / ((s + 1.5e-3) * (s**2 + 52 * s + 1376)))
    ki, note = restore_integrator(k, 1.5e-3)
    assert "moved to the origin" in note
    assert np.min(np.abs(ki.poles())) < 1e-9
    w = np.logspace(np.log10(1.5e-2), 2, 30)
    np.testing.assert_allclose(np.abs(control.frequency_response(ki, w).complex.ravel()),
                               np.abs(control.frequency_response(k, w).complex.ravel()),
                               rtol=0.01)
    same, note2 = restore_integrator(k, 1.0)
    assert "no integrator restored" in note2 and same.nstates == k.nstates


def test_mode_split_is_exact_and_keeps_the_near_integrator():
    """The block-diagonal split of a controller into its near-integrator mode and the rest
    sums to the same transfer function (1e-9), and the mode keeps its pole exactly."""
    from cdhr_design.synthesis.reduction import _separate, near_integrator

    s = control.tf("s")
    k = control.ss(5.0 * (s + 1.6) * (s + 1e-4) * (s + 30)
                   / ((s + 1.5e-3) * (s**2 + 52 * s + 1376) * (s + 200)))
    p = near_integrator(k, 1.5e-3)
    assert p.real == pytest.approx(-1.5e-3, rel=1e-9)
    a, b, c, d = (np.atleast_2d(np.asarray(m, float)) for m in (k.A, k.B, k.C, k.D))
    (a1, b1, c1), (a2, b2, c2) = _separate(a, b, c, lambda re, im: abs(complex(re, im) - p)
                                           <= 1e-9)
    assert a1.shape == (1, 1) and a1[0, 0] == pytest.approx(-1.5e-3, rel=1e-9)
    total = control.ss(a1, b1, c1, 0) + control.ss(a2, b2, c2, d)
    w = np.logspace(-5, 4, 40)
    np.testing.assert_allclose(control.frequency_response(total, w).complex.ravel(),
                               control.frequency_response(k, w).complex.ravel(), rtol=1e-9)
    assert near_integrator(k, 1.0) is None


def test_reduced_controllers_keep_their_integrator():
    """Planar joint 3 (derived weights, Riccati path): the reduction keeps W1's
    near-integrator, so the reduced controller has its pole at the origin (balanced
    truncation of the whole controller moved it to -0.13 rad/s and the whole-arm
    optimiser, which needs one integrator per joint, refused the start)."""
    from cdhr_design.synthesis.inner import design_inner_loop

    d = design_inner_loop("planar6_ansaldo", 3, robust=False, method="riccati")
    poles = control.ss(d.reduced).poles()
    assert np.sum(np.abs(poles) < 1e-9) == 1
    assert d.passed


def test_design_speaks_the_result_protocol(design, tmp_path):
    """The design, its verifications and its synthesis answer passed / status / table /
    to_dict / to_json alike; each Table 3.1 line is a '<=' Check (cli JSON keys kept)."""
    import json

    from cdhr_design.results import Check, Status

    ver = design.verification_reduced
    assert all(isinstance(c, Check) and c.sense == "<=" for c in ver.checks)
    assert ver.status is (Status.PASSED if ver.passed else Status.FAILED)
    assert design.status is (Status.PASSED if design.passed else Status.FAILED)
    line = ver.to_dict()["t_r"]
    assert {"required", "achieved", "unit", "pass"} <= set(line)
    assert line["pass"] == ver.checks[3].passed and line["unit"] == "s"
    doc = json.loads(design.to_json(tmp_path / "d.json"))
    assert doc == json.loads((tmp_path / "d.json").read_text())
    assert doc["verification"] == json.loads(json.dumps(ver.to_dict()))
    assert doc["method"] == design.synthesis.method and doc["passed"] == design.passed
    assert doc["status"] == design.status.value and doc["parameter_box"] is None
    assert "reduced controller on the real plant" in design.table()
    import matplotlib.pyplot as plt

    figs = design.plot()
    assert len(figs) == 2 and all(f.axes for f in figs)
    for f in figs:
        plt.close(f)
    paths = design.plot(tmp_path)
    assert [p.name for p in paths] == ["inner_J5_frequency.png", "inner_J5_step.png"]
    assert all(p.stat().st_size > 0 for p in paths)


def test_unknown_weights_kind_is_bad_input():
    from cdhr_design.errors import InputError

    with pytest.raises(InputError, match="weights_kind"):
        design_inner_loop("planar6_ansaldo", 5, weights_kind="printed")
