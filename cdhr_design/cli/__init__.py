"""The ``cdhr`` command: thin argument parsing over the library.

Each command imports the library modules it needs when it runs, so that ``cdhr --help``,
``cdhr params ...`` and every ``cdhr COMMAND --help`` answer without loading CasADi,
cvxpy, scipy or matplotlib (``tests/cli/test_cli_imports.py`` checks it).
"""


from __future__ import annotations

import os
import sys

from ..cores import BLAS_THREAD_VARIABLES
from ..errors import exit_code
from ..fileio import staged_outputs
from .parser import build_parser
from .values import check_target, join_negative_values

__all__ = ["BLAS_THREAD_VARIABLES", "build_parser", "exit_code", "main"]


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``cdhr`` console script.

    Exit codes (the same in every command): 0 done; 1 a solver failed
    (:class:`~cdhr_design.errors.SolverError`); 2 bad input, a flag, file or field
    (:class:`~cdhr_design.errors.InputError`, and argparse's own errors); 3 the command ran
    and its result does not meet the requirements; 4 no model can be built from valid
    inputs (:class:`~cdhr_design.errors.ModelError`); 130 interrupted (Ctrl-C). Anything
    else is a bug and keeps its traceback.

    Output targets are checked before the command runs, and its files are written
    together when it ends (:func:`cdhr_design.fileio.staged_outputs`): a command that
    fails or is interrupted writes nothing.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(join_negative_values(argv))
    # the one place a backend is chosen: the command writes figures to files and shows
    # none, so matplotlib draws with Agg (no display needed) unless MPLBACKEND names
    # another; the library never sets one (a notebook keeps its own)
    os.environ.setdefault("MPLBACKEND", "Agg")
    # one BLAS thread per process unless the user says otherwise: the toolkit's matrices
    # are small (up to about 100 x 100), where a threaded OpenBLAS spins more than it
    # computes, and its parallel work runs in processes (measured on 2 cores: the 66 x 66
    # closed-loop eigen-decomposition 2.0 ms against 4.0 ms threaded, the model tests 8 %
    # faster); set here, before the command imports numpy, and inherited by its workers
    for var in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(var, "1")
    try:
        for attr, kind, suffixes in getattr(args, "outputs", ()):
            value = getattr(args, attr, None)
            if value is not None:               # before minutes of work, not after
                check_target(value, "--" + attr.replace("_", "-"), kind, suffixes)
        if not getattr(args, "staged", True):    # report: writes its own fresh directory
            return args.func(args)
        with staged_outputs():                  # every output at the end, all or none
            code = args.func(args)
        return code
    except KeyboardInterrupt:
        print("cdhr: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:                     # `cdhr params show X | head -1`
        _quiet_stdout()
        return 0
    except Exception as exc:                    # the family once; anything else is a bug
        code = exit_code(exc)
        if code is None:
            if isinstance(exc, OSError) and exc.filename is None and exc.errno is not None:
                # writing the command's own output failed (a full disk, /dev/full)
                print(f"cdhr: error: cannot write the output: {exc.strerror}",
                      file=sys.stderr)
                return 1
            raise
        print(f"cdhr: error: {exc}", file=sys.stderr)
        return code


def _quiet_stdout() -> None:
    """After a closed pipe: point stdout at /dev/null so the interpreter's final flush
    does not raise again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":
    sys.exit(main())
