"""studies/ch5_gear_joint.py and cdhr_design.analysis.gear_joint*: the gear-joint bench of
5.2.2 (Tables 5.2, 5.3, Figs. 5.7, 5.8) and the sliding-cable friction feed-forward of 6.2
(issue 19, first two items).  The pipeline runs once (module fixture, fast mode)."""

from __future__ import annotations

import numpy as np
import pytest

from cdhr_design.analysis import gear_joint as gj
from cdhr_design.analysis import gear_joint_feedforward as gff
from cdhr_design.errors import InputError


@pytest.fixture(scope="module")
def study(tmp_path_factory, load_study):
    out = tmp_path_factory.mktemp("ch5_gear_joint")
    mod = load_study("ch5_gear_joint")
    res = mod.run(out, fast=True)
    return mod, res, out


def test_identified_model_reproduces_the_log_within_its_band(study):
    """Issue 19's acceptance: the filtered log (1 Hz, the samples the procedure of 5.2.2
    uses) lies inside the identified model's 95 % prediction band for >= 95 % of the
    samples, each cable; away from the jumps the force error is the 2 N sensor noise of
    the log (within 25 %), and each force jump of Fig. 5.8 is reproduced within 1.5 N."""
    mod, res, _ = study
    bench, _ff = res["results"]
    assert np.all(bench.coverage >= mod.MIN_COVERAGE)
    assert np.all(bench.rms_error_steady <= 2.0 * 1.25)
    assert bench.events_log.size == 6                      # 3 moves: start and stop each
    np.testing.assert_allclose(bench.jumps_sim, bench.jumps_log, atol=1.5)
    assert np.all(np.abs(bench.t_shift) < 0.025)           # s: dead band + drive lag
    assert bench.angle_rms < 1e-3 and bench.velocity_rms < 1e-3   # rad, rad/s
    assert bench.passed


def test_identified_parameters_match_truth_and_tables(study):
    """Each identified coefficient within twice its 95 % half-width of the log's truth (18
    parameters: one outside its 95 % interval is expected by chance), and, referred to the
    rest tension, within twice its half-width plus 0.01 N of Tables 5.2 / 5.3 (the values
    the logs were made with; the rest-tension estimate adds its own scatter)."""
    bench = study[1]["results"][0]
    outside = 0
    for name, _unit, pub, _ph, truth, val, half, rest in bench.parameter_rows():
        assert abs(val - truth) <= 2 * half, name
        outside += abs(val - truth) > half
        assert abs(rest - pub) <= 2 * half + (0.01 if ".a" in name else 0.0), name
    assert outside <= 2
    np.testing.assert_allclose(bench.pipeline.rest_tension, 300.0, atol=0.1)   # T_p [N]


def test_feedforward_halves_the_joint_force_error(study):
    """Section 6.2 on the bench: with the 5.13 feed-forward the RMS joint force error is at
    least halved (measured: about 45 x), for the identified parameters and for every
    sample of the sweep over their 95 % intervals; the tracking error falls with it.  The
    printed reading of 5.13 (Table 5.3) loses the joint in both runs (the measured fact
    behind the passive reading)."""
    mod, res, _ = study
    ff = res["results"][1]
    assert ff.law == "passive"
    assert ff.ratio >= mod.MIN_RATIO
    assert ff.sweep_ratios.size == mod.SWEEP[True]
    assert np.all(ff.sweep_ratios >= mod.MIN_RATIO)
    a, b = ff.without.metrics(), ff.with_ff.metrics()
    assert b["e_q_rms"] < 0.5 * a["e_q_rms"]
    assert np.isnan(ff.without.diverged_at) and np.isnan(ff.with_ff.diverged_at)
    assert ff.other_law == "table"
    assert all(np.isfinite(r.diverged_at) for r in ff.other_runs)
    assert ff.passed


def test_physical_checks(study):
    """Friction dissipates: the harmonic drive over the run and the passive reading of
    5.13 at every sampled (F, q, v); the bench run's energy balance closes (stored +
    dissipated = supplied to 1e-6); the printed reading with Table 5.3 has negative power
    somewhere (why the passive reading is used in the loop)."""
    bench = study[1]["results"][0]
    assert bench.dissipated_harmonic > 0
    assert abs(bench.energy_residual) < 1e-6
    assert bench.bushing_power_min < 0
    rng = np.random.default_rng(3)
    co = {c: float(getattr(bench.pipeline.truth.bushing_friction, c)[0]) for c in gj.COEFFS}
    for F, q, v in zip(rng.uniform(150, 450, 200), rng.uniform(-1.0, 1.0, 200),
                       rng.uniform(-4e-3, 4e-3, 200), strict=True):
        for smoothing in (None, 1e-4):
            fa = float(gff.passive_bushing_force(F, q, v, smoothing=smoothing, **co))
            assert fa * v >= 0.0


def test_bench_tensions_reproduce_the_bench_generator(study):
    """The measurement model of the study (each cable its preload plus eq. (5.13), solved
    for the tension) with Table 5.3 and T_p = 300 N on the log's own angle and velocity
    gives the log's tensions within its 2 N noise (the generator of ``cdhr simulate-bench
    bushing``)."""
    pipe = study[1]["results"][0].pipeline
    cols = pipe.bushing_log.columns
    k = slice(None, None, 50)
    F, _ = gj.bench_tensions(pipe.truth.bushing_friction, (300.0, 300.0),
                             cols["angle_rad"][k], cols["velocity_m_s"][k])
    for c in (0, 1):
        resid = F[:, c] - cols[f"force{c + 1}_N"][k]
        assert abs(resid.mean()) < 0.1 and resid.std() == pytest.approx(2.0, rel=0.1)


def test_study_output(study):
    """Figures, logs, the identified parameter set (reloads equal) and the printed
    comparison with the published tables."""
    _mod, res, out = study
    for name in ("ch5_gear_joint_fig5_8.png", "ch5_gear_joint_fig5_7.png",
                 "ch5_gear_joint_feedforward.png",
                 "gear_joint_identified.toml", "ch5_gear_joint.json"):
        assert (out / name).stat().st_size > 0, name
    assert res["bench"]["status"] == "passed" and res["feedforward"]["status"] == "passed"


def test_bad_input():
    """One-line input errors: a set without the bench frictions, an unknown 5.13 reading."""
    with pytest.raises(InputError, match="gear-joint bench"):
        gj.identify_bench("planar6_ansaldo")
    with pytest.raises(InputError, match="bushing law"):
        gff.bench_plant(None, law="coulomb")
    with pytest.raises(InputError, match="differ in length"):
        gj.bench_tensions(None, (300.0, 300.0), np.zeros(3), np.zeros(2))
