"""Suite-wide test infrastructure: results shared between tests, and how the tests are
spread over the pytest-xdist workers.

Shared results.  A few expensive, deterministic computations (an inner-loop design, the
rig's whole-arm design, a validation run) are asked for, with the same arguments, by
several tests and by the studies those tests run.  :class:`SharedResults` computes each
once per process and hands the same (read-only) result to every caller: the ``shared``
fixture calls them explicitly; ``shared_results`` also puts the memoised functions in place
of the library's for the duration of one test, so that a study or report function calling
them gets the shared result too.  Arguments are compared by value (their pickle, a
parameter-set name read as the parameter set it names); anything that cannot be pickled
(a progress callback) is computed afresh.

Distribution (``--dist loadgroup`` in pyproject.toml).  Every test gets an ``xdist_group``:
its file, or a named group of the files that share results (:data:`GROUPS`), or -- for
the independent studies of tests/studies/test_studies.py -- itself.  A group runs on one
worker, so its module and session fixtures are built once; the groups are queued longest
first (:data:`WEIGHTS`, measured seconds), so no long group starts last while the other
worker idles.  The order inside a file is kept.
"""

from __future__ import annotations

import importlib
import os
import pickle

import pytest

# The report's result cache (cdhr_design.result_cache) lives in the user's cache
# directory: a local run must not take results an earlier run left there (CI's cache is
# cold, so it never would). Off for the suite and the commands it starts; the cache's own
# tests switch it on in a temporary directory.
os.environ.setdefault("CDHR_RESULT_CACHE", "0")
# one BLAS thread per process, as the cdhr command sets (cdhr_design.cli): the suite runs
# on every core in xdist workers, and a threaded BLAS in each would oversubscribe them
from cdhr_design.cli import BLAS_THREAD_VARIABLES  # noqa: E402 - imports no numpy

for _var in BLAS_THREAD_VARIABLES:
    os.environ.setdefault(_var, "1")

#: named groups: node-id prefixes whose tests share results (one worker runs each group)
GROUPS = {
    # the inner-loop designs of J5/J6 (derived and printed weights), the rig's arm design and
    # its validation on Table 3.2's move, and the rig's per-joint design
    "designs": (
        "tests/synthesis/test_inner.py",
        "tests/validation/test_report_section.py",
        "tests/studies/test_studies.py::test_ch3_inner_loop",
        "tests/studies/test_studies.py::test_ch3_cascade",
        "tests/studies/test_studies.py::test_ch2_cable_damping",      # J1-J4 as the report's
        "tests/validation/test_arm_design.py::test_rig_meets",
    ),
    # the rig's synthesised cascade (default and Riccati path): session fixtures below
    "rig-design": (
        "tests/validation/test_path.py",
        "tests/validation/test_stability.py",
        "tests/validation/test_validate.py",
        "tests/validation/test_coupled.py",
        "tests/cli/test_arm_cli.py",
    ),
}

#: files whose tests are independent of each other and long: one group per test
PER_TEST = ("tests/studies/test_studies.py",)

#: cost of the longest groups [s of the two workers' time, measured 2026-12-18 on a
#: 2-core machine, --durations=0], to queue them first
WEIGHTS = {
    "tests/validation/test_arm_design.py": 50,
    "tests/trajectory/test_ocp.py": 41,
    "designs": 40,
    "tests/cli/test_cli.py": 28,
    "rig-design": 22,
    "tests/studies/test_ch5_spatial_robot.py": 17,
    "tests/cli/test_synth_cli.py": 16,
    "tests/identification/test_identification.py": 15,
    "tests/trajectory/test_ik.py": 14,
    "tests/models/test_multibody.py": 14,
    "tests/trajectory/test_scenario_3d.py": 11,
    "tests/models/test_flory.py": 11,
    "tests/validation/test_robustness.py": 11,
    "tests/identification/test_identify_cli.py": 9,
    "tests/synthesis/test_hinf.py": 8,
    "tests/studies/test_studies.py::test_ch4_pulley_in_the_loop": 8,
    "tests/plotting/test_backend.py": 8,
    "tests/cli/test_plan_cli.py": 7,
    "tests/studies/test_studies.py::test_ch4_pulley_acceptance": 7,
    "tests/report/test_spatial_section.py": 7,
    "tests/identification/test_cable_damping.py": 7,
    "tests/pulley/test_study.py": 6,
    "tests/pulley/test_design.py": 6,
}


def _group_of(nodeid: str) -> str:
    for name, prefixes in GROUPS.items():
        if nodeid.startswith(prefixes):
            return name
    path = nodeid.split("::", 1)[0]
    if path in PER_TEST:
        return nodeid.split("[", 1)[0]
    return path


def pytest_configure(config):
    # queue the groups in the order given below, not by their number of tests (the
    # default of pytest-xdist >= 3.6; 3.5 keeps the collection order anyway)
    if hasattr(config.option, "loadscopereorder"):
        config.option.loadscopereorder = False


def pytest_collection_modifyitems(config, items):
    if not config.pluginmanager.hasplugin("xdist"):    # -p no:xdist: nothing to spread
        return
    groups = {}
    for item in items:
        name = _group_of(item.nodeid)
        item.add_marker(pytest.mark.xdist_group(name))
        groups.setdefault(name, []).append(item)
    # longest groups first (stable: the rest in collection order), each group contiguous
    order = sorted(groups, key=lambda g: -WEIGHTS.get(g, 0))
    items[:] = [item for g in order for item in groups[g]]


# --- results shared between tests -----------------------------------------------------

#: name -> (module, whether the first argument is a robot (a name is read as its set))
SHARED_FUNCTIONS = {
    "design_inner_loop": ("cdhr_design.synthesis.inner", True),
    "synthesised_design": ("cdhr_design.validation.design", True),
    "arm_design": ("cdhr_design.validation.arm", True),
    "validate": ("cdhr_design.validation.validator", False),
}


class SharedResults:
    """The functions of :data:`SHARED_FUNCTIONS`, each result computed once per process
    for arguments equal by value."""

    def __init__(self):
        self._memo: dict[bytes, object] = {}
        self._originals = {name: getattr(importlib.import_module(mod), name)
                           for name, (mod, _robot) in SHARED_FUNCTIONS.items()}
        self.hits = 0

    def _key(self, name, args, kwargs):
        from cdhr_design.params import load_robot

        if args and SHARED_FUNCTIONS[name][1] and isinstance(args[0], str):
            args = (load_robot(args[0]), *args[1:])
        try:
            return pickle.dumps((name, args, sorted(kwargs.items())), protocol=5)
        except Exception:  # noqa: BLE001 - not comparable by value: not shared
            return None

    def call(self, name, *args, **kwargs):
        key = self._key(name, args, kwargs)
        if key is None:
            return self._originals[name](*args, **kwargs)
        if key in self._memo:
            self.hits += 1
            return self._memo[key]
        out = self._originals[name](*args, **kwargs)
        self._memo[key] = out
        return out

    def __getattr__(self, name):
        if name not in SHARED_FUNCTIONS:
            raise AttributeError(name)

        def fun(*args, **kwargs):
            return self.call(name, *args, **kwargs)

        fun.__name__ = fun.__qualname__ = name
        fun.__doc__ = self._originals[name].__doc__
        return fun


_SHARED: SharedResults | None = None


@pytest.fixture(scope="session")
def shared() -> SharedResults:
    """The memoised functions (``shared.design_inner_loop(...)``, ...)."""
    global _SHARED
    if _SHARED is None:
        _SHARED = SharedResults()
    return _SHARED


@pytest.fixture
def shared_results(shared, monkeypatch) -> SharedResults:
    """As ``shared``, with the library's functions replaced by the memoised ones for the
    test (so that the studies and report functions the test runs share them)."""
    for name, (mod, _robot) in SHARED_FUNCTIONS.items():
        monkeypatch.setattr(importlib.import_module(mod), name, getattr(shared, name))
    return shared


@pytest.fixture(scope="session")
def rig_design(shared):
    """The rig's synthesised cascade, default path (tests/validation/test_{path,stability,
    validate}.py)."""
    return shared.synthesised_design("two_link_rig")


@pytest.fixture(scope="session")
def rig_design_riccati(shared):
    """The rig's synthesised cascade on the Riccati path (test_coupled, test_validate,
    tests/cli/test_arm_cli.py)."""
    return shared.synthesised_design("two_link_rig", synthesis="riccati")
