"""Inner-loop plants from the models against transfer functions derived by hand from
2.17 (with the PI current loop) and 2.25."""

from __future__ import annotations

import control
import numpy as np
import pytest

from cdhr_design import params
from cdhr_design.synthesis.plant import joint_plants, nominal

ROBOT = params.load_robot("planar6_ansaldo")
W = np.logspace(-6, 4.5, 60)


def _resp(sys_, w=W):
    return np.asarray(control.frequency_response(sys_, w).complex).ravel()


@pytest.mark.parametrize("joint", [5, 6])
def test_actuator_plant_equals_hand_derivation(joint):
    """G_a = N_t k/(Js + c) * C/(Ls + R + C + k^2/(Js + c)) * i_n / 1000, C = K_p + K_i/s:
    torque command in per mille of the rated torque k_m i_n."""
    i = joint - 1
    m, d = ROBOT.motor, ROBOT.driver
    s = control.tf("s")
    R, L, k, c = m.resistance[i], m.inductance[i], m.torque_constant[i], m.damping[i]
    J, nt = ROBOT.motor_inertia[i], ROBOT.transmission_ratio[i]
    C = d.kp[i] + d.ki[i] / s
    mech = 1 / (J * s + c)
    ref = nt * k * mech * C / (L * s + R + C + k**2 * mech) * m.nominal_current[i] / 1000
    ours = joint_plants(ROBOT, joint).actuator
    np.testing.assert_allclose(_resp(ours), _resp(ref), rtol=1e-8)


@pytest.mark.parametrize("joint", [5, 6])
def test_cable_plant_equals_hand_derivation(joint):
    """G_p = K1 (2/l_c) (s + b) / ((s + a)(s + b) - b e), a = K1 (c2+c3)/(c2 c3),
    b = K3/c3, e = K1/c3 (eq. 2.25)."""
    mat = ROBOT.cable_material
    lc = ROBOT.cables.length[joint - 1]
    a = mat.K1 * (mat.c2 + mat.c3) / (mat.c2 * mat.c3)
    b, e = mat.K3 / mat.c3, mat.K1 / mat.c3
    s = control.tf("s")
    ref = mat.K1 * (2 / lc) * (s + b) / ((s + a) * (s + b) - b * e)
    np.testing.assert_allclose(_resp(joint_plants(ROBOT, joint).cable), _resp(ref), rtol=1e-8)



def test_cable_plant_follows_the_material_over_the_box():
    """The cable pair is linearised once per cable geometry with the material symbolic
    (synthesis.plant._cable_linearisation): every set of the Table A.2 box, on joints of two
    lengths, still equals the hand derivation of eq. (2.25) for its own material."""
    from cdhr_design.synthesis.plant import cable_plant
    from cdhr_design.synthesis.uncertainty import parameter_box

    s = control.tf("s")
    for joint in (1, 6):
        lc = ROBOT.cables.length[joint - 1]
        for r in parameter_box(ROBOT, n_random=2)[::3]:
            mat = r.cable_material
            a = mat.K1 * (mat.c2 + mat.c3) / (mat.c2 * mat.c3)
            b, e = mat.K3 / mat.c3, mat.K1 / mat.c3
            ref = mat.K1 * (2 / lc) * (s + b) / ((s + a) * (s + b) - b * e)
            np.testing.assert_allclose(_resp(cable_plant(r, joint)), _resp(ref), rtol=1e-8)

def test_nominal_plant_matches_real_in_the_band():
    """B.3: the nominal plants agree with the real ones between the creep pole and the
    current-loop poles (1e-3 .. 1e2 rad/s) to a few per cent."""
    p = joint_plants(ROBOT, 5)
    n = nominal(p)
    w = np.logspace(-3, 2, 30)
    np.testing.assert_allclose(np.abs(_resp(n.loop, w)), np.abs(_resp(p.loop, w)), rtol=0.05)
    assert n.K_pn == pytest.approx(p.cable_factored.dc_gain * p.cable_factored.poles[0])


def test_torque_unit_in_newton_metres_scales_the_gain():
    a = joint_plants(ROBOT, 5, torque_unit="Nm").actuator_factored
    b = joint_plants(ROBOT, 5).actuator_factored
    assert a.dc_gain / b.dc_gain == pytest.approx(1000 / (ROBOT.motor.torque_constant[4]
                                                          * ROBOT.motor.nominal_current[4]))
    assert a.dc_gain == pytest.approx(ROBOT.transmission_ratio[4] / ROBOT.motor.damping[4],
                                      rel=1e-9)
