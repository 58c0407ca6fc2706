"""The package's run-time imports are covered by its declared dependencies.

`pip install .` (no extras) must run the main job: every third-party module the package
imports, and every optional backend a called library needs (python-control's SLICOT
routines through slycot), must be brought by ``[project] dependencies`` itself, not by
the ``test`` extra.  CI also runs ``cdhr report --fast`` in an environment without extras
(``.ci/run``); this test names the offending import without running anything.
"""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "cdhr_design"

# python-control functions that need slycot (SLICOT) and have no slycot-free fallback
# giving the same answer: linfnorm (AB13DD), balred (AB09AD/AB09ND), hinfsyn (SB10AD),
# minreal of a StateSpace (TB01PD).
_SLYCOT_FUNCTIONS = {"linfnorm", "balred", "hinfsyn", "h2syn", "mixsyn"}


def _name(req: str) -> str:
    return re.sub(r"[-_.]+", "-", re.split(r"[ <>=!~;\[(]", req, maxsplit=1)[0]).lower()


def _declared() -> dict[str, str]:
    proj = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    return {_name(d): d for d in proj["dependencies"]}


def _third_party_imports() -> dict[str, str]:
    """Top-level module -> first ``file:line`` importing it, over the package."""
    stdlib = set(sys.stdlib_module_names) | {"__future__", "cdhr_design"}
    found: dict[str, str] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                mods = [node.module]
            else:
                continue
            for mod in mods:
                top = mod.split(".")[0]
                if top not in stdlib:
                    found.setdefault(top, f"{path.relative_to(ROOT)}:{node.lineno}")
    return found


def test_every_runtime_import_is_a_declared_dependency() -> None:
    declared = set(_declared())
    dist_of = metadata.packages_distributions()
    missing = []
    for top, where in _third_party_imports().items():
        dists = {_name(d) for d in dist_of.get(top, [top])}
        if not dists & declared:
            missing.append(f"{top} (imported at {where}; distributions {sorted(dists)})")
    assert not missing, "imported but not in [project] dependencies: " + "; ".join(missing)


def test_slycot_is_declared_where_control_needs_it() -> None:
    used = set()
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Attribute) and node.attr in _SLYCOT_FUNCTIONS
                    and isinstance(node.value, ast.Name) and node.value.id == "control"):
                used.add(f"control.{node.attr} ({path.relative_to(ROOT)}:{node.lineno})")
    if not used:
        pytest.skip("the package calls no slycot-backed python-control function")
    assert "slycot" in _declared(), (
        "the package calls " + ", ".join(sorted(used)) + ", which need slycot, but slycot is "
        "not a declared run-time dependency")


def test_every_dependency_has_a_tested_range() -> None:
    """Each run-time dependency has a lower and an upper bound, and .ci/oldest.txt pins a
    release of the lower bound's line that the range admits (CI tests both ends)."""
    from packaging.requirements import Requirement
    from packaging.version import Version

    oldest = {}
    for line in (ROOT / ".ci" / "oldest.txt").read_text().splitlines():
        line = line.split("#")[0].strip()
        if line:
            name, version = line.split("==")
            oldest[_name(name)] = Version(version.strip())
    for name, text in _declared().items():
        req = Requirement(text)
        lows = [s.version for s in req.specifier if s.operator == ">="]
        assert lows and any(s.operator == "<" for s in req.specifier), (
            f"pyproject.toml dependency {text!r}: expected a range '>=low,<high'")
        assert name in oldest, f"{name} is declared but .ci/oldest.txt does not pin it"
        low, pinned = Version(lows[0]), oldest[name]
        assert req.specifier.contains(pinned), f"{name}: oldest.txt pins {pinned}, outside {text!r}"
        assert pinned.release[:len(low.release)] <= low.release + (999,) and \
            pinned.release[:2] == (low.release + (0,))[:2], (
                f"{name}: oldest.txt pins {pinned}, not the lower bound's release line {low}")
