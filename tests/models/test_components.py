"""Component-level facts: power balance, cable closed forms, actuator closed forms,
screw-nut friction (2.22)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from cdhr_design import params
from cdhr_design.models import actuator as act
from cdhr_design.models import cable as cab
from cdhr_design.models import friction as fri
from cdhr_design.models.ports import Port, assemble, component
from cdhr_design.models.sources import fixed_end, flow_source, free_end

ROBOT = params.load_robot("planar6_ansaldo")
MAT = ROBOT.cable_material
N = ROBOT.n_joints


def _actuator(kind, n=N, **kw):
    m = ROBOT.motor
    return act.actuator(n, resistance=m.resistance[:n], inductance=m.inductance[:n],
                        torque_constant=m.torque_constant[:n], inertia=ROBOT.motor_inertia[:n],
                        damping=m.damping[:n], ratio=ROBOT.transmission_ratio[:n],
                        kp=ROBOT.driver.kp[:n], ki=ROBOT.driver.ki[:n], kind=kind, **kw)


def _cables(kind, n=N):
    return cab.cable_pair(n, length=ROBOT.cables.length[:n], preload=ROBOT.cables.preload[:n],
                          K1=MAT.K1, c2=MAT.c2, K3=MAT.K3, c3=MAT.c3, kind=kind)


def _screw(n=N, law="exact"):
    s = ROBOT.screw
    return fri.screw_nut_friction(n, ratio=ROBOT.transmission_ratio[:n],
                                  mean_diameter=s.mean_diameter[:n],
                                  friction_angle=s.friction_angle[:n],
                                  lead_angle=s.lead_angle[:n],
                                  gear_ratio=ROBOT.motor.gear_ratio[:n], law=law)


def _all_components():
    out = [_actuator(k) for k in act.KINDS] + [_cables(k) for k in cab.KINDS]
    out += [_screw(), _screw(law="tanh"), _screw(law="karnopp"),
            fri.harmonic_friction(N, alpha=0.0777, beta=0.02),
            fri.bushing_friction(N, params=params.load_robot("gear_joint_bench")
                                 .bushing_friction)]
    return out


COMPONENTS = _all_components()


@settings(max_examples=40, deadline=None)
@given(idx=st.integers(0, len(COMPONENTS) - 1), seed=st.integers(0, 2**32 - 1),
       scale=st.sampled_from([1e-4, 1e-2, 1.0, 1e2]))
def test_component_power_balance(idx, seed, scale):
    """dH/dt = port power + supplied - dissipated for random states and inputs."""
    c = COMPONENTS[idx]
    rng = np.random.default_rng(seed)
    syms = c.symbols()
    f = ca.Function("f", syms, [c.power_residual(), c.dissipation, c.supplied,
                                sum((p.power for p in c.ports), ca.SX(0))])
    vals = [scale * rng.standard_normal(s.numel()) for s in syms]
    res, dis, sup, port = (float(v) for v in f(*vals))
    ref = max(abs(dis), abs(sup), abs(port), 1e-300)
    assert abs(res) <= 1e-9 * ref + 1e-300


def test_reduced_pair_equals_difference_of_two_cables():
    """2.25 is 2.23 in the difference coordinates (2.24): same derivative, same dF."""
    full, red = _cables("four_element_per_cable"), _cables("four_element")
    rng = np.random.default_rng(1)
    xf = rng.standard_normal(4 * N) * 1e-3
    va, vj = rng.standard_normal(N), rng.standard_normal(N)
    ff = ca.Function("f", full.symbols(), [full.state_derivative, full.signal("dF")])
    fr = ca.Function("r", red.symbols(), [red.state_derivative, red.signal("dF")])
    dfull, dF_full = (np.asarray(v).ravel() for v in ff(xf, [], va, vj))
    q1, q2, q12, q22 = np.split(xf, 4)
    xr = np.concatenate([q1 - q12, q2 - q22])
    dred, dF_red = (np.asarray(v).ravel() for v in fr(xr, [], va, vj))
    d1, d2, d12, d22 = np.split(dfull, 4)
    np.testing.assert_allclose(dred, np.concatenate([d1 - d12, d2 - d22]), rtol=1e-12,
                               atol=1e-15)
    np.testing.assert_allclose(dF_red, dF_full, rtol=1e-12)


def _single_cable_rhs():
    c = cab.cable_pair(1, length=1.0, preload=0.0, K1=MAT.K1, c2=MAT.c2, K3=MAT.K3, c3=MAT.c3,
                       kind="four_element_per_cable")
    f = ca.Function("f", c.symbols(), [c.state_derivative, c.signal("F1") - 0.0])
    return f


def test_relaxation_matches_closed_form():
    """Cable held at constant length after a strain step: F(t) equals the closed form with
    the two relaxation rates of the four-element model (Table A.2 parameters)."""
    f = _single_cable_rhs()
    eps = 1e-3
    rates = cab.relaxation_rates(MAT.K1, MAT.c2, MAT.K3, MAT.c3)
    # closed-form rates: s1 s2 = K1 K3/(c2 c3), s1 + s2 = K1 (c2+c3)/(c2 c3) + K3/c3
    assert rates.prod() == pytest.approx(MAT.K1 * MAT.K3 / (MAT.c2 * MAT.c3), rel=1e-12)
    t_end = 5.0 / rates[1] + 50.0
    t = np.linspace(0, t_end, 200)
    sol = solve_ivp(lambda _t, x: np.asarray(f(x, [], 0.0, 0.0)[0]).ravel(), (0, t_end),
                    [eps, 0.0, 0.0, 0.0], t_eval=t, method="LSODA", rtol=1e-10, atol=1e-14)
    force = np.array([float(f(x, [], 0.0, 0.0)[1]) for x in sol.y.T])
    ref = cab.relaxation_force(t, eps, MAT.K1, MAT.c2, MAT.K3, MAT.c3)
    np.testing.assert_allclose(force, ref, rtol=1e-6, atol=1e-9 * MAT.K1 * eps)
    # F(0+) = K1 eps; the plateau is close to the series stiffness K1 K3/(K1 + K3)
    assert force[0] == pytest.approx(MAT.K1 * eps, rel=1e-12)
    # slow-mode amplitude (fast mode gone, slow decay divided out) ~ series stiffness
    t_slow = 30.0 / rates[1]
    amp = cab.relaxation_force(t_slow, eps, MAT.K1, MAT.c2, MAT.K3, MAT.c3) \
        * math.exp(rates[0] * t_slow)
    assert amp == pytest.approx(MAT.K1 * MAT.K3 / (MAT.K1 + MAT.K3) * eps, rel=1e-3)


def test_relaxation_rates_reproduce_table_b1a_cable_poles():
    """The cable-pair poles of Table B.1a are the four-element relaxation rates:
    p_p1 = 4.89e-5 and p_p2 = 8.76e-2 rad/s (3 digits published -> 0.5 % tolerance)."""
    s1, s2 = cab.relaxation_rates(MAT.K1, MAT.c2, MAT.K3, MAT.c3)
    assert s1 == pytest.approx(4.89e-5, rel=5e-3)   # ours: 4.887e-5
    assert s2 == pytest.approx(8.76e-2, rel=5e-3)   # ours: 8.770e-2


def test_creep_under_constant_force_matches_burgers_compliance():
    """Constant force F on one cable: strain(t) = F (1/K1 + t/c2 + (1 - e^{-K3 t/c3})/K3)."""
    force = 500.0
    # drive the cable through its joint end with a force source on the actuator side is a
    # force-controlled test: integrate strains directly with the four-element equations
    K1, c2, K3, c3 = MAT.K1, MAT.c2, MAT.K3, MAT.c3

    def rhs(_t, z):          # z = (eps_total) with F fixed: eps1 = F/K1, eps3 Kelvin
        eps3 = z[1]
        return [force / c2 + (force - K3 * eps3) / c3, (force - K3 * eps3) / c3]

    t = np.linspace(0.0, 200.0, 50)
    sol = solve_ivp(rhs, (0, 200.0), [force / K1, 0.0], t_eval=t, rtol=1e-11, atol=1e-16)
    np.testing.assert_allclose(sol.y[0], force * cab.creep_compliance(t, K1, c2, K3, c3),
                               rtol=1e-8)
    # the same strain rate from the model of 2.23: with q1 = F/K1 held, d(eps)/dt equals
    # the model's qdot_1 = 0 condition solved for the input strain rate
    f = _single_cable_rhs()
    q1, q2 = force / K1, 0.3 * force / K3
    d = np.asarray(f([q1, q2, 0.0, 0.0], [], 0.0, 0.0)[0]).ravel()
    # with zero input, qdot_1 = -(strain rate needed to hold q1): equals -(F/c2 + qdot_2)
    assert d[0] == pytest.approx(-(force / c2 + d[1]), rel=1e-10)


def _motor_bench(kind, load):
    """One actuator with its nut port closed by ``load`` and no friction."""
    a = _actuator(kind, n=1, friction_port=False)
    return assemble("bench", [a, load], bonds=[("actuator.cable", f"{load.name}.port")])


@pytest.mark.parametrize("kind", ["dc_motor", "dc_motor_reduced"])
def test_steady_speed_under_constant_voltage(kind):
    sys_ = _motor_bench(kind, free_end(1))
    V = 24.0
    x = sys_.equilibrium(np.ones(sys_.nx), [V])
    w = float(sys_.output("actuator.speed", x, [V])[0])
    m = ROBOT.motor
    ref = act.steady_speed(V, m.resistance[0], m.torque_constant[0], m.damping[0])
    assert w == pytest.approx(ref, rel=1e-10)
    # closed form: w = k V / (k^2 + R c)
    k, r, c = m.torque_constant[0], m.resistance[0], m.damping[0]
    assert ref == pytest.approx(k * V / (k * k + r * c), rel=1e-14)


def test_stall_current():
    """Shaft held (omega = 0): i = V / R."""
    sys_ = _motor_bench("dc_motor", free_end(1))
    V = 12.0
    x = sys_.equilibrium(np.zeros(sys_.nx), [V], free=["actuator.p_e[0]"])
    i = float(sys_.output("actuator.current", x, [V])[0])
    assert i == pytest.approx(act.stall_current(V, ROBOT.motor.resistance[0]), rel=1e-12)
    assert i == pytest.approx(V / 4.198, rel=1e-12)    # Table A.4, R_m of joint 1


def test_torque_mode_tracks_current_reference():
    """Under the driver's PI loop the steady current equals tau_cmd / k_m."""
    sys_ = _motor_bench("torque_mode", free_end(1))
    tau = 0.01
    x = sys_.equilibrium(np.ones(sys_.nx), [tau])
    i = float(sys_.output("actuator.current", x, [tau])[0])
    assert i == pytest.approx(tau / ROBOT.motor.torque_constant[0], rel=1e-10)


def _screw_reference(omega, F1, F2):
    """Eq. 2.22 evaluated by hand from Table A.4 numbers (d = 15 mm, phi = 0.471,
    alpha = 0.064, N_g = 212.34), with d/(2 N_g) in place of N_t d/2."""
    h = 0.015 / (2 * 212.34)
    if omega > 0:
        return -h * (F1 * math.tan(0.471 + 0.064) + F2 * math.tan(0.471 - 0.064))
    if omega < 0:
        return h * (F1 * math.tan(0.471 - 0.064) + F2 * math.tan(0.471 + 0.064))
    return 0.0


@pytest.mark.parametrize("omega", [3.0, -3.0, 0.0])
def test_screw_nut_friction_follows_2_22(omega):
    fr = _screw(n=1)
    F1, F2 = 1200.0, 800.0
    f = ca.Function("f", fr.symbols(), [fr.signal("load"), fr.signal("torque")])
    load, tau = (float(v) for v in f([], [], [-omega], [F1], [F2]))
    assert load == pytest.approx(_screw_reference(omega, F1, F2), rel=1e-12, abs=1e-15)
    # the motor sees 2.22: friction element + transmission term -N_t dF
    nt = ROBOT.transmission_ratio[0]
    assert tau - nt * (F1 - F2) == pytest.approx(load, rel=1e-12, abs=1e-15)
    # dissipative for positive tensions
    assert tau * omega <= 0.0


def _tension_source():
    """Cable tensions F1, F2 as inputs, imposing dF = F1 - F2 on the nut port."""
    F = ca.SX.sym("F", 2)
    v = ca.SX.sym("v", 1)
    return component("load", ports=[Port("port", "flow_in", v, F[0] - F[1])], inputs=F,
                     input_names=["F1", "F2"], supplied=-(F[0] - F[1]) * v,
                     signals=[("F1", F[0]), ("F2", F[1])])


def test_screw_nut_is_not_back_drivable():
    """Unpowered motor at rest: a cable force imbalance does not accelerate it (2.22 is 0
    at rest); moving, the motor feels exactly 2.22."""
    a = _actuator("dc_motor", n=1)
    sys_ = assemble("bench", [a, _screw(n=1), _tension_source()],
                    bonds=[("actuator.cable", "load.port"),
                           ("actuator.friction", "friction.motor")],
                    links=[("load.F1", "friction.F1"), ("load.F2", "friction.F2")])
    F1, F2 = 900.0, 300.0
    ipm = sys_.state_index("actuator.p_m[0]")
    xdot = sys_.rhs(np.zeros(sys_.nx), [0.0, F1, F2])
    assert xdot[ipm] == 0.0
    # moving forward / backward with no current: d(p_m)/dt = -c w + 2.22
    jm = ROBOT.motor_inertia[0]
    for w in (2.0, -2.0):
        x = np.zeros(sys_.nx)
        x[ipm] = jm * w
        xdot = sys_.rhs(x, [0.0, F1, F2])
        ref = -ROBOT.motor.damping[0] * w + _screw_reference(w, F1, F2)
        assert xdot[ipm] == pytest.approx(ref, rel=1e-12)
        assert xdot[ipm] * w < 0          # always braked: the load cannot drive it


def test_harmonic_friction_is_odd_and_dissipative():
    w = np.linspace(-50, 50, 11)
    tau = np.array([float(fri.harmonic_drive_torque(x, alpha=0.0777, beta=0.02)) for x in w])
    np.testing.assert_allclose(tau, -tau[::-1])
    assert np.all(tau * w <= 0)
    assert tau[-1] == pytest.approx(-0.0777 * math.atan(0.02 * 50))   # Table 5.2


def test_bushing_friction_branches():
    b = params.load_robot("gear_joint_bench").bushing_friction
    co = {k: float(getattr(b, k)[0]) for k in ("a1", "a2", "b11", "b12", "b21", "b22",
                                               "c1", "c2")}
    F, q = 400.0, 0.3
    pos = float(fri.bushing_force(F, q, 1e-3, **co))
    assert pos == pytest.approx(60.60 - 0.7088 * F * math.sin((q + 0.1524) / 2))
    neg = float(fri.bushing_force(F, -0.5, -1e-3, **co))
    assert neg == pytest.approx(4.35 + 0.9346 * F * math.sin((-0.5 + 0.04185) / 2))
    assert float(fri.bushing_force(F, q, 0.0, **co)) == 0.0


def test_flow_source_closes_a_cable():
    """A cable pair between two flow sources: dF integrates 2 K1 (v_a - v_j)/l_c."""
    c = _cables("spring", n=1)
    s1, s2 = flow_source(1, name="act"), flow_source(1, name="joint")
    sys_ = assemble("c", [c, s1, s2], bonds=[("cables.actuator", "act.port"),
                                              ("cables.joint", "joint.port")])
    xdot = sys_.rhs(np.zeros(1), [-0.01, 0.004])   # source flows point into the sources
    assert xdot[0] == pytest.approx(2 * (0.01 - 0.004) / ROBOT.cables.length[0], rel=1e-12)
    dh, sup, dis = sys_.power_balance([1e-3], [-0.01, 0.004])
    assert dh == pytest.approx(sup - dis, rel=1e-12)


def test_clamping_an_inertia_is_refused():
    """A motor inertia returns a flow; a fixed end also returns a flow: refused by name."""
    from cdhr_design.models.ports import AssemblyError
    with pytest.raises(AssemblyError, match="actuator.cable -- fixed_end.port"):
        _motor_bench("dc_motor", fixed_end(1))


def test_current_loop_overshoot_closed_form_equals_scipy_step():
    """The PI current loop's overshoot from its closed-form step response equals scipy's
    time-stepped step response of the same transfer function on random loops (under-
    and overdamped, with and without overshoot) and at a double pole."""
    from scipy import signal

    rng = np.random.default_rng(7)
    loops = [tuple(10.0 ** rng.uniform(lo, hi) for lo, hi in ((-1, 1), (-4, -2), (-1, 1.5),
                                                                 (2, 6))) for _ in range(6)]
    loops.append((1.0, 1e-3, 1.0, 1e3))           # (R + K_p)^2 = 4 L K_i: a double pole
    seen = []
    for r, l_, kp, ki in loops:
        b = r + kp
        t = np.linspace(0.0, 20.0 * max(l_ / b, b / ki), 20001)
        _, y = signal.step(signal.lti([kp, ki], [l_, b, ki]), T=t)
        ref = max(0.0, float(y.max()) - 1.0)
        ours = float(act.current_loop_overshoot(r, l_, kp, ki)[0])
        assert ours == pytest.approx(ref, rel=1e-6, abs=1e-9)
        seen.append(ref > 0.01)
    assert any(seen) and not all(seen)
