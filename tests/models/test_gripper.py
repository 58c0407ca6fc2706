"""The modulated resistor (MR) and the hydraulic gripper on the arm (section 6.2).

MR: state equations against the hand derivation of a valve filling a tank, a resistance
MR modulated by a state, causality (only its form), TOML round trip and one-line errors.
Gripper: the parameter set loads with its checks, the valve closed gives no flow, the
contact only pushes, the steady grasp equals the static balance p A - k_s (gap + delta)
(fixed body: to 1e-6; on the moving arm: to GRASP_TOL), the attached model's arm part is
``robots.build(friction=False)`` when the gripper exerts nothing, and the power balance
holds pointwise and integrated to 1e-9."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cdhr_design.analysis.grasp import GRASP_TOL, POWER_TOL, grasp_during_move
from cdhr_design.errors import InputError, ModelError
from cdhr_design.models import robots
from cdhr_design.models.bondgraph import MR, BondGraph, C, I, One, R, Se, Sf, Zero, dumps, load
from cdhr_design.models.bondgraph.gripper import (
    contact_force,
    gripper_arm,
    gripper_component,
    gripper_graph,
    gripper_state,
    load_gripper,
    static_grasp,
)
from cdhr_design.simulation import simulate
from cdhr_design.simulation.energy import power_balance_check

RNG = np.random.default_rng(62)


@pytest.fixture(scope="module")
def par():
    return load_gripper()


def _tank(conductance=2.0, compliance=0.5, leak=4.0):
    g = BondGraph("tank")
    g.add(Se("ps"), One("dp"), MR("valve", conductance, signal="u"), Zero("p"),
          C("tank", compliance), R("leak", leak))
    for t, h in (("ps", "dp"), ("dp", "valve"), ("dp", "p"), ("p", "tank"), ("p", "leak")):
        g.connect(t, h)
    return g


# -- the modulated resistor --------------------------------------------------------------
def test_valve_filling_a_tank_against_the_hand_derivation():
    # q' = G u (p_s - q/C) - q / (C R_leak); dissipation G u dp^2 + (q/C)^2 / R_leak
    g, cap, leak = _tank(), 0.5, 4.0
    assert g.causality().effort_to["b2"] == "valve"        # conductance: receives dp
    s = g.system()
    assert s.state_names == ("tank.q",) and s.input_names == ("ps", "u")
    for _ in range(5):
        q, ps, u = RNG.normal(size=3)
        dp = ps - q / cap
        np.testing.assert_allclose(s.rhs([q], [ps, u]),
                                   [2.0 * u * dp - q / (cap * leak)], rtol=1e-13)
        dh, sup, dis = s.power_balance([q], [ps, u])
        assert dis == pytest.approx(2.0 * u * dp**2 + (q / cap)**2 / leak, rel=1e-12)
        assert sup == pytest.approx(ps * 2.0 * u * dp, rel=1e-12)   # u supplies nothing
        assert dh == pytest.approx(sup - dis, rel=1e-12, abs=1e-14)


def test_resistance_form_modulated_by_a_state():
    # a damper whose resistance grows with the spring's deflection: e = c (1 + q^2) v
    g = BondGraph("msd")
    g.add(Se("F"), One("v"), I("m", 2.0), C("k", 0.1),
          MR("d", law=lambda s: 3.0 * (1 + s["k.q"]**2), form="resistance"))
    for t, h in (("F", "v"), ("v", "m"), ("v", "k"), ("v", "d")):
        g.connect(t, h)
    s = g.system()
    p, q, force = 0.4, -0.7, 1.3
    v = p / 2.0
    np.testing.assert_allclose(s.rhs([p, q], [force]),
                               [force - q / 0.1 - 3.0 * (1 + q**2) * v, v], rtol=1e-13)
    assert s.power_balance([p, q], [force])[2] == pytest.approx(3.0 * (1 + q**2) * v**2)


def test_mr_modulated_by_an_external_signal_of_another_component():
    # f = 2 z e with z a signal input of the graph's component (e.g. another part's state)
    from cdhr_design.models.bondgraph import as_component
    from cdhr_design.models.ports import assemble, component

    z = ca.SX.sym("z")
    g = BondGraph("orifice")
    g.add(Se("e"), MR("m", 2.0, signal="z", external=(("z", z),)))
    g.connect("e", "m")
    comp = as_component(g, {}, signal_inputs=[("z", z)])
    x = ca.SX.sym("x")
    src = component("src", states=x, state_names=["x"], state_derivative=-x,
                    energy=x**2 / 2, dissipation=x**2, signals=[("x", x)])
    s = assemble("both", [comp, src], bonds=[], links=[("src.x", "orifice.z")])
    assert s.input_names == ("orifice.e",)
    assert s.power_balance([0.5], [3.0])[2] == pytest.approx(2 * 0.5 * 9.0 + 0.25)


def test_mr_accepts_only_its_form():
    g = BondGraph("forced")
    g.add(Sf("v"), MR("valve", 1.0, signal="u"))
    g.connect("v", "valve")
    with pytest.raises(ModelError, match=r"MR 'valve' is forced into resistance.*only its"):
        g.causality()
    with pytest.raises(InputError, match="MR 'x'"):
        MR("x", -1.0, signal="u")
    with pytest.raises(InputError, match="signal"):
        MR("x", 1.0)


def test_mr_toml_round_trip_and_python_law_refused(tmp_path):
    # both forms: a conductance modulated by a state, a resistance by the input u
    g = _tank()
    g.add(MR("bleed", 0.3, signal="tank.q"), Sf("w"), One("s"),
          MR("damp", 0.7, signal="u", form="resistance"))
    for t, h in (("p", "bleed"), ("w", "s"), ("s", "damp")):
        g.connect(t, h)
    path = tmp_path / "tank.toml"
    path.write_text(dumps(g), encoding="utf-8")
    text = path.read_text()
    assert text.count('kind = "MR"') == 3 and "resistance = 0.7" in text
    g2 = load(path)
    assert g2.elements == g.elements and g2.bonds == g.bonds
    s1, s2 = g.system(), g2.system()
    assert s1.input_names == s2.input_names == ("ps", "w", "u")
    x, u = [0.2], [1.5, 0.4, 0.6]
    np.testing.assert_array_equal(s1.rhs(x, u), s2.rhs(x, u))
    np.testing.assert_allclose(s1.rhs(x, u), [2.0 * 0.6 * (1.5 - 0.4) - 0.4 / 4.0
                                              - 0.3 * 0.2 * 0.4], rtol=1e-13)
    assert s1.power_balance(x, u)[2] == pytest.approx(
        2.0 * 0.6 * 1.1**2 + 0.4**2 / 4.0 + 0.3 * 0.2 * 0.4**2 + 0.7 * 0.6 * 0.4**2)
    lawful = BondGraph("law")
    lawful.add(Se("e"), MR("m", law=lambda s: 1.0 + 0 * s["e"]))
    lawful.connect("e", "m")
    with pytest.raises(InputError, match="Python law"):
        dumps(lawful)


@pytest.mark.parametrize("body, key", [
    ('kind = "MR"\nsignal = "u"\n', "elements.v.conductance"),
    ('kind = "MR"\nconductance = 1.0\n', "elements.v.signal"),
    ('kind = "MR"\nconductance = 1.0\nresistance = 2.0\nsignal = "u"\n',
     "elements.v.resistance"),
    ('kind = "MR"\nconductance = -1.0\nsignal = "u"\n', "elements.v.conductance"),
    ('kind = "MR"\nconductance = 1.0\nsignal = "u"\nopening = 1\n', "elements.v.opening"),
])
def test_bad_mr_toml_is_a_one_line_error_naming_the_key(tmp_path, body, key):
    path = tmp_path / "bad.toml"
    path.write_text('[elements.e]\nkind = "Se"\n[elements.v]\n' + body, encoding="utf-8")
    with pytest.raises(InputError) as info:
        load(path)
    msg = str(info.value)
    assert "\n" not in msg and str(path) in msg and key in msg


# -- the parameter set -------------------------------------------------------------------
def test_parameter_set_loads_in_si(par):
    assert par.supply_pressure == 2.0e6 and par.bore == pytest.approx(0.016)
    assert par.piston_area == pytest.approx(np.pi * 0.016**2 / 4)
    assert par.fluid_compliance == pytest.approx(15e-6 / 1e9)
    assert all(par.sources[s].startswith("assumed") for s in par.sources)
    assert len(par.rows()) == 16


@pytest.mark.parametrize("old, new, key", [
    ("bore_mm = 16.0", "bore_inch = 0.63", "[cylinder] bore_inch"),
    ("mass_g = 50.0", "mass_g = -50.0", "[jaw] mass_g"),
    ("pressure_MPa = 2.0", 'pressure_MPa = "high"', "[supply] pressure_MPa"),
    ("gap_mm = 5.0", "gap_mm = 12.0", "[contact] gap"),
    ("line_volume_cm3 = 15.0", "line_volume_cm3 = 1e30", "[fluid] line_volume_cm3"),
])
def test_bad_parameter_file_is_refused_naming_file_and_key(tmp_path, old, new, key):
    from importlib import resources

    text = (resources.files("cdhr_design.models.bondgraph") / "data"
            / "hydraulic_gripper.toml").read_text(encoding="utf-8")
    assert old in text
    path = tmp_path / "gripper.toml"
    path.write_text(text.replace(old, new), encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_gripper(path)
    msg = str(info.value)
    assert "\n" not in msg and str(path) in msg and key in msg


# -- the gripper alone (body fixed) ------------------------------------------------------
@pytest.fixture(scope="module")
def fixed(par):
    comp = gripper_component(par)
    from cdhr_design.models.ports import assemble

    return assemble("fixed_gripper", [comp], bonds=[])


def _open(system, par):
    return gripper_state(system, par)


def test_causality_is_integral_and_the_valve_in_conductance(par):
    g = gripper_graph(par)
    c = g.causality()
    assert c.derivative == ()
    assert c.effort_to["orifice"] == "valve"          # the valve receives the drop
    assert c.effort_to["pad_damper"] == "stroke"      # the pad damper receives v_rel


def test_valve_closed_gives_no_flow(fixed, par):
    xs = RNG.normal(size=(20, fixed.nx)) * [1e-8, 1e-3, 1e-3, 1e-3]
    us = np.column_stack([RNG.uniform(0, 3e6, 20), np.zeros(20)])
    f = fixed.output_function(["gripper.valve_flow"]).map(20)(xs.T, us.T)
    assert np.all(np.asarray(f) == 0.0)
    res = simulate(fixed, 0.2, x0=_open(fixed, par), inputs=[par.supply_pressure, 0.0],
                   rate=200.0, outputs=["gripper.pressure", "gripper.jaw_position",
                                        "gripper.valve_flow"])
    assert np.all(res.output("gripper.valve_flow") == 0.0)
    # only the open pad's exp(-gap / width) ~ 1e-86 N acts: nothing moves
    assert np.all(np.abs(res.output("gripper.pressure")) < 1e-6)
    assert np.all(np.abs(res.output("gripper.jaw_position")) < 1e-12)


def test_contact_only_pushes(par, fixed):
    d = np.linspace(-par.contact_gap, par.stroke, 2001)
    f = contact_force(d, par)
    assert np.all(f >= 0.0)
    assert np.all(f[d < -20 * par.contact_smoothing] < 1e-6)      # no contact: ~0 N
    deep = d > 20 * par.contact_smoothing
    np.testing.assert_allclose(f[deep], par.contact_stiffness * d[deep], rtol=1e-6)
    x = np.tile(_open(fixed, par), (50, 1))
    x[:, fixed.state_index("gripper.contact.q")] = np.linspace(-5e-3, 5e-3, 50)
    e = fixed.output_function(["gripper.pad_spring.effort"]).map(50)(x.T, np.zeros((2, 50)))
    assert np.all(np.asarray(e) >= 0.0)


def test_steady_grasp_equals_the_static_balance(fixed, par):
    st = static_grasp(par)
    res = simulate(fixed, 1.5, x0=_open(fixed, par), inputs=[par.supply_pressure, 1.0],
                   rate=100.0, rtol=1e-10, atol=1e-16,
                   outputs=["gripper.contact_force", "gripper.pressure"])
    assert res.output("gripper.contact_force")[-1] == pytest.approx(st.force, rel=1e-6)
    assert res.output("gripper.pressure")[-1] == pytest.approx(st.pressure, rel=1e-6)
    # the balance itself: p A = F_c + k_s (gap + delta), and the leak-free value above it
    assert st.force + st.spring_force == pytest.approx(st.pressure * par.piston_area)
    assert st.spring_force == pytest.approx(par.spring_stiffness
                                            * (par.contact_gap + st.penetration))
    assert 0 < st.simple_force - st.force < 0.01 * st.force


# -- on the arm --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def arm(par):
    return gripper_arm("two_link_rig", par)


def test_arm_part_is_the_robot_model_when_the_gripper_exerts_nothing(arm, par):
    ref = robots.build("two_link_rig", friction=False)
    assert arm.state_names[:ref.nx] == ref.state_names
    for _ in range(3):
        q = RNG.uniform(-1, 1, 2)
        x = gripper_state(arm, par, robots.state_at(arm, q=q, qdot=RNG.normal(size=2)))
        v = RNG.normal(size=2) * 10
        u = np.r_[v, 0.0, 0.0]
        np.testing.assert_allclose(arm.rhs(x, u)[:ref.nx], ref.rhs(x[:ref.nx], v),
                                   rtol=1e-12, atol=1e-12)
        assert arm.output("gripper.reaction", x, u)[0] == pytest.approx(0.0, abs=1e-12)


def test_reaction_reaches_the_joints_through_the_tip_jacobian(arm, par):
    # tau = J_a^T F: the torque port's power equals F times the body's axial velocity
    x = gripper_state(arm, par, robots.state_at(arm, q=[-1.2, 0.4], qdot=[0.3, -0.2]))
    x[arm.state_index("gripper.contact.q")] = 1e-3
    u = np.r_[0.0, 0.0, par.supply_pressure, 1.0]
    tau = arm.output("chain.torque.effort", x, u)
    qdot = arm.output("chain.qdot", x, u)
    f, v = arm.output("gripper.reaction", x, u)[0], arm.output("gripper.tool.flow", x, u)[0]
    assert abs(f) > 10.0
    assert float(tau @ qdot) == pytest.approx(f * v, rel=1e-12)
    with pytest.raises(ModelError, match="1 x 2"):
        gripper_graph(par, arm=(ca.SX.sym("q", 2), ca.SX.zeros(2, 1)))


def test_power_balance_pointwise_at_random_states(arm, par):
    xs = np.array([gripper_state(arm, par, robots.state_at(
        arm, q=RNG.uniform(-1, 1, 2), qdot=RNG.normal(size=2))) for _ in range(20)])
    xs[:, arm.state_index("gripper.contact.q")] = RNG.uniform(-5e-3, 3e-3, 20)
    xs[:, arm.state_index("gripper.oil.q")] = RNG.uniform(0, 3e-8, 20)
    xs[:, arm.state_index("gripper.jaw.p")] = RNG.normal(size=20) * 1e-3
    us = np.column_stack([RNG.normal(size=(20, 2)) * 10, RNG.uniform(0, 3e6, 20),
                          RNG.uniform(0, 1, 20)])
    assert power_balance_check(arm, xs, us, tol=POWER_TOL).passed


@pytest.fixture(scope="module")
def grasp(par):
    return grasp_during_move("two_link_rig", par, t_final=1.5, move=(0.5, 1.2))


def test_grasp_during_a_move(grasp):
    """The jaw closes on the object and holds while both joints move; the held force is
    the static balance within GRASP_TOL; the energy audit closes to 1e-9."""
    assert np.all(grasp.joint_excursion > 5e-3)                 # the arm moved
    assert grasp.force_error <= GRASP_TOL
    assert grasp.audit.relative_error <= POWER_TOL
    assert grasp.pointwise.max_relative_error <= POWER_TOL
    assert grasp.passed
    force = grasp.result.output("gripper.contact_force")
    assert np.all(force[grasp.result.t < grasp.t_valve] < 1e-6)  # no grasp before
    assert "grasp force vs static" in grasp.table()
    d = grasp.to_dict()
    assert d["passed"] and d["static_force_N"] == pytest.approx(grasp.static.force)
