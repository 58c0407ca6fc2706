"""Study: the cable-pair transfer function G_p of Table B.1a from the four-element model.

G_p(s) = dF(s) / v_a(s) of eq. 3.7, obtained by linearising the reduced cable-pair
component 2.25 (Table A.2 parameters, Table A.4 lengths of joints 5 and 6) with the
joint end held, compared with Table B.1a: DC gain K_pdc, zero z_p, poles p_p1, p_p2.

Run: python studies/ch2_cable_pair.py [--out DIR]   (writes a Bode figure into DIR)
"""

from __future__ import annotations

import argparse
from pathlib import Path

import control
import numpy as np

from cdhr_design import params
from cdhr_design.models import cable as cab
from cdhr_design.models.ports import assemble
from cdhr_design.models.sources import flow_source

#: Table B.1a, G_p rows: published value per joint (3 significant digits)
PUBLISHED = {
    5: {"K_pdc": 3.96e9, "z_p": 8.44e-2, "p_p1": 4.89e-5, "p_p2": 8.76e-2},
    6: {"K_pdc": 3.38e9, "z_p": 8.44e-2, "p_p1": 4.89e-5, "p_p2": 8.76e-2},
}
#: relative tolerance per entry: 3 digits published -> 0.5 %, K_pdc 1 % (see NOTE)
TOLERANCE = {"K_pdc": 1e-2, "z_p": 5e-3, "p_p1": 5e-3, "p_p2": 5e-3}
NOTE = ("K_pdc = 2 c2 / l_c exactly for 2.25 (the product of the poles is K1 K3/(c2 c3)); "
        "both published gains are 0.6 % below 2 c2 / l_c with Table A.2 and A.4, as if the "
        "cables were 0.6 % longer. No consistent reading of the tables gives 3.96e9 "
        "exactly; the poles and the zero agree to 0.2 %.")


def cable_plant(joint: int) -> control.TransferFunction:
    """G_p = dF / v_a [N/(m/s)] of joint 5 or 6 of planar6_ansaldo (joint end held)."""
    robot = params.load_robot("planar6_ansaldo")
    mat = robot.cable_material
    lc = robot.cables.length[joint - 1]
    pair = cab.cable_pair(1, length=lc, preload=robot.cables.preload[joint - 1], K1=mat.K1,
                          c2=mat.c2, K3=mat.K3, c3=mat.c3, kind="four_element")
    act = flow_source(1, name="nut")       # the source's flow points into it: -v_a
    held = flow_source(1, name="anchor")
    sys_ = assemble("cable_pair", [pair, act, held],
                    bonds=[("cables.actuator", "nut.port"), ("cables.joint", "anchor.port")])
    lin = sys_.linearize(np.zeros(sys_.nx), outputs=["cables.dF"])
    g = control.ss2tf(lin[0, 0])
    return -g                              # input v_a = -(source flow)


def identify(tf: control.TransferFunction) -> dict[str, float]:
    """K_pdc, z_p, p_p1, p_p2 of a G_p in the factored form of 3.7."""
    poles = np.sort(np.abs(np.real(tf.poles())))
    zeros = np.abs(np.real(tf.zeros()))
    return {"K_pdc": float(np.real(tf.dcgain())), "z_p": float(zeros[0]),
            "p_p1": float(poles[0]), "p_p2": float(poles[1])}


def run(out: Path | None = None) -> dict[int, dict[str, float]]:
    """Compute, print the comparison table, optionally save the Bode figure."""
    results = {}
    print("Table B.1a, G_p (cable pair 2.25, Table A.2 parameters):")
    print(f"{'joint':>5s} {'entry':>6s} {'published':>11s} {'ours':>11s} {'rel. diff':>9s} "
          f"{'tol':>6s}")
    for joint in (5, 6):
        ours = identify(cable_plant(joint))
        results[joint] = ours
        for key, pub in PUBLISHED[joint].items():
            rel = ours[key] / pub - 1
            flag = "" if abs(rel) <= TOLERANCE[key] else "  OUTSIDE"
            print(f"{joint:5d} {key:>6s} {pub:11.4g} {ours[key]:11.4g} {100 * rel:8.2f}% "
                  f"{100 * TOLERANCE[key]:5.1f}%{flag}")
    print("Note:", NOTE)
    if out is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        out.mkdir(parents=True, exist_ok=True)
        w = np.logspace(-6, 2, 400)
        fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
        for joint in (5, 6):
            mag, phase, _ = control.frequency_response(cable_plant(joint), w)
            ax[0].loglog(w, mag, label=f"joint {joint}")
            ax[1].semilogx(w, np.degrees(phase))
        ax[0].set_ylabel("|G_p| [N s/m]")
        ax[1].set_ylabel("phase [deg]")
        ax[1].set_xlabel("frequency [rad/s]")
        ax[0].legend()
        for a in ax:
            a.grid(True, which="both", alpha=0.3)
        fig.suptitle("Cable-pair plant G_p (cf. Fig. 3.6)")
        fig.tight_layout()
        fig.savefig(out / "ch2_cable_pair_bode.png", dpi=110)
        plt.close(fig)
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="directory for the figure")
    run(parser.parse_args().out)


if __name__ == "__main__":
    main()
