"""How many CPU cores this process may use (pool sizes, thread maps, the report's
parallel sections), and how its worker processes start."""

from __future__ import annotations

import os
import sys

__all__ = ["BLAS_THREAD_VARIABLES", "available_cores", "start_method"]

#: the environment variables that set the BLAS threads (OpenBLAS, MKL), read when numpy
#: loads: the command line sets them to 1, :func:`start_method` checks them
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity where the platform has one,
    else the machine's count); at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:                      # not on Linux
        return max(1, os.cpu_count() or 1)


def start_method(*, single_threaded_blas: bool = False) -> str:
    """The multiprocessing start method for this process's workers.

    ``"fork"`` on Linux when this process runs no other Python thread: the workers start
    with its imports, compiled libraries and models in memory instead of importing and
    loading them again (2-4 s of CPU a worker, measured on the report's sweep).  With
    ``single_threaded_blas``, also only when the BLAS thread variables say 1 (a forked
    worker keeps the BLAS threads of this process; a pool of one worker per core wants
    one thread each).  Else ``"spawn"``: a threaded host (a test runner, a GUI) and other
    platforms (macOS' system libraries are not fork-safe).
    """
    import threading

    if not sys.platform.startswith("linux") or threading.active_count() != 1:
        return "spawn"
    if single_threaded_blas and any(os.environ.get(v) != "1" for v in BLAS_THREAD_VARIABLES):
        return "spawn"
    return "fork"
