"""The robot model eq. (2.40) from bond graphs (actuators eq. (2.17), reduced cable pairs
eq. (2.25), screw-nut friction eq. (2.22)) against the hand-written
``robots.build("planar6_ansaldo")``: states, f(x, u), H and the linearisation at rest."""

from __future__ import annotations

import numpy as np
import pytest

from cdhr_design import params
from cdhr_design.errors import InputError, ModelError
from cdhr_design.models import robots
from cdhr_design.models.bondgraph.robot import (
    STATE_MAP,
    actuator_graph,
    cable_pair_graph,
    robot_from_bond_graphs,
    state_map,
)

ROBOT = params.load_robot("planar6_ansaldo")
RNG = np.random.default_rng(1802)


def _permutation(bg, hand, mapping=STATE_MAP) -> np.ndarray:
    """perm[k] = index in ``hand`` of the bond-graph state k, through the state map (a
    graph on bonds of size 1 names its states without an index)."""
    out = []
    for name in bg.state_names:
        base, idx = name.rsplit("[", 1) if name.endswith("]") else (name, "0]")
        out.append(hand.state_index(f"{mapping[base]}[{idx}"))
    assert sorted(out) == list(range(hand.nx))
    return np.array(out)


def _random_states(hand, k):
    """States around the rest pose: motor, cable strain and chain scales of the robot."""
    scale = np.empty(hand.nx)
    for name, s in (("p_e", 1e-3), ("p_m", 1e-4), ("dq", 1e-4), ("dq2", 1e-5),
                    ("chain.q", 0.5), ("chain.p", 0.1)):
        scale[[i for i, nm in enumerate(hand.state_names) if name in nm]] = s
    return RNG.normal(size=(k, hand.nx)) * scale


@pytest.fixture(scope="module", params=[True, False], ids=["friction", "no_friction"])
def pair(request):
    opts = dict(friction=request.param)
    return robot_from_bond_graphs(ROBOT, **opts), robots.build(ROBOT, **opts)


def test_state_correspondence(pair):
    bg, hand = pair
    assert bg.nx == hand.nx == 6 * ROBOT.n_joints
    assert bg.input_names == hand.input_names
    perm = _permutation(bg, hand)
    np.testing.assert_array_equal(perm, np.arange(hand.nx))    # same order, too
    assert bg.state_names[12] == "cables.K1.q[0]" and hand.state_names[12] == "cables.dq1[0]"


def test_rhs_and_energy_agree_to_round_off(pair):
    bg, hand = pair
    perm = _permutation(bg, hand)
    for x in _random_states(hand, 20):
        u = RNG.normal(size=hand.nu) * 10.0
        xd_hand = hand.rhs(x, u)
        xd_bg = bg.rhs(x[perm], u)
        np.testing.assert_allclose(xd_bg, xd_hand[perm], rtol=1e-10,
                                   atol=1e-12 * np.max(np.abs(xd_hand)))
        assert bg.stored_energy(x[perm]) == pytest.approx(hand.stored_energy(x), rel=1e-12)
        np.testing.assert_allclose(bg.power_balance(x[perm], u), hand.power_balance(x, u),
                                   rtol=1e-9, atol=1e-9)


def test_linearisation_at_rest_agrees(pair):
    bg, hand = pair
    perm = _permutation(bg, hand)
    x0 = robots.state_at(hand)
    u0 = np.zeros(hand.nu)
    lh, lb = hand.linearize(x0, u0), bg.linearize(x0[perm], u0)
    a_h = np.asarray(lh.A)[np.ix_(perm, perm)]
    b_h = np.asarray(lh.B)[perm]
    np.testing.assert_allclose(lb.A, a_h, rtol=1e-10, atol=1e-12 * np.max(np.abs(a_h)))
    np.testing.assert_allclose(lb.B, b_h, rtol=1e-10, atol=1e-12 * np.max(np.abs(b_h)))


def test_friction_reaches_the_motor():
    # moving motors: the friction eq. (2.22) changes p_m' and nothing else
    with_f, without = robot_from_bond_graphs(ROBOT), robot_from_bond_graphs(ROBOT,
                                                                             friction=False)
    x = _random_states(robots.build(ROBOT), 1)[0]
    d = with_f.rhs(x, np.zeros(6)) - without.rhs(x, np.zeros(6))
    n = ROBOT.n_joints
    assert np.all(np.abs(d[n:2 * n]) > 0) and np.all(d[:n] == 0) and np.all(d[2 * n:] == 0)


#: the other variants with a bond-graph model: (robot, options)
VARIANTS = [("planar6_ansaldo", dict(friction_law="tanh", friction_band=0.05)),
            ("planar6_ansaldo", dict(actuator="dc_motor_reduced")),
            ("planar6_ansaldo", dict(cable_damping_time=5e-4)),
            ("planar6_ansaldo", dict(cable="spring", friction=False)),
            ("gear_joint_bench", {}),        # harmonic-drive friction eq. (5.1), n = 1
            ("spatial5_concept", dict(cable_damping_time=1e-3))]


@pytest.mark.parametrize("name,opts", VARIANTS,
                         ids=[f"{n}-{'-'.join(map(str, o.values())) or 'default'}"
                              for n, o in VARIANTS])
def test_variants_agree_with_the_hand_written_build(name, opts):
    """tanh-smoothed screw-nut friction, the motor without inductance, the structural
    cable dashpot tau_d, the linear-spring cable, the harmonic drive eq. (5.1) of the
    gear-joint bench and the spatial robot: f, H and the power balance to round-off at
    random states, in the hand-written build's state order."""
    robot = params.load_robot(name)
    bg, hand = robot_from_bond_graphs(robot, **opts), robots.build(robot, **opts)
    perm = _permutation(bg, hand, state_map(**opts))
    np.testing.assert_array_equal(perm, np.arange(hand.nx))
    assert bg.input_names == hand.input_names
    for x in _random_states(hand, 10):
        u = RNG.normal(size=hand.nu) * 10.0
        xd_hand = hand.rhs(x, u)
        np.testing.assert_allclose(bg.rhs(x, u), xd_hand, rtol=1e-10,
                                   atol=1e-12 * np.max(np.abs(xd_hand)))
        assert bg.stored_energy(x) == pytest.approx(hand.stored_energy(x), rel=1e-12)
        np.testing.assert_allclose(bg.power_balance(x, u), hand.power_balance(x, u),
                                   rtol=1e-9, atol=1e-9)


def test_dashpot_dissipates_what_the_hand_written_pair_does():
    """The tau_d dashpot's power 2 tau_d K1 l_c (de/dt)^2 per pair is the only change in
    the dissipation (without the screw-nut friction, whose power depends on the tensions
    the dashpot changes): with and without it the difference equals its closed form."""
    tau = 5e-4
    with_d, without = (robot_from_bond_graphs(ROBOT, cable_damping_time=t, friction=False)
                       for t in (tau, 0))
    x = _random_states(robots.build(ROBOT), 1)[0]
    u = np.zeros(6)
    extra = with_d.power_balance(x, u)[2] - without.power_balance(x, u)[2]
    # both ends' flows run into the pair: it elongates at their sum [m/s]
    elongation = with_d.output("cables.drive.flow", x) + with_d.output("cables.anchor.flow", x)
    lc = np.broadcast_to(np.asarray(ROBOT.cables.length, float), (6,))
    strain_rate = elongation / lc
    closed_form = float(np.sum(2 * tau * ROBOT.cable_material.K1 * lc * strain_rate**2))
    assert closed_form > 0
    assert extra == pytest.approx(closed_form, rel=1e-9)


def test_bad_input_and_unsupported_options():
    with pytest.raises(ModelError, match="unsupported options.*cable"):
        robot_from_bond_graphs(ROBOT, cable="rigid")
    with pytest.raises(ModelError, match="friction_law"):
        robot_from_bond_graphs(ROBOT, friction_law="karnopp")
    with pytest.raises(ModelError, match="actuator"):
        robot_from_bond_graphs(ROBOT, actuator="torque_mode")
    with pytest.raises(InputError, match="robot_from_bond_graphs"):
        robot_from_bond_graphs(ROBOT, colour="red")
    with pytest.raises(InputError, match="number of joints"):
        cable_pair_graph(0, length=1.0, K1=1.0, c2=1.0, K3=1.0, c3=1.0)
    with pytest.raises(InputError, match="cable length"):
        cable_pair_graph(2, length=[1.0, -1.0], K1=1.0, c2=1.0, K3=1.0, c3=1.0)
    with pytest.raises(InputError, match="damping time"):
        cable_pair_graph(2, length=1.0, K1=1.0, c2=1.0, K3=1.0, c3=1.0, damping_time=-1)
    with pytest.raises(InputError, match="friction needs exactly"):
        actuator_graph(1, resistance=1, inductance=1, torque_constant=1, inertia=1,
                       damping=1, ratio=1, friction={"mean_diameter": 0.01})
