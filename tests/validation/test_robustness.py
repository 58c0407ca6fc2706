"""Monte-Carlo robustness engine: sampling laws, executors, failures, the result.

The validation function of the sweeps is real but cheap: the Table 3.1 check of the inner
force controller B.11 (appendix B, joint 5 of the planar prototype) on each sampled
cable plant, ~0.1-0.4 s per sample.
"""

from __future__ import annotations

import doctest
import io
import json
import os
from dataclasses import replace
from functools import partial

import control
import numpy as np
import pytest

import cdhr_design.validation.montecarlo as rb
from cdhr_design.errors import InputError
from cdhr_design.identification.fit import FitResult
from cdhr_design.params import load_robot
from cdhr_design.results import Check, Status

ROBOT = "planar6_ansaldo"


def b11():
    """Inner force controller of joint 5, eq. B.11."""
    s = control.tf("s")
    return 880.85 * (s + 1.6) * (s + 0.682) / ((s + 0.144) * (s**2 + 52.55 * s + 1376))


def inner_fn():
    return partial(rb.inner_loop_metrics, controller=b11(), joint=5)


def _fit(kind, names, values, cov, units=None):
    values = np.asarray(values, float)
    std = np.sqrt(np.diag(cov))
    return FitResult(title="synthetic", names=tuple(names),
                     units=tuple(units or ["1"] * len(names)), values=values, std=std,
                     ci95=np.column_stack([values - 2 * std, values + 2 * std]),
                     covariance=np.asarray(cov, float),
                     correlation=np.asarray(cov) / np.outer(std, std),
                     residuals=np.zeros(10), rss=1.0, dof=10, r_squared=0.99, kind=kind)


# --- sampling --------------------------------------------------------------------------
def test_table_a2_samples_uniform_within_bounds():
    """Table A.2: value +- uncertainty, read as uniform on the interval: mean = value,
    std = half / sqrt(3).  With N = 2000 draws the standard error of the mean is
    half / sqrt(3 N) = 0.013 half and of the std half / sqrt(15 N) = 0.0058 half
    (uniform law, fourth moment half^4 / 5); tolerance 4 standard errors."""
    n = 2000
    mat = load_robot(ROBOT).cable_material
    samples = rb.draw_samples(ROBOT, n, seed=11)
    for name in rb.CABLE_NAMES:
        x = np.array([s.params[f"cable_material.{name}"] for s in samples])
        v, h = getattr(mat, name), getattr(mat, f"{name}_uncertainty")
        assert h > 0
        assert np.all(x >= v - h) and np.all(x <= v + h), name
        assert abs(x.mean() - v) < 4 * h / np.sqrt(3 * n), name
        assert abs(x.std(ddof=1) - h / np.sqrt(3)) < 4 * h / np.sqrt(15 * n), name
    # independent parameters: correlation within 4 / sqrt(N)
    xs = np.array([[s.params[f"cable_material.{k}"] for k in rb.CABLE_NAMES]
                   for s in samples])
    corr = np.corrcoef(xs.T)
    assert np.all(np.abs(corr[np.triu_indices(4, 1)]) < 4 / np.sqrt(n))


def test_sample_i_independent_of_n_seed_sensitive():
    few, many = rb.draw_samples(ROBOT, 3, seed=5), rb.draw_samples(ROBOT, 40, seed=5)
    assert few == many[:3]
    assert [s.index for s in many] == list(range(40))
    assert rb.draw_samples(ROBOT, 3, seed=6)[0] != few[0]


def test_apply_sample_and_spreads():
    base = load_robot(ROBOT)
    spreads = dict(rb.EXTRA_SPREADS)
    samples = rb.draw_samples(base, 200, seed=2, spreads=spreads)
    # the cable draws (K1..c3 and tau_d) do not depend on the extra groups (drawn first)
    assert [s.values[:5] for s in samples[:5]] == [s.values for s in
                                                   rb.draw_samples(base, 5, seed=2)]
    # tau_d uniform over the parameter set's interval
    lo, hi = base.cable_material.damping_interval
    tau = np.array([s.params["cable_material.damping_time"] for s in samples])
    assert lo < hi and np.all((tau >= lo) & (tau <= hi))
    assert abs(tau.mean() - 0.5 * (lo + hi)) < 4 * (hi - lo) / np.sqrt(12 * len(tau))
    r = rb.apply_sample(base, samples[0])
    assert r.cable_material.K1 == samples[0].params["cable_material.K1"]
    np.testing.assert_array_equal(r.motor.resistance,
                                  samples[0].params["motor.resistance"])
    assert base.cable_material.K1 == load_robot(ROBOT).cable_material.K1   # untouched
    for key, rel in spreads.items():
        group, name = key.split(".")
        nominal = getattr(getattr(base, group), name)
        x = np.array([s.params[key] for s in samples])
        assert x.shape == (200, nominal.size)
        assert np.all(np.abs(x / nominal - 1) <= rel)
    robots = rb.sample_robots(base, 2, seed=2, spreads=spreads)
    np.testing.assert_array_equal(robots[1].links.mass, samples[1].params["links.mass"])


def test_covariance_source_reproduces_fit_covariance():
    """Normal law of a cable fit (values of Table A.2, correlated, e.g. c2 with K3): with
    N = 2000 draws the sample covariance entry (i, j) has standard error
    sqrt((S_ii S_jj + S_ij^2) / N); tolerance 4 standard errors, means 4 std / sqrt(N)."""
    n = 2000
    mat = load_robot(ROBOT).cable_material
    values = np.array([mat.K1, mat.c2, mat.K3, mat.c3])
    std = 0.05 * values
    corr = np.array([[1.0, 0.3, -0.2, 0.0], [0.3, 1.0, 0.6, 0.1],
                     [-0.2, 0.6, 1.0, -0.4], [0.0, 0.1, -0.4, 1.0]])
    cov = corr * np.outer(std, std)
    fit = _fit("cable", rb.CABLE_NAMES, values, cov)
    samples = rb.draw_samples(ROBOT, n, seed=3, source=fit)
    x = np.array([[s.params[f"cable_material.{k}"] for k in rb.CABLE_NAMES]
                  for s in samples])
    assert not any(s.clipped for s in samples)
    assert np.all(np.abs(x.mean(axis=0) - values) < 4 * std / np.sqrt(n))
    se = np.sqrt((np.outer(np.diag(cov), np.diag(cov)) + cov**2) / n)
    assert np.all(np.abs(np.cov(x.T) - cov) < 4 * se)
    # the samples apply to the robot with the identified material
    nom = rb.nominal_robot(ROBOT, fit)
    assert nom.cable_material.K1 == pytest.approx(mat.K1)
    r = rb.sample_robots(ROBOT, 1, seed=3, source=fit)[0]
    assert r.cable_material.c3 == samples[0].params["cable_material.c3"]


def test_covariance_source_clips_to_positive_and_maps_bushing_columns():
    fit = _fit("harmonic", ("alpha", "beta"), [0.2, 0.05], np.diag([0.2, 0.01]) ** 2)
    samples = rb.draw_samples("gear_joint_bench", 300, seed=0, source=fit)
    alpha = np.array([s.params["harmonic_friction.alpha"] for s in samples])
    assert np.all(alpha > 0)
    clipped = [s for s in samples if "harmonic_friction.alpha" in s.clipped]
    assert 0 < len(clipped) < 150                 # P(alpha < 0) = P(z < -1) = 16 %
    r = rb.apply_sample(rb.nominal_robot("gear_joint_bench", fit), samples[0])
    assert r.actuator_friction == "harmonic"
    assert np.all(r.harmonic_friction.alpha == samples[0].params["harmonic_friction.alpha"])
    # bushing: parameter cableK.c maps onto column K-1 of [bushing_friction] (Table 5.3)
    coeffs = ("a1", "a2", "b11", "b12", "b21", "b22", "c1", "c2")
    names = [f"cable{k}.{c}" for k in (1, 2) for c in coeffs]
    values = np.linspace(-2.0, 2.0, len(names))
    bfit = _fit("bushing", names, values, np.diag(np.full(len(names), 0.1)) ** 2)
    s0 = rb.draw_samples("gear_joint_bench", 1, seed=1, source=bfit)[0]
    rb_ = rb.apply_sample(rb.nominal_robot("gear_joint_bench", bfit), s0)
    assert rb_.bushing_friction.a1[0] == s0.params["bushing_friction.a1[0]"]
    assert rb_.bushing_friction.a1[1] == s0.params["bushing_friction.a1[1]"]
    assert rb_.bushing_friction.c2[1] == s0.params["bushing_friction.c2[1]"]


# --- execution -------------------------------------------------------------------------
def test_executors_give_identical_results():
    """serial (1 process), local process pool (2 workers, chunks of 2 completing in any
    order) and a Dask LocalCluster on loopback (2 worker processes) give bit-identical
    records for the same seed."""
    from distributed import LocalCluster

    n, seed = 6, 7
    fn, lim = inner_fn(), rb.inner_loop_limits()
    ser = rb.robustness(ROBOT, fn, n, seed, executor="serial", limits=lim)
    loc = rb.robustness(ROBOT, fn, n, seed, executor="local", workers=2, chunksize=2,
                        limits=lim)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        dsk = rb.robustness(ROBOT, fn, n, seed, executor="dask",
                            scheduler=cluster.scheduler_address, limits=lim)
    assert ser.pass_rate == 1.0 and ser.n_failed == 0
    out = json.loads(ser.to_json())
    assert out["parameters"]["cable_material.K1"][2] == ser.samples[2].params[
        "cable_material.K1"]
    assert f"worst sample overall: {ser.worst_sample}" in ser.table()
    assert (loc.workers, dsk.workers) == (2, 2)
    for other in (loc, dsk):
        assert other.samples == ser.samples
        assert other.metrics.keys() == ser.metrics.keys()
        for k in ser.metrics:
            np.testing.assert_array_equal(other.metrics[k], ser.metrics[k], err_msg=k)
        np.testing.assert_array_equal(other.sample_passed, ser.sample_passed)
    assert ser.passed and ser.status is Status.PASSED and out["status"] == "passed"


def test_a_forked_pool_gives_the_serial_records(monkeypatch):
    """The local pool started by fork (what the command line gets: one thread, BLAS at
    one thread; forced here, since the test runner has threads) gives the serial records
    to the last bit."""
    import cdhr_design.validation.montecarlo.executor as ex

    monkeypatch.setattr(ex, "start_method", lambda **_: "fork")
    n, seed = 4, 11
    fn, lim = inner_fn(), rb.inner_loop_limits()
    ser = rb.robustness(ROBOT, fn, n, seed, executor="serial", limits=lim)
    forked = rb.robustness(ROBOT, fn, n, seed, executor="local", workers=2, chunksize=1,
                           limits=lim)
    assert forked.workers == 2 and forked.n_failed == 0
    for k in ser.metrics:
        np.testing.assert_array_equal(forked.metrics[k], ser.metrics[k], err_msg=k)


def test_the_start_method_forks_only_where_it_is_safe(monkeypatch):
    import threading

    from cdhr_design import cores

    monkeypatch.setattr(cores.sys, "platform", "linux")
    monkeypatch.setattr(threading, "active_count", lambda: 1)
    for var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        monkeypatch.setenv(var, "1")
    assert cores.start_method() == "fork"
    assert cores.start_method(single_threaded_blas=True) == "fork"
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")      # the workers would inherit 2
    assert cores.start_method() == "fork"
    assert cores.start_method(single_threaded_blas=True) == "spawn"
    monkeypatch.setattr(threading, "active_count", lambda: 2)
    assert cores.start_method() == "spawn"
    monkeypatch.setattr(threading, "active_count", lambda: 1)
    monkeypatch.setattr(cores.sys, "platform", "darwin")
    assert cores.start_method() == "spawn"


def test_failing_samples_are_recorded_not_fatal():
    def flaky(sample):
        if sample.index % 3 == 1:
            raise RuntimeError(f"integrator failed at t = {sample.index} s")
        return {"x": float(sample.index), "passed": sample.index != 0}

    samples = rb.draw_samples(ROBOT, 7, seed=0)
    res = rb.summarise(rb.run_sweep(flaky, samples, executor="serial"), limits={"x": 4.0})
    assert res.n_failed == 2 and [f.index for f in res.failures] == [1, 4]
    assert all(isinstance(f, rb.SampleFailure) for f in res.failures)
    assert not res.passed and res.status is Status.FAILED
    assert "RuntimeError: integrator failed at t = 1 s" in res.failures[0].error
    assert res.pass_rate == pytest.approx(4 / 7)        # 2, 3, 5, 6 passed
    np.testing.assert_array_equal(res.metrics["x"][[0, 2, 3, 5, 6]], [0, 2, 3, 5, 6])
    assert np.isnan(res.metrics["x"][1])
    assert res.worst_sample == 1                        # a failed evaluation is the worst
    assert "2 failed evaluation(s)" in res.table()
    assert len(res.failure_messages) == 2
    # what fn returns: a dict with 'passed', or a report with .metrics and .passed
    class Report:
        metrics = {"t_s": 1.0, "saturated": True}
        passed = True

    class Metric:                                   # the validator's: name, value, limit
        def __init__(self, name, value, limit):
            self.name, self.value, self.limit = name, value, limit

    class Validated:
        metrics = (Metric("e_q J5", 2e-3, 5e-3), Metric("e_q J6", 6e-3, 5e-3))
        passed = False

    class Checked:                                  # the validator's: results.Check
        metrics = (Check("e_q J5", required=5e-3, achieved=2e-3, unit="rad"),
                   Check("margin", required=0.5, achieved=0.7, sense=">="))
        passed = True

    recs = rb.run_sweep(lambda s: [3.0, Report(), Validated(), Checked()][s], [1, 0, 2, 3],
                        executor="serial")
    # a check's requirement is the metric's limit when it reads achieved <= required
    assert recs[3] == {"e_q J5": 2e-3, "margin": 0.7, "passed": True,
                       "limits": {"e_q J5": 5e-3}}
    recs = recs[:3]
    assert recs[0] == {"t_s": 1.0, "saturated": 1.0, "passed": True}
    assert recs[1]["error"].startswith("TypeError: the validation function must return")
    assert recs[2] == {"e_q J5": 2e-3, "e_q J6": 6e-3, "passed": False,
                       "limits": {"e_q J5": 5e-3, "e_q J6": 5e-3}}
    res = rb.summarise(recs, limits={"e_q J6": 1e-2})
    assert res.limits == {"e_q J5": 5e-3, "e_q J6": 1e-2}


def test_failures_inside_worker_processes():
    """Records come back in sample order whatever the chunking or worker count; the
    guard runs in the worker: ``dict`` (a picklable builtin) raises on a malformed sample;
    ``os._exit`` kills the worker, the samples are retried once in a
    fresh pool and then recorded as failed, the sweep still returns."""
    items = [[("passed", k % 2 == 0), ("x", float(k))] for k in range(40)]
    items[7] = [(1,)]
    recs = rb.run_sweep(dict, items, executor="local", workers=2, chunksize=3)
    assert recs[7]["passed"] is False and recs[7]["error"].startswith("ValueError")
    del recs[7], items[7]
    assert recs == [dict(x) for x in items]                    # in sample order
    rev = rb.run_sweep(dict, items[::-1], executor="local", workers=1, chunksize=5)
    assert rev[::-1] == recs
    died = rb.run_sweep(os._exit, [0, 0], executor="local", workers=1)
    assert all(r["passed"] is False and "BrokenProcessPool" in r["error"] for r in died)


def test_bad_input_one_line_value_errors():
    fn = inner_fn()
    cases = [(lambda: rb.robustness(ROBOT, fn, 0), "n"),
             (lambda: rb.draw_samples(ROBOT, -3), "n"),
             (lambda: rb.draw_samples(ROBOT, 2, seed=-1), "seed"),
             (lambda: rb.robustness(ROBOT, fn, 2, executor="threads"), "executor"),
             (lambda: rb.run_sweep(fn, [1], executor="threads"), "executor"),
             (lambda: rb.robustness(ROBOT, fn, 2, executor="dask"), "scheduler"),
             (lambda: rb.run_sweep(fn, [1], executor="dask"), "scheduler"),
             (lambda: rb.run_sweep(fn, [1], workers=0), "workers"),
             (lambda: rb.draw_samples(ROBOT, 2, source="gaussian"), "source"),
             (lambda: rb.draw_samples(ROBOT, 2, spreads={"motor.resistance": 5}), "spreads"),
             (lambda: rb.draw_samples(ROBOT, 2, source="none"), "source")]
    for call, arg in cases:
        with pytest.raises(InputError, match=f"^{arg}:") as err:
            call()
        assert "\n" not in str(err.value)
    zero = load_robot(ROBOT)
    zero = replace(zero, cable_material=replace(zero.cable_material, K1_uncertainty=0.0,
                                                c2_uncertainty=0.0, K3_uncertainty=0.0,
                                                c3_uncertainty=0.0, damping_time_min=None,
                                                damping_time_max=None))
    with pytest.raises(ValueError, match="^source: .*no uncertainty"):
        rb.draw_samples(zero, 2)
    with pytest.raises(TypeError, match="^fn:"):
        rb.run_sweep(lambda s: {"passed": True}, [1], executor="local")


def test_unreachable_dask_scheduler_names_the_address():
    import dask

    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}), \
            pytest.raises(OSError, match="^scheduler: .*tcp://127.0.0.1:9"):
        rb.run_sweep(dict, [[("passed", True)]], executor="dask",
                     scheduler="tcp://127.0.0.1:9")


# --- result ----------------------------------------------------------------------------
def test_result_statistics_json_and_plot(tmp_path):
    recs = [{"t_s": 1.0, "ov": 10.0, "passed": True},
            {"t_s": 2.0, "ov": 20.0, "passed": False},   # violates both (0.33, 0.33)
            {"t_s": 1.2, "ov": 40.0, "passed": False},   # violates one by 1.67
            {"t_s": float("inf"), "ov": 12.0, "passed": False},
            {"t_s": 1.4, "ov": 11.0, "passed": True}]
    res = rb.summarise(recs, limits={"t_s": 1.5, "ov": 15.0}, seed=1, time_s=2.0)
    assert res.pass_rate == pytest.approx(0.4)
    assert res.worst["t_s"] == rb.Worst(3, float("inf"))
    assert res.worst["ov"] == rb.Worst(2, 40.0)
    assert res.worst_sample == 1                       # two requirements violated
    assert res.violations["ov"][2] == pytest.approx(25 / 15)
    assert res.percentiles["ov"][1] == 12.0
    assert res.samples_per_s == pytest.approx(2.5)
    text = res.to_json(tmp_path / "robustness.json")
    assert json.loads(text)["metrics"]["t_s"][3] is None
    assert json.loads(text)["passed"] == [True, False, False, False, True]
    assert (tmp_path / "robustness.json").read_text() == text
    assert res.to_dict()["status"] == "failed" and not res.passed
    assert "pass rate 40.0 %" in res.table()
    fig = res.plot(tmp_path / "robustness.png")
    assert (tmp_path / "robustness.png").stat().st_size > 0
    assert len([a for a in fig.axes if a.get_visible()]) == 2


def test_docstring_example():
    assert doctest.testmod(rb, verbose=False).failed == 0


def test_text_progress_bar():
    out = io.StringIO()
    bar = rb.TextProgress(stream=out, interval=0.0, width=10)
    for k in range(1, 5):
        bar(k, 4, 0.5 * k)
    text = out.getvalue()
    assert "50.0%" in text and "100.0% |##########|" in text and "2.00 samples/s" in text
    assert text.endswith("\n")


def test_package_layout_and_exports():
    """The sweep's three jobs live in their own modules; the package and
    ``cdhr_design.validation`` export the entry points (the latter's ``robustness`` is
    the function)."""
    import cdhr_design.validation as validation
    from cdhr_design.validation.montecarlo import executor, result, sampling

    assert validation.robustness is rb.robustness and callable(validation.robustness)
    assert validation.RobustnessResult is result.RobustnessResult
    assert rb.draw_samples is sampling.draw_samples and rb.run_sweep is executor.run_sweep
    assert not hasattr(rb, "Failure")               # renamed: SampleFailure
