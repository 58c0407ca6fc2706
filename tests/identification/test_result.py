"""The FitResult speaks the result protocol; a failing solver is a solver error (not an
input error); the harmonic fit carries its confidence band as numbers (the figure
computes nothing)."""

from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pytest

from cdhr_design import params
from cdhr_design.errors import InputError, SolverError
from cdhr_design.identification import (
    FitResult,
    FitSolverError,
    IdentificationError,
    Log,
    bench,
    identify_harmonic,
    weighted_least_squares,
)
from cdhr_design.identification.harmonic import CURVE_POINTS, band
from cdhr_design.results import Result, Status

DAMPING = float(params.load_robot("gear_joint_bench").motor.damping[0])


@pytest.fixture(scope="module")
def harmonic_fit():
    b = bench.harmonic_bench(seed=1, dwell=1.0)
    return identify_harmonic([Log("sim", b.columns)], damping=DAMPING)


def test_fit_result_protocol(harmonic_fit, tmp_path):
    fit = harmonic_fit
    assert isinstance(fit, Result) and fit.status is Status.SOLVED and fit.passed
    assert str(fit) == fit.table() and "Coefficient" in fit.table()
    text = fit.to_json(tmp_path / "fit.json")
    assert (tmp_path / "fit.json").read_text() == text
    doc = json.loads(text)
    assert doc == json.loads(json.dumps(fit.to_dict()))
    # the keys of `cdhr identify --json` (and the solver's message kept beside the status)
    assert set(doc) == {"title", "parameters", "rss", "dof", "r_squared", "correlation",
                        "status", "message", "sources"}
    assert doc["status"] == "solved" and doc["message"]
    assert set(doc["parameters"]["alpha"]) == {"value", "std", "ci95", "unit"}
    assert doc["parameters"]["alpha"]["value"] == fit.value("alpha")
    lo, hi = fit.interval("beta")
    assert fit.half_width("beta") == pytest.approx(0.5 * (hi - lo))


def test_harmonic_band_is_carried_by_the_result(harmonic_fit):
    """The figure's band is data of the fit: the model curve over the measured speeds
    with the delta-method half-width, the same numbers band() computes."""
    curve = harmonic_fit.data["curve"]
    w = curve["speed"]
    assert w.size == CURVE_POINTS
    assert (w[0], w[-1]) == (harmonic_fit.data["speed"].min(),
                             harmonic_fit.data["speed"].max())
    y, half = band(harmonic_fit, w)
    np.testing.assert_allclose(curve["torque"], y, rtol=1e-12)
    np.testing.assert_allclose(curve["half_width"], half, rtol=1e-12)
    assert np.all(half > 0)
    # the fitted values at the plateaus lie on the curve
    np.testing.assert_allclose(np.interp(harmonic_fit.data["speed"], w, y),
                               harmonic_fit.data["fitted"], atol=2e-3 * np.ptp(y))


def test_a_failing_solver_is_a_solver_error_with_its_status():
    """A start outside the bounds: scipy refuses it; and an evaluation budget too small
    for a model that never converges: both are the solver's failure, not the data's."""
    x = ca.MX.sym("x")
    p = ca.MX.sym("p", 2)
    model = ca.Function("m", [x, p], [p[0] * ca.exp(p[1] * x)])
    xs = np.linspace(0, 1, 40)
    ys = 2.0 * np.exp(0.5 * xs)
    with pytest.raises(FitSolverError, match="solver failed") as err:
        weighted_least_squares(model, xs, ys, [5.0, 0.5], ("a", "b"),
                               bounds=([0.0, 0.0], [1.0, 1.0]))
    assert err.value.status == "error"
    assert isinstance(err.value, SolverError) and not isinstance(err.value, InputError)
    assert issubclass(IdentificationError, InputError)


def test_evaluation_limit_reports_the_status(monkeypatch):
    from scipy import optimize

    real = optimize.least_squares

    def one_step(*args, **kw):
        return real(*args, **{**kw, "max_nfev": 1})

    monkeypatch.setattr(optimize, "least_squares", one_step)
    x = ca.MX.sym("x")
    p = ca.MX.sym("p", 2)
    model = ca.Function("m", [x, p], [p[0] * ca.exp(p[1] * x)])
    xs = np.linspace(0, 1, 40)
    with pytest.raises(FitSolverError, match=r"status 0") as err:
        weighted_least_squares(model, xs, 2.0 * np.exp(0.5 * xs), [1.0, 0.1], ("a", "b"))
    assert err.value.status == "0"


def test_export_refuses_an_unknown_kind(harmonic_fit):
    from dataclasses import replace

    odd = replace(harmonic_fit, kind="spring")
    assert isinstance(odd, FitResult)
    with pytest.raises(IdentificationError, match="no parameter export for a 'spring' fit"):
        odd.to_params()
