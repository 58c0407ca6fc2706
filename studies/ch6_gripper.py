"""Study: a hydraulic gripper at the end effector, grasping during a move (section 6.2,
future work; issue 18).

The dissertation proposes using its modelling framework for "the dynamics of hydraulic or
pneumatic grippers" in pick and place. Here the gripper is drawn as a bond graph
(:mod:`cdhr_design.models.bondgraph.gripper`): an ideal pressure supply, the valve as a
modulated resistor, the fluid compliance V / beta, leakage, the cylinder as a TF to the
jaw, the jaw mass, guide friction, a return spring and a one-sided contact against the
object; the gripper body rides on the arm's last link and its reaction enters the
chain's torque port through an MTF with the tool-axis Jacobian J_a(q).

1. The parameter set (``hydraulic_gripper.toml``): every value is an assumption, printed
   with its stated reasoning.
2. The grasp during a move (:func:`cdhr_design.analysis.grasp.grasp_during_move`): the
   arm at rest in its hanging pose, the valve opens at 0.1 s, the jaw closes on the
   object, then every motor gets 24 V while the grasp holds. The held grasp force
   against the static balance p A - k_s (gap + delta) (p from the valve/leakage divider;
   also p_s A - spring without the leakage), the energy audit H(t) - H(0) = int (P_s -
   P_d) dt and the pointwise balance dH/dt = P_s - P_d, both to 1e-9 relative.
3. The simplifications of the attached model.

Full: the six-joint prototype (planar6_ansaldo, Table A.4), 3 s. Fast: the two-link rig
(joints 5 and 6), 1.5 s.

Run: python studies/ch6_gripper.py [OUT_DIR] [--fast]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from cdhr_design.analysis.grasp import grasp_during_move
from cdhr_design.models.bondgraph.gripper import load_gripper


def parameter_table(par) -> list[str]:
    """The parameter set, SI, with the stated source of each section."""
    rows = [f"{'section':9s} {'parameter':17s} {'value (SI)':>12s} {'unit':11s} source"]
    last = None
    for section, name, value, unit, source in par.rows():
        note = source if (section, source) != last else '"'
        last = (section, source)
        rows.append(f"{section:9s} {name:17s} {value:12.5g} {unit:11s} {note}")
    return rows


def run(out_dir=None, fast: bool = False) -> dict:
    """Print the parameters, the grasp and its checks; write ``ch6_gripper.png`` to
    ``out_dir`` if given. Returns the grasp's numbers (:meth:`GraspRun.to_dict`) and the
    study's runtime [s]."""
    start = time.perf_counter()
    par = load_gripper()
    print(f"1. gripper parameter set {par.name!r}: {par.source}")
    for row in parameter_table(par):
        print("   " + row)
    if fast:
        grasp = grasp_during_move("two_link_rig", par, t_final=1.5, move=(0.5, 1.2))
    else:
        grasp = grasp_during_move("planar6_ansaldo", par, t_final=3.0, move=(0.6, 2.0))
    print("2. " + grasp.table().replace("\nsimplifications:", "\n3. simplifications:"))
    out = grasp.to_dict()
    if out_dir is not None:
        import matplotlib.pyplot as plt

        path = Path(out_dir) / "ch6_gripper.png"
        plt.close(grasp.plot(path))
        print(f"   figure: {path}")
    out["runtime_s"] = time.perf_counter() - start
    print(f"   study runtime {out['runtime_s']:.2f} s (simulation {grasp.result.wall_time:.2f} s)")
    return out


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--fast"]
    run(args[0] if args else None, fast="--fast" in sys.argv[1:])
