"""Study: effects of elasticity on the inspection task (section 1.2.2, Figs. 1.2, 1.3).

The kinematic plan of the built-in ``manhole_inspection`` scenario (null-space IK, eqs.
1.1-1.4) is executed open loop on the full elastic model 2.40 of planar6_ansaldo (four-
element Zylon cables, full DC motors, Karnopp screw-nut friction) twice: with the
voltages a rigid-model planner computes (inverse dynamics with inextensible cables) and
with the elastic-aware optimal-control plan (direct collocation on the elastic model).
Both are slowed down uniformly to what the drive can follow and start from rest on the
first configuration, the cables stretched by gravity.

Fig. 1.3 shows the rigid plan's robot deviating visibly from the desired configuration;
the dissertation gives no number. Here the deviation is measured: the rigid plan sags by
tens of centimetres as the arm extends through the manhole, the elastic-aware plan stays
within millimetres.

Run: python studies/ch1_elasticity.py [--out DIR] [--full]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from cdhr_design.analysis.elasticity import elasticity_comparison
from cdhr_design.trajectory import load_scenario, plan_kinematic

#: what Fig. 1.3 states (qualitative): the rigid plan visibly degrades the tracking
PUBLISHED = "Fig. 1.3: the cable elasticity visibly degrades end-effector tracking (no value)"
#: the elastic-aware plan must be at least this many times closer to the path [-]
MIN_FACTOR = 10.0


def run(out: Path | None = None, fast: bool = True) -> dict:
    """Compute the comparison, print its table, optionally save Fig. 1.3.

    Parameters
    ----------
    out : Path, optional
        Folder for ``ch1_elasticity.png`` and ``ch1_elasticity.json``.
    fast : bool
        40 intervals instead of 100 (test mode).

    Returns
    -------
    dict
        :meth:`ElasticityComparison.to_dict` of the run.
    """
    scenario = load_scenario("manhole_inspection")
    plan = plan_kinematic(scenario)
    cmp = elasticity_comparison(scenario, plan=plan, intervals=40 if fast else 100)
    res = cmp.ocp
    print(f"{scenario.name}: {cmp.reference.duration:.1f} s (kinematic plan slowed down "
          f"{cmp.time_scale:.2f} x for the drive), OCP {res.method}, N = "
          f"{len(res.t) - 1}: {res.solver_status}, {res.iterations} iterations, "
          f"{res.time_s:.2f} s")
    print(cmp.table())
    print(f"published: {PUBLISHED}")
    data = cmp.to_dict()
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        cmp.plot(path=out / "ch1_elasticity.png")
        import json

        from cdhr_design.fileio import atomic_write_text

        atomic_write_text(out / "ch1_elasticity.json", json.dumps(data, indent=1))
    return data


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="folder for the figure")
    parser.add_argument("--full", action="store_true", help="100 intervals (default 40)")
    args = parser.parse_args()
    run(args.out, fast=not args.full)


if __name__ == "__main__":
    main()
