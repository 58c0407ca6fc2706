"""Study: the gear-joint bench of section 5.2.2 (Figs. 5.7, 5.8, Tables 5.2, 5.3) and the
sliding-cable friction as feed-forward (section 6.2; issue 19, first two items).

1. **Bench.**  Simulated bench logs with known truth (``cdhr simulate-bench
   harmonic|bushing``), the frictions identified from them (``cdhr identify
   harmonic|bushing``; eq. (5.1), eq. (5.13)), the identified parameter set (``--out``)
   built into the bench model and driven along the logged three-set-point trapezoidal
   trajectory by the drive's position loop.  Printed: the identified parameters beside
   Tables 5.2/5.3, the force error against the log (RMS, away from the jumps, at the
   reversals), the share of the log inside the model's 95 % band, the force jumps at the
   direction changes with the time shift T_shift of Fig. 5.8, and the friction's share of
   the motor torque.
2. **Feed-forward.**  The cascade of chapter 3 (eq. (3.16) outer loop, PI force loop) on
   the bench with and without the eq. (5.13) force of each cable from the reference
   velocity; the joint force error, the inner-loop error and the tracking error, and a
   sweep of feed-forward parameters over the identified 95 % intervals.

The published side: Tables 5.2 and 5.3 (values and 95 % half-widths); Fig. 5.8 shows
T_shift but gives no value; 6.2 proposes the feed-forward without a result.

Run: python studies/ch5_gear_joint.py [--out DIR] [--full]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from cdhr_design.analysis.gear_joint import (
    REST_BAND_M_S,
    gear_joint_bench_study,
    identify_bench,
)
from cdhr_design.analysis.gear_joint_feedforward import feedforward_comparison
from cdhr_design.compile_cache import have_compiler

#: feed-forward sweep size: the test's fast mode and the full run
SWEEP = {True: 2, False: 20}
#: the acceptance of issue 19: the RMS joint force error at least halved [-]
MIN_RATIO = 2.0
#: the log inside the identified model's 95 % band, share of the usable samples [-]
MIN_COVERAGE = 0.95


def _parameters(bench) -> None:
    print("Tables 5.2 / 5.3: published / ours / tolerance (the 95 % half-width of each)")
    print(f"  {'parameter':12s} {'unit':>5s} {'published':>10s} {'ours, rest':>10s} "
          f"{'|diff|':>9s} {'tol pub.':>9s} {'log truth':>10s} {'ours':>10s} "
          f"{'tol ours':>9s}")
    for name, unit, pub, ph, tv, val, h, refd in bench.parameter_rows():
        f, u = (1e3, "mN m") if name == "alpha" else (1.0, unit)
        print(f"  {name:12s} {u:>5s} {f * pub:10.4g} {f * refd:10.4g} "
              f"{f * abs(refd - pub):9.2g} {f * ph:9.2g} {f * tv:10.4g} {f * val:10.4g} "
              f"{f * h:9.2g}")
    p = bench.pipeline
    print("  (ours: the fit of the mean-removed tensions, its truth the log's; ours, rest: "
          "a referred to the rest tension, comparable with the table)")
    print(f"  rest tension {p.rest_tension[0]:.2f} / {p.rest_tension[1]:.2f} N, mean "
          f"tension {p.mean_tension[0]:.2f} / {p.mean_tension[1]:.2f} N (cable 1 / 2)")


def _simulation(bench) -> None:
    print("Fig. 5.8: identified model against the log (cable 1 / cable 2)")
    for label, arr, unit in (("force RMS, whole run", bench.rms_error, "N"),
                             ("force RMS, > 1 s from the jumps", bench.rms_error_steady, "N"),
                             ("force max, < 0.5 s from a jump", bench.max_error_reversal, "N")):
        print(f"  {label:34s} {arr[0]:8.3g} / {arr[1]:8.3g} {unit}")
    print(f"  {'log inside the 95 % band':34s} {100 * bench.coverage[0]:8.1f} / "
          f"{100 * bench.coverage[1]:8.1f} %   (required >= {100 * MIN_COVERAGE:.0f} %)")
    print(f"  joint angle RMS error {1e3 * bench.angle_rms:.3g} mrad, velocity RMS error "
          f"{1e3 * bench.velocity_rms:.3g} mrad/s")
    print("  force jumps at the logged direction changes: log / simulation [N], T_shift [ms]")
    for k, te in enumerate(bench.events_log):
        print(f"    t = {te:6.2f} s  cable 1 {bench.jumps_log[k, 0]:+7.1f} / "
              f"{bench.jumps_sim[k, 0]:+7.1f}  cable 2 {bench.jumps_log[k, 1]:+7.1f} / "
              f"{bench.jumps_sim[k, 1]:+7.1f}  T_shift {1e3 * bench.t_shift[k]:+6.1f} ms")
    print("  (T_shift: simulated minus logged direction change, with the dead band "
          f"{1e3 * REST_BAND_M_S:.3g} mm/s of the simulated sliding direction, which alone "
          "gives about +-10 ms at q = 0 and +-16 ms at 0.9 rad; published: shown in Fig. 5.8, "
          "no value)")
    print(f"  without the dead band the simulated joint changes direction "
          f"{bench.switches_no_band} times (log: {len(bench.events_log)}): the spurious "
          "reversals at almost zero velocity that 5.2.2 describes")
    print(f"  friction's share of the motor torque (RMS while moving): harmonic drive "
          f"{100 * bench.share_harmonic:.1f} %, sliding cables {100 * bench.share_bushing:.2f} %")
    print(f"  harmonic-drive friction dissipated {bench.dissipated_harmonic:.4g} J; energy "
          f"balance residual {bench.energy_residual:.1e}")
    print(f"  bushing element eq. (5.13) as printed with Table 5.3: least power "
          f"{bench.bushing_power_min:.3g} W at 1 mm/s (negative: it supplies energy)")


def run(out_dir=None, fast: bool = True) -> dict:
    """Both parts; prints the tables, writes figures and JSON to ``out_dir``.

    Parameters
    ----------
    out_dir : folder for ``ch5_gear_joint_*.png``, ``ch5_gear_joint.json``, the identified
        parameter set and (full run) the two bench logs as CSV
    fast : a sweep of 2 feed-forward parameter sets instead of 20, no CSV logs

    Returns
    -------
    dict
        ``bench`` and ``feedforward`` (the results' ``to_dict()``), ``runtime_s``,
        ``ratio``, ``sweep_ratios`` and ``results`` (the two result objects).
    """
    start = time.perf_counter()
    pipe = identify_bench("gear_joint_bench")
    bench = gear_joint_bench_study(pipeline=pipe)
    _parameters(bench)
    _simulation(bench)
    ff = feedforward_comparison(pipe, samples=SWEEP[fast], compile_c=have_compiler())
    print("Section 6.2: sliding-cable friction as feed-forward (published: proposed, no "
          "value)")
    print("  " + ff.table().replace("\n", "\n  "))
    ratios = ff.sweep_ratios
    print(f"  acceptance: e_J RMS ratio {ff.ratio:.3g} (required >= {MIN_RATIO:g}); worst "
          f"of the sweep {ratios.min():.3g}" if ratios.size else "")
    runtime = time.perf_counter() - start
    print(f"runtime {runtime:.1f} s")
    out = {"bench": bench.to_dict(), "feedforward": ff.to_dict(), "runtime_s": runtime}
    if out_dir is not None:
        from cdhr_design.fileio import atomic_write_text
        from cdhr_design.identification.logs import write_log
        from cdhr_design.params import dump, equal, load_robot
        from cdhr_design.plotting.gear_joint import plot_bench_fit
        from cdhr_design.results import jsonable

        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        bench.plot(out_dir / "ch5_gear_joint_fig5_8.png")
        plot_bench_fit(bench, out_dir / "ch5_gear_joint_fig5_7.png")
        ff.plot(out_dir / "ch5_gear_joint_feedforward.png")
        # the files a user of the CLI has: the logs (full run) and the identified set
        if not fast:
            write_log(out_dir / "bench_harmonic.csv", pipe.harmonic_log.columns)
            write_log(out_dir / "bench_bushing.csv", pipe.bushing_log.columns)
        dump(pipe.identified, out_dir / "gear_joint_identified.toml")
        again = load_robot(str(out_dir / "gear_joint_identified.toml"))
        print(f"wrote {out_dir}: figures, logs, identified parameter set (reloads equal: "
              f"{equal(again.bushing_friction, pipe.identified.bushing_friction)})")
        atomic_write_text(out_dir / "ch5_gear_joint.json",
                          json.dumps(jsonable(out), indent=1, allow_nan=False))
    out["ratio"], out["sweep_ratios"] = ff.ratio, np.asarray(ratios)
    out["results"] = (bench, ff)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="folder for the figures")
    parser.add_argument("--full", action="store_true", help="sweep of 20 (default 2)")
    args = parser.parse_args()
    run(args.out, fast=not args.full)


if __name__ == "__main__":
    main()
