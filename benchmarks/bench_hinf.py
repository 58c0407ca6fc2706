"""Benchmark: H-infinity synthesis (hinf_syn) on the five COMPleib plants.

For each plant prints our level (``hinf_syn``, default settings: the path it took, the
verified closed-loop norm, the reference level and the wall time, best of a few runs,
set-up included), the same with ``backoff=1.001`` (closer to the optimum, faster controller
poles), then the closest Python peer, dkpy's ``HinfSynLmi`` (cvxpy + Clarabel, one SDP; an
optional benchmark dependency: ``pip install dkpy``), and python-control's Riccati
``hinfsyn`` (SLICOT SB10AD).  Every controller's closed loop is checked the same way,
independently of the synthesis: stable poles, ``control.linfnorm`` (SLICOT AB13DD).

hinfsyn runs in a child process with a time limit because it fails or hangs on most of
these plants, and with single-threaded BLAS there (on a loaded 2-core machine the threaded
OpenBLAS made SB10AD 10-100 times slower on these tiny matrices and its time erratic).

Run: python benchmarks/bench_hinf.py [--repeat N] [--timeout SECONDS]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import multiprocessing as mp
import os
import time
import warnings
from pathlib import Path

import control
import numpy as np

from cdhr_design.synthesis.hinf import hinf_syn, partitioned_plant

COMPLEIB = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "compleib"
NAMES = ("AC2", "AC4", "HE5", "REA1", "DIS2")


def _plant(name: str) -> control.StateSpace:
    d = np.load(COMPLEIB / f"{name}.npz")
    return partitioned_plant(d["A"], d["B1"], d["B"], d["C1"], d["C"], d["D11"], d["D12"],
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


def _verified(plant, k, nmeas: int, ncon: int) -> float:
    """Closed-loop ``||T_zw||_inf`` of ``u = K y`` (``inf`` if unstable)."""
    cl = plant.lft(k, ncon, nmeas)
    if not np.all(np.linalg.eigvals(np.asarray(cl.A, dtype=float)).real < 0):
        return float("inf")
    return float(control.linfnorm(cl)[0])


def _dkpy(plant, nmeas: int, ncon: int, repeat: int):
    """dkpy HinfSynLmi with its defaults: (verified norm or a word, best time) or None."""
    try:
        import dkpy
    except ImportError:
        return None
    times, k = [], None
    for _ in range(repeat):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            try:
                k, *_ = dkpy.HinfSynLmi().synthesize(plant, nmeas, ncon)
            except Exception:  # noqa: BLE001 - the peer's failure is a result here
                k = None
            times.append(time.perf_counter() - t0)
    if k is None:
        return "failed", min(times)
    g = _verified(plant, k, nmeas, ncon)
    return (g if np.isfinite(g) else "unstable"), min(times)


def _ours(plant, nmeas: int, ncon: int, repeat: int, **kw):
    times, res = [], None
    for _ in range(repeat):
        res = hinf_syn(plant, nmeas, ncon, **kw)
        times.append(res.time_s)
    return res, min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs of each synthesis (best kept)")
    parser.add_argument("--timeout", type=float, default=10.0, help="hinfsyn limit, s")
    args = parser.parse_args()
    if not COMPLEIB.is_dir():
        raise SystemExit(f"COMPleib data not found at {COMPLEIB}")
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")  # read by the hinfsyn child processes only
    ref = json.loads((COMPLEIB / "reference.json").read_text())

    have_dkpy = importlib.util.find_spec("dkpy") is not None
    if not have_dkpy:
        print("dkpy not importable: pip install dkpy for its column")
    print(f"{'plant':5s} {'path':7s} {'achieved':>10s} {'/ref':>7s} {'time s':>7s} | "
          f"{'b=1.001':>10s} {'time s':>7s} | {'dkpy':>10s} {'time s':>7s} {'ours/dk':>8s} "
          f"{'b.001/dk':>8s} | {'hinfsyn':>10s} {'time s':>7s}")
    for name in NAMES:
        r = ref[name]
        plant = _plant(name)
        res, t_ours = _ours(plant, r["ny"], r["nu"], args.repeat)
        res2, t_ours2 = _ours(plant, r["ny"], r["nu"], args.repeat, backoff=1.001)
        g, g2 = res.gamma_achieved, res2.gamma_achieved
        line = (f"{name:5s} {res.method:7s} {g:10.6f} {g / r['best_verified']:7.4f} "
                f"{t_ours:7.3f} | {g2:10.6f} {t_ours2:7.3f} | ")
        if have_dkpy:
            dk, t_dk = _dkpy(plant, r["ny"], r["nu"], args.repeat)
            if isinstance(dk, str):
                line += f"{dk:>10s} {t_dk:7.3f} {'':8s} {'':8s} | "
            else:
                line += f"{dk:10.6f} {t_dk:7.3f} {g / dk:8.5f} {g2 / dk:8.5f} | "
        else:
            line += f"{'-':>10s} {'':7s} {'':8s} {'':8s} | "
        base = _hinfsyn(name, r["ny"], r["nu"], args.timeout)
        if base[0] == "ok" and np.isfinite(base[3]):
            line += f"{base[3]:10.6f} {base[1]:7.3f}"
        elif base[0] == "ok":
            line += f"{'unstable':>10s} {base[1]:7.3f}"
        else:
            line += f"{base[0]}: {base[1]}"
        print(line)


if __name__ == "__main__":
    main()
