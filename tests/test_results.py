"""The result protocol and the one Check record."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
import pytest

from cdhr_design.errors import InputError
from cdhr_design.results import Check, Result, Status, jsonable


def test_check_sense_slack_and_nan():
    assert Check("t_s", 0.5, 0.4, "s").passed
    assert not Check("t_s", 0.5, 0.6, "s").passed
    assert Check("clearance", 0.0, 1e-3, "m", ">=").passed
    assert not Check("clearance", 0.0, -1e-3, "m", ">=").passed
    assert Check("ratio", 1.0, 1.0 + 1e-12, "-", slack=1e-9).passed
    assert not Check("t_s", 0.5, float("nan"), "s").passed
    assert Check("t_s", 0.5, float("nan"), "s").to_dict()["achieved"] is None
    with pytest.raises(InputError, match="sense"):
        Check("x", 1.0, 1.0, sense="<")


@dataclass(frozen=True)
class _Demo(Result):
    checks: tuple
    x: np.ndarray

    @property
    def status(self):
        return Status.PASSED if all(c.passed for c in self.checks) else Status.FAILED

    def table(self):
        return "\n".join(f"{c.name} {c.achieved:.3g} {c.unit}" for c in self.checks)

    def to_dict(self):
        return {"status": self.status, "x": self.x,
                "checks": {c.name: c.to_dict() for c in self.checks}}


def test_protocol_passed_to_json_and_file(tmp_path):
    r = _Demo((Check("a", 1.0, 0.5, "N"), Check("b", 1.0, np.inf, "N")),
              np.array([1.0, np.nan]))
    assert r.status is Status.FAILED and not r.passed and not r.status.ok
    text = r.to_json(tmp_path / "r.json")
    assert isinstance(text, str) and json.loads(text) == json.loads(
        (tmp_path / "r.json").read_text())
    doc = json.loads(text)
    assert doc["status"] == "failed" and doc["x"] == [1.0, None]
    assert doc["checks"]["b"]["pass"] is False
    assert str(r).startswith("a 0.5 N")
    with pytest.raises(NotImplementedError, match="_Demo has no figure"):
        r.plot()


def test_jsonable_types():
    assert jsonable({1: (np.float64(2.0), np.int64(3), np.bool_(True))}) == {"1": [2.0, 3, True]}
    assert jsonable(math.inf) is None and jsonable(Status.SOLVED) == "solved"
