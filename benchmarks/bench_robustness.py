"""Benchmark: Monte-Carlo robustness sweeps, serial against the local process pool (and a
Dask LocalCluster on loopback with ``--dask``).

The validation function is the Table 3.1 check of the inner controller B.11 on joint 5 of
``planar6_ansaldo`` per sampled cable plant (``--fn inner``, default), or the closed-loop
validator on the two-link rig (``--fn two-link``; see :func:`two_link_sample`), or nothing
(``--fn noop``: the engine's own cost per sample).  The
serial run is the baseline measured in the same run (single-threaded BLAS, as the
workers); printed are the throughput
[samples/s] with start-up included and at steady state (after the first result), the
ratios to serial (speed-up), the Dask overhead against the local pool, a check that every
executor gave bit-identical records, and the time projected for 1,000 samples.

With ``--fn two-link`` a few samples are also run on the validator's CVODES engine (the
engine before the fixed-step RODAS3 one) and the speed ratio and metric agreement are
printed.

Run: python benchmarks/bench_robustness.py [--samples N] [--workers W] [--dask]
     [--fn inner|two-link|noop] [--move table-3.2|short] [--engine rodas3|cvodes]
     [--compile] [--cvodes-baseline K]
"""

from __future__ import annotations

import argparse
import os
import resource
import time
from functools import partial

# Before numpy loads: the serial baseline runs with the single-threaded BLAS / OpenMP the
# local pool gives its workers (and Dask's nanny its workers), so that the ratio measures
# the parallelism alone.  Set the variables to compare: on this workload threaded OpenBLAS
# costs ~1.5x the CPU per sample (measured 295 against 200 ms on 2 loaded cores).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import control  # noqa: E402

from cdhr_design.params import load_robot  # noqa: E402
from cdhr_design.validation.montecarlo import inner_loop_metrics, robustness  # noqa: E402


def b11() -> control.TransferFunction:
    """Inner force controller of joint 5, eq. B.11."""
    s = control.tf("s")
    return 880.85 * (s + 1.6) * (s + 0.682) / ((s + 0.144) * (s**2 + 52.55 * s + 1376))


def two_link_sample(robot, *, design, trajectory, engine="rodas3", compile_c=False):
    """Validate ``design`` (a :class:`~cdhr_design.validation.design.CascadeDesign` made on
    the nominal rig) on the sampled plant ``robot`` along ``trajectory``: the validator's
    report (metrics with their limits, and the verdict)."""
    from cdhr_design.validation.validator import validate

    return validate(design, trajectory, plant=robot, engine=engine, compile_c=compile_c)


def _two_link_fn(move: str = "table-3.2", engine: str = "rodas3", compile_c: bool = False):
    """(robot, fn, design, trajectory) for the closed-loop validator on the two-link rig.

    ``move``: ``"table-3.2"`` (0 -> pi/6 rad, 34 s simulated) or ``"short"`` (0 -> 0.1 rad,
    the default of ``cdhr robustness``, 13 s simulated)."""
    import numpy as np

    from cdhr_design.validation.design import synthesised_design
    from cdhr_design.validation.trajectory import JointTrajectory

    robot = load_robot("two_link_rig")
    t0 = time.perf_counter()
    design = synthesised_design(robot)
    print(f"two-link design synthesised in {time.perf_counter() - t0:.1f} s")
    traj = (JointTrajectory.table_3_2(n=robot.n_joints) if move == "table-3.2" else
            JointTrajectory(np.zeros(2), np.full(2, 0.1), 0.02, 0.01))
    print(f"move: {move}, {traj.duration:.1f} s simulated per sample, engine {engine}"
          f"{' (compiled)' if compile_c else ''}")
    fn = partial(two_link_sample, design=design, trajectory=traj, engine=engine,
                 compile_c=compile_c)
    return robot, fn, design, traj


def noop_sample(robot) -> dict:
    """--fn noop: no validation, to measure the engine's own cost per sample (sampling,
    sending, rebuilding the robot, collecting)."""
    return {"K1_N": float(robot.cable_material.K1), "passed": True}


def _timed(robot, fn, n, seed, **kw):
    """Run a sweep; return the result, wall time [s] and time of the first result [s]."""
    first = []
    t0 = time.perf_counter()

    def progress(done, total, elapsed):
        if not first:
            first.append((time.perf_counter() - t0, done))

    res = robustness(robot, fn, n, seed, progress=progress, **kw)
    return res, time.perf_counter() - t0, first[0] if first else (0.0, 0)


def _line(name, res, wall, first, base_rate=None, base_steady=None):
    t_first, done_first = first
    steady = ((res.n - done_first) / (wall - t_first) if wall > t_first and
              res.n > done_first else float("nan"))
    rate = res.n / wall
    ratio = f"{rate / base_rate:7.2f}" if base_rate else f"{'1.00':>7s}"
    sratio = f"{steady / base_steady:7.2f}" if base_steady else f"{'1.00':>7s}"
    print(f"{name:8s} {res.workers:7d} {res.n:7d} {wall:8.2f} {t_first:9.2f} {rate:9.3f} "
          f"{steady:9.3f} {ratio} {sratio} {1e3 * wall / res.n:10.1f}")
    return rate, steady


def _children_cpu() -> float:
    """CPU time [s] of the terminated child processes (the pool's joined workers)."""
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _same(a, b) -> bool:
    return (a.metrics.keys() == b.metrics.keys() and (a.sample_passed == b.sample_passed).all()
            and all((a.metrics[k] == b.metrics[k]).all() for k in a.metrics))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=24, help="samples per executor")
    parser.add_argument("--workers", type=int, default=os.cpu_count(), help="pool size")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--fn", choices=("inner", "two-link", "noop"), default="inner")
    parser.add_argument("--dask", action="store_true", help="also a Dask LocalCluster")
    parser.add_argument("--move", choices=("table-3.2", "short"), default="table-3.2",
                        help="--fn two-link: the trajectory validated per sample")
    parser.add_argument("--engine", choices=("rodas3", "cvodes"), default="rodas3",
                        help="--fn two-link: the validator's integrator")
    parser.add_argument("--compile", action="store_true",
                        help="--fn two-link: JIT-compile the run (once per worker)")
    parser.add_argument("--cvodes-baseline", type=int, default=3, metavar="K",
                        help="--fn two-link: also time K serial samples on the CVODES "
                        "engine (the validator before the fixed-step engine); 0: skip")

    args = parser.parse_args()
    if args.fn == "two-link":
        robot, fn, design, traj = _two_link_fn(args.move, args.engine, args.compile)
    elif args.fn == "noop":
        robot, fn = load_robot("planar6_ansaldo"), noop_sample
    else:
        robot = load_robot("planar6_ansaldo")
        fn = partial(inner_loop_metrics, controller=b11(), joint=5)
    print(f"fn={args.fn}, robot={robot.name}, {args.samples} samples, "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}, "
          f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}")
    print(f"{'executor':8s} {'workers':>7s} {'samples':>7s} {'wall s':>8s} {'first s':>9s} "
          f"{'samp/s':>9s} {'steady/s':>9s} {'ratio':>7s} {'st.ratio':>7s} "
          f"{'ms/sample':>10s}")
    cpu0 = time.process_time()
    ser, wall, first = _timed(robot, fn, args.samples, args.seed, executor="serial")
    cpu = time.process_time() - cpu0
    base, base_steady = _line("serial", ser, wall, first)
    kids0 = _children_cpu()
    loc, wall_l, first_l = _timed(robot, fn, args.samples, args.seed, executor="local",
                                  workers=args.workers)
    kids = _children_cpu() - kids0
    _, steady_l = _line("local", loc, wall_l, first_l, base, base_steady)
    identical = _same(ser, loc)
    if args.dask:
        from distributed import LocalCluster

        t0 = time.perf_counter()
        with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                          host="127.0.0.1", dashboard_address=None) as cluster:
            up = time.perf_counter() - t0
            dsk, wall_d, first_d = _timed(robot, fn, args.samples, args.seed,
                                          executor="dask", scheduler=cluster.scheduler_address)
            _line("dask", dsk, wall_d, first_d, base, base_steady)
            dsk2, wall_d2, first_d2 = _timed(robot, fn, args.samples, args.seed,
                                             executor="dask",
                                             scheduler=cluster.scheduler_address)
            _line("dask2", dsk2, wall_d2, first_d2, base, base_steady)
        identical = identical and _same(ser, dsk) and _same(ser, dsk2)
        print(f"dask: cluster start-up {up:.2f} s; first run {wall_d:.2f} s against "
              f"{wall_l:.2f} s local (ratio {wall_d / wall_l:.2f}); warm cluster (dask2) "
              f"{1e3 * (wall_d2 - wall_l) / args.samples:+.1f} ms/sample against local")
    for name, res in (("serial", ser), ("local", loc)):
        if res.n_failed:
            print(f"{name}: {res.n_failed} failed evaluation(s): "
                  + "; ".join(res.failure_messages))
    print(f"serial: {1e3 * cpu / args.samples:.1f} ms CPU per sample (all threads of this "
          f"process; wall {1e3 * wall / args.samples:.1f} ms)")
    print(f"local: workers used {kids:.1f} CPU s in {wall_l:.1f} s wall = {kids / wall_l:.2f} "
          f"cores on average ({1e3 * kids / args.samples:.1f} ms CPU per sample, start-up "
          "imports included); the speed-up is bounded by the cores the machine gives")
    print(f"bit-identical records across executors: {'yes' if identical else 'NO'}")
    if args.fn == "two-link" and args.cvodes_baseline > 0 and args.engine != "cvodes":
        base_fn = partial(two_link_sample, design=design, trajectory=traj, engine="cvodes")
        cv, wall_cv, _ = _timed(robot, base_fn, args.cvodes_baseline, args.seed,
                                executor="serial")
        ms_cv = 1e3 * wall_cv / cv.n
        ms_new = 1e3 * wall / ser.n
        agree = max(abs(a - b) / max(abs(b), 1e-12)
                    for k in cv.metrics if k.startswith(("e_q", "e_dF"))
                    for a, b in zip(ser.metrics[k][:cv.n], cv.metrics[k], strict=True))
        print(f"baseline CVODES engine (serial, {cv.n} samples): {ms_cv:.0f} ms/sample; "
              f"{args.engine}{' compiled' if args.compile else ''}: {ms_new:.0f} ms/sample "
              f"= {ms_cv / ms_new:.1f}x faster; largest relative difference in the e_q/e_dF "
              f"metrics of the same samples {100 * agree:.2f} %")
    # projection: start-up (time to the first result) + 1000 samples at the steady rate
    print(f"pass rate {100 * ser.pass_rate:.1f} %; projected 1000 samples: local pool "
          f"{(first_l[0] + 1000 / steady_l) / 60:.1f} min, serial "
          f"{1000 / base / 60:.1f} min")


if __name__ == "__main__":
    main()
