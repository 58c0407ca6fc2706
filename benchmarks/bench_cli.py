"""Start-up time of the ``cdhr`` command (issue 13: the command line answers at once).

Each command runs in a fresh subprocess (the ``cdhr`` console script next to this
interpreter, or ``python -m cdhr_design.cli`` if there is none), ``--repeats`` times; the
median wall time is printed beside the interpreter's own start (``python -c pass``,
measured in the same run) as a ratio, and against the 0.5 s target. Run on demand::

    python benchmarks/bench_cli.py [--repeats 7]

Nothing here is asserted by a test (no test asserts a wall-clock time); the test that
goes with it, ``tests/cli/test_cli_imports.py``, asserts the fact behind the speed: the
heavy modules are not imported to parse arguments or list parameter sets.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

TARGET_S = 0.5
COMMANDS = (
    ("--help",),
    ("params", "list"),
    ("params", "show", "planar6_ansaldo"),
    ("report", "--help"),
    ("synth", "--help"),
)


def _median_wall_time(argv: list[str], repeats: int) -> float:
    """Median wall time of ``argv`` in a fresh subprocess, s (output discarded)."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _cdhr() -> list[str]:
    """The command that runs ``cdhr``: the console script beside ``sys.executable``."""
    script = Path(sys.executable).with_name("cdhr")
    return [str(script)] if script.exists() else [sys.executable, "-m", "cdhr_design.cli"]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7, help="runs per command (median)")
    args = ap.parse_args(argv)
    if sys.flags.dont_write_bytecode:
        print("note: PYTHONDONTWRITEBYTECODE is set, so every run compiles the package's "
              "sources again (an installed package keeps its bytecode); to measure that, run "
              "with `env -u PYTHONDONTWRITEBYTECODE PYTHONPYCACHEPREFIX=/tmp/pyc`")
    base = _median_wall_time([sys.executable, "-c", "pass"], args.repeats)
    print(f"median of {args.repeats} runs; baseline `python -c pass` {base:.3f} s; "
          f"target {TARGET_S:.1f} s")
    print(f"{'command':36s} {'time [s]':>9s} {'x baseline':>11s} {'target':>7s}")
    for cmd in COMMANDS:
        t = _median_wall_time([*_cdhr(), *cmd], args.repeats)
        verdict = "ok" if t <= TARGET_S else "SLOW"
        print(f"{'cdhr ' + ' '.join(cmd):36s} {t:9.3f} {t / base:11.1f} {verdict:>7s}")


if __name__ == "__main__":
    main()
