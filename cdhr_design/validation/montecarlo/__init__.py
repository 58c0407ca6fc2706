"""Monte-Carlo robustness: draw plants from the parameter uncertainty, validate each one,
and report the pass rate, the worst case and the distribution of every metric.

Three steps, each in its own module and usable on its own:

1. **Sampling** (:mod:`.sampling`: :func:`draw_samples`, :func:`apply_sample`,
   :func:`sample_robots`, :func:`nominal_robot`): light picklable :class:`Sample` records
   of the perturbed parameters -- the Table A.2 cable box (uniform, the default), a
   :class:`~cdhr_design.identification.fit.FitResult`'s covariance (normal) and optional
   relative ``spreads`` (e.g. :data:`EXTRA_SPREADS`); sample i is the same whatever the
   executor, the order or the number of samples.
2. **Execution** (:mod:`.executor`: :func:`run_sweep`): ``fn(sample) -> dict`` over the
   samples in process (``"serial"``), on a local process pool (``"local"``, spawn) or on
   a Dask cluster (``"dask"``), the records in sample order; a sample that raises is
   recorded as failed and does not stop the sweep.
3. **Result** (:mod:`.result`: :class:`RobustnessResult`, built by :func:`summarise`):
   pass rate, failures (:class:`SampleFailure`), per-metric arrays and 5/50/95
   percentiles, the worst sample of each metric and overall, wall time and throughput;
   the result protocol of :class:`cdhr_design.results.Result` (``status``, ``passed``,
   ``table()``, ``to_dict()``, ``to_json()``, ``plot()``).

:func:`robustness` ties the three together for a function ``fn(robot) -> dict`` (or a
report with ``.metrics`` and ``.passed``, e.g. the closed-loop validator's).
:func:`inner_loop_metrics` (:mod:`.inner_metric`) is a cheap but real validation
function: the Table 3.1 check of an inner force controller on the sampled plant (0.1-0.4 s
per sample).

Example
-------
>>> import control
>>> from functools import partial
>>> from cdhr_design.validation.montecarlo import (robustness, inner_loop_metrics,
...                                                inner_loop_limits)
>>> s = control.tf("s")
>>> K = 880.85 * (s + 1.6) * (s + 0.682) / ((s + 0.144) * (s**2 + 52.55 * s + 1376))
>>> res = robustness("planar6_ansaldo", partial(inner_loop_metrics, controller=K, joint=5),
...                  4, seed=1, executor="serial", limits=inner_loop_limits())
>>> res.pass_rate
1.0
"""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import partial
from typing import Any

from ...params import Robot, load_robot
from .executor import EXECUTORS, TextProgress, check_options, execute, run_sweep
from .inner_metric import inner_loop_limits, inner_loop_metrics
from .result import RobustnessResult, SampleFailure, Worst, summarise
from .sampling import (
    CABLE_NAMES,
    EXTRA_SPREADS,
    Sample,
    apply_sample,
    describe_source,
    draw_samples,
    nominal_robot,
    sample_robots,
)

__all__ = ["CABLE_NAMES", "EXECUTORS", "EXTRA_SPREADS", "RobustnessResult", "Sample",
           "SampleFailure", "TextProgress", "Worst", "apply_sample", "draw_samples",
           "inner_loop_limits", "inner_loop_metrics", "nominal_robot", "robustness",
           "run_sweep", "sample_robots", "summarise"]


def _evaluate(fn, robot: Robot, sample: Sample):
    """Worker side of :func:`robustness`: rebuild the sampled robot and validate it."""
    return fn(apply_sample(robot, sample))


def robustness(robot: Robot | str, fn: Callable[[Robot], Any], n: int, seed: int = 0, *,
               executor: str = "local", workers: int | None = None, scheduler=None,
               progress=None, source=None, spreads: dict[str, float] | None = None,
               limits: dict[str, float] | None = None,
               chunksize: int | None = None) -> RobustnessResult:
    """Monte-Carlo robustness of a design: draw ``n`` plants, validate each, summarise.

    Parameters
    ----------
    robot : parameter set or the name of a built-in one
    fn : picklable top-level callable ``fn(robot) -> dict`` (metrics and ``passed``) or a
        report with ``.metrics`` and ``.passed``; bind the design with
        :func:`functools.partial`, e.g. ``partial(inner_loop_metrics, controller=K)``
    n : number of samples (> 0)
    seed : root seed (non-negative integer)
    executor, workers, scheduler, progress, chunksize : see :func:`run_sweep`
    source, spreads : see :func:`draw_samples`
    limits : ``{metric: requirement}`` (metric <= limit passes) for the normalised
        violations and the worst case, beside those the reports state; the pass rate
        uses ``fn``'s own ``passed``

    Returns
    -------
    RobustnessResult

    Raises
    ------
    InputError
        Bad ``n``, ``seed``, ``source``, ``spreads`` or executor options (checked before
        any sample runs).
    """
    check_options(executor, workers, scheduler, chunksize, progress)
    robot = load_robot(robot) if isinstance(robot, str) else robot
    base = nominal_robot(robot, source)
    samples = draw_samples(robot, n, seed, source=source, spreads=spreads)   # checks n, seed
    t0 = time.perf_counter()
    records, used = execute(partial(_evaluate, fn, base), samples, executor=executor,
                            workers=workers, scheduler=scheduler, progress=progress,
                            chunksize=chunksize)
    elapsed = time.perf_counter() - t0
    return summarise(records, limits=limits, seed=int(seed), executor=executor, workers=used,
                     time_s=elapsed, samples=samples, source=describe_source(source, spreads))
