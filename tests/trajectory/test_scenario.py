"""Inspection scenarios (section 1.2.2): loading, validation, the spline path and its
trapezoidal speed profile."""

from __future__ import annotations

import doctest
import math
import tomllib
from importlib import resources

import numpy as np
import pytest
import tomli_w

from cdhr_design.models.robots import chain_of
from cdhr_design.params import load_robot
from cdhr_design.trajectory import (
    Obstacle,
    Plane,
    ScenarioError,
    builtin_scenarios,
    load_scenario,
    scenario_from_dict,
)
from cdhr_design.trajectory import scenario as scenario_module


@pytest.fixture(scope="module")
def sc():
    return load_scenario("manhole_inspection")


def _builtin_doc() -> dict:
    text = (resources.files("cdhr_design.trajectory") / "data"
            / "manhole_inspection.toml").read_text()
    return tomllib.loads(text)


# ------------------------------------------------------------------ the built-in scenario


def test_builtin_is_listed_and_loads(sc):
    assert "manhole_inspection" in builtin_scenarios()
    assert sc.robot == "planar6_ansaldo"
    assert sc.checkpoint_names == ("A", "B", "C", "D", "E")
    assert sc.target_name == "F" and sc.target.shape == (3,)
    assert {o.name for o in sc.obstacles} >= {"O1", "O2", "manhole_lower", "manhole_upper"}
    assert {p.name for p in sc.planes} == {"ground", "ceiling"}
    assert all(o.kind == "repulsive" for o in sc.obstacles)
    assert sc.q0.shape == sc.q_min.shape == sc.q_max.shape == sc.qd_max.shape == (6,)
    assert np.all(sc.q_min < sc.q0) and np.all(sc.q0 < sc.q_max)
    # TOML degrees converted to SI
    assert sc.q_max[0] == pytest.approx(math.radians(105.0))


def test_builtin_lies_in_the_plane_of_motion(sc):
    """planar6_ansaldo (modified DH, alpha_0 = pi/2) moves in the x-z plane of its base:
    the joint axes are along y and every frame origin has y = 0 for any q."""
    chain = chain_of(load_robot("planar6_ansaldo"))
    rng = np.random.default_rng(0)
    for q in rng.uniform(-1.5, 1.5, (5, 6)):
        for pose in chain.frame_poses(q):
            assert abs(pose[1, 3]) < 1e-12
            assert abs(abs(pose[1, 2]) - 1.0) < 1e-12      # joint axis along +-y
    y_base = sc.base[1, 3]
    assert np.allclose(sc.checkpoints[:, 1], y_base)
    assert all(abs(o.centre[1] - y_base) < 1e-12 for o in sc.obstacles)
    assert abs(sc.target[1] - y_base) < 1e-12


def test_builtin_checkpoints_within_reach_and_first_at_q0(sc):
    chain = chain_of(load_robot("planar6_ansaldo"))
    base = sc.base[:3, 3]
    assert np.max(np.linalg.norm(sc.checkpoints - base, axis=1)) < 3.0 - 0.3  # 3 m reach
    tool = sc.to_world(chain.frame_poses(sc.q0)[-1][:3, 3])
    assert np.linalg.norm(tool - sc.checkpoints[0]) < 1e-3


def test_manhole_edges_tangent_to_ground_and_ceiling(sc):
    """The casing leaves no passage but the aperture: each edge sphere touches a plane."""
    ground, ceiling = (next(p for p in sc.planes if p.name == n) for n in ("ground", "ceiling"))
    lower = next(o for o in sc.obstacles if o.name == "manhole_lower")
    upper = next(o for o in sc.obstacles if o.name == "manhole_upper")
    assert float(ground.clearance(lower.centre)) + ground.safety == pytest.approx(lower.radius)
    assert float(ceiling.clearance(upper.centre)) + ceiling.safety == pytest.approx(upper.radius)


# ------------------------------------------------------------------ path and speed profile


def test_spline_passes_exactly_through_checkpoints(sc):
    p, _v = sc.path(sc.checkpoint_times)
    assert np.max(np.abs(p - sc.checkpoints)) < 1e-12
    p_s = sc.curve(sc.checkpoint_arclengths)[0]
    assert np.max(np.abs(p_s - sc.checkpoints)) < 1e-12


def test_path_is_parameterised_by_arc_length(sc):
    s = np.linspace(0.0, sc.length, 20001)
    p, tangent, _k = sc.curve(s)
    assert np.allclose(np.linalg.norm(tangent, axis=1), 1.0, atol=1e-12)
    chord = np.linalg.norm(np.diff(p, axis=0), axis=1)
    assert np.allclose(chord, s[1] - s[0], rtol=2e-3)       # equal steps in s, equal chords
    assert np.sum(chord) == pytest.approx(sc.length, rel=1e-6)


def test_speed_profile_respects_speed_and_accel(sc):
    t = np.linspace(-1.0, sc.duration + 1.0, 40001)
    _p, v = sc.path(t)
    speed = np.linalg.norm(v, axis=1)
    assert speed.max() <= sc.speed * (1 + 1e-12)
    assert speed.max() == pytest.approx(sc.speed)           # the path is long enough to cruise
    dspeed = np.diff(speed) / np.diff(t)
    assert np.max(np.abs(dspeed)) <= sc.accel * (1 + 1e-6)
    assert speed[0] == 0.0 and speed[-1] == 0.0
    # trapezoid: T = L / v + v / a
    assert sc.duration == pytest.approx(sc.length / sc.speed + sc.speed / sc.accel)
    s, sd, sdd = sc.arclength(t)
    assert s[0] == 0.0 and s[-1] == pytest.approx(sc.length)
    assert np.all(np.diff(s) >= 0)
    assert np.allclose(sc.time_of_arclength(s[(t > 0) & (t < sc.duration)]),
                       t[(t > 0) & (t < sc.duration)], atol=1e-9)


def test_triangular_profile_when_the_path_is_short(sc):
    short = sc.with_(speed=5.0)
    assert short.duration == pytest.approx(2.0 * math.sqrt(short.length / short.accel))
    speed = np.linalg.norm(short.sample(2001)[2], axis=1)
    assert speed.max() <= math.sqrt(short.accel * short.length) * (1 + 1e-9)


def test_velocity_and_acceleration_are_derivatives_of_the_path(sc):
    t = np.linspace(0.3, sc.duration - 0.3, 6001)
    h = 1e-5
    p_plus, v_plus = sc.path(t + h)
    p_minus, v_minus = sc.path(t - h)
    _p, v = sc.path(t)
    assert np.max(np.abs((p_plus - p_minus) / (2 * h) - v)) < 1e-6
    # away from the two switching instants of the trapezoid, where sdd jumps
    s_acc = sc.speed / sc.accel
    keep = (np.abs(t - s_acc) > 1e-3) & (np.abs(t - (sc.duration - s_acc)) > 1e-3)
    acc = sc.path_acceleration(t)
    fd = (v_plus - v_minus) / (2 * h)
    assert np.max(np.abs(fd - acc)[keep]) < 1e-4


def test_sample_shapes(sc):
    t, p, v = sc.sample(101)
    assert t.shape == (101,) and p.shape == v.shape == (101, 3)
    assert t[0] == 0.0 and t[-1] == pytest.approx(sc.duration)
    p1, v1 = sc.path(2.0)
    assert p1.shape == v1.shape == (3,)
    with pytest.raises(ValueError):
        sc.sample(1)


def test_world_base_round_trip(sc):
    rotated = sc.with_(base=np.array([[0.0, -1, 0, 0.5], [1, 0, 0, 0.2], [0, 0, 1, 0.3],
                                      [0, 0, 0, 1]]))
    pts = np.random.default_rng(1).normal(size=(7, 3))
    assert np.allclose(rotated.to_base(rotated.to_world(pts)), pts)


def test_obstacle_and_plane_clearance():
    ob = Obstacle("o", centre=[1.0, 0.0, 0.0], radius=0.2, safety=0.05)
    assert ob.clearance([1.5, 0.0, 0.0]) == pytest.approx(0.25)
    att = Obstacle("a", centre=[0.0, 0.0, 0.0], radius=1.0, safety=0.1, kind="attractive")
    assert att.clearance([0.5, 0.0, 0.0]) == pytest.approx(0.4)
    pl = Plane("g", point=[0, 0, 0], normal=[0, 0, 2.0], safety=0.05)
    assert np.allclose(pl.normal, [0, 0, 1])
    assert pl.clearance([[0, 0, 1.0], [3, 4, -0.5]]) == pytest.approx([0.95, -0.55])


def test_docstring_examples():
    """The examples of the package and of its modules (model: the path, io: loading)."""
    import importlib

    attempted = 0
    for name in ("", ".model", ".io", ".checks"):
        module = importlib.import_module(scenario_module.__name__ + name)
        result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
        assert result.failed == 0, name
        attempted += result.attempted
    assert attempted >= 3


# ------------------------------------------------------------------ errors


def _set(doc, path, value):
    """Set (or delete, value=None) doc[path...]; integers index arrays of tables."""
    node = doc
    for key in path[:-1]:
        node = node[key]
    if value is _DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value


_DELETE = object()

#: (change, words the one-line message must contain)
BAD = {
    "missing radius": ((("obstacles", 2, "radius_m"), _DELETE), ("[obstacles.O1]", "radius_m",
                                                                 "missing")),
    "centre wrong shape": ((("obstacles", 3, "centre_m"), [2.2, 1.2]),
                           ("[obstacles.O2]", "centre_m", "3 numbers")),
    "negative radius": ((("obstacles", 2, "radius_m"), -0.2), ("[obstacles.O1]", "radius_m",
                                                               "positive")),
    "negative safety": ((("planes", 0, "safety_m"), -0.01), ("[planes.ground]", "safety_m")),
    "q_min above q_max": ((("joints", "q_min_deg"), 110.0), ("[joints]", "q_min_rad",
                                                             "below q_max")),
    "q0 outside limits": ((("joints", "q0_deg"), [100.0, 42.0, -59.0, -85.0, -50.0, 120.0]),
                          ("[joints]", "q0_rad", "joint 6", "outside")),
    "q0 wrong size": ((("joints", "q0_deg"), [0.0, 0.0, 0.0]), ("[joints]", "q0_rad", "6")),
    "limits wrong size": ((("joints", "q_max_deg"), [90.0, 90.0]), ("[joints]", "q_max_rad")),
    "one checkpoint": ((("checkpoints",), [{"name": "A", "position_m": [0.8, 0.0, 0.9]}]),
                       ("[checkpoints]", "position_m", "at least 2")),
    "zero normal": ((("planes", 1, "normal"), [0.0, 0.0, 0.0]), ("[planes.ceiling]", "normal",
                                                                 "non-zero")),
    "unknown key": ((("obstacles", 2, "colour"), "red"), ("[obstacles.O1]", "colour",
                                                          "unknown field")),
    "unknown section": ((("robots",), {}), ("[robots]", "unknown section")),
    "bad kind": ((("obstacles", 2, "kind"), "sticky"), ("[obstacles.O1]", "kind",
                                                        "repulsive")),
    "negative speed": ((("scenario", "speed_m_s"), -0.1), ("[scenario]", "speed_m_s",
                                                           "positive")),
    "speed not a number": ((("scenario", "speed_m_s"), "fast"), ("[scenario]", "speed_m_s",
                                                                 "a number")),
    "duplicate checkpoint": ((("checkpoints", 1, "position_m"), [0.802, 0.0, 0.906]),
                             ("[checkpoints.B]", "coincides")),
    "missing joints": ((("joints",), _DELETE), ("[joints]", "missing required section")),
    "unknown robot": ((("scenario", "robot"), "no_such_robot"), ("[scenario]", "robot")),
    "radius twice": ((("obstacles", 2, "radius_mm"), 200.0), ("[obstacles.O1]", "given twice")),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_names_the_field(tmp_path, case):
    (path, value), words = BAD[case]
    doc = _builtin_doc()
    _set(doc, path, value)
    file = tmp_path / "bad.toml"
    file.write_text(tomli_w.dumps(doc))
    with pytest.raises(ScenarioError) as err:
        load_scenario(file)
    msg = str(err.value)
    assert "\n" not in msg
    assert str(file) in msg
    for word in words:
        assert word in msg, (case, msg)


def test_not_toml_and_missing_file(tmp_path):
    file = tmp_path / "broken.toml"
    file.write_text("[scenario\nname = 1")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(file)
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario(tmp_path / "absent.toml")


def test_scenario_error_is_a_value_error():
    assert issubclass(ScenarioError, ValueError)


def test_with_revalidates(sc):
    with pytest.raises(ScenarioError, match="q0_rad"):
        sc.with_(q0=sc.q_max + 0.1)
    with pytest.raises(ScenarioError, match="at least 2"):
        sc.with_(checkpoints=sc.checkpoints[:1], checkpoint_names=("A",))


def test_units_are_converted():
    doc = _builtin_doc()
    doc["obstacles"][2]["radius_mm"] = doc["obstacles"][2].pop("radius_m") * 1e3
    doc["scenario"]["speed_mm_s"] = doc["scenario"].pop("speed_m_s") * 1e3
    sc = scenario_from_dict(doc, origin="<test>")
    assert sc.obstacles[2].radius == pytest.approx(0.2)
    assert sc.speed == pytest.approx(0.1)
