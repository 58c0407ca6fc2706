"""Inner force loop: generalised plant of Fig. 3.4, LMI synthesis, reduction, verification.

Pipeline for one joint: plants from the models (:mod:`plant`), nominal plant (B.3/B.4),
uncertainty weight W_u (3.13), weights from the requirements (or B.7-B.10 as printed),
W3 = max(|W_T|, |W_u|) bounded by a rational weight, the mixed-sensitivity generalised
plant [W1 S; W2 G_c S; W3 T] (python-control ``augw``), LMI H-infinity synthesis
(:func:`hinf.hinf_lmi`), reduction of the controller by removing its fast modes
(DC gain matched, as "the simplification of the high-frequency poles" of appendix B),
and verification of every Table 3.1 requirement on the *real* plant G_p G_a.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import control
import numpy as np

from ..params import Robot, load_robot
from .hinf import HinfResult, SynthesisError, hinf_lmi
from .plant import JointPlants, NominalPlants, joint_plants, nominal
from .requirements import Requirements, Weights, paper_weights, weights
from .uncertainty import UncertaintyWeight, fit_weight, uncertainty_weight


@dataclass(frozen=True)
class Check:
    """One verified requirement."""

    name: str
    required: float
    achieved: float
    unit: str
    passed: bool


@dataclass(frozen=True, eq=False)
class Verification:
    """Closed-loop figures of a controller on a plant (Table B.3 layout)."""

    checks: tuple[Check, ...]
    stable: bool

    @property
    def passed(self) -> bool:
        """All requirements met and the loop stable."""
        return self.stable and all(c.passed for c in self.checks)

    def table(self) -> str:
        """Printed like Table B.3, with the requirement beside each figure."""
        rows = [f"{'':18s} {'Required':>10s} {'Achieved':>10s} {'Unit':>5s}  pass"]
        for c in self.checks:
            rows.append(f"{c.name:18s} {c.required:10.4g} {c.achieved:10.4g} {c.unit:>5s}  "
                        f"{'yes' if c.passed else 'NO'}")
        rows.append(f"closed loop stable: {'yes' if self.stable else 'NO'}")
        return "\n".join(rows)

    def to_json(self) -> dict:
        """{name: {required, achieved, unit, pass}}."""
        return {c.name: {"required": c.required, "achieved": c.achieved, "unit": c.unit,
                         "pass": c.passed} for c in self.checks}


@dataclass(frozen=True, eq=False)
class InnerLoopDesign:
    """Result of :func:`design_inner_loop`."""

    joint: int
    plants: JointPlants
    nominal: NominalPlants
    uncertainty: UncertaintyWeight
    weights: Weights
    W3: control.TransferFunction
    synthesis: HinfResult
    full: control.StateSpace
    reduced: control.StateSpace
    verification_full: Verification
    verification_reduced: Verification
    weights_kind: str
    time_s: float
    notes: tuple[str, ...] = field(default_factory=tuple)


def verify(controller, plant, req: Requirements, horizon: float = 30.0) -> Verification:
    """Check Table 3.1 on the loop ``plant`` (command -> dF) with ``controller``
    (error -> command): step (rise 10-90 %, 2 % settling, overshoot), ramp error after
    ``horizon`` seconds, steady responses to d_p (direct path) and d_s (sensor)."""
    loop = control.series(control.ss(controller), control.ss(plant))
    t_cl = control.feedback(loop, 1)
    s_cl = control.feedback(control.ss([], [], [], [[1.0]]), loop)
    stable = bool(np.all(np.real(t_cl.poles()) < 0))
    if not stable:
        return Verification(checks=(), stable=False)
    info = control.step_info(t_cl, SettlingTimeThreshold=0.02,
                             T=np.linspace(0, max(20 * req.settling_time_s, 10.0), 20001))
    t = np.linspace(0, horizon, 30001)
    e = control.forced_response(s_cl, T=t, U=req.r0_N_s * t).outputs
    ramp_err = float(np.abs(np.ravel(e)[-1]))
    dp = req.dp0_N * float(np.abs(control.frequency_response(s_cl, [req.wp_rad_s])
                                  .complex).ravel()[0])
    ds = req.ds0_N * float(np.abs(control.frequency_response(t_cl, [req.ws_rad_s])
                                  .complex).ravel()[0])
    checks = (Check("e_dFc (ramp)", req.ramp_error_N, ramp_err, "N",
                    ramp_err <= req.ramp_error_N),
              Check("dFc_dp", req.dp_response_N, dp, "N", dp <= req.dp_response_N),
              Check("dFc_ds", req.ds_response_N, ds, "N", ds <= req.ds_response_N),
              Check("t_r", req.rise_time_s, info["RiseTime"], "s",
                    info["RiseTime"] <= req.rise_time_s),
              Check("t_s,2%", req.settling_time_s, info["SettlingTime"], "s",
                    info["SettlingTime"] <= req.settling_time_s),
              Check("overshoot", 100 * req.overshoot, info["Overshoot"], "%",
                    info["Overshoot"] <= 100 * req.overshoot))
    return Verification(checks=checks, stable=True)


def reduce_fast_modes(controller: control.StateSpace, cutoff: float = 500.0
                      ) -> control.StateSpace:
    """Residualise the modes faster than ``cutoff`` [rad/s] (DC gain kept).

    "The simplification of the high-frequency poles" of appendix B: ordered real Schur
    form (slow block first), block-diagonalised by a Sylvester equation, then the fast
    block replaced by its static gain.
    """
    from scipy import linalg

    k = control.ss(controller)
    a, b, c, d = (np.atleast_2d(np.asarray(m, float)) for m in (k.A, k.B, k.C, k.D))
    mag = np.abs(np.linalg.eigvals(a))
    if np.all(mag < cutoff) or np.all(mag >= cutoff):
        return k
    thr = mag[mag < cutoff].max()
    t, z, n1 = linalg.schur(a, output="real",
                            sort=lambda re, im: np.hypot(re, im) <= thr * (1 + 1e-9))
    b1, c1 = z.T @ b, c @ z
    t11, t12, t22 = t[:n1, :n1], t[:n1, n1:], t[n1:, n1:]
    x = linalg.solve_sylvester(t11, -t22, -t12)
    bs = b1[:n1] - x @ b1[n1:]
    cs, cf = c1[:, :n1], c1[:, :n1] @ x + c1[:, n1:]
    d_red = d - cf @ np.linalg.solve(t22, b1[n1:])
    return control.ss(t11, bs, cs, d_red)


def generalised_plant(nom: NominalPlants, w: Weights, unc: UncertaintyWeight | None,
                      paper: bool = False):
    """Mixed-sensitivity plant of Fig. 3.4 with W3 = max(|W_T|, |W_u|) (a bounding
    rational fit; B.8 as printed when ``paper``). Inputs [r; u], outputs
    [W1 e; W2 u; W3 y; e] with e = r - P_n u (python-control ``augw``)."""
    if paper or unc is None:
        w3 = w.W_T
    else:
        grid = unc.frequencies
        wt = np.abs(control.frequency_response(w.W_T, grid).complex).ravel()
        w3, _margin = fit_weight(grid, np.maximum(wt, unc.magnitude()), order=2)
    gen = control.augw(control.ss(nom.loop), control.ss(w.W1), control.ss(w.W2),
                       control.ss(w3))
    return gen, w3


def design_inner_loop(robot: Robot | str = "planar6_ansaldo", joint: int = 5, *,
                      requirements: Requirements | None = None, weights_kind: str = "derived",
                      cutoff: float = 500.0, backoff: float = 1.01) -> InnerLoopDesign:
    """Design and verify the inner force controller of one joint.

    Parameters
    ----------
    robot, joint : the parameter set and the joint (1-based; joints 5, 6 of the prototype)
    requirements : Table 3.1 (default) or the designer's
    weights_kind : ``"derived"`` (from the requirements) or ``"paper"`` (B.5-B.10 printed)
    cutoff : modes of the controller above this frequency [rad/s] are residualised
    backoff : gamma back-off for the controller reconstruction (see :func:`hinf_lmi`)

    Raises
    ------
    SynthesisError
        If the synthesis fails (with the solver's status).
    """
    t0 = time.perf_counter()
    robot = load_robot(robot) if isinstance(robot, str) else robot
    req = requirements or Requirements()
    plants = joint_plants(robot, joint)
    nom = nominal(plants)
    unc = uncertainty_weight(robot, joint)
    if weights_kind == "paper":
        w = paper_weights(joint)
    elif weights_kind == "derived":
        w = weights(req, nom.p_a)
    else:
        raise ValueError(f"weights_kind must be 'derived' or 'paper', got {weights_kind!r}")
    gen, w3 = generalised_plant(nom, w, unc, paper=weights_kind == "paper")
    syn = hinf_lmi(gen, nmeas=1, ncon=1, backoff=backoff)
    full = syn.controller
    reduced = reduce_fast_modes(full, cutoff)
    v_full = verify(full, plants.loop, req)
    v_red = verify(reduced, plants.loop, req)
    return InnerLoopDesign(joint=joint, plants=plants, nominal=nom, uncertainty=unc,
                           weights=w, W3=w3, synthesis=syn, full=full, reduced=reduced,
                           verification_full=v_full, verification_reduced=v_red,
                           weights_kind=weights_kind, time_s=time.perf_counter() - t0)


__all__ = ["Check", "InnerLoopDesign", "SynthesisError", "Verification", "design_inner_loop",
           "reduce_fast_modes", "verify"]
