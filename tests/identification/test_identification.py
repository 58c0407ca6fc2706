"""Identification: recovery of the spec's parameters from simulated bench logs, interval
coverage over seeds, tables, export to parameter files."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cdhr_design import params
from cdhr_design.identification import bench
from cdhr_design.identification.bushing import identify_bushing
from cdhr_design.identification.cable import identify_cable
from cdhr_design.identification.fit import IdentificationError, weighted_least_squares
from cdhr_design.identification.harmonic import identify_harmonic
from cdhr_design.identification.logs import Log
from cdhr_design.models import robots

DAMPING = float(params.load_robot("gear_joint_bench").motor.damping[0])


def _log(b, name="sim"):
    return Log(name, b.columns)


def _covered(fit, truth):
    return {n: fit.interval(n)[0] <= truth[n] <= fit.interval(n)[1] for n in fit.names}


def test_harmonic_recovers_table_5_2():
    """Table 5.2: alpha = 77.7 mN m, beta = 20e-3 s/rad; both inside the 95 % intervals."""
    b = bench.harmonic_bench(seed=3)
    fit = identify_harmonic([_log(b)], damping=DAMPING)
    assert b.truth == {"alpha": pytest.approx(77.7e-3), "beta": pytest.approx(20e-3)}
    assert all(_covered(fit, b.truth).values()), fit.table()
    assert fit.value("alpha") == pytest.approx(77.7e-3, rel=0.01)
    assert fit.r_squared > 0.999


def test_bushing_recovers_table_5_3():
    b = bench.bushing_bench(seed=5)
    fit = identify_bushing([_log(b)])
    assert len(fit.names) == 16
    cov = _covered(fit, b.truth)
    assert sum(cov.values()) >= 14, {k: v for k, v in cov.items() if not v}
    # the b and c coefficients are Table 5.3's own numbers
    assert fit.value("cable1.b11") == pytest.approx(-0.7088, abs=5e-3)
    assert fit.value("cable2.c2") == pytest.approx(-0.0254, abs=2e-3)


def test_bushing_export_refers_the_offsets_to_the_rest_tension():
    """The procedure of 5.2.2 subtracts the mean tension, so the fitted a1, a2 are relative
    to it; Table 5.3's are relative to the rest tension (the preload, 300 N on the bench).
    The rest tension found in the log is the preload within 0.5 N, and the exported set's
    a's are Table 5.3's within two of their fitted 95 % half-widths (the fit's own are off
    by mean - rest, several newtons)."""
    from cdhr_design.identification.export import to_params

    b = bench.bushing_bench(seed=5)
    fit = identify_bushing([_log(b)])
    tension = fit.data["tension"]
    np.testing.assert_allclose(tension["rest_N"], 300.0, atol=0.5)
    shift = tension["mean_N"] - tension["rest_N"]
    assert np.max(np.abs(shift)) > 2.0
    table = params.load_robot("gear_joint_bench").bushing_friction
    out = to_params(fit).bushing_friction
    for c in ("a1", "a2"):
        for k in (0, 1):
            half = fit.half_width(f"cable{k + 1}.{c}")
            assert abs(getattr(out, c)[k] - getattr(table, c)[k]) <= 2 * half, (c, k)
            assert getattr(out, c)[k] == pytest.approx(fit.value(f"cable{k + 1}.{c}")
                                                       + shift[k], abs=1e-12)
    assert "rest tension" in fit.message


def test_cable_recovers_table_a2():
    logs = bench.cable_bench(seed=11)
    fit = identify_cable([_log(b, f"e{i}") for i, b in enumerate(logs)],
                         [b.truth["length"] for b in logs])
    truth = {k: logs[0].truth[k] for k in ("K1", "c2", "K3", "c3")}
    assert truth["K1"] == pytest.approx(2.933e5)          # Table A.2
    assert all(_covered(fit, truth).values()), fit.table()
    # each experiment recovers its own sample's draw: inside the experiment's own 95 %
    # interval (at least 22 of the 24 pairs) and within 5 %
    inside = []
    for b, values, ci in zip(logs, fit.data["per_experiment"],
                             fit.data["per_experiment_ci95"], strict=True):
        own = np.array([b.truth[f"sample.{k}"] for k in ("K1", "c2", "K3", "c3")])
        np.testing.assert_allclose(values, own, rtol=0.05)
        inside += list((ci[:, 0] <= own) & (own <= ci[:, 1]))
    assert sum(inside) >= 22


def test_interval_coverage_over_seeds():
    """Over repeated seeds the 95 % intervals cover the truth at about the nominal rate.

    Harmonic: 20 runs x 2 parameters; bushing: 6 runs x 16 (correlated within a run);
    cable: 8 runs x 4. With the nominal 0.95 the binomial standard deviation of a
    fraction over 40 checks is 0.034; each kind must lie in [0.85, 1.0] (three of those
    below nominal) and the pooled fraction in [0.9, 1.0], which still rejects intervals
    too narrow by a factor 1.5 (true coverage 0.85).
    """
    inside = []
    for seed in range(20):
        b = bench.harmonic_bench(seed=100 + seed, dwell=1.0)
        inside += list(_covered(identify_harmonic([_log(b)], damping=DAMPING),
                                b.truth).values())
    frac_h = np.mean(inside)
    inside = []
    for seed in range(6):
        b = bench.bushing_bench(seed=200 + seed)
        inside += list(_covered(identify_bushing([_log(b)]), b.truth).values())
    frac_b = np.mean(inside)
    inside = []
    for seed in range(8):
        logs = bench.cable_bench(seed=300 + seed, lengths=(1.27, 1.27, 1.65, 1.65),
                                 hold=60.0)
        fit = identify_cable([_log(b) for b in logs], [b.truth["length"] for b in logs])
        inside += list(_covered(fit, {k: logs[0].truth[k] for k in fit.names}).values())
    frac_c = np.mean(inside)
    print(f"coverage of 95 % intervals: harmonic {frac_h:.2f}, bushing {frac_b:.2f}, "
          f"cable {frac_c:.2f}")
    for frac in (frac_h, frac_b, frac_c):
        assert 0.85 <= frac <= 1.0
    assert 0.9 <= (40 * frac_h + 96 * frac_b + 32 * frac_c) / 168 <= 1.0


def test_singular_covariance_names_the_parameters():
    """A model in which two parameters only enter as a product: refused, both named."""
    x = ca.MX.sym("x")
    p = ca.MX.sym("p", 3)
    model = ca.Function("m", [x, p], [p[0] * p[1] * x + p[2]])
    xs = np.linspace(0, 1, 50)
    ys = 2.0 * xs + 1.0
    with pytest.raises(IdentificationError, match="do not determine .*gain_a.*gain_b|"
                                                  "do not determine .*gain_b.*gain_a"):
        weighted_least_squares(model, xs, ys + 1e-3 * np.sin(40 * xs), [1.0, 1.5, 0.5],
                               ("gain_a", "gain_b", "offset"))


def test_tables_have_the_dissertation_columns():
    b = bench.harmonic_bench(seed=1, dwell=1.0)
    t52 = identify_harmonic([_log(b)], damping=DAMPING).table()
    assert all(c in t52 for c in ("Coefficient", "Value", "Uncertainty", "Unit", "mNm",
                                  "s/rad"))
    t53 = identify_bushing([_log(bench.bushing_bench(seed=1))]).table()
    assert all(c in t53 for c in ("Coefficient", "Cable 1", "Cable 2", "Uncertainty",
                                  "b22", "c2"))
    logs = bench.cable_bench(seed=1, lengths=(1.27, 1.65), hold=60.0)
    ta2 = identify_cable([_log(x) for x in logs], [1.27, 1.65]).table()
    assert all(c in ta2 for c in ("Value", "Uncertainty", "e%", "K1", "c3"))


def test_identified_values_go_back_into_models(tmp_path):
    b = bench.harmonic_bench(seed=2, dwell=1.0)
    fit = identify_harmonic([_log(b)], damping=DAMPING)
    robot = fit.to_params("gear_joint_bench")
    path = tmp_path / "bench.toml"
    params.dump(robot, path)
    again = params.load_robot(path)
    assert again.harmonic_friction.alpha[0] == pytest.approx(fit.value("alpha"))
    sys_ = robots.build(again)
    assert sys_.nx > 0
    mat = identify_cable([_log(x) for x in bench.cable_bench(seed=2, lengths=(1.27, 1.65),
                                                             hold=60.0)],
                         [1.27, 1.65]).to_params()
    params.dump(mat, tmp_path / "cable.toml")
    assert params.load(tmp_path / "cable.toml").K1 == pytest.approx(mat.K1)


def test_cable_response_model_equals_the_virtual_machines():
    """The cable fit's recursion runs on the compiled sensitivity step where gcc is
    (identification.cable._recursion_step): force and Jacobian equal, to the last bit,
    those of the same recursion in CasADi's virtual machine, on a record with uneven
    sampling."""
    from cdhr_design.compile_cache import have_compiler
    from cdhr_design.identification.cable import (
        ResponseModel,
        _recursion_step,
        _sensitivity_step,
    )

    if not have_compiler():
        pytest.skip("no C compiler: the recursion runs in the virtual machine anyway")
    assert _recursion_step().class_name() == "External"
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 4001))
    strain = np.concatenate([np.linspace(0.0, 4e-3, 2000), np.full(2001, 4e-3)])
    strain = strain + 1e-6 * rng.standard_normal(strain.size)
    p = np.array([1.1e5, 2.2e9, 2.1e6, 2.3e7, 3.0])
    model = ResponseModel(t, strain)
    vm = ResponseModel(t, strain)
    vm.acc = _sensitivity_step().mapaccum("cable_sens", t.size - 1)
    for got, want in zip(model.evaluate(p), vm.evaluate(p), strict=True):
        assert np.all(np.isfinite(got)) and np.abs(got).max() > 0
        np.testing.assert_array_equal(got, want)
