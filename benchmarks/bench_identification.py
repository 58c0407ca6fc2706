"""Benchmark: reading and identifying 10^6-row logs (a 5-10 kHz channel for minutes).

- bushing: the three-set-point run of the gear-joint bench sampled at 10 kHz (~1e6 rows);
- harmonic: a velocity sweep resampled to 5 kHz (1e6 rows).
Prints the time to read (with validation) and to identify, and the ratio of the read to
a bare ``numpy.loadtxt`` of the same file measured in the same run.

Run: python benchmarks/bench_identification.py
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from cdhr_design import params
from cdhr_design.identification import bench, bushing, harmonic
from cdhr_design.identification.logs import read_log, write_log


def _timed(fun):
    t0 = time.perf_counter()
    out = fun()
    return out, time.perf_counter() - t0


def main() -> None:
    tmp = Path(tempfile.mkdtemp())
    b = bench.bushing_bench(rate=10_000.0)
    h = bench.harmonic_bench(dwell=10.0)
    t5 = np.arange(0, h.columns["time_s"][-1], 2e-4)[:1_000_000]
    rng = np.random.default_rng(0)
    hcols = {"time_s": t5}
    for name, noise in (("speed_rad_s", 0.2), ("torque_Nm", 3e-3)):
        clean = np.interp(t5, h.columns["time_s"], h.columns[name])
        hcols[name] = clean + noise * rng.standard_normal(t5.size)
    damping = float(params.load_robot("gear_joint_bench").motor.damping[0])
    cases = [("bushing", b.columns, bushing.COLUMNS, lambda log: bushing.identify_bushing([log])),
             ("harmonic", hcols, harmonic.COLUMNS,
              lambda log: harmonic.identify_harmonic([log], damping=damping))]
    print(f"{'log':10s} {'rows':>9s} {'file [MB]':>10s} {'loadtxt [s]':>12s} "
          f"{'read_log [s]':>13s} {'ratio':>6s} {'identify [s]':>13s}")
    for name, cols, required, identify in cases:
        path = tmp / f"{name}.csv"
        write_log(path, cols)
        _, t_raw = _timed(lambda p=path: np.loadtxt(p, delimiter=",", skiprows=1))
        log, t_read = _timed(lambda p=path, r=required: read_log(p, r))
        _, t_fit = _timed(lambda lg=log, f=identify: f(lg))
        print(f"{name:10s} {log.n_rows:9d} {path.stat().st_size / 1e6:10.1f} {t_raw:12.2f} "
              f"{t_read:13.2f} {t_read / t_raw:6.2f} {t_fit:13.2f}")


if __name__ == "__main__":
    main()
