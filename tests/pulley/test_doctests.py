"""The examples in the docstrings of the pulley package run."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = ["antagonistic", "convex", "design", "result", "robot", "spec", "spring", "verify",
           "__init__"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    mod = importlib.import_module("cdhr_design.pulley" if name == "__init__"
                                  else f"cdhr_design.pulley.{name}")
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0
