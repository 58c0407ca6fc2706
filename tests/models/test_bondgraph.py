"""Bond graphs: causality as published, state equations against the textbook and the
hand-written components (actuator eq. (2.17) motor part, cable eq. (2.23)), power
balance, errors (conflict, derivative causality), the TOML format and the drawing."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cdhr_design import params
from cdhr_design.errors import InputError, ModelError
from cdhr_design.models import actuator as act
from cdhr_design.models import cable as cab
from cdhr_design.models.bondgraph import (
    MTF,
    TF,
    BondGraph,
    C,
    I,
    One,
    R,
    Se,
    Sf,
    Zero,
    dumps,
    load,
    loads,
)
from cdhr_design.models.bondgraph.library import dc_motor, four_element_cable, mass_spring_damper
from cdhr_design.simulation import simulate
from cdhr_design.simulation.energy import power_balance_check

ROBOT = params.load_robot("planar6_ansaldo")
MAT = ROBOT.cable_material
RNG = np.random.default_rng(18)


def _balance(system, scale_x, scale_u, n=20):
    xs = RNG.normal(size=(n, system.nx)) * scale_x
    us = RNG.normal(size=(n, system.nu)) * scale_u
    check = power_balance_check(system, xs, us)
    assert check.passed, check.max_relative_error


# -- mass-spring-damper ------------------------------------------------------------------
def test_mass_spring_damper_causality_is_the_textbook_one():
    g = mass_spring_damper(2.0, 400.0, 3.0)
    c = g.causality()
    # Se imposes the effort on the 1-junction; the mass sets the common flow (stroke at
    # the I); spring and damper receive the flow and return their efforts
    assert c.effort_to == {"b1": "v", "b2": "m", "b3": "v", "b4": "v"}


def test_mass_spring_damper_equations_and_power_balance():
    m, k, b = 2.0, 400.0, 3.0
    s = mass_spring_damper(m, k, b).system()
    assert s.state_names == ("m.p", "k.q") and s.input_names == ("F",)
    for _ in range(10):
        p, q, force = RNG.normal(size=3)
        expected = [force - k * q - b * p / m, p / m]
        np.testing.assert_allclose(s.rhs([p, q], [force]), expected, rtol=1e-14, atol=1e-14)
        assert s.stored_energy([p, q]) == pytest.approx(p**2 / (2 * m) + k * q**2 / 2)
    assert float(s.output("b4.effort", [1.0, 0.0], [0.0])[0]) == pytest.approx(b / m)
    _balance(s, [1.0, 0.01], [5.0])
    lin = s.linearize([0.0, 0.0], [0.0])
    np.testing.assert_allclose(lin.A, [[-b / m, -k], [1 / m, 0]], rtol=1e-14)


def test_mass_spring_damper_simulates():
    m, k, b = 1.0, 100.0, 0.5
    s = mass_spring_damper(m, k, b).system()
    res = simulate(s, 1.0, x0=[0.0, 0.01], inputs=[0.0], rtol=1e-10, atol=1e-12)
    wd = np.sqrt(k / m - (b / (2 * m))**2)
    t = res.t
    q = np.asarray(res.x)[:, s.state_index("k.q")]
    q_exact = 0.01 * np.exp(-b / (2 * m) * t) * (np.cos(wd * t)
                                                 + b / (2 * m * wd) * np.sin(wd * t))
    np.testing.assert_allclose(q, q_exact, atol=1e-7)


# -- DC motor with load: the motor part of eq. (2.17) ----------------------------------
def test_dc_motor_matches_the_hand_written_actuator():
    m = ROBOT.motor
    par = dict(resistance=m.resistance[0], inductance=m.inductance[0],
               torque_constant=m.torque_constant[0], inertia=ROBOT.motor_inertia[0],
               damping=m.damping[0], ratio=ROBOT.transmission_ratio[0])
    g = dc_motor(**par)
    s = g.system()
    assert s.state_names == ("L_m.p", "J_m.p") and s.input_names == ("V", "dF")
    eff = g.causality().effort_to
    assert eff["inductance"] == "L_m" and eff["rotor"] == "J_m"      # integral causality
    hand = act.actuator(1, kind="dc_motor", friction_port=False, **par)
    df = hand.port("cable").received
    f_hand = ca.Function("h", [hand.states, hand.inputs, df],
                         [hand.state_derivative, hand.signal("velocity"), hand.energy])
    for _ in range(10):
        x = RNG.normal(size=2) * [1e-3, 1e-4]
        v, force = RNG.normal(size=2) * [10.0, 50.0]
        xd, vel, energy = (np.asarray(a).ravel() for a in f_hand(x, [v], [force]))
        np.testing.assert_allclose(s.rhs(x, [v, force]), xd, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(s.output("nut.flow", x, [v, force]), vel, rtol=1e-12)
        assert s.stored_energy(x) == pytest.approx(float(energy[0]), rel=1e-12)
    _balance(s, [1e-3, 1e-4], [10.0, 50.0])


# -- four-element cable, eq. (2.23) -----------------------------------------------------
def test_four_element_cable_matches_the_per_cable_form():
    lc = float(ROBOT.cables.length[0])
    g = four_element_cable(length=lc, K1=MAT.K1, c2=MAT.c2, K3=MAT.K3, c3=MAT.c3)
    s = g.system()
    assert s.state_names == ("K1.q", "K3.q") and s.input_names == ("v",)
    hand = cab.cable_pair(1, length=lc, preload=0.0, K1=MAT.K1, c2=MAT.c2, K3=MAT.K3,
                          c3=MAT.c3, kind="four_element_per_cable")
    va, vj = hand.port("actuator").received, hand.port("joint").received
    f_hand = ca.Function("h", [hand.states, va, vj],
                         [hand.state_derivative, hand.signal("F1")])
    for _ in range(10):
        q = RNG.normal(size=4) * 1e-3
        a, j = RNG.normal(size=2) * 0.1
        xd, f1 = (np.asarray(v).ravel() for v in f_hand(q, [a], [j]))
        x_bg = lc * q[:2]                    # displacements = l_c x strains
        np.testing.assert_allclose(s.rhs(x_bg, [a + j]), lc * xd[:2], rtol=1e-10,
                                   atol=1e-14)
        np.testing.assert_allclose(s.output("drive.effort", x_bg, [a + j]), f1,
                                   rtol=1e-12)
    _balance(s, [1e-4, 1e-4], [0.1])


# -- resistive algebraic loop, nonlinear and modulated elements ---------------------------
def test_linear_resistive_loop_is_solved_symbolically():
    r1, r2, r3, cap = 2.0, 3.0, 5.0, 0.1
    g = BondGraph("loop")
    g.add(Se("V"), One("a"), R("R1", r1), Zero("n"), R("R2", r2), One("c"), R("R3", r3),
          C("C", cap))
    for t, h in (("V", "a"), ("a", "R1"), ("a", "n"), ("n", "R2"), ("n", "c"),
                 ("c", "R3"), ("c", "C")):
        g.connect(t, h)
    s = g.system()
    for _ in range(5):
        q, v = RNG.normal(size=2)
        e0 = (v / r1 + q / (cap * r3)) / (1 / r1 + 1 / r2 + 1 / r3)
        np.testing.assert_allclose(s.rhs([q], [v]), [(e0 - q / cap) / r3], rtol=1e-12)
    _balance(s, [1.0], [1.0])


def test_nonlinear_spring_and_modulated_transformer():
    g = BondGraph("lever")
    g.add(Se("tau"), One("w"), I("J", 0.5), R("c", 0.1), C("k", energy_law=lambda q:
                                                               q**2 / 2 + q**4 / 4))
    g.add(MTF("arm", law=lambda sig: 1.0 + ca.cos(sig["k.q"])), One("tip"), R("d", 2.0))
    for t, h in (("tau", "w"), ("w", "J"), ("w", "c"), ("w", "k"), ("w", "arm"),
                 ("arm", "tip"), ("tip", "d")):
        g.connect(t, h)
    s = g.system()
    p, q, tau = 0.3, 0.7, 1.1
    om = p / 0.5
    n = 1.0 + np.cos(q)
    expected = [tau - 0.1 * om - (q + q**3) - n * 2.0 * n * om, om]
    np.testing.assert_allclose(s.rhs([p, q], [tau]), expected, rtol=1e-12)
    _balance(s, [1.0, 1.0], [1.0])


# -- errors ------------------------------------------------------------------------------
def test_causal_conflict_names_the_sources_and_bonds():
    g = BondGraph("conflict")
    g.add(Se("e1"), Se("e2"), Zero("j"), C("c", 1.0))
    g.connect("e1", "j", "b1")
    g.connect("e2", "j", "b2")
    g.connect("j", "c", "b3")
    with pytest.raises(ModelError, match=r"conflict.*Se 'e2'.*'b2'.*Se 'e1' \(bond 'b1'\) "
                                         r"through 0-junction 'j'"):
        g.causality()


def test_derivative_causality_is_reported_with_its_cause():
    g = BondGraph("rigid")
    g.add(Se("F"), One("v"), I("m1", 1.0), I("m2", 2.0))
    g.connect("F", "v")
    g.connect("v", "m1", "b2")
    g.connect("v", "m2", "b3")
    c = g.causality()
    assert c.derivative == (
        ("m2", "b3", "I 'm1' (integral, bond 'b2') through 1-junction 'v'"),)
    assert mass_spring_damper(2.0, 400.0, 3.0).causality().derivative == ()
    assert g.system().state_names == ("m1.p",)


def test_rigidly_joined_inertias_lump_into_one_mass():
    m1, m2, b = 1.5, 2.5, 0.7
    g = BondGraph("rigid")
    g.add(Se("F"), One("v"), I("m1", m1), I("m2", m2), R("b", b))
    g.connect("F", "v")
    g.connect("v", "m1", "b2")
    g.connect("v", "m2", "b3")
    g.connect("v", "b", "b4")
    s = g.system()
    assert s.state_names == ("m1.p",) and s.input_names == ("F",)
    for _ in range(10):
        p, force = RNG.normal(size=2)
        v = p / m1
        # (m1 + m2) dv/dt = F - b v, i.e. dp1/dt = m1 (F - b v) / (m1 + m2)
        np.testing.assert_allclose(s.rhs([p], [force]), [m1 * (force - b * v) / (m1 + m2)],
                                   rtol=1e-13, atol=1e-14)
        assert s.stored_energy([p]) == pytest.approx((m1 + m2) * v**2 / 2, rel=1e-13)
        assert float(s.output("b3.flow", [p], [force])[0]) == pytest.approx(v)
        # the rigidly joined mass takes its share of the force: m2 dv/dt
        dv = (force - b * v) / (m1 + m2)
        assert float(s.output("b3.effort", [p], [force])[0]) == pytest.approx(m2 * dv)
    check = power_balance_check(s, RNG.normal(size=(20, 1)), RNG.normal(size=(20, 1)) * 5,
                                tol=1e-9)
    assert check.passed, check.max_relative_error


def test_motor_inertia_behind_a_transformer_lumps_into_the_load():
    # TF convention (elements.py): e1 = n e2, f2 = n f1 -- port 1 the motor (torque,
    # speed w), port 2 the load (force, speed v = n w); the motor inertia J seen from the
    # load is J / n^2 (a ratio n = 1/r_pulley gives the familiar m_l + J / r^2)
    ml, jm, n, b = 3.0, 0.02, 0.25, 0.4
    g = BondGraph("geared")
    g.add(I("ml", ml), Se("tau"), One("w"), I("J", jm), TF("tf", n), One("v"), R("b", b))
    g.connect("tau", "w", "bt")
    g.connect("w", "J", "bJ")
    g.connect("w", "tf", "b1")
    g.connect("tf", "v", "b2")
    g.connect("v", "ml", "bl")
    g.connect("v", "b", "bb")
    c = g.causality()
    assert [d[0] for d in c.derivative] == ["J"]
    s = g.system()
    assert s.state_names == ("ml.p",)
    lumped = ml + jm / n**2
    for _ in range(10):
        p, tau = RNG.normal(size=2)
        v = p / ml
        np.testing.assert_allclose(s.rhs([p], [tau]), [ml * (tau / n - b * v) / lumped],
                                   rtol=1e-13, atol=1e-14)
        assert s.stored_energy([p]) == pytest.approx(lumped * v**2 / 2, rel=1e-13)
        assert float(s.output("bJ.flow", [p], [tau])[0]) == pytest.approx(v / n)
    check = power_balance_check(s, RNG.normal(size=(20, 1)), RNG.normal(size=(20, 1)),
                                tol=1e-9)
    assert check.passed, check.max_relative_error


def test_parallel_compliances_lump_into_one():
    c1, c2, r = 0.2, 0.6, 3.0
    g = BondGraph("parallel")
    g.add(Sf("Q"), Zero("p"), C("c1", c1), C("c2", c2), R("r", r))
    g.connect("Q", "p")
    g.connect("p", "c1")
    g.connect("p", "c2")
    g.connect("p", "r")
    s = g.system()
    assert s.state_names == ("c1.q",)
    for _ in range(5):
        q, flow = RNG.normal(size=2)
        e = q / c1
        np.testing.assert_allclose(s.rhs([q], [flow]), [c1 * (flow - e / r) / (c1 + c2)],
                                   rtol=1e-13, atol=1e-14)
        assert s.stored_energy([q]) == pytest.approx((c1 + c2) * e**2 / 2, rel=1e-13)
    _balance(s, [1.0], [1.0])


def test_derivative_causality_driven_by_an_input_is_refused():
    g = BondGraph("driven")
    g.add(Sf("vin"), One("v"), I("m", 2.0), R("b", 1.0))
    g.connect("vin", "v")
    g.connect("v", "m", "b2")
    g.connect("v", "b", "b3")
    assert g.causality().derivative[0][:2] == ("m", "b2")
    with pytest.raises(ModelError, match=r"I 'm' is in derivative causality on bond 'b2' "
                                         r"\(forced by Sf 'vin'.*depends on the input\(s\) "
                                         r"\['vin'\]"):
        g.system()


def test_nonlinear_storage_in_derivative_causality_is_refused():
    g = BondGraph("rigid_nl")
    g.add(Se("F"), One("v"), I("m1", 1.0), I("m2", energy_law=lambda p: p**4))
    g.connect("F", "v")
    g.connect("v", "m1", "b2")
    g.connect("v", "m2", "b3")
    with pytest.raises(ModelError, match=r"I 'm2' is forced into derivative causality on "
                                         r"bond 'b3' by I 'm1' \(integral, bond 'b2'\) "
                                         r"through 1-junction 'v'.*linear storage element"):
        g.system()


def test_wrong_number_of_bonds_is_a_model_error():
    g = BondGraph("dangling")
    g.add(Se("F"), One("v"), I("m", 1.0), R("r", 1.0))
    g.connect("F", "v")
    g.connect("v", "m")
    with pytest.raises(ModelError, match=r"R 'r' has 0 bonds"):
        g.system()


# -- text format and drawing -------------------------------------------------------------
def test_toml_round_trip(tmp_path):
    g = dc_motor(resistance=1.2, inductance=2e-4, torque_constant=0.05, inertia=1e-5,
                 damping=1e-6, ratio=1e-4)
    path = tmp_path / "motor.toml"
    path.write_text(dumps(g), encoding="utf-8")
    g2 = load(path)
    assert g2.name == g.name and g2.elements == g.elements and g2.bonds == g.bonds
    assert g2.positions == {k: (float(x), float(y)) for k, (x, y) in g.positions.items()}
    assert loads(dumps(g2)).bonds == g.bonds
    s1, s2 = g.system(), g2.system()
    x, u = [1e-3, 2e-4], [3.0, 10.0]
    np.testing.assert_array_equal(s1.rhs(x, u), s2.rhs(x, u))


@pytest.mark.parametrize("text, key", [
    ('[elements.F]\nkind = "Se"\n[elements.q]\nkind = "Q"\n', "elements.q.kind"),
    ('[elements.F]\nkind = "Se"\n[elements.v]\nkind = "1"\n'
     '[[bonds]]\nfrom = "F"\nto = "v"\n[[bonds]]\nfrom = "v"\nto = "mass"\n', "bonds[1].to"),
    ('[elements.m]\nkind = "I"\nmass = 1.0\n', "elements.m.mass"),
])
def test_bad_file_gives_one_line_input_error(tmp_path, text, key):
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as info:
        load(path)
    msg = str(info.value)
    assert "\n" not in msg and str(path) in msg and key in msg


def test_plot_draws_strokes(tmp_path):
    from matplotlib.figure import Figure

    g = mass_spring_damper(1.0, 10.0, 1.0)
    fig = Figure()
    ax = fig.add_subplot()
    out = g.plot(tmp_path / "msd.png", ax=ax)
    assert out is fig and (tmp_path / "msd.png").stat().st_size > 1000
    g.positions.clear()          # the automatic layout
    assert g.plot(ax=Figure().add_subplot()) is not None


def test_two_flow_sources_on_a_one_junction_conflict():
    g = BondGraph("conflict_f")
    g.add(Sf("v1"), Sf("v2"), One("j"), R("r", 1.0))
    for t, h in (("v1", "j"), ("v2", "j"), ("j", "r")):
        g.connect(t, h)
    with pytest.raises(ModelError, match=r"conflict.*Sf 'v2'.*flow.*Sf 'v1'"):
        g.system()


# -- interoperation: the graph as a port component ----------------------------------------
def test_motor_graph_as_component_assembles_like_the_actuator():
    from cdhr_design.models.bondgraph import as_component
    from cdhr_design.models.ports import assemble
    from cdhr_design.models.sources import fixed_end

    m = ROBOT.motor
    par = dict(resistance=m.resistance[0], inductance=m.inductance[0],
               torque_constant=m.torque_constant[0], inertia=ROBOT.motor_inertia[0],
               damping=m.damping[0], ratio=ROBOT.transmission_ratio[0])
    lc = ROBOT.cables.length[:1]

    def bench(motor):
        cables = cab.cable_pair(1, length=lc, preload=ROBOT.cables.preload[:1], K1=MAT.K1,
                                c2=MAT.c2, K3=MAT.K3, c3=MAT.c3, kind="four_element")
        return assemble("bench", [motor, cables, fixed_end(1, name="anchor")],
                        [("motor.cable", "cables.actuator"), ("cables.joint", "anchor.port")])

    graph = as_component(dc_motor(**par), {"cable": "load"}, name="motor",
                         units={"cable": ("N", "m/s")})
    assert graph.port("cable").causality == "effort_in" and graph.input_names == ("V",)
    s_bg = bench(graph)
    s_hand = bench(act.actuator(1, kind="dc_motor", friction_port=False, name="motor", **par))
    assert s_bg.state_names[:2] == ("motor.L_m.p", "motor.J_m.p")
    for _ in range(10):
        x = RNG.normal(size=4) * [1e-3, 1e-4, 1e-4, 1e-4]
        v = RNG.normal(size=1) * 10.0
        np.testing.assert_allclose(s_bg.rhs(x, v), s_hand.rhs(x, v), rtol=1e-12, atol=1e-12)
        assert s_bg.stored_energy(x) == pytest.approx(s_hand.stored_energy(x), rel=1e-12)
        np.testing.assert_allclose(s_bg.power_balance(x, v), s_hand.power_balance(x, v),
                                   rtol=1e-10, atol=1e-12)
        dh, sup, dis = s_bg.power_balance(x, v)
        assert abs(dh - (sup - dis)) <= 1e-9 * max(abs(dh), abs(sup), abs(dis))
    # the package's own check on the assembly (a fixed end's reaction signal has no flow)
    from cdhr_design.simulation.energy import power_balance_check

    xs = RNG.normal(size=(20, 4)) * [1e-3, 1e-4, 1e-4, 1e-4]
    us = RNG.normal(size=(20, 1)) * 10.0
    assert power_balance_check(s_bg, xs, us, tol=1e-9).passed


# -- multi-bonds ---------------------------------------------------------------------------
def test_multi_bond_mass_spring_damper_equals_scalar_copies():
    m, k, b = (1.0, 2.0, 3.0), (100.0, 200.0, 300.0), (0.5, 0.6, 0.7)
    g = BondGraph("msd3")
    g.add(Se("F"), One("v"), I("m", m), C("k", tuple(1 / s for s in k)), R("b", b))
    for t, h in (("F", "v"), ("v", "m"), ("v", "k"), ("v", "b")):
        g.connect(t, h, size=3)
    s = g.system()
    assert s.state_names == ("m.p[0]", "m.p[1]", "m.p[2]", "k.q[0]", "k.q[1]", "k.q[2]")
    assert s.input_names == ("F[0]", "F[1]", "F[2]") and s.outputs["b4.effort"].numel() == 3
    singles = [mass_spring_damper(m[i], k[i], b[i]).system() for i in range(3)]
    x, u = RNG.normal(size=6), RNG.normal(size=3)
    xd = s.rhs(x, u)
    for i, one in enumerate(singles):
        np.testing.assert_allclose(xd[[i, 3 + i]], one.rhs(x[[i, 3 + i]], u[[i]]),
                                   rtol=1e-14)
    _balance(s, 1.0, 1.0)
    g2 = loads(dumps(g))
    assert g2.bonds == g.bonds and g2.elements == g.elements
    # as a component with a size-3 port, the port's power is one number e . f (it was
    # summed element by element into a vector): the assembly's balance closes
    from cdhr_design.models.bondgraph import as_component
    from cdhr_design.models.ports import assemble
    from cdhr_design.models.sources import effort_source
    from cdhr_design.simulation.energy import power_balance_check

    comp = as_component(g, {"drive": "F"}, name="msd3")
    assert comp.port("drive").size == 3
    sys_ = assemble("pushed", [comp, effort_source(3, name="push")],
                    [("msd3.drive", "push.port")])
    xs, us = RNG.normal(size=(10, sys_.nx)), RNG.normal(size=(10, sys_.nu))
    assert power_balance_check(sys_, xs, us, tol=1e-9).passed


def test_matrix_transformer_between_multi_bonds():
    # two masses driven through a lever matrix M (2 x 2): e1 = M^T e2, f2 = M f1
    mat = ((1.0, 0.5), (0.0, 2.0))
    g = BondGraph("lever2")
    g.add(Se("tau"), One("q"), I("J", (1.0, 2.0)), TF("lever", mat), One("tip"),
          R("d", (3.0, 4.0)))
    for t, h in (("tau", "q"), ("q", "J"), ("q", "lever"), ("lever", "tip"), ("tip", "d")):
        g.connect(t, h, size=2)
    s = g.system()
    p, tau = RNG.normal(size=2), RNG.normal(size=2)
    mm = np.array(mat)
    w = p / [1.0, 2.0]
    expected = tau - mm.T @ (np.array([3.0, 4.0]) * (mm @ w))
    np.testing.assert_allclose(s.rhs(p, tau), expected, rtol=1e-13)
    _balance(s, 1.0, 1.0)
    bad = BondGraph("wrong")
    bad.add(Se("tau"), One("q"), I("J", (1.0, 2.0, 3.0)))
    bad.connect("tau", "q", size=3)
    bad.connect("q", "J", size=2)
    with pytest.raises(ModelError, match=r"1-junction 'q' joins bonds of different sizes"):
        bad.system()


def test_two_ports_in_their_inverse_causalities():
    from cdhr_design.models.bondgraph import GY

    g = BondGraph("gy")
    g.add(Se("V"), GY("k", 0.5), C("c", 2.0))
    g.connect("V", "k")
    g.connect("k", "c")
    assert g.causality().effort_to == {"b1": "k", "b2": "k"}     # GY receives both efforts
    np.testing.assert_allclose(g.system().rhs([0.3], [1.5]), [1.5 / 0.5])
    t = BondGraph("tf")
    t.add(Se("V"), TF("n", 4.0), I("m", 2.0))
    t.connect("V", "n")
    t.connect("n", "m")
    s = t.system()                                                 # TF receives e1, f2
    np.testing.assert_allclose(s.rhs([0.7], [2.0]), [2.0 / 4.0])
    np.testing.assert_allclose(s.output("b1.flow", [0.7], [2.0]), [0.7 / 2.0 / 4.0])
    _balance(s, 1.0, 1.0)
