"""Errors of the identification: the data do not determine the parameters, or the
fit's solver failed."""

from __future__ import annotations

from ..errors import InputError, SolverError

__all__ = ["FitSolverError", "IdentificationError"]


class IdentificationError(InputError):
    """The data do not determine the parameters (the message names them, or the file,
    column and value that is wrong)."""


class FitSolverError(SolverError):
    """The least-squares solver stopped without converging; ``status`` is its status
    code (scipy ``least_squares``: ``-1`` improper input, ``0`` evaluation limit)."""
