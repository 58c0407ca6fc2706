"""studies/ch5_spatial_robot.py and cdhr_design.analysis.spatial*: the spatial five-joint
concept of chapter 5 through the chapter 3 and 4 tools (issue 19).  The study runs once
in its fast mode (module fixture); every test checks a physical or mathematical fact
against an evaluation independent of the code under test.  No published values exist
(the robot of 5.1 was not built)."""

from __future__ import annotations

import numpy as np
import pytest

from cdhr_design.analysis import spatial, spatial_gravity
from cdhr_design.errors import InputError
from cdhr_design.models import robots
from cdhr_design.models.robots import chain_of


@pytest.fixture(scope="module")
def study(tmp_path_factory, load_study):
    out = tmp_path_factory.mktemp("ch5_spatial")
    mod = load_study("ch5_spatial_robot")
    res = mod.run(out, fast=True)
    return mod, res["study"], out


def _potential(robot, chain, q):
    """U(q) = -sum_k m_k g . r_k from the DH frames and the link table (not the chain's
    own energy or Newton-Euler code) [J]."""
    frames = chain.frame_poses(q)
    g = np.asarray(robot.kinematics.gravity, float)
    return -sum(m * g @ (frames[k][:3, :3] @ np.asarray(c, float) + frames[k][:3, 3])
                for k, (m, c) in enumerate(zip(robot.links.mass, robot.links.com,
                                               strict=True)))


def _gravity(robot, chain, q, h=1e-6):
    """dU/dq by central differences of :func:`_potential` [N m]."""
    eye = np.eye(len(q))
    return np.array([(_potential(robot, chain, q + h * e) - _potential(robot, chain, q - h * e))
                     / (2 * h) for e in eye])


def test_rest_pose_is_an_equilibrium(study):
    """f(x_rest, 0) = 0 on a freshly built full model (the same states), and the pose needs
    no gravity torque (dU/dq = 0 by differences of the potential from the frames) and is a
    minimum of U (no lower potential 0.05 rad away along any joint): the stable hanging
    equilibrium."""
    _, s, _ = study
    system = robots.build(s.robot)
    assert tuple(system.state_names) == s.rest.state_names
    assert np.max(np.abs(system.rhs(s.rest.x))) < spatial.EQUILIBRIUM_TOL
    chain = chain_of(s.robot)
    assert np.max(np.abs(_gravity(s.robot, chain, s.rest.q))) < 1e-5            # N m
    u0 = _potential(s.robot, chain, s.rest.q)
    for e in np.eye(s.robot.n_joints):
        for sign in (-1, 1):
            assert _potential(s.robot, chain, s.rest.q + sign * 0.05 * e) > u0
    # the elastic model at rest: every mode decays or is marginal (no growing one)
    assert all(m.eigenvalue.real <= 1e-9 for m in s.rest.modes.modes)


def test_inner_loop_verdicts_follow_their_checks(study):
    """Each joint's verdict is its Table 3.1 checks (reduced and full controllers on the
    real plant, each check on the right side of its limit) and the study's "Table 3.1
    met" check says the same."""
    _, s, _ = study
    by_name = {c.name: c for c in s.checks}
    for d in s.inner:
        for v in (d.verification_reduced, d.verification_full):
            assert v.checks
            for c in v.checks:
                ok = c.achieved <= c.required if c.sense == "<=" else c.achieved >= c.required
                assert c.passed == ok, (d.joint, c.name)
        expect = all(c.passed for c in d.verification_reduced.checks) and \
            all(c.passed for c in d.verification_full.checks) and \
            d.verification_reduced.stable and d.verification_full.stable
        assert d.passed == expect
        assert by_name[f"J{d.joint} Table 3.1 met"].passed == d.passed


def test_validator_verdicts_are_its_metrics_recomputed(study):
    """For every run the tracking and force errors per phase, the final error and the peak
    current are recomputed from the histories (q_ref from the trajectory itself); each
    metric's pass is achieved <= limit and the verdict is all of them."""
    _, s, _ = study
    traj = s.trajectory
    for r in s.runs:
        rep = r.report
        assert rep.t.size, r.label                       # the run completed
        np.testing.assert_allclose(rep.q_ref, traj.samples(rep.t)[:, :s.robot.n_joints])
        e_q = np.abs(rep.q_ref - rep.q)
        e_f = np.abs(rep.dF_ref - rep.dF)
        for i, nm in enumerate(rep.joint_names):
            for phase in ("acceleration", "constant velocity"):
                m = rep.phases[phase]
                assert rep.value(f"e_q {nm} ({phase})") == pytest.approx(e_q[m, i].max())
                assert rep.value(f"e_dF {nm} ({phase})") == pytest.approx(e_f[m, i].max())
            assert rep.value(f"e_q {nm} (final)") == pytest.approx(
                e_q[rep.phases["rest"], i][-1])
            assert rep.value(f"peak current {nm}") == pytest.approx(
                np.abs(rep.current[:, i]).max())
        for c in rep.metrics:
            assert c.passed == (c.achieved <= c.required)
        assert rep.passed == all(c.passed for c in rep.metrics)
        assert r.checks()[-1].achieved == len(rep.failing)


def test_closed_loop_stability_claims_hold_on_the_eigenvalues(study):
    """The linearised closed loop's verdict is its eigenvalues' (spectral radius = max
    |lambda|, stable iff < 1, the first mode the least stable); and the same verdict from
    an independent linearisation, the coupled sampled model of the arm design's tools
    (:func:`~cdhr_design.validation.coupled.coupled_models`) at the rest pose with the
    design's own inner controllers."""
    from cdhr_design.validation.coupled import coupled_models
    from cdhr_design.validation.validator import damping_time_of

    _, s, _ = study
    tau = damping_time_of(s.robot)
    linearised = [r for r in s.runs if r.modes is not None]
    assert len(linearised) == 2
    for r in linearised:
        m = r.modes
        lam = np.abs(m.eigenvalues)
        assert m.spectral_radius == pytest.approx(lam.max(), rel=1e-12)
        assert m.stable == (lam.max() < 1.0)
        assert m.modes[0].magnitude == pytest.approx(lam.max(), rel=1e-12)
        assert m.residual < 1e-6
        model = coupled_models(r.design, s.rest.q[None, :], cable_damping_times=(tau,))
        cl = model.models[0].closed_loop(r.design.inner)
        rho = float(np.max(np.abs(np.linalg.eigvals(cl))))
        assert (rho < 1.0 + 1e-9) == m.stable, (r.label, rho, m.spectral_radius)
    # the measured facts the study reports: the per-joint cascade (B.13) is unstable
    # together at rest, the whole-arm design stable
    assert not s.run("per-joint cascade (B.13)").modes.stable
    assert s.run("arm design").modes.stable


def test_gravity_fit_residual_holds_at_fresh_samples(study):
    """The one-joint fit's residual is what an independent evaluation (differences of the
    potential from the frames) gives at 150 fresh configurations: RMS within 25 % (a
    sampling tolerance: 150 samples estimate an RMS to about 6-10 %), and the chain's
    torques at the study's own samples are that evaluation's to 1e-5 N m."""
    _, s, _ = study
    dep = s.gravity
    chain = chain_of(s.robot)
    for k in range(0, len(dep.q), 150):
        np.testing.assert_allclose(dep.tau[k], _gravity(s.robot, chain, dep.q[k]), atol=1e-5)
    rng = np.random.default_rng(12345)
    q = dep.q_min + rng.random((150, dep.n)) * (dep.q_max - dep.q_min)
    tau = np.array([_gravity(s.robot, chain, qk) for qk in q])
    for i in range(dep.n):
        res = tau[:, i] - dep.fit(i, q[:, i])
        rms = float(np.sqrt(np.mean(res**2)))
        assert rms == pytest.approx(dep.residual_rms[i], rel=0.25), i
    # shares are fractions, the gradient shares of a row sum to one
    assert np.all((dep.share > -0.05) & (dep.share <= 1.0))
    np.testing.assert_allclose(dep.gradient_share.sum(axis=1), 1.0)
    # the measured fact: only J1's torque is mostly its own angle's
    assert dep.dominant == (0,)


def test_pulley_residual_is_gravity_minus_pulley_torque(study):
    """The residual the pulley leaves at each sampled configuration equals the gravity
    torque (independent evaluation) minus the pulleys' torques summed from the
    verification (each pulley's torque, not the stored net); the design error at the
    design pose is max |g_J - net| with g_J evaluated independently there; and no fixed
    pulley beats the best one-joint fit by more than the fit's own approximation."""
    _, s, _ = study
    chain = chain_of(s.robot)
    assert s.pulleys
    for p in s.pulleys:
        i = p.joint - 1
        ver = p.report[p.method].verification
        net = np.nansum(np.atleast_2d(ver.torque), axis=0)
        sel = np.arange(0, len(p.q), 20)
        q_all = s.gravity.q[sel]
        tau = np.array([_gravity(s.robot, chain, qk)[i] for qk in q_all])
        expect = tau - np.interp(q_all[:, i], np.asarray(ver.theta, float), net)
        np.testing.assert_allclose(p.residual[sel], expect, atol=1e-4)
        grid = np.asarray(ver.theta, float)[::10]
        g_pose = []
        for a in grid:
            qq = p.pose.copy()
            qq[i] = a
            g_pose.append(_gravity(s.robot, chain, qq)[i])
        err = np.max(np.abs(np.array(g_pose) - np.interp(grid, ver.theta, net)))
        assert err <= p.design_error + 1e-4
        assert p.rms >= 0.9 * p.floor_rms
        assert p.rms < p.rms_without


def test_sliding_cable_feedforward_removes_most_of_the_friction_error(study):
    """On the plant with the ASSUMED bushing friction of eq. (5.13) the arm design tracks
    worse than on the frictionless plant, and the 5.13 feed-forward removes at least 40 %
    of the RMS tracking error the friction adds (measured 55-60 % on the fast move); the
    ratio and share are the runs' errors recomputed from the validator's signals."""
    _, s, _ = study
    b = s.bushing
    assert b is not None and all(r.completed for r in (b.frictionless, b.without, b.with_ff))

    def rms(run):
        rep = run.report
        return float(np.sqrt(np.mean((rep.q_ref - rep.q) ** 2)))

    free, without, with_ff = rms(b.frictionless), rms(b.without), rms(b.with_ff)
    assert free < with_ff < without
    assert b.ratio == pytest.approx(without / with_ff, rel=1e-12)
    assert (without - with_ff) / (without - free) >= 0.4
    assert b.friction_share_removed == pytest.approx((without - with_ff) / (without - free),
                                                     rel=1e-9)
    assert "feed-forward" in s.table()


def test_study_prints_and_writes(study, capsys):
    """The study wrote its JSON and figures and the checks' verdict is the study's."""
    _, s, out = study
    for name in ("ch5_spatial_robot.json", "ch5_spatial_runs.png", "ch5_spatial_gravity.png",
                 "ch5_spatial_pulley_J1.png", "ch5_spatial_bushing_feedforward.png"):
        assert (out / name).stat().st_size > 0, name
    assert s.passed == all(c.passed for c in s.checks)
    assert "rest pose" in s.table()


def test_bad_input_is_one_line():
    """Limits that do not increase and too few samples are input errors."""
    with pytest.raises(InputError, match="q_max > q_min"):
        spatial_gravity.gravity_dependence("spatial5_concept", q_min=0.5, q_max=0.1,
                                           samples=100)
    with pytest.raises(InputError, match="samples"):
        spatial_gravity.gravity_dependence("spatial5_concept", samples=5)
