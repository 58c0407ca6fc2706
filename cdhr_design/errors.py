"""The toolkit's one error family.

Every error the toolkit raises on purpose is a :class:`CdhrError`, in one of three
branches that say whose move it is:

* :class:`InputError` -- the user's input is wrong: a parameter file, a log, a scenario,
  a command-line value, a requirement that contradicts itself.  It is also a
  :class:`ValueError`, so ``except ValueError`` keeps working for callers that predate
  the family.  The message names the file, section, key, column or value and what was
  expected.  The CLI exits with code 2.
* :class:`ModelError` -- the inputs are individually valid but no model can be built
  from them: two ports joined twice, a pulley profile asked outside its range.  Exit 4.
* :class:`SolverError` -- a solver ran and did not deliver: an infeasible LMI, an NLP
  that stopped short, an integrator that failed, an equilibrium that was not found.  It
  carries the solver's ``status`` and, where one is known, the ``requirement`` or
  constraint that could not be met.  Exit 1.

Anything else escaping a command is a bug in the toolkit and keeps its traceback.
Exit code 3 is not an error: a command ran and its result does not meet the requirements
(``validate``, ``synth``, ``plan`` ... whose ``passed`` is false).

This module imports nothing from the package, so any module (and the CLI, before it has
imported anything heavy) can use it.
"""

from __future__ import annotations

__all__ = ["CdhrError", "InputError", "ModelError", "SolverError", "exit_code"]


class CdhrError(Exception):
    """Base of every error the toolkit raises on purpose."""

    #: Exit code of the ``cdhr`` command for this branch.
    exit_code: int = 1


class InputError(CdhrError, ValueError):
    """Bad input: a file, field, column or value that is not what was expected."""

    exit_code = 2


class ModelError(CdhrError, ValueError):
    """Valid inputs from which no model can be built (an assembly, a range, a shape).

    Also a :class:`ValueError`: before the family existed these were raised as such."""

    exit_code = 4


class SolverError(CdhrError, RuntimeError):
    """A solver ran and failed.

    Parameters
    ----------
    message : str
        What failed, in one line.
    status : str, optional
        The solver's own status word (e.g. ``"infeasible"``, ``"Maximum_Iterations_Exceeded"``).
    requirement : str, optional
        The requirement or constraint that could not be met, when one is known.
    """

    exit_code = 1

    def __init__(self, message: str = "", *args, status: str | None = None,
                 requirement: str | None = None):
        super().__init__(message, *args)
        self.status = status
        self.requirement = requirement


def exit_code(exc: BaseException) -> int | None:
    """Exit code of the ``cdhr`` command for ``exc``: 2 for an :class:`InputError`, 4 for
    a :class:`ModelError`, 1 for a :class:`SolverError`; ``None`` for anything that is not
    of the family (a bug, which keeps its traceback)."""
    if isinstance(exc, InputError):
        return InputError.exit_code
    if isinstance(exc, ModelError):
        return ModelError.exit_code
    if isinstance(exc, CdhrError):
        return exc.exit_code
    return None
