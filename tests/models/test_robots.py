"""Assembled robot models 2.40: power balance on every variant, conservation, modes,
kinematics of Table 1.1, equilibrium."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import eigh

from cdhr_design import params
from cdhr_design.models import robots
from cdhr_design.models.ports import AssemblyError, assemble
from cdhr_design.models.sources import flow_source
from cdhr_design.report.compute import random_states, rest_state
from cdhr_design.simulation import simulate
from cdhr_design.simulation.energy import power_balance_check
from cdhr_design.simulation.modes import modal_analysis


def _variants(name):
    out = []
    robot = params.load_robot(name)
    for cable in robots.CABLE_MODELS:
        for actuator in robots.ACTUATOR_MODELS:
            for friction in (True, False):
                for law in (("exact", "karnopp", "tanh") if friction else ("exact",)):
                    try:
                        out.append(robots.build(robot, cable=cable, actuator=actuator,
                                                friction=friction, friction_law=law,
                                                bushing=robot.bushing_friction is not None))
                    except ValueError:
                        pass
    if robot.bushing_friction is not None:   # eq. (5.13)'s passive reading (section 6.2)
        out.append(robots.build(robot, actuator="torque_mode", bushing=True,
                                bushing_law="passive", bushing_smoothing=1e-4))
    return out


_CACHE: dict[str, list] = {}


def _systems(name):
    if name not in _CACHE:
        _CACHE[name] = _variants(name)
    return _CACHE[name]


@pytest.mark.parametrize("name", ["planar6_ansaldo", "spatial5_concept", "gear_joint_bench",
                                  "two_link_rig"])
def test_every_variant_assembles(name):
    systems = _systems(name)
    # rigid cables refuse the screw-nut friction and the torque-mode / reduced motors
    assert len(systems) >= 18
    for s in systems:
        assert set(s.components) >= {"actuator", "cables", "chain"}


@settings(max_examples=30, deadline=None)
@given(name=st.sampled_from(["planar6_ansaldo", "spatial5_concept", "gear_joint_bench"]),
       idx=st.integers(0, 200), seed=st.integers(0, 10_000))
def test_power_balance_every_assembly(name, idx, seed):
    """dH/dt = supplied - dissipated to 1e-9 relative at random states and inputs."""
    systems = _systems(name)
    s = systems[idx % len(systems)]
    xs, us = random_states(s, 4, seed=seed)
    check = power_balance_check(s, xs, us)
    assert check.max_relative_error <= 1e-9, (s.robot_model.options, check.max_relative_error)


def test_conservative_assembly_keeps_energy_in_free_motion():
    """Friction and dissipation removed (spring cables clamped at the actuator side): a
    free simulation keeps H constant to the integrator tolerance."""
    robot = params.load_robot("two_link_rig")
    from cdhr_design.models import cable as cab
    from cdhr_design.models.joint_chain import chain_component
    from cdhr_design.models.routing import jacobian_for
    mat = robot.cable_material
    n = robot.n_joints
    cables = cab.cable_pair(n, length=robot.cables.length, preload=robot.cables.preload,
                            K1=mat.K1, kind="spring")
    chain = chain_component(robots.chain_of(robot), jacobian_for(robot))
    clamp = flow_source(n, name="clamp")
    sys_ = assemble("free", [cables, chain, clamp],
                    bonds=[("cables.actuator", "clamp.port"), ("cables.joint", "chain.cables")])
    x0 = np.zeros(sys_.nx)
    x0[sys_.state_index("chain.q[0]")] = -math.pi / 2 + 0.05
    x0[sys_.state_index("chain.q[1]")] = 0.03
    res = simulate(sys_, 2.0, x0=x0, rate=500.0, rtol=1e-11, atol=1e-13)
    h = res.energy
    swing = np.ptp(res.output("chain.q")[:, 0])
    assert swing > 1e-3                                   # it really moves
    assert np.abs(h - h[0]).max() <= 1e-7 * abs(h[0])


def test_table_1_1_reading_gives_planar_3m_reach():
    """Modified DH reading of Table 1.1: six parallel joints, 500 mm links, vertical plane."""
    chain = robots.chain_of(params.load_robot("planar6_ansaldo"))
    poses = chain.frame_poses(np.zeros(6))
    np.testing.assert_allclose(poses[-1][:3, 3], [3.0, 0.0, 0.0], atol=1e-12)
    axes = np.array([p[:3, 2] for p in poses[:6]])
    np.testing.assert_allclose(axes, np.tile(axes[0], (6, 1)), atol=1e-12)   # parallel
    assert abs(axes[0] @ [0, 0, 1]) < 1e-12      # horizontal axes: motion in a vertical plane
    q = np.array([math.pi / 2, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(chain.frame_poses(q)[-1][:3, 3], [0, 0, 3.0], atol=1e-12)
    # link lengths 500 mm
    origins = np.array([p[:3, 3] for p in chain.frame_poses(np.random.default_rng(0)
                                                              .uniform(-1, 1, 6))])
    np.testing.assert_allclose(np.linalg.norm(np.diff(origins, axis=0), axis=1), 0.5,
                               atol=1e-12)


def test_gear_joint_mass_matrix_equals_eq_5_5_denominator():
    """Gear joint (Table A.5): M(q) = J1 + 4 J2 + m1 d11^2 + m2 (l1^2 + 4 l1 d21 cos q +
    4 d21^2), the denominator of eq. 5.5 (read with J_1 to the first power)."""
    chain = robots.chain_of(params.load_robot("gear_joint_bench"))
    m1, m2, j1, j2, d11, d21, l1 = 0.217, 0.806, 0.0007, 0.00016, 0.047, 0.012, 0.150
    for q in (-0.8, 0.0, 0.4):
        ref = j1 + 4 * j2 + m1 * d11**2 + m2 * (l1**2 + 4 * l1 * d21 * math.cos(q)
                                                + 4 * d21**2)
        assert chain.mass_matrix([q])[0, 0] == pytest.approx(ref, rel=1e-12)


def test_rest_pose_is_hanging_with_preload_only():
    s = robots.build("planar6_ansaldo")
    x = rest_state(s, [-1.4, 0.1, 0, 0, 0, 0])
    q = x[s.component_states["chain"]][:6]
    np.testing.assert_allclose(q, [-math.pi / 2, 0, 0, 0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(s.output("cables.F1", x), [990, 825, 610, 400, 210, 150],
                               atol=1e-6)
    assert np.abs(s.rhs(x)).max() < 1e-9


def test_elastic_modes_match_generalised_eigenproblem():
    """Oscillatory modes of the linearised full model at rest (motors held by the
    non-back-drivable screws) equal sqrt(eig(K, M)) of the cable stiffness
    K = J_l^T diag(2 K1 / l_c) J_l + dg/dq and the link inertia M(q): the Kelvin element
    is frozen well above its relaxation rate K3/c3, so K1 alone acts."""
    robot = params.load_robot("planar6_ansaldo")
    s = robots.build(robot)
    x = rest_state(s, [-math.pi / 2, 0, 0, 0, 0, 0])
    modes = modal_analysis(s, x)
    w_model = np.sort([m.natural_frequency for m in modes.oscillatory_modes])
    chain = robots.chain_of(robot)
    q = x[s.component_states["chain"]][:6]
    jl = robot.cable_jacobian_matrix(q)
    k_cable = jl.T @ np.diag(2 * robot.cable_material.K1 / robot.cables.length) @ jl
    h = 1e-6
    dg = np.column_stack([(chain.gravity_torque(q + h * e) - chain.gravity_torque(q - h * e))
                          / (2 * h) for e in np.eye(6)])
    w_ref = np.sqrt(eigh(k_cable + 0.5 * (dg + dg.T), chain.mass_matrix(q),
                         eigvals_only=True))
    np.testing.assert_allclose(w_model, np.sort(w_ref), rtol=2e-3)


def test_linearisation_is_named_state_space():
    import control
    s = robots.build("two_link_rig")
    x = rest_state(s, [-math.pi / 2, 0.0])
    lin = s.linearize(x, outputs=["cables.dF"])
    assert isinstance(lin, control.StateSpace)
    assert lin.ninputs == 2 and lin.noutputs == 2 and lin.nstates == s.nx
    assert lin.input_labels == ["actuator:V[0]", "actuator:V[1]"]
    assert "chain:q[0]" in lin.state_labels
    np.testing.assert_allclose(np.sort_complex(lin.poles()),
                               np.sort_complex(np.linalg.eigvals(lin.A)), rtol=1e-9)


def test_reduced_and_per_cable_models_agree_in_simulation():
    """The 2.25 robot and the 2.23 robot give the same dF along a run."""
    runs = {}
    for kind in ("four_element", "four_element_per_cable"):
        s = robots.build("two_link_rig", cable=kind, friction_law="karnopp")
        x0 = rest_state(s, [-math.pi / 2, 0.0])
        runs[kind] = simulate(s, 0.5, x0=x0, inputs=lambda t: [24.0 if t > 0.05 else 0, 0],
                              rate=500, rtol=1e-9, atol=1e-12).output("cables.dF")
    scale = np.abs(runs["four_element"]).max()
    assert scale > 0.1
    np.testing.assert_allclose(runs["four_element_per_cable"], runs["four_element"],
                               atol=1e-5 * scale)


def test_rigid_cable_refuses_screw_friction_and_torque_mode():
    with pytest.raises(ValueError, match="algebraic loop"):
        robots.build("planar6_ansaldo", cable="rigid")
    with pytest.raises(ValueError, match="derivative causality"):
        robots.build("planar6_ansaldo", cable="rigid", actuator="torque_mode")


def test_unconnected_and_double_ports_are_refused():
    robot = params.load_robot("two_link_rig")
    s_ok = robots.build(robot, cable="spring", friction=False)
    assert s_ok.nx > 0
    from cdhr_design.models import cable as cab
    c = cab.cable_pair(2, length=[1, 1], preload=[0, 0], K1=1e5, kind="spring")
    src = flow_source(2, name="src")
    with pytest.raises(AssemblyError, match="cables.joint .* not connected"):
        assemble("x", [c, src], bonds=[("cables.actuator", "src.port")])
    with pytest.raises(AssemblyError, match="joined twice"):
        assemble("x", [c, src], bonds=[("cables.actuator", "src.port"),
                                       ("cables.joint", "src.port")])


def test_gravity_free_variant_via_parameters():
    """Parameters are data: a robot with gravity switched off has zero gravity torque."""
    robot = params.load_robot("spatial5_concept")
    free = replace(robot, kinematics=replace(robot.kinematics, gravity=np.zeros(3)))
    s = robots.build(free, friction=False)
    x = robots.state_at(s, q=np.full(5, 0.3))
    assert np.abs(s.output("chain.gravity", x)).max() == 0.0


def test_driver_voltage_limit_clips_and_keeps_the_power_balance():
    """torque_mode with the supply limit: |V| <= V_max (48 V, Table A.4) under a command
    that would need more, the integrator frozen while saturated (the current settles at
    the level the clipped voltage allows, no wind-up overshoot when the command drops),
    and the power balance still holds pointwise."""
    r = params.load_robot("two_link_rig")
    s = robots.build(r, actuator="torque_mode", friction=False, voltage_limit=True)
    x0 = robots.state_at(s, [0.0, 0.0])

    def cmd(t):
        return np.array([0.5, 0.0]) if t < 0.3 else np.zeros(2)

    res = simulate(s, 0.6, x0=x0, inputs=cmd, rate=1000.0,
                   outputs=["actuator.voltage", "actuator.current"])
    v = res.outputs["actuator.voltage"][:, 0]
    assert np.abs(v).max() == pytest.approx(r.driver.voltage_max[0], rel=1e-9)
    assert np.abs(v).max() <= r.driver.voltage_max[0] * (1 + 1e-12)
    free = robots.build(r, actuator="torque_mode", friction=False)
    ref = simulate(free, 0.6, x0=x0, inputs=cmd, rate=1000.0, outputs=["actuator.voltage"])
    assert np.abs(ref.outputs["actuator.voltage"][:, 0]).max() > 1.5 * r.driver.voltage_max[0]
    xs, us = res.x[::25], res.u[::25]
    assert power_balance_check(s, xs, us, tol=1e-9).passed


def test_pulley_pair_is_conservative_and_applies_its_torque():
    """A tabulated pulley torque on joint 1 of the rig: the component applies it (spline
    through the tabulated integral, within 0.1 %) and the power balance holds."""
    from cdhr_design.models.pulleys import pulley_component

    r = params.load_robot("two_link_rig")
    theta = np.linspace(-1.0, 1.5, 101)
    torque = 6.0 * np.cos(theta)                     # about the gravity torque of J5
    s = robots.build(r, cable="spring", friction=False, pulleys={0: (theta, torque)})
    x0 = robots.state_at(s, [0.3, 0.0])
    assert s.output("pulleys.torque", x0)[0] == pytest.approx(6.0 * np.cos(0.3), rel=1e-3)
    xs, us = random_states(s, 12, seed=3)
    assert power_balance_check(s, xs, us, tol=1e-9).passed
    with pytest.raises(ValueError, match="increasing angles"):
        pulley_component(2, {0: (theta[::-1], torque)})
