"""The report's second process (report.side.SideProcess): results back as each section is
done, a section's exception raised in the main process with its own type, a process
that dies named as such."""

import os

import numpy as np
import pytest

from cdhr_design.errors import InputError
from cdhr_design.report.side import SideProcess


def _runner(name, key_parts, fn, args, use_cache):
    return fn(*args), 0.5, f"key-{name}", use_cache


def _square(x):
    return np.asarray(x, float) ** 2


def _bad(field):
    raise InputError(f"{field}: expected a number")


def _die():
    os._exit(7)


def test_results_come_back_in_order():
    side = SideProcess({"a": (_square, ([1.0, 2.0],)), "b": (_square, (3.0,))},
                       {"a": (), "b": ()}, True, _runner, "fork")
    try:
        got = side.finished(wait=True)
    finally:
        side.close()
    assert [g[0] for g in got] == ["a", "b"]
    np.testing.assert_array_equal(got[0][1], [1.0, 4.0])
    assert got[1][1] == 9.0 and got[1][2:] == (0.5, "key-b", True)
    assert side.pending == set()


def test_a_spawned_process_gives_the_same():
    """Spawned (a threaded host's case): what it runs must be importable there, so the
    package's own runner and a numpy function."""
    from cdhr_design.report.compute import _timed

    side = SideProcess({"a": (np.square, (np.array([1.0, 2.0]),))}, {"a": ("x",)}, False,
                       _timed, "spawn")
    try:
        ((name, result, seconds, _key, hit),) = side.finished(wait=True)
    finally:
        side.close()
    assert name == "a" and not hit and seconds >= 0.0
    np.testing.assert_array_equal(result, [1.0, 4.0])


def test_a_sections_error_is_raised_with_its_type():
    side = SideProcess({"ok": (_square, (2.0,)), "bad": (_bad, ("voltage",))},
                       {"ok": (), "bad": ()}, False, _runner, "fork")
    try:
        with pytest.raises(InputError, match="voltage: expected a number") as info:
            side.finished(wait=True)
    finally:
        side.close()
    assert any("'bad'" in note for note in info.value.__notes__)


def test_a_process_that_dies_is_named():
    side = SideProcess({"gone": (_die, ())}, {"gone": ()}, False, _runner, "fork")
    try:
        with pytest.raises(RuntimeError, match="exit code 7.*gone"):
            side.finished(wait=True)
    finally:
        side.close()
