"""Benchmark: the main job, ``cdhr report``, cold and warm.

Runs the README's main command twice in fresh subprocesses on the same robot with one
cache directory: first with it empty (cold: every CasADi function compiled, every section
computed), then again with nothing changed (warm: the compiled libraries and the
sections' results read back from the cache, :mod:`cdhr_design.result_cache`).  Prints
the per-section times of each run (as the command prints them), the wall time of each,
the ratio cold / warm, and the targets of issue 13 (cold <= 90 s, warm <= 30 s; --fast
<= 20 s cold).  The baseline measured in the same run is the interpreter start with the
package imported (``python -c "import cdhr_design.report"``), so the figures can be
compared between machines.

Run: python benchmarks/bench_report.py [--fast] [--robot NAME]
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGETS_S = {False: (90.0, 30.0), True: (20.0, 20.0)}


def _run(cmd: list[str], env: dict, cwd: Path) -> tuple[float, dict[str, float], str]:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed (exit {proc.returncode}):\n{proc.stderr[-2000:]}")
    sections = {m[1] + (" (result cache)" if m[3] else ""): float(m[2]) for m in
                re.finditer(r"^  ([a-z ]+): ([0-9.]+) s( \(from the result cache\))?$",
                            proc.stdout, re.M)}
    return wall, sections, proc.stdout


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fast", action="store_true", help="the quick form (cdhr report --fast)")
    ap.add_argument("--robot", default="planar6_ansaldo")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_report_") as tmp:
        tmp = Path(tmp)
        env = dict(os.environ, CDHR_CACHE_DIR=str(tmp / "cache"), MPLBACKEND="Agg")
        base, _, _ = _run([sys.executable, "-c", "import cdhr_design.report"], env, tmp)
        cmd = [sys.executable, "-m", "cdhr_design.cli", "report", "--robot", args.robot,
               "--out", str(tmp / "report")] + (["--fast"] if args.fast else [])
        cold, s_cold, _ = _run(cmd, env, tmp)
        warm, s_warm, _ = _run(cmd, env, tmp)
        left = sorted(p.name for p in tmp.iterdir() if p.name not in ("cache", "report"))
    t_cold, t_warm = TARGETS_S[args.fast]
    print(f"cdhr report{' --fast' if args.fast else ''} on {args.robot}, "
          f"{os.cpu_count()} cores")
    print(f"{'section':28s} {'cold [s]':>9s} {'warm [s]':>9s}")
    for name in s_cold:
        hit = f"{name} (result cache)"
        warm_s = s_warm.get(name, s_warm.get(hit, float("nan")))
        print(f"{name:28s} {s_cold[name]:9.1f} {warm_s:9.1f}{'  cached' if hit in s_warm else ''}")
    print(f"{'wall time':28s} {cold:9.1f} {warm:9.1f}")
    print(f"baseline (import cdhr_design.report): {base:.2f} s; cold / baseline "
          f"{cold / base:.0f}, warm / baseline {warm / base:.0f}")
    print(f"cold / warm: {cold / warm:.2f}")
    print(f"targets: cold <= {t_cold:g} s ({'met' if cold <= t_cold else 'NOT met'}), "
          f"warm <= {t_warm:g} s ({'met' if warm <= t_warm else 'NOT met'})")
    print("files left in the working directory: " + (", ".join(left) if left else "none"))


if __name__ == "__main__":
    main()
