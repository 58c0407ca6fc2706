"""Study: non-circular pulleys for torque generation (chapter 4, Tables 4.1-4.4).

Designs the two examples of section 4.4 - the inverted pendulum (4.4.1, Table 4.1) and the
generic torque (4.4.2, Table 4.3) - with the analytic solution of Kim et al. (4.1-4.5),
the convex program (4.36) and the refinement of this package (sequential convex
programming on the realised torque with the exact conditions 4.6/4.30), verifies every
design from its manufactured outline alone, and prints Tables 4.2 and 4.4 next to the
published values. Figures like Figs. 4.4-4.9 are saved when an output directory is given.

Why our verified errors differ from the published ones (we do not tune to the tables):

* The analytic pendulum design is exact: verified from its outline it produces the
  desired torque to 1e-5 N m (the chord discretisation of 2001 outline points). The
  published 0.9 N m at both ends, and 0.6 N m at pi/2 in *both* columns (where the desired
  torque is zero and the two mirror-symmetric pulleys cancel exactly) point to a bias of
  the paper's own torque evaluation, not of the designs.
* Table 4.2's convex errors are not antisymmetric about pi/2 although the text states the
  two pulleys are symmetric; ours are (-1.48 ... +1.48 N m), and the largest, 1.48 N m,
  is below the published 2.2 N m.
* Our v of 4.8 meets its boundary condition v(theta_i) = k u0 (trapezoidal rule); the
  literal sum of 4.8 (which includes tau(theta_i) d_alpha in v_0) moves our convex errors
  by up to 1.1 N m (printed as "convex, literal 4.8"), so the published convex
  numbers are sensitive to such details and to how the torque was evaluated.
* For the generic torque our convex errors agree with Table 4.4 in the first half of the
  range (4.0/5.9/5.1/3.2 vs 4.5/6.4/5.7/4.1 N m) and differ near theta_f (8.5 vs -4.5 N m):
  there the elongation error of pulley 2, designed from the desired rather than the
  realised torque (v of 4.8), has accumulated over the whole range. This is exactly what
  the refinement removes.

The refinement (beyond the paper) replaces v of 4.8 by the realised spring force
k (u0 + int r_m) and the sufficient condition 4.35 by 4.30 itself (and 4.17 by the exact
convex form of 4.6), solved by sequential convex programming from the convex solution;
verified from the outline it lowers the max error from 1.48 to 0.13 N m (pendulum) and
from 8.49 to 3.19 N m (generic). Refining both pulleys on the net torque instead of each
on its sub-profile gives 0.04 and 2.0 N m.

Run: python studies/ch4_pulley.py [--out DIR]
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from cdhr_design.pulley import (
    design_method,
    design_pulleys,
    load_spec,
    stiffness_for_radius,
)

#: Table 4.2 (pendulum): angle [rad] -> (analytic e_abs, e_%, convex e_abs, e_%)
TABLE_4_2 = {
    np.pi / 6: (0.9, 0.7, -1.6, -1.2), np.pi / 4: (0.1, 0.1, 0.2, 0.2),
    np.pi / 3: (0.2, 1.1, 0.9, 1.0), 5 * np.pi / 12: (0.4, 2.0, 1.0, 2.6),
    np.pi / 2: (0.6, 200.0, 0.6, 200.0), 7 * np.pi / 12: (0.8, 1.2, 0.2, 0.5),
    2 * np.pi / 3: (0.9, 0.7, 0.1, 0.2), 3 * np.pi / 4: (0.8, -0.2, 0.7, 0.7),
    5 * np.pi / 6: (0.3, -1.2, 2.2, 1.8),
}
#: Table 4.4 (generic torque): angle [rad] -> (convex e_abs, e_%)
TABLE_4_4 = {
    np.pi / 6: (4.5, 3.3), np.pi / 4: (6.4, 7.9), np.pi / 3: (5.7, 20.4),
    5 * np.pi / 12: (4.1, 19.5), np.pi / 2: (2.8, 4.4), 7 * np.pi / 12: (2.1, 2.2),
    2 * np.pi / 3: (1.7, 1.4), 3 * np.pi / 4: (0.4, 0.3), 5 * np.pi / 6: (-4.5, -3.9),
}
#: published maxima and findings (section 4.4)
PUBLISHED = {
    "pendulum": {"d_off_Nm": 79.6, "analytic_max_Nm": 0.9, "convex_max_Nm": 2.2},
    "generic": {"d_off_Nm": 86.4, "convex_max_Nm": 6.4, "curvature_zero_rad": 0.54,
                "non_regular_rad": 0.91},
    "spring": {"k_45mm_N_m": 30e3, "k_90mm_N_m": 8e3},
}
#: tolerances the printed digits support
TOLERANCE = {"d_off_Nm": 0.05, "angle_rad": 0.01, "spring_N_m": 500.0}


def _pct(e: float | None, tau_d: float) -> float | None:
    """Percent error 4.38 (None where undefined: no torque, or tau_d = 0 as at pi/2)."""
    if e is None or abs(tau_d) < 1e-9:
        return None
    tau = tau_d - e
    return 200.0 * e / (abs(tau_d) + abs(tau))


def _at(res_entry: dict[str, Any], a: float) -> float | None:
    """Entry of an ``error_at_Nm`` mapping at the table angle nearest to ``a``."""
    errs = res_entry["error_at_Nm"]
    key = min(errs, key=lambda k: abs(k - a))
    assert abs(key - a) < 1e-9, (key, a)
    return errs[key]


def _fmt(x: float | None, width: int = 7, digits: int = 1) -> str:
    return f"{'--':>{width}s}" if x is None else f"{x:{width}.{digits}f}"


def run(out_dir: str | Path | None = None) -> dict[str, Any]:
    """Design both examples, print the tables beside the published ones, save figures.

    Parameters
    ----------
    out_dir : str or Path, optional
        Directory for the figures (none saved if omitted).

    Returns
    -------
    dict
        Per example: ``d_off``, per method ``feasible``, ``max_abs_error_Nm``,
        ``error_at_Nm`` (table angle -> N m), ``failures``; plus ``spring`` sizing.
    """
    out: dict[str, Any] = {}
    reports = {}
    for name in ("pendulum", "generic"):
        spec = load_spec(name)
        rep = design_pulleys(spec)
        reports[name] = rep
        ex: dict[str, Any] = {"d_off_Nm": rep.split.d_off}
        for res in rep.results:
            ex[res.method] = {
                "feasible": res.feasible,
                "max_abs_error_Nm": res.max_abs_error,
                "error_at_Nm": res.error_at(),
                "failures": [(f.pulley, f.kind, f.angle_rad, f.design_angle_rad)
                             for f in res.failures],
                "solve_time_s": sum(p.solver.time_s for p in res.pulleys),
            }
        net = design_method(spec, "refined", split=rep.split, start=rep["convex"],
                            objective="net")
        ex["refined_net"] = {"feasible": net.feasible, "max_abs_error_Nm": net.max_abs_error,
                             "error_at_Nm": net.error_at()}
        lit = design_method(spec, "convex", split=rep.split, v_rule="literal")
        ex["convex_literal"] = {"feasible": lit.feasible,
                                "max_abs_error_Nm": lit.max_abs_error,
                                "error_at_Nm": lit.error_at()}
        out[name] = ex

    ang = list(TABLE_4_2)
    pend, gen = reports["pendulum"], reports["generic"]
    td = pend.spec.torque(np.array(ang))
    print("Table 4.1 / 4.3: torque offset d_off = 1.25 max(-lambda tau_d, (1 - lambda) tau_d)")
    for name in ("pendulum", "generic"):
        print(f"  {name:9s} published {PUBLISHED[name]['d_off_Nm']:6.1f} N m   ours "
              f"{out[name]['d_off_Nm']:7.3f} N m")
    print()
    print("Table 4.2: torque error, inverted pendulum (e = tau_d - tau, verified from the "
          "outline; e_% of 4.38, '--' where tau_d = 0)")
    print(f"{'angle':>7s} | {'analytic: published':>20s} {'ours':>14s} | "
          f"{'convex: published':>18s} {'ours':>14s} | {'refined':>14s}")
    print(f"{'[rad]':>7s} | {'e_abs':>10s} {'e_%':>9s} {'e_abs':>7s} {'e_%':>6s} | "
          f"{'e_abs':>9s} {'e_%':>8s} {'e_abs':>7s} {'e_%':>6s} | {'e_abs':>7s} {'e_%':>6s}")
    for a, t in zip(ang, td, strict=True):
        pa, pp, ca, cp_ = TABLE_4_2[a]
        ea = _at(out["pendulum"]["analytic"], a)
        ec = _at(out["pendulum"]["convex"], a)
        er = _at(out["pendulum"]["refined"], a)
        print(f"{a:7.4f} | {pa:10.1f} {pp:9.1f} {_fmt(ea, 7, 2)} {_fmt(_pct(ea, t), 6)} | "
              f"{ca:9.1f} {cp_:8.1f} {_fmt(ec, 7, 2)} {_fmt(_pct(ec, t), 6)} | "
              f"{_fmt(er, 7, 2)} {_fmt(_pct(er, t), 6)}")
    for m in ("analytic", "convex", "refined"):
        pub = PUBLISHED["pendulum"].get(f"{m}_max_Nm")
        print(f"  max |e| {m:8s}: published {_fmt(pub, 5)} N m, ours "
              f"{out['pendulum'][m]['max_abs_error_Nm']:.3g} N m")
    _net_row(out["pendulum"])
    _literal_row(out["pendulum"], ang)
    print()
    td = gen.spec.torque(np.array(ang))
    print("Table 4.4: torque error, generic torque")
    print(f"{'angle':>7s} | {'convex: published':>18s} {'ours':>14s} | {'refined':>14s}")
    for a, t in zip(ang, td, strict=True):
        ca, cp_ = TABLE_4_4[a]
        ec = _at(out["generic"]["convex"], a)
        er = _at(out["generic"]["refined"], a)
        print(f"{a:7.4f} | {ca:9.1f} {cp_:8.1f} {_fmt(ec, 7, 2)} {_fmt(_pct(ec, t), 6)} | "
              f"{_fmt(er, 7, 2)} {_fmt(_pct(er, t), 6)}")
    print(f"  max |e| convex : published {PUBLISHED['generic']['convex_max_Nm']:.1f} N m, "
          f"ours {out['generic']['convex']['max_abs_error_Nm']:.3g} N m")
    print(f"  max |e| refined: ours {out['generic']['refined']['max_abs_error_Nm']:.3g} N m")
    _net_row(out["generic"])
    _literal_row(out["generic"], ang)
    print("  analytic solution: " + ("feasible" if out["generic"]["analytic"]["feasible"]
                                     else "infeasible (no torque, as in the text)"))
    for p, kind, a, ad in out["generic"]["analytic"]["failures"]:
        pub = (PUBLISHED["generic"]["curvature_zero_rad"] if kind == "curvature"
               else PUBLISHED["generic"]["non_regular_rad"])
        print(f"    pulley {p}: {kind:11s} at design angle {ad:.3f} rad (published {pub:.2f})"
              f", joint angle {a:.3f} rad")
    print()
    # spring sizing (4.41) and Fig. 4.6
    rng = pend.spec.theta_f - pend.spec.theta_i
    k45 = stiffness_for_radius(147.1, 0.045, 0.015, rng)
    k90 = stiffness_for_radius(147.1, 0.090, 0.015, rng)
    print(f"Spring sizing 4.41 (tau_max = 147.1 N m, u0 = 0.015 m): 45 mm -> k = {k45:.0f} "
          f"N/m (published ~30e3), 90 mm -> k = {k90:.0f} N/m (published ~8e3)")
    r90 = design_pulleys(pend.spec.with_(stiffness=round(k90, -3)), methods=("convex",))
    mean90 = float(np.mean(np.hypot(*r90["convex"].pulleys[0].arc.T)))
    mean45 = float(np.mean(np.hypot(*pend["convex"].pulleys[0].arc.T)))
    print(f"  convex pulley 1: mean radius {1e3 * mean45:.1f} mm (k = 30e3), "
          f"{1e3 * mean90:.1f} mm (k = {round(k90, -3):.0f})")
    out["spring"] = {"k_45mm_N_m": k45, "k_90mm_N_m": k90, "mean_radius_45_m": mean45,
                     "mean_radius_90_m": mean90}
    if out_dir is not None:
        _figures(Path(out_dir), pend, gen, r90, mean45, mean90)
    return out


def _net_row(ex: dict[str, Any]) -> None:
    net = ex["refined_net"]
    print(f"  refined on the net torque (both pulleys, split only as start): max |e| "
          f"{net['max_abs_error_Nm']:.3g} N m, feasible: {net['feasible']}")


def _literal_row(ex: dict[str, Any], ang: list[float]) -> None:
    lit = ex["convex_literal"]
    vals = " ".join(_fmt(_at(lit, a), 6, 2) for a in ang)
    print(f"  convex, literal 4.8 (v_0 includes tau(theta_i) d_alpha): e_abs = {vals}; "
          f"max {lit['max_abs_error_Nm']:.3g} N m")


def _figures(out: Path, pend, gen, r90, mean45, mean90) -> None:
    from cdhr_design.plotting.pulley import (
        plot_constraints,
        plot_profiles,
        plot_radius_comparison,
        plot_torque,
    )

    out.mkdir(parents=True, exist_ok=True)
    import matplotlib.pyplot as plt

    figs = [
        plot_profiles(pend, out / "ch4_pendulum_profiles.png"),           # Fig. 4.4
        plot_torque(pend, out / "ch4_pendulum_torque.png"),               # Fig. 4.5
        plot_radius_comparison([(f"k = 30e3 N/m ({1e3 * mean45:.0f} mm)", pend["convex"],
                                 0.045),
                                (f"k = {r90.spec.stiffness:.0f} N/m ({1e3 * mean90:.0f} mm)",
                                 r90["convex"], 0.090)],
                               out / "ch4_radius.png"),                   # Fig. 4.6
        plot_profiles(gen, out / "ch4_generic_profiles.png"),             # Fig. 4.7
        plot_torque(gen, out / "ch4_generic_torque.png"),                 # Fig. 4.8
        plot_constraints(gen, out / "ch4_generic_constraints.png"),       # Fig. 4.9
    ]
    for f in figs:
        plt.close(f)


def main() -> None:
    """Command-line entry: print the tables, optionally save the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="directory for the figures")
    args = ap.parse_args()
    run(args.out)


if __name__ == "__main__":
    main()
