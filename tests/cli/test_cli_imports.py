"""The command line answers at once: parsing arguments and the ``params`` commands load
none of the heavy modules (CasADi, cvxpy, scipy, python-control, matplotlib), and the
error families still map to their exit codes. (The time itself is measured on demand by
``benchmarks/bench_cli.py``; no test asserts a wall-clock time.)"""

from __future__ import annotations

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


def test_exit_codes_follow_the_family_and_other_errors_keep_their_traceback(monkeypatch,
                                                                           capsys):
    from cdhr_design.errors import CdhrError, InputError, ModelError, SolverError
    from cdhr_design.identification.logs import LogError
    from cdhr_design.models.ports import AssemblyError
    from cdhr_design.params import ParameterError
    from cdhr_design.pulley.convex import PulleyInfeasibleError
    from cdhr_design.pulley.spec import PulleySpecError
    from cdhr_design.synthesis.hinf import SynthesisError

    assert cli.exit_code(ParameterError("x")) == 2
    assert cli.exit_code(PulleySpecError("x")) == 2
    assert cli.exit_code(LogError("x")) == 2                 # a bad log is bad input
    assert cli.exit_code(AssemblyError("x")) == 4
    err = PulleyInfeasibleError("x", ("torque_tolerance",), "infeasible")
    assert cli.exit_code(err) == 1 and err.status == "infeasible"
    assert err.requirement == "torque_tolerance"
    assert cli.exit_code(SynthesisError("x")) == 1
    assert cli.exit_code(ValueError("x")) is None            # not of the family: a bug
    assert cli.exit_code(KeyError("x")) is None
    assert all(issubclass(c, CdhrError) for c in (InputError, ModelError, SolverError))
    assert issubclass(InputError, ValueError) and issubclass(SolverError, RuntimeError)

    def fails_with(exc):
        def cmd(args):
            raise exc
        monkeypatch.setattr(cli.basic, "cmd_params", cmd)

    fails_with(SynthesisError("the plant is not stabilisable"))
    assert cli.main(["params", "list"]) == 1
    assert capsys.readouterr().err == "cdhr: error: the plant is not stabilisable\n"
    fails_with(RuntimeError("a bug"))
    with pytest.raises(RuntimeError, match="a bug"):
        cli.main(["params", "list"])


@pytest.mark.parametrize("given", [None, "3"])
def test_the_command_sets_one_blas_thread_unless_the_user_chose(given):
    """`cdhr` sets OPENBLAS_NUM_THREADS (and MKL's) to 1, before numpy loads (the probe
    imports it only after the command), and keeps a value the user set."""
    env_body = ("import os\n"
                + ("os.environ.pop('OPENBLAS_NUM_THREADS', None)\n" if given is None else
                   f"os.environ['OPENBLAS_NUM_THREADS'] = {given!r}\n")
                + "cli.main(['params', 'list'])\n"
                + "import numpy\n"
                + "print('VAR', os.environ['OPENBLAS_NUM_THREADS'])\n")
    proc = subprocess.run([sys.executable, "-c", _PROBE.format(body=env_body, heavy=HEAVY)],
                          capture_output=True, text=True, check=True)
    line = next(x for x in proc.stdout.splitlines() if x.startswith("VAR"))
    assert line == f"VAR {given or '1'}"
