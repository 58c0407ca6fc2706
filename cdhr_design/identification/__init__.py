"""Parameter identification from test-bench CSV logs (appendix A.1, sections 5.1, 5.2).

Each ``identify_*`` function reads :class:`Log` objects (:func:`read_log`) and returns a
:class:`FitResult` (values, covariance, 95 % intervals; ``table()``, ``to_dict()``,
``to_json()``, ``to_params()``, ``plot()``).  Data that do not determine the parameters
raise :class:`IdentificationError` (an input error), a solver that fails
:class:`FitSolverError`.
"""

from .bushing import identify_bushing
from .cable import identify_cable
from .cable_damping import identify_cable_damping, identify_flory
from .errors import FitSolverError, IdentificationError
from .fit import trajectory_least_squares, weighted_least_squares
from .harmonic import identify_harmonic
from .logs import Log, LogError, read_log, write_log
from .result import FitResult

__all__ = ["FitResult", "FitSolverError", "IdentificationError", "Log", "LogError",
           "identify_bushing", "identify_cable", "identify_cable_damping", "identify_flory",
           "identify_harmonic", "read_log", "trajectory_least_squares",
           "weighted_least_squares", "write_log"]
