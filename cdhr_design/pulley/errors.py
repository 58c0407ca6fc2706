"""Errors of the pulley design: a bad spec or argument, and a profile that cannot be
used for what was asked.  (A convex program that cannot be solved raises
:class:`~cdhr_design.pulley.convex.PulleyInfeasibleError`, a solver error.)"""

from __future__ import annotations

from ..errors import ModelError
from ..params.io import ParameterError

__all__ = ["PulleyProfileError", "PulleySpecError"]


class PulleySpecError(ParameterError):
    """A pulley design spec or a design argument is wrong or inconsistent; the one-line
    message names the file and field, or the argument and the accepted values."""


class PulleyProfileError(ModelError):
    """A designed profile cannot serve what was asked of it (a refinement that starts
    from a profile that is not convex and regular, the spring elongation of a moment arm
    that is not the polynomial kind)."""
