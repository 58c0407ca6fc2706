"""Benchmark: LMI H-infinity synthesis (hinf_lmi) on the five COMPleib plants.

For each plant prints gamma_lmi, gamma_achieved, the reference level and the wall time of
``hinf_lmi`` (best of a few runs, set-up included).  The Riccati synthesis of
python-control (``hinfsyn``, SLICOT SB10AD) is the baseline, measured in the same run where
it works; it is run in a child process with a time limit because it fails or hangs on
most of these plants, and with single-threaded BLAS there (on a loaded 2-core machine the
threaded OpenBLAS made SB10AD 10-100 times slower on these tiny matrices and its time
erratic; the LMI route is unaffected).  Ratios are LMI / Riccati.

Run: python benchmarks/bench_hinf.py [--repeat N] [--timeout SECONDS]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import time
import warnings
from pathlib import Path

import control
import numpy as np

from cdhr_design.synthesis.hinf import generalized_plant, hinf_lmi

COMPLEIB = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "compleib"
NAMES = ("AC2", "AC4", "HE5", "REA1", "DIS2")


def _plant(name: str) -> control.StateSpace:
    d = np.load(COMPLEIB / f"{name}.npz")
    return generalized_plant(d["A"], d["B1"], d["B"], d["C1"], d["C"], d["D11"], d["D12"],
                             d["D21"])


def _hinfsyn_child(name: str, nmeas: int, ncon: int, queue) -> None:
    """Child process: time hinfsyn and report (time, gamma, achieved) or the error."""
    plant = _plant(name)
    import slycot  # noqa: F401 - loaded before the clock starts (hinfsyn imports it lazily)

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            k, cl, gam, _ = control.hinfsyn(plant, nmeas, ncon)
            elapsed = time.perf_counter() - t0
        stable = bool(np.all(np.linalg.eigvals(cl.A).real < 0))
        achieved = float(control.linfnorm(cl)[0]) if stable else float("inf")
        queue.put(("ok", elapsed, float(gam), achieved))
    except Exception as err:  # noqa: BLE001 - report any failure of the baseline
        text = " ".join(str(err).replace("|", " ").replace("::", " ").split())
        queue.put(("error", f"{type(err).__name__}: {text[:60]}"))


def _hinfsyn(name: str, nmeas: int, ncon: int, timeout: float):
    queue = mp.get_context("spawn").Queue()
    proc = mp.get_context("spawn").Process(target=_hinfsyn_child,
                                           args=(name, nmeas, ncon, queue))
    proc.start()
    proc.join(timeout)
    if proc.is_alive():
        proc.terminate()
        proc.join()
        return ("timeout", f"no answer within {timeout:g} s")
    return queue.get() if not queue.empty() else ("error", f"exit code {proc.exitcode}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs of hinf_lmi (best kept)")
    parser.add_argument("--timeout", type=float, default=10.0, help="hinfsyn limit, s")
    args = parser.parse_args()
    if not COMPLEIB.is_dir():
        raise SystemExit(f"COMPleib data not found at {COMPLEIB}")
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")  # read by the hinfsyn child processes only
    ref = json.loads((COMPLEIB / "reference.json").read_text())

    print(f"{'plant':5s} {'gamma_lmi':>10s} {'achieved':>10s} {'reference':>10s} "
          f"{'ach/ref':>8s} {'time s':>7s} | {'hinfsyn':>10s} {'time s':>7s} "
          f"{'ach ratio':>9s} {'t ratio':>8s}")
    for name in NAMES:
        r = ref[name]
        plant = _plant(name)
        times, res = [], None
        for _ in range(args.repeat):
            res = hinf_lmi(plant, r["ny"], r["nu"])
            times.append(res.time_s)
        t_lmi = min(times)
        line = (f"{name:5s} {res.gamma_lmi:10.6f} {res.gamma_achieved:10.6f} "
                f"{r['gamma_lmi']:10.6f} {res.gamma_achieved / r['gamma_lmi']:8.5f} "
                f"{t_lmi:7.3f} | ")
        base = _hinfsyn(name, r["ny"], r["nu"], args.timeout)
        if base[0] == "ok" and np.isfinite(base[3]):
            _, t_ric, _, g_ric = base
            line += (f"{g_ric:10.6f} {t_ric:7.3f} {res.gamma_achieved / g_ric:9.5f} "
                     f"{t_lmi / t_ric:8.2f}")
        elif base[0] == "ok":
            line += f"{'unstable':>10s} {base[1]:7.3f}"
        else:
            line += f"{base[0]}: {base[1]}"
        print(line)


if __name__ == "__main__":
    main()
