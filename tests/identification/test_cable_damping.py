"""Identification of the cable's structural damping and of Flory's plastic spring from
simulated tensile-rig logs with known truth (cdhr_design.identification.cable_damping).

The benches integrate the continuous per-cable model (models/flory.py) with CVODES from
the exact strain input; the identification uses its own sampled-data model driven by the
noisy, filtered measured strain -- so a recovered truth tests both."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cdhr_design.cli import main
from cdhr_design.identification import damping_bench as db
from cdhr_design.identification.cable_damping import (
    identify_cable_damping,
    identify_flory,
    loss_factor,
)
from cdhr_design.identification.fit import IdentificationError
from cdhr_design.identification.logs import Log
from cdhr_design.params import load
from cdhr_design.validation.arm import damping_range_of
from cdhr_design.validation.validator import damping_time_of

MAT = load("zylon_pbo")
DAMPING = ("K1", "tau_d", "k_h", "beta")


def logs_of(benches, stem="log"):
    return [Log(path=f"{stem}_{i + 1}.csv", columns=b.columns) for i, b in enumerate(benches)]


def covered(fit, truth, names):
    return [fit.interval(k)[0] <= truth[k] <= fit.interval(k)[1] for k in names]


def test_cyclic_tests_recover_the_truth_with_calibrated_intervals():
    """Cyclic tests at 2 amplitudes x 2 frequencies, 6 seeds: tau_d within 3 % of the
    truth, every estimate within three 95 % half-widths of it, and the intervals cover
    the truth in 0.85-1.0 of the 24 checks (binomial sd at nominal 0.95: 0.044)."""
    inside = []
    for seed in range(6):
        benches = db.cyclic_bench(seed=100 + seed, amplitudes=(1e-4, 1e-3),
                                  frequencies=(2.0, 10.0), cycles=3)
        fit = identify_cable_damping(logs_of(benches), [1.27], MAT)
        truth = benches[0].truth
        assert fit.value("tau_d") == pytest.approx(truth["tau_d"], rel=0.03)
        for k in DAMPING:
            lo, hi = fit.interval(k)
            assert abs(fit.value(k) - truth[k]) <= 1.5 * (hi - lo), k
        inside += covered(fit, truth, DAMPING)
    assert 0.85 <= np.mean(inside) <= 1.0


def test_ringdown_pins_the_viscous_part_only_weakly_the_hysteresis():
    """Ring-down of 50 and 100 kg masses (7-10 Hz, strain amplitude ~1.6e-4), 4 seeds:
    tau_d within 10 % and inside its interval in at least 3; the Bouc-Wen element,
    excited at one small amplitude only, is left with intervals many times wider than a
    cyclic test's (the study shows which experiment pins what)."""
    widths, inside = [], []
    for seed in range(4):
        benches = db.ringdown_bench(seed=200 + seed)
        fit = identify_cable_damping(logs_of(benches, "ring"), [1.27], MAT)
        assert fit.value("tau_d") == pytest.approx(benches[0].truth["tau_d"], rel=0.1)
        inside += covered(fit, benches[0].truth, ("tau_d",))
        lo, hi = fit.interval("k_h")
        widths.append((hi - lo) / fit.value("k_h"))
    cyc = identify_cable_damping(logs_of(db.cyclic_bench(seed=1, amplitudes=(1e-4, 1e-3),
                                                         frequencies=(2.0, 10.0),
                                                         cycles=3)), [1.27], MAT)
    lo, hi = cyc.interval("k_h")
    assert min(widths) > 5 * (hi - lo) / cyc.value("k_h")
    assert sum(inside) >= 3


def test_flory_kp_from_loading_unloading_reloading():
    """K_p from triangles to rising maxima on a virgin sample, 12 seeds: within 2 % of
    the truth, and K_p and K_1 inside their 95 % intervals in 0.85-1.0 of the 24 checks.
    (Two choices measured on these logs: without the parallel dashpot as a regressor K_p
    comes out 1.3 % low even without noise; with the running maximum taken of the
    filtered measured force rather than of the fitted one, 0.5-1.8 % low.)"""
    inside = []
    for seed in range(12):
        bench = db.lur_bench(seed=400 + seed)
        fit = identify_flory(logs_of([bench], "lur"), [1.27], MAT)
        assert fit.value("Kp") == pytest.approx(bench.truth["Kp"], rel=0.02)
        inside += covered(fit, bench.truth, ("Kp", "K1"))
    assert 0.85 <= np.mean(inside) <= 1.0


def test_loss_factor_matches_the_simulated_loop():
    """The loss factor of the fitted elements at a log's amplitude and frequency equals
    the truth's: the viscous part eta = omega tau_d exactly, the hysteretic part from the
    closed-form loop (tested against the simulated loop in tests/models/test_flory.py)."""
    truth = {"K1": MAT.K1, "tau_d": 1e-3, "k_h": 0.02 * MAT.K1, "beta": 5e3}
    lf = loss_factor(truth, 4e-4, 4.0)
    assert lf["eta_viscous"] == pytest.approx(2 * np.pi * 4.0 * 1e-3, rel=1e-12)
    # small amplitude: the n = 1 Bouc-Wen loss grows as a^3 (eta ~ a)
    small = [loss_factor(truth, a, 1.0)["eta_hysteretic"] for a in (1e-6, 2e-6)]
    assert small[1] / small[0] == pytest.approx(2.0, rel=1e-2)
    assert lf["zeta"] == pytest.approx(0.5 * (lf["eta_viscous"] + lf["eta_hysteretic"]))


def test_identified_damping_goes_into_the_parameter_set_and_the_validator(tmp_path, capsys):
    """`cdhr simulate-bench cable-cyclic` then `cdhr identify cable-damping ... --out`:
    the written material carries tau_d with its 95 % interval and the Bouc-Wen element;
    a robot using it has that interval as the arm design's damping range and the
    validator's tau_d."""
    out = tmp_path / "cyc.csv"
    assert main(["simulate-bench", "cable-cyclic", "--out", str(out), "--seed", "4"]) == 0
    csvs = sorted(tmp_path.glob("cyc_*.csv"))
    assert len(csvs) == 9
    mat_file, js = tmp_path / "mat.toml", tmp_path / "fit.json"
    assert main(["identify", "cable-damping", *map(str, csvs), "--length", "1.27",
                 "--out", str(mat_file), "--json", str(js)]) == 0
    printed = capsys.readouterr().out
    assert "loss factors of the logs" in printed and "tau_d" in printed
    fit = json.loads(js.read_text())["parameters"]
    truth = json.loads((tmp_path / "cyc_1.truth.json").read_text())["truth"]
    lo, hi = fit["tau_d"]["ci95"]
    assert lo <= truth["tau_d"] <= hi
    mat = load(str(mat_file))
    assert mat.damping_interval == pytest.approx((lo, hi))
    assert "identified" in mat.damping_source
    assert mat.hysteresis_stiffness == pytest.approx(fit["k_h"]["value"])
    k_lo, k_hi = fit["k_h"]["ci95"]
    assert mat.hysteresis_stiffness_uncertainty == pytest.approx(0.5 * (k_hi - k_lo))
    robot = load("planar6_ansaldo")
    import dataclasses

    robot = dataclasses.replace(robot, cable_material=mat)
    assert damping_range_of(robot) == pytest.approx((lo, hi))
    assert damping_time_of(robot) == pytest.approx(fit["tau_d"]["value"])


def test_bad_logs_and_options_are_refused_in_one_line(tmp_path, capsys):
    """A log that does not move, an unknown model, a missing sample length, a Flory log
    that never exceeds its previous maximum: one line naming the file or the option."""
    bench = db.cyclic_bench(seed=0, amplitudes=(1e-4,), frequencies=(2.0,), cycles=3)[0]
    still = dict(bench.columns)
    still["elongation_m"] = np.zeros_like(still["elongation_m"])
    with pytest.raises(IdentificationError, match="still.csv: column 'elongation_m' does "
                                                  "not move"):
        identify_cable_damping([Log(path="still.csv", columns=still)], [1.27], MAT)
    with pytest.raises(IdentificationError, match="model: expected one of"):
        identify_cable_damping(logs_of([bench]), [1.27], MAT, model="maxwell")
    with pytest.raises(IdentificationError, match="2 logs but 3 sample lengths"):
        identify_cable_damping(logs_of([bench, bench]), [1.27, 1.0, 1.0], MAT)
    with pytest.raises(IdentificationError, match="never exceeds the previous maximum"):
        identify_flory([Log(path="cyc.csv", columns=bench.columns)], [1.27], MAT,
                       previous_maximum=2000.0)
    path = tmp_path / "cyc.csv"
    from cdhr_design.identification.logs import write_log

    write_log(path, bench.columns)
    assert main(["identify", "cable-damping", str(path)]) == 2
    assert "give the sample length(s) with --length" in capsys.readouterr().err


def test_response_jacobian_equals_casadis_derivative():
    """The fit's force and Jacobian (one pass of the sensitivity recursion, on the
    compiled step where gcc is) against CasADi's own forward derivative of the same
    recursion in its virtual machine (mapaccum of the step, ca.jacobian): equal to 1e-9,
    on a cyclic bench log at the truth."""
    import casadi as ca

    from cdhr_design.identification.cable_damping import _damping_step, _Response, _strain

    mat = load("zylon_pbo")
    bench = db.cyclic_bench(seed=5, amplitudes=(1e-3,), frequencies=(10.0,))[0]
    t, strain = _strain(Log(path="bench", columns=bench.columns), 1.27, 50.0)
    fixed = [mat.c2, mat.K3, mat.c3]
    theta = np.array([mat.K1, 2e-3, 0.02 * mat.K1, 500.0, 3.0])   # K1, tau_d, k_h, beta, F0
    force, jac = _Response(t, strain, fixed).evaluate(*theta)

    dt = np.diff(t)
    r = np.diff(strain) / dt
    p = ca.MX.sym("p", 5)
    xs = _damping_step().mapaccum("roll", dt.size)(ca.DM.zeros(3), ca.DM(r).T, ca.DM(dt).T,
                                                   ca.vertcat(p[0], p[3]), ca.DM(fixed))
    xs = ca.horzcat(ca.DM.zeros(3), xs)
    rate = np.concatenate([[r[0]], 0.5 * (r[1:] + r[:-1]), [r[-1]]])
    f = (p[4] + p[0] * xs[0, :] + p[2] * xs[2, :] + p[1] * p[0] * ca.DM(rate).T).T
    ref = ca.Function("ref", [p], [f, ca.jacobian(f, p)])
    f_ref, j_ref = (np.asarray(v) for v in ref(theta))
    np.testing.assert_allclose(force, f_ref.ravel(), rtol=1e-12, atol=1e-9)
    scale = np.abs(j_ref).max(axis=0)
    np.testing.assert_allclose(jac / scale, j_ref / scale, rtol=0, atol=1e-9)
