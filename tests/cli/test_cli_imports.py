"""The command line answers at once: parsing arguments and the ``params`` commands load
none of the heavy modules (CasADi, cvxpy, scipy, python-control, matplotlib), and the
error families still map to their exit codes. (The time itself is measured on demand by
``benchmarks/bench_cli.py``; no test asserts a wall-clock time.)"""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

from cdhr_design import cli

HEAVY = ("casadi", "cvxpy", "scipy", "control", "matplotlib", "trimesh", "ezdxf")

_PROBE = """
import sys
import cdhr_design.cli as cli
{body}
print(sorted(m for m in {heavy!r} if m in sys.modules))
"""


def _heavy_loaded(body: str) -> str:
    proc = subprocess.run([sys.executable, "-c", _PROBE.format(body=body, heavy=HEAVY)],
                          capture_output=True, text=True, check=True)
    return proc.stdout.strip().splitlines()[-1]


@pytest.mark.parametrize("body", [
    "cli.build_parser()",
    "cli.main(['params', 'list'])",
    "cli.main(['params', 'show', 'planar6_ansaldo'])",
    "cli.main(['params', 'show', 'zylon_pbo'])",
    "cli.main(['params', 'dump', 'two_link_rig'])",
])
def test_parsing_and_params_import_no_heavy_module(body):
    assert _heavy_loaded(body) == "[]"


@pytest.mark.parametrize("command", [[], ["report"], ["synth"], ["pulley"], ["validate"],
                                     ["robustness"], ["plan"], ["identify"], ["params"]])
def test_help_imports_no_heavy_module_and_no_numpy(command):
    body = f"""
try:
    cli.main({[*command, "--help"]!r})
except SystemExit as exc:
    assert exc.code == 0
"""
    assert _heavy_loaded(body + "\nassert 'numpy' not in sys.modules") == "[]"


def test_every_error_family_entry_names_a_real_error_class():
    for _code, names in cli._EXIT_CODES:
        for name in names:
            module, _, cls = name.partition(":")
            found = getattr(importlib.import_module(module), cls)
            assert isinstance(found, type) and issubclass(found, Exception), name


def test_exit_codes_follow_the_family_and_other_errors_keep_their_traceback(monkeypatch,
                                                                           capsys):
    from cdhr_design.params import ParameterError
    from cdhr_design.pulley.convex import PulleyInfeasibleError
    from cdhr_design.pulley.spec import PulleySpecError
    from cdhr_design.synthesis.hinf import SynthesisError

    assert cli._exit_code(ParameterError("x")) == 2
    assert cli._exit_code(PulleySpecError("x")) == 2        # a ParameterError first
    assert cli._exit_code(PulleyInfeasibleError("x", ("torque_tolerance",),
                                                      "infeasible")) == 1
    assert cli._exit_code(SynthesisError("x")) == 1
    assert cli._exit_code(ValueError("x")) is None
    assert cli._exit_code(KeyError("x")) is None

    def fails_with(exc):
        def cmd(args):
            raise exc
        monkeypatch.setattr(cli, "_cmd_params", cmd)

    fails_with(SynthesisError("the plant is not stabilisable"))
    assert cli.main(["params", "list"]) == 1
    assert capsys.readouterr().err == "cdhr: error: the plant is not stabilisable\n"
    fails_with(RuntimeError("a bug"))
    with pytest.raises(RuntimeError, match="a bug"):
        cli.main(["params", "list"])
