"""Pulley designs of section 4.4 against the published findings (Tables 4.1-4.4).

Reference values, their source and the tolerance the printed digits support:

=============================================  =========  ==================  =============
quantity                                       published  source              tolerance
=============================================  =========  ==================  =============
d_off, pendulum                                79.6 N m   Table 4.1           0.05 N m
d_off, generic torque                          86.4 N m   Table 4.3           0.05 N m
analytic generic: curvature zero, one pulley   0.54 rad   4.4.2, Fig. 4.9a    0.01 rad
analytic generic: non-regular point, other     0.91 rad   4.4.2, Fig. 4.9b    0.02 rad
convex max error, pendulum                     2.2 N m    4.4.1, Table 4.2    (upper bound)
convex max error, generic                      6.4 N m    4.4.2, Table 4.4    (upper bound)
=============================================  =========  ==================  =============

The analytic pendulum design is exact, so its verified error is the discretisation error of
the 2001-point outline: below 1e-4 N m (1e-6 of the 147 N m peak).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from cdhr_design.pulley import (
    METHODS,
    PulleyInfeasibleError,
    convex_moment_arm,
    design_method,
    design_pulleys,
    load_spec,
    offset_rule,
    split_torque,
)
from cdhr_design.pulley.convex import desired_force

D_OFF = {"pendulum": (79.6, 0.05), "generic": (86.4, 0.05)}
CURVATURE_ZERO, NON_REGULAR = (0.54, 0.01), (0.91, 0.02)
CONVEX_MAX = {"pendulum": 2.2, "generic": 6.4}


@pytest.fixture(scope="module")
def reports(pendulum_report, generic_report):
    return {"pendulum": pendulum_report, "generic": generic_report}


@pytest.mark.parametrize("name", ["pendulum", "generic"])
def test_offset_reproduces_tables(name, reports):
    value, tol = D_OFF[name]
    assert reports[name].split.d_off == pytest.approx(value, abs=tol)
    spec = load_spec(name)
    th = np.linspace(spec.theta_i, spec.theta_f, 4001)
    assert offset_rule(spec.torque(th), 0.5)[0] == pytest.approx(value, abs=tol)


def test_split_sums_to_desired_torque():
    spec = load_spec("generic")
    split = split_torque(spec)
    th = np.linspace(spec.theta_i, spec.theta_f, 101)
    net = sum(s.direction * s(s.design_angle(th)) for s in split.subs)
    assert np.allclose(net, spec.torque(th), atol=1e-12)
    assert all(np.min(s(th)) > 0 for s in split.subs)
    # the mirrored pulley's integral is that of its design-frame torque
    sub = split.subs[0]
    x = np.linspace(spec.theta_i, spec.theta_f, 20001)
    num = np.concatenate([[0], np.cumsum(0.5 * (sub(x)[1:] + sub(x)[:-1]) * np.diff(x))])
    assert np.allclose(sub.integral(x), num, atol=1e-6)


def test_pendulum_pulleys_are_symmetric(reports):
    """lambda = 0.5 and a symmetric torque give two mirror-image pulleys (4.4.1)."""
    for m in METHODS:
        p1, p2 = reports["pendulum"][m].pulleys
        assert np.allclose(p1.r, p2.r, atol=1e-9)


def test_analytic_pendulum_is_feasible_and_exact(reports):
    res = reports["pendulum"]["analytic"]
    assert res.feasible and res.failures == ()
    assert res.max_abs_error < 1e-4                     # N m, outline discretisation


def test_analytic_generic_is_infeasible_where_the_text_says(reports):
    res = reports["generic"]["analytic"]
    assert not res.feasible
    assert res.max_abs_error is None
    assert all(e is None for e in res.error_at().values())
    kinds = {f.pulley: f for f in res.failures}
    assert len(res.failures) == 2 and set(kinds) == {1, 2}
    curv = [f for f in res.failures if f.kind == "curvature"]
    nreg = [f for f in res.failures if f.kind == "non_regular"]
    assert len(curv) == 1 and len(nreg) == 1 and curv[0].pulley != nreg[0].pulley
    assert curv[0].design_angle_rad == pytest.approx(CURVATURE_ZERO[0], abs=CURVATURE_ZERO[1])
    assert nreg[0].design_angle_rad == pytest.approx(NON_REGULAR[0], abs=NON_REGULAR[1])
    # pulley 1 is designed in the mirrored frame: the joint angle is theta_i + theta_f - it
    spec = res.spec
    assert curv[0].angle_rad == pytest.approx(spec.theta_i + spec.theta_f
                                              - curv[0].design_angle_rad, abs=1e-9)
    # the geometric failures coincide with the sign changes of 4.6 and 4.30
    for f in res.failures:
        pred = [a for k, a in res.pulleys[f.pulley - 1].predicted if k == f.kind]
        assert pred and pred[0] == pytest.approx(f.design_angle_rad, abs=5e-3)


def test_sufficient_condition_violated_but_profile_regular(reports):
    """4.35 fails on the analytic pendulum pulleys, yet they have no cusp: only the
    geometric check decides (a vanishing test function is not a non-regular point)."""
    res = reports["pendulum"]["analytic"]
    for pr in res.pulleys:
        assert any(k == "sufficient_regularity" for k, _ in pr.predicted)
        assert not any(k == "non_regular" for k, _ in pr.predicted)
    assert res.feasible


@pytest.mark.parametrize("name", ["pendulum", "generic"])
def test_convex_and_refined_are_feasible(name, reports):
    for m in ("convex", "refined"):
        res = reports[name][m]
        assert res.feasible, (m, res.failures)
        assert all(p.closure == "smooth" for p in res.pulleys)
        assert all(p.solver.status in ("optimal", "converged") for p in res.pulleys)


@pytest.mark.parametrize("name", ["pendulum", "generic"])
def test_refined_beats_convex_and_published(name, reports):
    conv = reports[name]["convex"].max_abs_error
    ref = reports[name]["refined"].max_abs_error
    assert ref < conv
    assert ref < CONVEX_MAX[name]
    # recorded values (N m): pendulum 1.48 -> 0.13, generic 8.49 -> 3.19
    assert conv == pytest.approx({"pendulum": 1.48, "generic": 8.49}[name], abs=0.05)
    assert ref == pytest.approx({"pendulum": 0.13, "generic": 3.19}[name], abs=0.05)


def test_net_objective_lowers_the_error_further(reports):
    for name, bound in (("pendulum", 0.06), ("generic", 2.1)):
        rep = reports[name]
        net = design_method(rep.spec, "refined", split=rep.split, start=rep["convex"],
                            objective="net")
        assert net.feasible
        assert net.max_abs_error < rep["refined"].max_abs_error
        assert net.max_abs_error < bound                    # recorded: 0.041, 2.01 N m


def test_convex_solution_meets_4_36_on_the_grid(reports):
    spec = reports["generic"].spec
    L = spec.insertion_length
    for pr in reports["generic"]["convex"].pulleys:
        assert np.all(pr.r > 0) and np.all(pr.r < L)                        # 4.11, 4.12
        assert np.all(pr.r**2 + pr.dr**2 < L**2)                             # 4.17
        assert np.all(pr.sufficient > 0)                                     # 4.35
        v = desired_force(pr.theta_design, pr.target, spec.stiffness,
                          spec.initial_elongation)
        assert v[0] == pytest.approx(spec.stiffness * spec.initial_elongation)   # 4.8 b.c.
    for pr in reports["generic"]["refined"].pulleys:
        assert np.all(pr.curvature > 0) and np.all(pr.regularity > 0)      # 4.6, 4.30


def test_cutting_plane_equals_full_program():
    spec = load_spec("generic")
    sub = split_torque(spec).subs[0]
    th = np.linspace(spec.theta_i, spec.theta_f, 1500)
    kw = dict(stiffness=spec.stiffness, initial_elongation=spec.initial_elongation,
              insertion_length=spec.insertion_length, order=7,
              min_moment_arm=spec.moment_arm_floor)
    full, _ = convex_moment_arm(th, sub(th), strategy="full", **kw)
    cut, info = convex_moment_arm(th, sub(th), strategy="cutting_plane", **kw)
    assert info.constrained_points < th.size
    assert np.allclose(full.coefficients, cut.coefficients, atol=1e-6)        # m


def test_high_order_stays_well_conditioned():
    spec = load_spec("generic").with_(order=25)
    res = design_method(spec, "convex")
    assert res.feasible
    assert all(p.solver.status == "optimal" for p in res.pulleys)
    assert res.max_abs_error < 8.5


def test_infeasible_program_names_the_family():
    """A torque tolerance the feasibility constraints cannot meet (4.4.2: neither analytic
    pulley is feasible, so no feasible design fits the sub-profiles exactly)."""
    spec = load_spec("generic").with_(max_error=0.5)
    with pytest.raises(PulleyInfeasibleError) as err:
        design_method(spec, "convex")
    msg = str(err.value)
    assert "torque_tolerance" in msg and "\n" not in msg
    assert "torque_tolerance" in err.value.families
    assert err.value.status == "infeasible"
    assert "pulley 1" in msg               # (pulley 1: its analytic profile loses convexity)
    # a looser tolerance conflicts with the regularity family only: relaxing either helps
    with pytest.raises(PulleyInfeasibleError) as err:
        design_method(load_spec("generic").with_(max_error=3.0), "convex")
    assert set(err.value.families) == {"non_regular", "torque_tolerance"}


def test_report_dict_layout(reports):
    doc = json.loads(json.dumps(reports["generic"].to_dict(points=True), allow_nan=False))
    assert set(doc["designs"]) == set(METHODS)
    an = doc["designs"]["analytic"]
    assert an["feasible"] is False and an["max_abs_error_Nm"] is None
    assert {f["kind"] for f in an["failures"]} == {"curvature", "non_regular"}
    assert all({"pulley", "kind", "angle_rad"} <= set(f) for f in an["failures"])
    cv = doc["designs"]["convex"]
    assert cv["feasible"] is True and cv["max_abs_error_Nm"] > 0
    assert len(cv["error_at_Nm"]) == 9
    assert float(next(iter(cv["error_at_Nm"]))) == pytest.approx(np.pi / 6, abs=1e-6)
    p = cv["pulleys"][0]
    assert len(p["moment_arm"]["chebyshev_coefficients_m"]) == 6
    assert len(p["moment_arm"]["power_coefficients"]) == 6
    assert p["solver"]["status"] == "optimal" and p["solver"]["time_s"] > 0
    assert len(p["profile_m"][0]) == 2 and len(p["profile_m"]) == 2001
    assert doc["split"]["d_off_Nm"] == pytest.approx(86.4, abs=0.05)


def test_unknown_method():
    with pytest.raises(ValueError, match="unknown method"):
        design_pulleys(load_spec("pendulum"), methods=("magic",))


def test_json_document_is_small_and_keeps_the_profile(reports, tmp_path):
    """The JSON a reader gets: below 100 kB for the pendulum pair (the dense dict is
    2.2 MB), each profile at 101 of its 2001 points, about 1 mm apart along it; its radii
    match the dense profile's within the chord sag spacing^2 / (8 r) (3.4 um at most
    here, against a machining tolerance of 10 um) plus the 0.1 um rounding."""
    rep = reports["pendulum"]
    path = tmp_path / "pendulum.json"
    text = rep.to_json(path)
    doc = json.loads(text)
    assert path.read_text() == text and doc == rep.to_dict()
    assert path.stat().st_size < 100_000
    assert "profile_m" not in json.dumps(doc) and "outline_m" not in json.dumps(doc)
    for m in METHODS:
        d = doc["designs"][m]
        assert d["max_abs_error_Nm"] == rep[m].max_abs_error
        assert d["error_at_Nm"] == {f"{a:.6f}": e for a, e in rep[m].error_at().items()}
        for pulley, entry in zip(rep[m].pulleys, d["pulleys"], strict=True):
            prof = entry["profile"]
            assert (prof["samples"], prof["of_points"]) == (101, 2001)
            assert prof["spacing_m"] < 1.5 * prof["length_m"] / 100        # ~even steps
            kept = np.hypot(np.array(prof["x_m"], float), np.array(prof["y_m"], float))
            full = np.hypot(pulley.arc[:, 0], pulley.arc[:, 1])
            assert (prof["min_radius_m"], prof["max_radius_m"]) == (full.min(), full.max())
            tol = prof["spacing_m"] ** 2 / (8 * full.min()) + prof["rounded_to_m"]
            assert tol < 5e-6
            assert abs(kept.max() - full.max()) <= tol
            assert abs(kept.min() - full.min()) <= tol
            assert np.allclose([prof["x_m"][0], prof["y_m"][0]], pulley.arc[0], atol=1e-7)
            assert np.allclose([prof["x_m"][-1], prof["y_m"][-1]], pulley.arc[-1], atol=1e-7)
