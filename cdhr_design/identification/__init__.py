"""Parameter identification from test-bench CSV logs (appendix A.1, sections 5.1, 5.2)."""

from .bushing import identify_bushing
from .fit import FitResult, IdentificationError, weighted_least_squares
from .harmonic import identify_harmonic
from .logs import Log, LogError, read_log, write_log

__all__ = ["FitResult", "IdentificationError", "Log", "LogError", "identify_bushing",
           "identify_harmonic", "read_log", "weighted_least_squares", "write_log"]
