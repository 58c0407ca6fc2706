"""The result cache: a stored result is returned for the same key and source, recomputed
for any other, survives a broken entry, keeps CasADi expressions intact, and can be
turned off and cleared."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cdhr_design import result_cache as rc


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("CDHR_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("CDHR_RESULT_CACHE", raising=False)
    return tmp_path / "results"


class Counter:
    def __init__(self):
        self.calls = 0

    def __call__(self, x):
        self.calls += 1
        return {"x": x, "square": np.asarray(x) ** 2}


def test_same_key_hits_other_key_misses(cache):
    fn = Counter()
    a, key_a, hit_a = rc.cached("demo", ("robot", 1), fn, 3.0)
    b, key_b, hit_b = rc.cached("demo", ("robot", 1), fn, 3.0)
    assert (hit_a, hit_b, fn.calls) == (False, True, 1)
    assert key_a == key_b and b["square"] == 9.0 == a["square"]
    c, key_c, hit_c = rc.cached("demo", ("robot", 2), fn, 4.0)
    assert not hit_c and key_c != key_a and c["square"] == 16.0 and fn.calls == 2
    # another computation name on the same parts is another entry
    assert rc.result_key("other", ("robot", 1)) != key_a
    assert rc.result_cache_info().entries == 2
    assert (cache / f"demo-{key_a}.pkl").stat().st_mode & 0o777 == 0o644


def test_broken_entry_is_recomputed_and_replaced(cache):
    fn = Counter()
    _, key, _ = rc.cached("demo", (1,), fn, 1.0)
    (cache / f"demo-{key}.pkl").write_bytes(b"truncated")
    out, _, hit = rc.cached("demo", (1,), fn, 1.0)
    assert not hit and fn.calls == 2 and out["square"] == 1.0
    assert rc.cached("demo", (1,), fn, 1.0)[2]           # the replacement is read back


def test_casadi_expressions_keep_their_dependencies(cache):
    def build():
        x = ca.SX.sym("x", 2)
        return x, ca.sin(x) * x[0]

    rc.cached("expr", (), build)
    (x, e), _, hit = rc.cached("expr", (), build)
    assert hit and ca.depends_on(e, x)
    f = ca.Function("f", [x], [e])
    np.testing.assert_allclose(np.asarray(f([0.5, 2.0])).ravel(),
                               [np.sin(0.5) * 0.5, np.sin(2.0) * 0.5])


def test_unpicklable_result_is_returned_not_stored(cache):
    out, _, hit = rc.cached("fn", (), lambda: (lambda t: t + 1))
    assert not hit and out(1) == 2
    assert rc.result_cache_info().entries == 0


def test_switched_off_and_cleared(cache, monkeypatch):
    fn = Counter()
    monkeypatch.setenv("CDHR_RESULT_CACHE", "0")
    assert not rc.enabled()
    rc.cached("demo", (1,), fn, 1.0)
    rc.cached("demo", (1,), fn, 1.0)
    assert fn.calls == 2 and rc.result_cache_info().entries == 0
    monkeypatch.setenv("CDHR_RESULT_CACHE", "1")
    rc.cached("demo", (1,), fn, 1.0)
    assert rc.cached("demo", (1,), fn, 1.0, use=False)[2] is False and fn.calls == 4
    assert rc.clear_results().entries == 1 and rc.result_cache_info().entries == 0


def test_only_the_newest_entries_per_computation_are_kept(cache):
    fn = Counter()
    for k in range(rc.KEEP + 3):
        rc.cached("demo", (k,), fn, float(k))
    assert rc.result_cache_info().entries == rc.KEEP
    assert rc.cached("demo", (rc.KEEP + 2,), fn, 0.0)[2]        # the newest survived


def test_state_space_systems_round_trip(cache):
    """python-control's StateSpace (which pickle refuses in 0.10: local lambdas) is kept
    by its matrices and names: the same frequency response after the round trip."""
    import control

    def build():
        return {"plant": control.ss([[-1.0, 2.0], [0.0, -3.0]], [[0.0], [1.0]],
                                    [[1.0, 0.0]], [[0.5]], inputs="u", outputs="y",
                                    name="demo"),
                "discrete": control.ss([[0.9]], [[1.0]], [[0.2]], [[0.0]], 0.005)}

    first, _, _ = rc.cached("lti", (), build)
    again, _, hit = rc.cached("lti", (), build)
    assert hit and again["plant"].input_labels == ["u"] and again["discrete"].dt == 0.005
    w = np.logspace(-2, 2, 30)
    for k in first:
        np.testing.assert_allclose(control.frequency_response(again[k], w).complex,
                                   control.frequency_response(first[k], w).complex,
                                   rtol=1e-14)


def test_files_are_kept_whole_and_only_the_newest(cache, tmp_path):
    """store_files / stored_files: the same bytes back under the same name and key,
    nothing for another key or a damaged entry, the newest KEEP per name, cleared with the
    results."""
    src = tmp_path / "src"
    src.mkdir()
    (src / "a.png").write_bytes(b"\x89PNG a")
    (src / "b.html").write_text("<b>")
    rc.store_files("figures.demo.0", "k1", [src / "a.png", src / "b.html"])
    got = rc.stored_files("figures.demo.0", "k1")
    assert [p.name for p in got] == ["a.png", "b.html"]
    assert got[0].read_bytes() == b"\x89PNG a" and got[1].read_text() == "<b>"
    assert rc.stored_files("figures.demo.0", "k2") is None
    got[1].unlink()                                   # a damaged entry is not used
    assert rc.stored_files("figures.demo.0", "k1") is None
    for k in range(rc.KEEP + 2):
        rc.store_files("figures.demo.1", f"n{k}", [src / "a.png"])
    kept = sorted((cache.parent / "files").glob("figures_demo_1-*"))
    assert len(kept) == rc.KEEP and rc.stored_files("figures.demo.1", f"n{rc.KEEP + 1}")
    rc.clear_results()
    assert rc.stored_files("figures.demo.1", f"n{rc.KEEP + 1}") is None


def test_report_figures_are_reused_only_from_cached_results(cache, tmp_path, monkeypatch):
    """The report's figure jobs through the figure cache: drawn and kept when the section
    has a key, copied (not drawn) the next time when its result came from the cache,
    drawn again when it did not, never kept without a key."""
    from types import SimpleNamespace

    from cdhr_design.report import html

    calls = []

    def jobs(data, d):
        def draw(name):
            calls.append(name)
            (d / f"{name}.png").write_bytes(name.encode() * 3)
        return [(1, "validation", lambda: draw("v0")), (1, "validation", lambda: draw("v1")),
                (1, "build", lambda: draw("b0"))]

    monkeypatch.setattr(html, "_figure_jobs", jobs)

    def run(cached, out):
        out.mkdir()
        data = SimpleNamespace(keys={"validation": "abc"}, cached=cached)
        html._draw_all(html._kept(data, out))
        return {p.name: p.read_bytes() for p in out.iterdir()}

    first = run((), tmp_path / "r1")
    assert calls == ["v0", "v1", "b0"]
    second = run(("validation",), tmp_path / "r2")
    assert calls[3:] == ["b0"] and second == first      # the validation figures copied
    run((), tmp_path / "r3")
    assert calls[4:] == ["v0", "v1", "b0"]               # not from the cache: drawn again
    assert not any(p.name.startswith(".figure") for p in (tmp_path / "r3").iterdir())
