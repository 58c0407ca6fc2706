"""Study: inner-loop plants G_p, G_a (Table B.1a) and their nominal forms (Table B.1b).

G_p (cable pair 2.25) and G_a (actuator 2.17 with the EPOS4 PI current loop) are
linearised from the models for joints 5 and 6 of planar6_ansaldo and factored as in
B.1/B.2; the nominal plants follow rule B.3. Each entry is printed beside the published
value with the tolerance its three printed digits support (0.5 %), and entries that no
consistent reading reproduces are flagged with the reason.

Run: python studies/ch3_plants.py [--out DIR]   (writes Bode figures like Figs. 3.6, 3.7)
"""

from __future__ import annotations

import argparse
from pathlib import Path

import control
import numpy as np

from cdhr_design.synthesis.plant import joint_plants, nominal

#: Table B.1a (real plant) and B.1b (nominal plant), per joint
PUBLISHED = {
    5: {"K_pdc": 3.96e9, "z_p": 8.44e-2, "p_p1": 4.89e-5, "p_p2": 8.76e-2,
        "K_adc": 9.31e-5, "z_a": 3.43e3, "p_a1": 6.82e-1, "p_a2": 3.37e3, "p_a3": 8.26e3,
        "K_pn": 1.71e5, "p_p": 8.76e-2, "K_an": 9.31e-5, "p_a": 6.82e-1},
    6: {"K_pdc": 3.38e9, "z_p": 8.44e-2, "p_p1": 4.89e-5, "p_p2": 8.76e-2,
        "K_adc": 9.31e-5, "z_a": 3.42e3, "p_a1": 6.58e-1, "p_a2": 3.35e3, "p_a3": 8.23e3,
        "K_pn": 1.65e5, "p_p": 8.76e-2, "K_an": 9.31e-5, "p_a": 6.58e-1},
}
TOLERANCE = 5e-3          # three printed digits
#: entries no consistent reading reproduces within TOLERANCE, and why
FLAGGED = {
    (5, "K_pdc"): "2.25 gives K_pdc = 2 c2 / l_c = 3.986e9 exactly; the printed value is "
                  "0.66 % lower (joint 6: 0.59 %), as if l_c were 0.6 % longer",
    (6, "K_pdc"): "see joint 5: 2 c2 / l_c = 3.400e9",
    (5, "K_pn"): "B.3 gives K_pn = K_pdc p_p1; with the table's own K_pdc and p_p1 that is "
                 "1.94e5, not 1.71e5 (joint 6: 3.38e9 x 4.89e-5 = 1.65e5 as printed); "
                 "1.71e5 matches no reading",
    (6, "K_pn"): "follows K_pdc (0.6 % high, see K_pdc)",
}


def compute() -> dict[int, dict[str, float]]:
    """Our value of every entry of Tables B.1a/B.1b."""
    out = {}
    for joint in (5, 6):
        p = joint_plants("planar6_ansaldo", joint)
        c, a = p.cable_factored, p.actuator_factored
        n = nominal(p)
        out[joint] = {"K_pdc": c.dc_gain, "z_p": c.zeros[0], "p_p1": c.poles[0],
                      "p_p2": c.poles[1], "K_adc": a.dc_gain, "z_a": a.zeros[0],
                      "p_a1": a.poles[0], "p_a2": a.poles[1], "p_a3": a.poles[2],
                      "K_pn": n.K_pn, "p_p": n.p_p, "K_an": n.K_an, "p_a": n.p_a}
    return out


def run(out: Path | None = None) -> dict[int, dict[str, float]]:
    """Print the comparison; optionally save the Bode figures."""
    ours = compute()
    print("Tables B.1a / B.1b: inner-loop plants of joints 5 and 6 (torque command in per "
          "mille of k_m i_n)")
    print(f"{'joint':>5s} {'entry':>6s} {'published':>11s} {'ours':>11s} {'diff':>8s}  "
          f"{'within 0.5 %':12s}")
    for joint in (5, 6):
        for key, pub in PUBLISHED[joint].items():
            rel = ours[joint][key] / pub - 1
            ok = abs(rel) <= TOLERANCE
            flag = "yes" if ok else "NO (flagged)" if (joint, key) in FLAGGED else "NO"
            print(f"{joint:5d} {key:>6s} {pub:11.4g} {ours[joint][key]:11.4g} "
                  f"{100 * rel:7.2f}%  {flag}")
    print("Flagged entries:")
    for (joint, key), why in FLAGGED.items():
        print(f"  joint {joint} {key}: {why}")
    if out is not None:
        _figures(out)
    return ours


def _figures(out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    p = joint_plants("planar6_ansaldo", 5)
    n = nominal(p)
    for name, real, nom, w in (("cable", p.cable, n.cable, np.logspace(-6, 2, 400)),
                               ("actuator", p.actuator, n.actuator, np.logspace(-2, 5, 400))):
        fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
        for sys_, style, label in ((real, "-", "real"), (nom, "--", "nominal")):
            mag, phase, _ = control.frequency_response(sys_, w)
            ax[0].loglog(w, mag, style, label=label)
            ax[1].semilogx(w, np.degrees(np.unwrap(phase)), style)
        ax[0].legend()
        ax[0].set_ylabel("magnitude")
        ax[1].set_ylabel("phase [deg]")
        ax[1].set_xlabel("frequency [rad/s]")
        for a in ax:
            a.grid(True, which="both", alpha=0.3)
        fig.suptitle(f"Joint 5 {name} plant, real vs nominal (cf. Fig. "
                     f"{'3.6' if name == 'cable' else '3.7'})")
        fig.tight_layout()
        fig.savefig(out / f"ch3_{name}_bode.png", dpi=110)
        plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="directory for the figures")
    run(parser.parse_args().out)


if __name__ == "__main__":
    main()
