"""The interface of an OCP transcription (rockit's idea: the method is a pluggable object).

A transcription turns the continuous problem on the grid into NLP variables and
constraints of a CasADi ``Opti``: given the node states and the inputs at both ends of
every interval, it returns the states at the interval ends (for the continuity
constraints :func:`~.plan.plan_optimal` adds), the weighted path residuals along every
interval (the objective's path term), the defects the failure diagnosis inspects, and a
hook that sets the initial guess of its own variables. Two implement it:
:class:`~.collocation.Collocation` and :class:`~.shooting.MultipleShooting`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

__all__ = ["Transcribed", "Transcription"]


@dataclass
class Transcribed:
    """What a transcription added to the NLP.

    Attributes
    ----------
    x_end : casadi.MX
        (nx, N) states at the interval ends, the model's units.
    path_residuals : casadi.MX
        (r, k N) weighted path residuals; their squared norm over N is the path cost.
    defects : list of (str, casadi.MX, int)
        (kind, scaled defects (nx, per N), columns per interval) for the diagnosis.
    initialise : callable
        ``initialise(opti, interp, nodes, h_ref)``: set the initial guess of the
        transcription's own variables, called after the node states and inputs have
        theirs; ``interp(t)`` gives (nx, len(t)) guessed states at times ``t`` [s].
    label : str
        The transcription as :attr:`OcpResult.method` names it.
    owned : list
        Objects the NLP's functions call but CasADi does not own (the multiple-shooting
        Callback): they must live as long as the NLP is solved, so the caller keeps this
        record until then.
    """

    x_end: Any
    path_residuals: Any
    defects: list = field(default_factory=list)
    initialise: Callable[..., None] = lambda opti, interp, nodes, h_ref: None
    label: str = ""
    owned: list = field(default_factory=list)


class Transcription:
    """Base of the transcriptions (see the module docstring)."""

    #: the ``method`` name of :class:`~.settings.OcpSettings`
    method: str = ""

    def transcribe(self, opti: ca.Opti, stage, sx: np.ndarray, xm, u_start, u_end, hrow,
                   refdata: np.ndarray, threads: int) -> Transcribed:  # pragma: no cover
        """Add the intervals to ``opti``.

        Parameters
        ----------
        opti : casadi.Opti
        stage : Stage
            The model's per-interval functions (:class:`~.stage.Stage`).
        sx : numpy.ndarray
            (nx,) state scales (the NLP's states are x / sx).
        xm : casadi.MX
            (nx, N+1) node states in the model's units.
        u_start, u_end : casadi.MX
            (nu, N) inputs at the start and the end of every interval [V].
        hrow : casadi.MX or casadi.DM
            (1, N) interval lengths [s].
        refdata : numpy.ndarray
            (n_ref, N) the reference's Hermite data of every interval.
        threads : int
            Threads evaluating the intervals.
        """
        raise NotImplementedError
