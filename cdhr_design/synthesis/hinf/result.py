"""What an H-infinity synthesis returns (:class:`HinfResult`) or raises
(:class:`SynthesisError`), and the words that qualify its level."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from ...errors import SolverError
from ...results import Result, Status

__all__ = ["BOUND_LIMITED", "METHODS", "OPTIMAL", "OPTIMAL_INACCURATE", "STATUSES",
           "HinfResult", "SynthesisError", "level_status"]

#: The level is the optimum to the solver's accuracy: the LMI level converged as the bound on
#: the Lyapunov variables was raised (solver status optimal), or the Riccati bisection
#: converged to its relative tolerance.
OPTIMAL = "optimal"
#: As :data:`OPTIMAL`, but the SDP that gave the level ended ``optimal_inaccurate``.
OPTIMAL_INACCURATE = "optimal_inaccurate"
#: The LMI level was still falling at the largest bound on the Lyapunov variables: the
#: optimum lies lower (it needs larger, worse conditioned Lyapunov matrices).
BOUND_LIMITED = "bound_limited"
#: Every :attr:`HinfResult.solver_status` (the quality of the level, in the solvers' words).
STATUSES = (OPTIMAL, OPTIMAL_INACCURATE, BOUND_LIMITED)
#: The solution paths: ``"lmi"`` (:func:`~.lmi.hinf_lmi`) and ``"riccati"``
#: (:func:`~.riccati.hinf_riccati`).
METHODS = ("lmi", "riccati")

_STATUS_OF = {OPTIMAL: Status.SOLVED, OPTIMAL_INACCURATE: Status.SOLVED_INACCURATE,
              BOUND_LIMITED: Status.SOLVED_INACCURATE}


def level_status(solver_status: str) -> Status:
    """The :class:`~cdhr_design.results.Status` of a level qualified by ``solver_status``
    (one of :data:`STATUSES`): ``SOLVED`` for :data:`OPTIMAL`, ``SOLVED_INACCURATE`` for
    :data:`OPTIMAL_INACCURATE` and :data:`BOUND_LIMITED` (a verified controller whose level
    lies above the optimum, and says so)."""
    return _STATUS_OF[solver_status]


class SynthesisError(SolverError):
    """The synthesis ran and could not deliver: an infeasible LMI (no stabilising
    controller), a solver failure, a controller that could not be reconstructed or does
    not stabilise the plant, no verified Riccati level.

    ``status`` is the solver's (``"infeasible"``, ``"solver_error"``, a cvxpy status) and
    ``requirement`` what could not be met (e.g. ``"stabilising controller"``).  Bad input
    (shapes, channel counts, options) is an :class:`~cdhr_design.errors.InputError`
    instead."""


@dataclass(frozen=True, eq=False)
class HinfResult(Result):
    """Result of :func:`~.syn.hinf_syn`, :func:`~.lmi.hinf_lmi` or
    :func:`~.riccati.hinf_riccati`.

    Attributes
    ----------
    controller : control.StateSpace
        Full-order controller, ``u = K y`` (python-control ``hinfsyn`` sign convention).
    gamma_lmi : float
        Optimal H-infinity level returned by the SDP (before the backoff), -; ``nan`` when
        the LMI path was not run.
    gamma_achieved : float
        ``||T_zw||_inf`` of the closed loop with ``controller`` on the plant as given, -,
        computed independently of the solvers (SLICOT ``AB13DD`` via ``control.linfnorm``;
        ``inf`` if the loop is unstable).
    stable : bool
        All closed-loop poles in the open left half plane.
    closed_loop : control.StateSpace
        ``T_zw`` with the controller in the loop (states: plant then controller).
    closed_loop_poles : numpy.ndarray
        Poles of ``closed_loop``, rad/s.
    status : Status
        Machine-readable outcome: ``SOLVED`` (level optimal to the solver's accuracy) or
        ``SOLVED_INACCURATE`` (the SDP ended inaccurate, or the level is bound-limited);
        :attr:`solver_status` says which.  A failed synthesis raises
        :class:`SynthesisError` instead of returning.
    solver_status : str
        The quality of the level in the solvers' words, one of :data:`STATUSES`.
    time_s : float
        Wall time of the whole synthesis, s.
    method : str
        The path that produced ``controller``, one of :data:`METHODS`.
    gamma_riccati : float
        Verified closed-loop level of the Riccati path on the plant as given, -
        (``nan`` when it was not run: a singular plant, or ``method="lmi"``).
    detail : str
        Human-readable account: solver statuses of the SDPs, the backoff used, the
        regularisation of the Riccati path and why the result was chosen.
    """

    controller: control.StateSpace
    gamma_lmi: float
    gamma_achieved: float
    stable: bool
    closed_loop: control.StateSpace
    closed_loop_poles: np.ndarray
    status: Status
    solver_status: str
    time_s: float
    method: str = "lmi"
    gamma_riccati: float = float("nan")
    detail: str = ""

    @property
    def passed(self) -> bool:
        """A stabilising controller was found (``status.ok`` and ``stable``)."""
        return bool(self.stable) and Status(self.status).ok

    def table(self) -> str:
        """The levels of both paths, the chosen one, the status and the controller order."""
        k = self.controller
        rows = [f"H-infinity synthesis: {self.method} path, {self.status} "
                f"({self.solver_status}), {self.time_s:.2f} s",
                f"  gamma achieved     {self.gamma_achieved:11.6g} -  (closed loop, SLICOT "
                "AB13DD)",
                f"  gamma LMI          {self.gamma_lmi:11.6g} -",
                f"  gamma Riccati      {self.gamma_riccati:11.6g} -",
                f"  controller         {k.nstates} states, {k.ninputs} in, {k.noutputs} out; "
                f"closed loop {'stable' if self.stable else 'UNSTABLE'}"]
        return "\n".join(rows)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary with the controller matrices.

        Returns
        -------
        dict
            Keys ``"A", "B", "C", "D"`` (controller matrices as lists of rows),
            ``"gamma_achieved", "gamma_lmi", "gamma_riccati"`` (``None`` for ``nan``),
            ``"method", "status"`` (the :class:`~cdhr_design.results.Status` value),
            ``"solver_status"`` (one of :data:`STATUSES`), ``"detail", "stable",
            "time_s"``.
        """
        k = self.controller

        def num(x):
            return float(x) if np.isfinite(x) else None

        return {
            "A": np.asarray(k.A, dtype=float).tolist(),
            "B": np.asarray(k.B, dtype=float).tolist(),
            "C": np.asarray(k.C, dtype=float).tolist(),
            "D": np.asarray(k.D, dtype=float).tolist(),
            "gamma_achieved": num(self.gamma_achieved),
            "gamma_lmi": num(self.gamma_lmi),
            "gamma_riccati": num(self.gamma_riccati),
            "method": self.method,
            "status": Status(self.status).value,
            "solver_status": self.solver_status,
            "detail": self.detail,
            "stable": bool(self.stable),
            "time_s": float(self.time_s),
        }
