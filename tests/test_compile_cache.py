"""The compile cache: compiled functions equal the CasADi originals, are built once per
expression, and write nothing outside the cache directory."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cdhr_design import compile_cache as cc

pytestmark = pytest.mark.skipif(not cc.have_compiler(), reason="no C compiler")


def _run_function(gain: float) -> ca.Function:
    """A damped pendulum stepped 50 times by mapaccum (the shape of a sampled run)."""
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 1)
    h = 0.01
    step = ca.Function("pend", [x, p], [ca.vertcat(x[0] + h * x[1],
                                                   x[1] - h * (gain * ca.sin(x[0]) + p[0] * x[1]))])
    return step.mapaccum("pend_run", 50)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("CDHR_CACHE_DIR", str(tmp_path / "cache"))
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    return tmp_path


def test_compiled_equals_original_and_is_built_once(cache, monkeypatch) -> None:
    f = _run_function(9.81)
    g = cc.compiled(f)
    rng = np.random.default_rng(0)
    for _ in range(3):
        x0, p = rng.normal(size=2), rng.uniform(0, 1, (1, 50))
        np.testing.assert_allclose(np.asarray(g(x0, p)), np.asarray(f(x0, p)), rtol=1e-13,
                                   atol=1e-14)
    assert cc.cache_info().entries == 1
    # a hit needs no compiler: the library is loaded from the cache
    monkeypatch.setenv("PATH", str(cache / "work"))          # no gcc on PATH any more
    h = cc.compiled(_run_function(9.81))
    assert cc.cache_info().entries == 1
    np.testing.assert_allclose(np.asarray(h(x0, p)), np.asarray(f(x0, p)), rtol=1e-13)
    # a different expression is a miss, and without a compiler that is said in one line
    with pytest.raises(cc.CompileError, match="no C compiler"):
        cc.compiled(_run_function(1.62))


def test_nothing_outside_the_cache_and_clear(cache) -> None:
    cc.compiled(_run_function(2.0))
    assert list((cache / "work").iterdir()) == []          # no jit_tmp*.c, no .so here
    libs = list((cache / "cache").glob("*.so"))
    assert len(libs) == 1 and (libs[0].stat().st_mode & 0o777) == 0o644
    keep = cache / "cache" / "notes.txt"
    keep.write_text("mine")
    info = cc.clear_cache()
    assert info.entries == 1 and cc.cache_info().entries == 0
    assert keep.read_text() == "mine"                       # only what it wrote is deleted


def test_cache_command(cache, capsys) -> None:
    from cdhr_design.cli import main

    cc.compiled(_run_function(3.0))
    assert main(["cache", "info"]) == 0
    assert "1 compiled function," in capsys.readouterr().out
    assert main(["cache", "clear"]) == 0
    assert "removed 1 compiled function " in capsys.readouterr().out
    assert cc.cache_info().entries == 0


def test_compiled_integrator_model_is_one_library_and_the_same_numbers(cache) -> None:
    """simulate(compile_c=True) with CVODES: the model and its Jacobian compiled once into
    the cache (not CasADi's JIT, which wrote jit_tmp*.c into the working directory), one
    library for every segment length of constant input, and the numbers of the virtual
    machine to the last bit."""
    from cdhr_design.models import robots
    from cdhr_design.simulation import simulate

    sys_ = robots.build("two_link_rig", cable="spring", actuator="dc_motor_reduced",
                        friction=False)

    def volts(t):                  # segments of 4 and 6 samples: two integrators
        return [1.0, 0.0] if t < 0.02 else [0.5, -0.5]

    res_c = simulate(sys_, 0.05, inputs=volts, compile_c=True)
    res = simulate(sys_, 0.05, inputs=volts)
    assert np.abs(res.x[-1] - res.x[0]).max() > 1e-6                 # it moved
    np.testing.assert_array_equal(res_c.x, res.x)
    np.testing.assert_array_equal(res_c.dissipated_energy, res.dissipated_energy)
    assert cc.cache_info().entries == 1
    assert list((cache / "work").iterdir()) == []
    assert not list((cache / "cache").glob(".build-*"))


def test_compiled_period_equals_the_vm_and_shares_the_plant_step(cache) -> None:
    """The compiled control period of the two-link rig gives the virtual machine's next
    state and outputs (1e-12 relative), and a second controller on the same model compiles
    its control law only: the plant's step library is shared."""
    from cdhr_design.models import robots
    from cdhr_design.params import load_robot
    from cdhr_design.simulation.sampled import period_function

    system = robots.build(load_robot("two_link_rig"),
                          robots.ModelOptions(actuator="torque_mode", friction=False))
    names = ["chain.q[0]", "chain.q[1]"]
    y = ca.SX.sym("y", 2)
    z = ca.SX.sym("z", 2)

    def law(gain):
        r, w = ca.SX.sym("r", 2), ca.SX.sym("w", 0)
        u = gain * (r - y) - 0.1 * z
        return ca.Function(f"law{int(gain)}", [z, y, r, w], [0.9 * z + 0.01 * (r - y), u, u])

    rng = np.random.default_rng(5)
    s0 = np.concatenate([rng.normal(0.0, 0.01, system.nx), [0.1, -0.2]])
    rw = np.array([0.05, -0.03])
    for k, gain in enumerate((2.0, 3.0)):
        ctrl = law(gain)
        vm = period_function(system, ctrl, names, 5e-3, 3)
        cc_fn = period_function(system, ctrl, names, 5e-3, 3, compile_c=True)
        for a, b in zip(vm(s0, rw), cc_fn(s0, rw), strict=True):
            np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=1e-12,
                                       atol=1e-14)
        assert cc.cache_info().entries == 2 + k     # the step once, one law per controller
