"""The result of a Monte-Carlo robustness sweep: pass rate, failures, per-metric arrays and
5/50/95 percentiles, the worst sample of each metric and overall, wall time and throughput
(:class:`RobustnessResult`, built from the executor's records by :func:`summarise`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ...results import Result, Status
from .executor import RESERVED_KEYS
from .sampling import Sample

__all__ = ["FIRST_MESSAGES", "RobustnessResult", "SampleFailure", "Worst", "summarise"]

#: Failure messages kept in the result's summary (all are kept in ``failures``).
FIRST_MESSAGES = 5


@dataclass(frozen=True)
class SampleFailure:
    """A sample whose evaluation raised: its index and the error text.

    (Not :class:`cdhr_design.pulley.verify.Failure`, a pulley's torque-check failure.)"""

    index: int
    error: str


@dataclass(frozen=True)
class Worst:
    """The worst sample of one metric: its index and value (units of the metric)."""

    index: int
    value: float


@dataclass(frozen=True, eq=False)
class RobustnessResult(Result):
    """Outcome of a Monte-Carlo robustness sweep.

    The result protocol (:class:`~cdhr_design.results.Result`): ``status`` is ``PASSED``
    when every sample passed and ``passed`` says so; the per-sample verdicts are
    ``sample_passed`` (``"passed"`` in :meth:`to_dict`, the CLI's JSON key).

    Attributes
    ----------
    n, seed : number of samples and root seed
    executor, workers : how the sweep ran (workers: local pool size, Dask worker count or 1)
    sample_passed : (n,) the validation function's own verdict per sample (authoritative;
        a failed sample counts as not passed)
    metrics : {name: (n,) values} in the metric's units; NaN where a sample failed or did
        not report the metric
    limits : {name: requirement}, metric <= limit passes (used for the normalised
        violations and the overall worst case)
    failures : the samples whose evaluation raised, with the error text
    time_s : wall time of the sweep [s]
    samples : the parameter samples (None when the sweep was run on other items)
    source : what the samples were drawn from
    """

    n: int
    seed: int | None
    executor: str
    workers: int
    sample_passed: np.ndarray
    metrics: dict[str, np.ndarray]
    limits: dict[str, float]
    failures: tuple[SampleFailure, ...]
    time_s: float
    samples: tuple[Sample, ...] | None = None
    source: str = ""
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def pass_rate(self) -> float:
        """Fraction of samples passed [-] (failed samples count as not passed)."""
        return float(np.mean(self.sample_passed)) if self.n else float("nan")

    @property
    def status(self) -> Status:
        """``PASSED`` when every sample passed (pass rate 1), else ``FAILED``."""
        ok = self.n > 0 and bool(np.all(self.sample_passed))
        return Status.PASSED if ok else Status.FAILED

    @property
    def n_failed(self) -> int:
        """Number of samples whose evaluation raised."""
        return len(self.failures)

    @property
    def failure_messages(self) -> list[str]:
        """The first :data:`FIRST_MESSAGES` distinct error texts with their count."""
        counts: dict[str, int] = {}
        for f in self.failures:
            counts[f.error] = counts.get(f.error, 0) + 1
        return [f"{c} x {msg}" for msg, c in list(counts.items())[:FIRST_MESSAGES]]

    @property
    def samples_per_s(self) -> float:
        """Throughput [samples/s]."""
        return self.n / self.time_s if self.time_s > 0 else float("inf")

    @property
    def violations(self) -> dict[str, np.ndarray]:
        """Normalised violation (value - limit) / |limit| [-] of each limited metric per
        sample: > 0 fails the requirement; NaN where the metric is missing."""
        if "violations" not in self._cache:
            out = {}
            for name, lim in self.limits.items():
                if name in self.metrics:
                    with np.errstate(invalid="ignore"):
                        out[name] = (self.metrics[name] - lim) / (abs(lim) or 1.0)
            self._cache["violations"] = out
        return self._cache["violations"]

    @property
    def worst(self) -> dict[str, Worst]:
        """The largest value of each metric (larger is worse: metric <= limit passes),
        its sample index and value; metrics with no finite-or-infinite value are left
        out."""
        if "worst" not in self._cache:
            out = {}
            for name, vals in self.metrics.items():
                ok = ~np.isnan(vals)
                if ok.any():
                    i = int(np.flatnonzero(ok)[np.argmax(vals[ok])])
                    out[name] = Worst(i, float(vals[i]))
            self._cache["worst"] = out
        return self._cache["worst"]

    @property
    def worst_sample(self) -> int | None:
        """Index of the worst sample overall: failed evaluations first, then not passed,
        then the most requirements violated, then the largest normalised violation."""
        if self.n == 0:
            return None
        failed = np.zeros(self.n, bool)
        failed[[f.index for f in self.failures]] = True
        viol = self.violations
        if viol:
            stack = np.vstack(list(viol.values()))
            count = np.sum(np.nan_to_num(stack, nan=-np.inf) > 0, axis=0)
            largest = np.max(np.nan_to_num(stack, nan=-np.inf, posinf=np.inf), axis=0)
        else:
            count = np.zeros(self.n)
            largest = np.zeros(self.n)
        # lexsort: last key is primary; ascending, so negate "worse is larger"
        order = np.lexsort((np.arange(self.n), -largest, -count, self.sample_passed,
                             ~failed))
        return int(order[0])

    @property
    def percentiles(self) -> dict[str, tuple[float, float, float]]:
        """5th, 50th and 95th percentiles of each metric over the samples that reported
        it (metric units)."""
        out = {}
        for name, vals in self.metrics.items():
            v = vals[~np.isnan(vals)]
            if not v.size:
                out[name] = (float("nan"),) * 3
                continue
            with np.errstate(invalid="ignore"):
                q = np.percentile(v, [5, 50, 95])
            if np.any(np.isnan(q)):     # interpolating between two infinite values
                q = np.percentile(v, [5, 50, 95], method="nearest")
            out[name] = tuple(float(x) for x in q)
        return out

    def table(self) -> str:
        """Summary: pass rate, failures, and per metric the limit, percentiles, worst
        value and sample, and the fraction within the limit."""
        rate = self.samples_per_s
        lines = [f"robustness: {self.n} samples{'' if self.seed is None else f', seed {self.seed}'}"
                 f"{f' ({self.source})' if self.source else ''}, {self.executor} executor, "
                 f"{self.workers} worker(s), {self.time_s:.1f} s ({rate:.3g} samples/s)",
                 f"passed {int(np.sum(self.sample_passed))}/{self.n} "
                 f"(pass rate {100 * self.pass_rate:.1f} %), "
                 f"{self.n_failed} failed evaluation(s)"]
        lines += [f"  {m}" for m in self.failure_messages]
        if self.metrics:
            width = max(12, *(len(k) for k in self.metrics))
            lines.append(f"{'metric':{width}s} {'limit':>10s} {'p5':>10s} {'p50':>10s} "
                         f"{'p95':>10s} {'worst':>10s} {'at':>5s} {'within':>7s}")
            pct, worst = self.percentiles, self.worst
            for name, vals in self.metrics.items():
                lim = self.limits.get(name)
                w = worst.get(name)
                within = (f"{100 * np.mean(vals <= lim):6.1f}%" if lim is not None
                          else f"{'':>7s}")
                lines.append(f"{name:{width}s} {_g(lim):>10s} "
                             + " ".join(f"{_g(x):>10s}" for x in pct[name])
                             + f" {_g(w.value if w else None):>10s} "
                               f"{'' if w is None else w.index:>5} {within}")
        ws = self.worst_sample
        if ws is not None:
            lines.append(f"worst sample overall: {ws}"
                         + (f" {self._params_text(ws)}" if self.samples else ""))
        return "\n".join(lines)

    def _params_text(self, i: int) -> str:
        parts = []
        for k, v in self.samples[i].values:
            parts.append(f"{k}={_g(v)}" if np.ndim(v) == 0 else
                         f"{k}=[{', '.join(_g(x) for x in v)}]")
        return "(" + ", ".join(parts) + ")"

    def to_dict(self) -> dict:
        """JSON-safe summary and per-sample arrays (``passed``: the per-sample verdicts;
        ``status``: the sweep's); non-finite numbers (NaN of a failed sample, an infinite
        settling time) are written as null."""
        worst = self.worst
        ws = self.worst_sample
        return {
            "status": self.status.value,
            "n": self.n, "seed": self.seed, "executor": self.executor,
            "workers": self.workers, "source": self.source,
            "pass_rate": _j(self.pass_rate), "passed": [bool(p) for p in self.sample_passed],
            "n_failed": self.n_failed,
            "failures": [{"index": f.index, "error": f.error} for f in self.failures],
            "time_s": _j(self.time_s), "samples_per_s": _j(self.samples_per_s),
            "limits": {k: _j(v) for k, v in self.limits.items()},
            "percentiles": {k: {"p5": _j(a), "p50": _j(b), "p95": _j(c)}
                            for k, (a, b, c) in self.percentiles.items()},
            "worst": {k: {"index": w.index, "value": _j(w.value)} for k, w in worst.items()},
            "worst_sample": ws,
            "worst_sample_parameters": (
                {k: _j(v) if np.ndim(v) == 0 else [_j(x) for x in v]
                 for k, v in self.samples[ws].values} if self.samples and ws is not None
                else None),
            "metrics": {k: [_j(x) for x in v] for k, v in self.metrics.items()},
            "parameters": self._parameters_json(),
        }

    def _parameters_json(self) -> dict | None:
        """{key: [value of each sample]} (SI units) of the sampled parameters."""
        if not self.samples:
            return None
        out: dict[str, list] = {}
        for s in self.samples:
            for k, v in s.values:
                out.setdefault(k, []).append(_j(v) if np.ndim(v) == 0 else [_j(x) for x in v])
        return out

    def plot(self, path: str | Path | None = None, **kw: Any) -> Any:
        """Histogram of every metric with its requirement line, passed and not passed
        samples coloured apart (:func:`cdhr_design.plotting.robustness.plot_robustness`)."""
        from ...plotting.robustness import plot_robustness

        return plot_robustness(self, path=path, **kw)


def _g(x) -> str:
    if x is None:
        return "-"
    x = float(x)
    return "nan" if math.isnan(x) else f"{x:.4g}"


def _j(x):
    x = float(x)
    return x if math.isfinite(x) else None


def summarise(records: Sequence[dict], *, limits: dict[str, float] | None = None,
              seed: int | None = None, executor: str = "serial", workers: int = 1,
              time_s: float = 0.0, samples: Sequence[Sample] | None = None,
              source: str = "") -> RobustnessResult:
    """Build the :class:`RobustnessResult` of the records of :func:`run_sweep`.

    Parameters
    ----------
    records : one dict per sample, in sample order
    limits : ``{metric: requirement}`` in the metric's units, metric <= limit passes;
        metrics not given here take the limit their reports state (first sample stating
        it)
    seed, executor, workers, time_s [s], samples, source : carried into the result
    """
    stated: dict[str, float] = {}
    for r in records:
        for k, v in r.get("limits", {}).items():
            stated.setdefault(k, v)
    limits = {**stated, **{str(k): float(v) for k, v in (limits or {}).items()}}
    n = len(records)
    names: list[str] = []
    for r in records:
        names += [k for k in r if k not in RESERVED_KEYS and k not in names]
    metrics = {k: np.array([r.get(k, np.nan) for r in records], dtype=float) for k in names}
    failures = tuple(SampleFailure(i, r["error"]) for i, r in enumerate(records) if "error" in r)
    sample_passed = np.array([bool(r.get("passed", False)) and "error" not in r
                              for r in records], dtype=bool)
    return RobustnessResult(n=n, seed=seed, executor=executor, workers=workers,
                            sample_passed=sample_passed, metrics=metrics, limits=limits,
                            failures=failures, time_s=float(time_s),
                            samples=None if samples is None else tuple(samples),
                            source=source)
