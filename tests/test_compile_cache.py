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


def test_casadi_jit_of_an_integrator_leaves_nothing_in_the_working_directory(cache) -> None:
    """simulate(compile_c=True) uses CasADi's own JIT (CVODES cannot be code-generated):
    its jit_tmp*.c sources go to a scratch directory, not the user's."""
    from cdhr_design.models import robots
    from cdhr_design.simulation import simulate

    sys_ = robots.build("two_link_rig", cable="spring", actuator="dc_motor_reduced",
                        friction=False)
    res_c = simulate(sys_, 0.02, inputs=lambda t: [1.0, 0.0], compile_c=True)
    res = simulate(sys_, 0.02, inputs=lambda t: [1.0, 0.0])
    np.testing.assert_allclose(res_c.x[-1], res.x[-1], rtol=1e-6, atol=1e-9)
    assert list((cache / "work").iterdir()) == []
    assert not list((cache / "cache").glob(".build-*"))
