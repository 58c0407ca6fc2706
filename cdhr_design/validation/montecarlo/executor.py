"""Execution of a Monte-Carlo robustness sweep: ``fn(sample) -> dict`` over the samples,
in this process, on a local process pool or on a Dask cluster, the records in sample order.

:func:`run_sweep` runs in process (``"serial"``), on a process pool over the cores
(``"local"``, chunked submission) or on a Dask distributed cluster (``"dask"``, given the
scheduler address).  An exception in ``fn`` (or a worker process dying) does not stop the
sweep: the sample is recorded as failed with the error text.  The pool forks where that
is safe (:func:`~cdhr_design.cores.start_method`: Linux, no other thread in this process,
single-threaded BLAS, as in the command line): the workers then start with this process's
imports and loaded models (the report's 200-plant sweep 17.9 -> 14.1 CPU-s, 9.1 -> 7.2 s,
the same records); else it spawns (forkserver measured the same as spawn: 2-4 s of worker
start-up, the imports of CasADi and python-control).  Its workers run
single-threaded BLAS/OpenMP (as Dask's nanny does): on these small matrices threaded
OpenBLAS cost 1.5x the CPU per sample.  Dask workers must be able to import
``cdhr_design`` (the same version as the client).

A record is ``{metric: float, ..., "passed": bool}`` (and ``"limits"`` when the report
states them, ``"error"`` for a failed sample: :data:`RESERVED_KEYS`);
:func:`~.result.summarise` turns the records into the result.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import pickle
import sys
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from ...cores import available_cores, start_method
from ...errors import InputError

__all__ = ["EXECUTORS", "RESERVED_KEYS", "TextProgress", "check_options", "execute",
           "run_sweep"]

EXECUTORS = ("local", "dask", "serial")


#: Keys of a record that are not metrics: the verdict, the error text of a failed sample
#: and the limits a report states.
RESERVED_KEYS = ("passed", "error", "limits")


def _record(out) -> dict:
    """Normalise what a validation function returned into ``{metric: float, "passed":
    bool}`` (plus ``"limits"`` when the report states them).

    Accepted: a dict with ``passed``; or a report with ``.passed`` and ``.metrics``, either a
    mapping name -> value or a sequence of checks: :class:`~cdhr_design.results.Check`
    (``.name``, ``.achieved``, ``.required``; the validator's) or objects with ``.name``,
    ``.value`` and optionally ``.limit``.  A check's requirement becomes the metric's limit
    when it reads "achieved <= required" (the sweep's convention: larger is worse).
    """
    limits: dict[str, float] = {}
    if not isinstance(out, dict) and hasattr(out, "metrics") and hasattr(out, "passed"):
        metrics = out.metrics
        if not isinstance(metrics, Mapping):
            items = list(metrics)
            if not all(hasattr(m, "name") and (hasattr(m, "achieved") or hasattr(m, "value"))
                       for m in items):
                raise TypeError("report.metrics: expected a mapping or checks with .name "
                                "and .achieved (or .value)")
            values, limits = {}, {}
            for m in items:
                if hasattr(m, "achieved"):
                    value, limit = m.achieved, getattr(m, "required", None)
                    if getattr(m, "sense", "<=") != "<=":
                        limit = None
                else:
                    value, limit = m.value, getattr(m, "limit", None)
                values[m.name] = value
                if isinstance(limit, int | float | np.number):
                    limits[str(m.name)] = float(limit)
            metrics = values
        out = {**dict(metrics), "passed": out.passed}
    if not isinstance(out, dict) or "passed" not in out:
        raise TypeError(f"the validation function must return a dict with a 'passed' entry "
                        f"(or a report with .metrics and .passed), got "
                        f"{type(out).__name__}")
    rec: dict[str, Any] = {"passed": bool(out["passed"])}
    for k, v in out.items():
        if k == "passed":
            continue
        if k in RESERVED_KEYS:
            raise TypeError(f"metric name {k!r} is reserved")
        if not isinstance(v, int | float | np.number | np.bool_):   # bools become 0 / 1
            raise TypeError(f"metric {k!r}: expected a real number, got {type(v).__name__}")
        rec[str(k)] = float(v)
    if limits:
        rec["limits"] = limits
    return rec


def _error_text(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _guarded(fn, sample) -> dict:
    """Run ``fn(sample)``; an exception becomes ``{"passed": False, "error": text}``."""
    try:
        return _record(fn(sample))
    except Exception as exc:  # noqa: BLE001 - a failing sample must not stop the sweep
        tb = traceback.extract_tb(exc.__traceback__)
        where = f" (at {Path(tb[-1].filename).name}:{tb[-1].lineno})" if tb else ""
        return {"passed": False, "error": _error_text(exc) + where}


def _chunk(fn, samples) -> list[dict]:
    return [_guarded(fn, s) for s in samples]


class TextProgress:
    """A text progress bar on stderr: percent, samples done, samples/s and ETA.

    Call as ``progress(done, total, elapsed_s)``; redrawn at most every ``interval`` [s]
    (and always at the end).
    """

    def __init__(self, label: str = "robustness", width: int = 30, interval: float = 0.25,
                 stream=None):
        self.label, self.width, self.interval = label, width, interval
        self.stream = sys.stderr if stream is None else stream
        self._last = -math.inf

    def __call__(self, done: int, total: int, elapsed_s: float) -> None:
        now = time.monotonic()
        if done < total and now - self._last < self.interval:
            return
        self._last = now
        frac = done / total if total else 1.0
        bar = "#" * int(round(frac * self.width))
        rate = done / elapsed_s if elapsed_s > 0 else 0.0
        eta = (total - done) / rate if rate > 0 else math.inf
        self.stream.write(f"\r{self.label} {100 * frac:5.1f}% |{bar:<{self.width}s}| "
                          f"{done}/{total} {rate:6.2f} samples/s ETA {_duration(eta)}  ")
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "--:--"
    m, s = divmod(int(round(seconds)), 60)
    h, m = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


def _progress_callable(progress) -> Callable[[int, int, float], None]:
    if progress is None or progress is False:
        return lambda done, total, elapsed: None
    if progress is True:
        return TextProgress()
    if callable(progress):
        return progress
    raise InputError(f"progress: expected None, a bool or a callable, got {progress!r}")


def _check_workers(workers) -> int:
    if workers is None:
        return available_cores()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers <= 0:
        raise InputError(f"workers: expected a positive integer, got {workers!r}")
    return workers


def run_sweep(fn: Callable[[Any], dict], samples: Sequence, *, executor: str = "local",
              workers: int | None = None, scheduler=None, progress=None,
              chunksize: int | None = None) -> list[dict]:
    """Evaluate ``fn`` on every sample and return the records in sample order.

    Parameters
    ----------
    fn : picklable top-level callable ``fn(sample) -> dict`` with metric values (real
        numbers, in the units their names say) and a ``passed`` bool, or returning a
        report with ``.passed`` and ``.metrics`` (a mapping, or objects with ``.name``,
        ``.value`` and ``.limit``, or :class:`~cdhr_design.results.Check` records such as
        the validator's); bind arguments with
        :func:`functools.partial`
    samples : picklable items (e.g. :class:`~.sampling.Sample`)
    executor : ``"serial"`` (this process), ``"local"`` (process pool over the cores,
        forked or spawned as the module docstring says, single-threaded BLAS/OpenMP in the
        workers unless
        ``OMP_NUM_THREADS`` etc. are set) or ``"dask"`` (a Dask distributed cluster)
    workers : local pool size (default the cores this process may use, at most one per sample)
    scheduler : Dask scheduler address (``"tcp://host:8786"``) or a
        ``distributed.Client``; required for ``"dask"`` (a client given is not closed)
    progress : ``None``/``False`` (silent), ``True`` (:class:`TextProgress` on stderr) or
        a callable ``(done, total, elapsed_s [s])``
    chunksize : samples per local task (default: about 32 tasks per worker)

    Returns
    -------
    list of dicts ``{metric: float, ..., "passed": bool}`` (and ``"limits"`` when the
    report states them); a sample whose ``fn`` raised (or whose worker process died)
    gives ``{"passed": False, "error": text}``.

    Raises
    ------
    InputError
        Unknown ``executor``, ``"dask"`` without ``scheduler``, bad ``workers``,
        ``chunksize`` or ``progress``.
    TypeError
        ``fn`` cannot be pickled for the local pool (a lambda or a local function).
    OSError
        The Dask scheduler cannot be reached.
    """
    return execute(fn, samples, executor=executor, workers=workers, scheduler=scheduler,
                   progress=progress, chunksize=chunksize)[0]


def check_options(executor: str = "local", workers: int | None = None, scheduler=None,
                  chunksize: int | None = None, progress=None) -> int:
    """Check the executor options of :func:`run_sweep` before any work is done and return
    the local pool size they ask for (the cores this process may use when ``workers`` is
    None).

    Raises
    ------
    InputError
        Unknown ``executor``, ``"dask"`` without ``scheduler``, bad ``workers``,
        ``chunksize`` or ``progress``.
    """
    if executor not in EXECUTORS:
        raise InputError(f"executor: expected one of {', '.join(EXECUTORS)}, got {executor!r}")
    if executor == "dask" and scheduler is None:
        raise InputError("scheduler: executor 'dask' needs a scheduler address "
                         "(e.g. tcp://host:8786)")
    workers = _check_workers(workers)
    if chunksize is not None and (isinstance(chunksize, bool) or not isinstance(chunksize, int)
                                  or chunksize <= 0):
        raise InputError(f"chunksize: expected a positive integer, got {chunksize!r}")
    _progress_callable(progress)
    return workers


def execute(fn: Callable[[Any], dict], samples: Sequence, *, executor: str = "local",
            workers: int | None = None, scheduler=None, progress=None,
            chunksize: int | None = None) -> tuple[list[dict], int]:
    """:func:`run_sweep` (same arguments, records and errors) and the number of workers
    that ran it: the local pool size (at most one per sample), the Dask cluster's worker
    count, 1 in process, 0 for no samples."""
    workers = check_options(executor, workers, scheduler, chunksize, progress)
    report = _progress_callable(progress)
    samples = list(samples)
    if not samples:
        return [], 0
    if executor == "serial":
        return _run_serial(fn, samples, report), 1
    if executor == "local":
        try:
            pickle.dumps(fn)
        except Exception as exc:  # noqa: BLE001 - pickle raises several types
            raise TypeError(f"fn: cannot be sent to worker processes ({_error_text(exc)}); "
                            "use a top-level function, with functools.partial for its "
                            "arguments") from None
        workers = min(workers, len(samples))
        return _run_local(fn, samples, workers, chunksize, report), workers
    return _run_dask(fn, samples, scheduler, report)


def _run_serial(fn, samples, report) -> list[dict]:
    t0 = time.perf_counter()
    out = []
    for s in samples:
        out.append(_guarded(fn, s))
        report(len(out), len(samples), time.perf_counter() - t0)
    return out


#: Thread-pool sizes of the numerical libraries, set to 1 in the local pool's workers
#: (as Dask's nanny does) unless already set: one process per core, and on small matrices
#: threaded BLAS only adds contention (measured in benchmarks/bench_robustness.py).
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")


@contextmanager
def _single_threaded_children():
    """Environment inherited by the processes spawned inside the block (the variables
    the user has not set become "1"; restored afterwards)."""
    added = [v for v in _THREAD_VARS if v not in os.environ]
    for v in added:
        os.environ[v] = "1"
    try:
        yield
    finally:
        for v in added:
            os.environ.pop(v, None)


def _run_local(fn, samples, workers, chunksize, report) -> list[dict]:
    n = len(samples)
    workers = min(workers, n)
    size = chunksize or max(1, math.ceil(n / (32 * workers)))
    results: list[dict | None] = [None] * n
    pending = [list(range(i, min(i + size, n))) for i in range(0, n, size)]
    t0 = time.perf_counter()
    done = 0
    # one retry round, one sample per task, for samples lost with a dying worker process
    for attempt in range(2):
        method = start_method(single_threaded_blas=True)
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context(method))
        try:
            with _single_threaded_children():     # the workers start in submit()
                futures = {pool.submit(_chunk, fn, [samples[i] for i in idx]): idx
                           for idx in pending}
            broken: list[int] = []
            while futures:
                finished, _ = wait(futures, return_when=FIRST_COMPLETED)
                for fut in finished:
                    idx = futures.pop(fut)
                    try:
                        recs = fut.result()
                    except BrokenProcessPool:
                        broken += idx
                        continue
                    except Exception as exc:  # noqa: BLE001 - e.g. a sample not picklable
                        recs = [{"passed": False, "error": _error_text(exc)}] * len(idx)
                    for i, rec in zip(idx, recs, strict=True):
                        results[i] = rec
                    done += len(idx)
                    report(done, n, time.perf_counter() - t0)
        except BaseException:           # e.g. Ctrl-C: drop the queued chunks, do not wait
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
        if not broken:
            break
        pending = [[i] for i in sorted(broken)]
        if attempt == 1:
            for i in broken:
                results[i] = {"passed": False,
                              "error": "BrokenProcessPool: the worker process died while "
                                       "running this sample (or one beside it), twice"}
            done += len(broken)
            report(done, n, time.perf_counter() - t0)
    return results


def _run_dask(fn, samples, scheduler, report) -> tuple[list[dict], int]:
    import distributed

    own = not isinstance(scheduler, distributed.Client)
    try:
        client = distributed.Client(scheduler) if own else scheduler
    except (OSError, TimeoutError) as exc:
        raise OSError(f"scheduler: cannot connect to the Dask scheduler at {scheduler!r}: "
                      f"{_error_text(exc)}") from exc
    try:
        n_workers = len(client.scheduler_info().get("workers", {}))
        n = len(samples)
        futures = client.map(partial(_guarded, fn), samples, pure=False)
        position = {f.key: i for i, f in enumerate(futures)}
        results: list[dict | None] = [None] * n
        t0 = time.perf_counter()
        done = 0
        try:
            for fut in distributed.as_completed(futures):
                i = position[fut.key]
                if fut.status == "finished":
                    results[i] = fut.result()
                elif fut.status == "error":  # e.g. KilledWorker after repeated worker deaths
                    results[i] = {"passed": False, "error": _error_text(fut.exception())}
                else:
                    results[i] = {"passed": False, "error": f"dask task {fut.status}"}
                fut.release()
                done += 1
                report(done, n, time.perf_counter() - t0)
        except BaseException:           # e.g. Ctrl-C: do not leave the tasks running
            client.cancel(futures)
            raise
        return results, n_workers
    finally:
        if own:
            client.close()
