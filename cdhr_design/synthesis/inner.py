"""Inner force loop: generalised plant of Fig. 3.4, LMI synthesis, reduction, verification.

Pipeline for one joint: plants from the models (:mod:`plant`), nominal plant (B.3/B.4),
uncertainty weight W_u (3.13), weights from the requirements (or B.7-B.10 as printed),
W3 = max(|W_T|, |W_u|) on the shaped band (:func:`third_weight`), the mixed-sensitivity generalised
plant [W1 S; W2 G_c S; W3 T] (python-control ``augw``), LMI H-infinity synthesis
(:func:`hinf.hinf_syn`: the LMI and, on the input-regularised plant, the certified Riccati
path, the better verified one kept), reduction of the controller by removing its fast modes
(DC gain matched, as "the simplification of the high-frequency poles" of appendix B) and
then balanced truncation to the least order that still meets the requirements and the
restoration of the integrator that W1's near-integrator stands for,
and verification of every Table 3.1 requirement on the *real* plant G_p G_a.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import control
import numpy as np

from ..params import Robot, load_robot
from .hinf import HinfResult, SynthesisError, hinf_syn
from .lti import ramp_response_at, step_response_samples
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
    robust: RobustVerification | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def passed(self) -> bool:
        """Full and reduced controllers meet Table 3.1 on the real plant (and over the
        parameter box when checked)."""
        return (self.verification_full.passed and self.verification_reduced.passed
                and (self.robust is None or self.robust.passed))


def step_metrics(system, t_final: float, settle: float = 0.02,
                 points: int = 20001) -> tuple[float, float, float]:
    """Rise time 10-90 % [s], settling time to +-``settle`` of the final value [s] and
    overshoot [%] of the unit-step response of a stable SISO ``system``.

    The final value is the DC gain; crossing times are interpolated linearly between the
    ``points`` samples on [0, t_final].  A response that never reaches 90 % of its final
    value (or a final value of zero) has infinite rise and settling times; one still
    outside the band at ``t_final`` has an infinite settling time.
    """
    t = np.linspace(0.0, t_final, points)
    y = np.ravel(step_response_samples(system, t))
    y_f = float(np.real(np.ravel(control.ss(system).dcgain())[0]))
    if not np.isfinite(y_f) or abs(y_f) < 1e-12:
        return float("inf"), float("inf"), float("inf")
    z = y / y_f

    def first_crossing(level):
        idx = np.nonzero(z >= level)[0]
        if idx.size == 0:
            return float("inf")
        i = int(idx[0])
        if i == 0:
            return float(t[0])
        return float(t[i - 1] + (level - z[i - 1]) / (z[i] - z[i - 1]) * (t[i] - t[i - 1]))

    t90 = first_crossing(0.9)
    rise = t90 - first_crossing(0.1) if np.isfinite(t90) else float("inf")
    outside = np.nonzero(np.abs(z - 1.0) > settle)[0]
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == points - 1:
        settling = float("inf")
    else:
        i = int(outside[-1])
        e0, e1 = abs(z[i] - 1.0) - settle, abs(z[i + 1] - 1.0) - settle
        settling = float(t[i] + e0 / (e0 - e1) * (t[i + 1] - t[i]))
    overshoot = max(0.0, 100.0 * (float(z.max()) - 1.0))
    return float(rise), settling, overshoot


def verify(controller, plant, req: Requirements, horizon: float = 30.0,
           points: int = 20001) -> Verification:
    """Check Table 3.1 on the loop ``plant`` (command -> dF) with ``controller``
    (error -> command): step (rise 10-90 %, 2 % settling, overshoot; :func:`step_metrics`
    on ``points`` samples), ramp error after ``horizon`` seconds [N], steady responses to
    d_p (direct path) and d_s (sensor) [N]."""
    loop = control.series(control.ss(controller), control.ss(plant))
    t_cl = control.feedback(loop, 1)
    s_cl = control.feedback(control.ss([], [], [], [[1.0]]), loop)
    stable = bool(np.all(np.real(t_cl.poles()) < 0))
    if not stable:
        return Verification(checks=(), stable=False)
    rise, settling, overshoot = step_metrics(t_cl, max(20 * req.settling_time_s, 10.0),
                                             points=points)
    ramp_err = float(np.abs(ramp_response_at(s_cl, horizon, req.r0_N_s)[0]))
    dp = req.dp0_N * float(np.abs(control.frequency_response(s_cl, [req.wp_rad_s])
                                  .complex).ravel()[0])
    ds = req.ds0_N * float(np.abs(control.frequency_response(t_cl, [req.ws_rad_s])
                                  .complex).ravel()[0])
    checks = (Check("e_dFc (ramp)", req.ramp_error_N, ramp_err, "N",
                    ramp_err <= req.ramp_error_N),
              Check("dFc_dp", req.dp_response_N, dp, "N", dp <= req.dp_response_N),
              Check("dFc_ds", req.ds_response_N, ds, "N", ds <= req.ds_response_N),
              Check("t_r", req.rise_time_s, rise, "s", rise <= req.rise_time_s),
              Check("t_s,2%", req.settling_time_s, settling, "s",
                    settling <= req.settling_time_s),
              Check("overshoot", 100 * req.overshoot, overshoot, "%",
                    overshoot <= 100 * req.overshoot))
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


def third_weight(w: Weights, unc: UncertaintyWeight | None) -> tuple[
        control.TransferFunction, str]:
    """W3 = max(|W_T|, |W_u|) (Fig. 3.4) on the band where the loop is shaped, and why.

    The band starts at W1's near-integrator corner eps: below it the relative error of the
    nominal plant rises to 1 only because B.4 replaces the creep pole (4.9e-5 rad/s) by an
    integrator, a real pole shift inside the loop's integral action (S ~ 0) that the
    multiplicative small-gain test over-bounds (it would force gamma >= |W_u(0)| ~ 1 with
    T(0) = 1; B.8 likewise stays below B.5 there).  Robust stability against the whole
    parameter box, creep pole included, is checked directly instead (:func:`verify_robust`).
    Where W_T bounds |W_u| on the band, W3 = W_T exactly; otherwise the maximum is bounded by
    a fitted rational weight.
    """
    if unc is None:
        return w.W_T, "W3 = W_T (no uncertainty weight given)"
    eps = float(np.min(np.abs(control.ss(w.W1).poles())))
    grid = unc.frequencies
    band = grid >= eps
    wt = np.abs(control.frequency_response(w.W_T, grid).complex).ravel()
    wu = unc.magnitude()
    if np.all(wt[band] >= wu[band]):
        below = grid[wu > wt]
        where = (f"; |W_u| exceeds it only below {below.max():.2g} rad/s" if below.size
                 else "")
        return w.W_T, (f"W3 = W_T: it bounds |W_u| for w >= {eps:.3g} rad/s (W1's "
                       f"near-integrator corner){where}")
    w3, margin = fit_weight(grid[band], np.maximum(wt, wu)[band], order=2)
    return w3, (f"W3 = rational bound of max(|W_T|, |W_u|) on w >= {eps:.3g} rad/s "
                f"(margin {margin:.3g})")


def restore_integrator(controller: control.StateSpace, eps: float
                       ) -> tuple[control.StateSpace, str]:
    """Move the controller pole that W1's near-integrator leaves at about ``eps`` [rad/s]
    to the origin: K(s) (s + p) / s.

    The near-integrator (eps = a / 100) is a numerical device of the synthesis (an exact
    integrator in W1 is unstabilisable in the generalised plant); the controller inherits
    it as a real pole near eps, which caps its gain below eps (0.5 at DC instead of the
    4.85 of B.11 for joint 5).  Above about 10 eps the controller is unchanged; the
    cascade on the nonlinear rig then rejects the slow friction and gravity disturbances
    (constant-velocity force error 7.5 N -> 3.3 N, measured).  The caller re-verifies.
    Unchanged (with the reason) when no real pole lies within a factor two of eps.
    """
    k = control.ss(controller)
    poles = k.poles()
    real = [p for p in poles if abs(p.imag) < 1e-12 and p.real < 0]
    if not real:
        return k, "no integrator restored (no real controller pole)"
    p = min(real, key=lambda v: abs(abs(v.real) - eps))
    if not 0.5 * eps <= abs(p.real) <= 2 * eps:
        return k, (f"no integrator restored (no real pole near eps = {eps:.3g} rad/s)")
    s = control.tf("s")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        k_int = control.minreal(control.tf(k) * (s - p.real) / s, verbose=False)
    return control.ss(k_int), (f"pole at {p.real:.3g} rad/s (W1's near-integrator) moved to "
                               "the origin")


def least_order(controller: control.StateSpace, plant, req: Requirements,
                min_order: int = 1) -> tuple[control.StateSpace, str]:
    """Balanced truncation (DC gain matched) of a stable ``controller`` to the least order,
    from ``min_order`` up, whose loop with ``plant`` still meets every Table 3.1 line; the
    controller itself if no lower order does (B.11/B.12 are third order)."""
    k = control.ss(controller)
    if k.nstates <= min_order or np.any(np.real(k.poles()) >= 0):
        return k, f"kept at {k.nstates} states"
    for order in range(min_order, k.nstates):
        try:
            cand = control.balred(k, order, method="matchdc")
        except (ValueError, np.linalg.LinAlgError, control.ControlArgument):
            continue
        if verify(cand, plant, req).passed:
            return control.ss(cand), (f"balanced truncation {k.nstates} -> {order} states, "
                                      "the least order meeting every requirement")
    return k, f"kept at {k.nstates} states (no lower order meets every requirement)"


def generalised_plant(nom: NominalPlants, w: Weights, unc: UncertaintyWeight | None,
                      paper: bool = False):
    """Mixed-sensitivity plant of Fig. 3.4 with W3 from :func:`third_weight` (B.8 as printed
    when ``paper``). Inputs [r; u], outputs [W1 e; W2 u; W3 y; e] with e = r - P_n u
    (python-control ``augw``)."""
    w3 = w.W_T if paper else third_weight(w, unc)[0]
    with warnings.catch_warnings():       # python-control's augw uses its own connect()
        warnings.filterwarnings("ignore", category=FutureWarning)
        gen = control.augw(control.ss(nom.loop), control.ss(w.W1), control.ss(w.W2),
                           control.ss(w3))
    return gen, w3


@dataclass(frozen=True, eq=False)
class RobustVerification:
    """Table 3.1 figures over the cable-parameter box: worst case of each line."""

    samples: int
    stable: int
    worst: tuple[Check, ...]

    @property
    def passed(self) -> bool:
        """Every sampled plant stable and every worst-case figure within its requirement."""
        return self.stable == self.samples and all(c.passed for c in self.worst)

    def table(self) -> str:
        """Worst case over the box, one line per requirement."""
        rows = [f"worst case over {self.samples} cable parameter sets (Table A.2 box), "
                f"{self.stable} stable"]
        rows += [f"  {c.name:16s} {c.required:10.4g} {c.achieved:10.4g} {c.unit:>5s}  "
                 f"{'yes' if c.passed else 'NO'}" for c in self.worst]
        return "\n".join(rows)

    def to_json(self) -> dict:
        """{samples, stable, worst: {name: {required, achieved, unit, pass}}}."""
        return {"samples": self.samples, "stable": self.stable,
                "worst": {c.name: {"required": c.required, "achieved": c.achieved,
                                   "unit": c.unit, "pass": c.passed} for c in self.worst}}


def verify_robust(controller, robot: Robot | str, joint: int, req: Requirements,
                  n_random: int = 0) -> RobustVerification:
    """:func:`verify` on the real plant of every parameter set of the cable-parameter box
    (16 corners and the centre, plus ``n_random`` interior points): the number of stable
    loops and the worst figure of each Table 3.1 line."""
    from .uncertainty import parameter_box

    box = parameter_box(robot, n_random=n_random)
    results = [verify(controller, joint_plants(r, joint).loop, req) for r in box]
    stable = [v for v in results if v.stable]
    worst = []
    if stable:
        for i, c in enumerate(stable[0].checks):
            vals = [v.checks[i].achieved for v in stable]
            val = float(np.nanmax(vals)) if not np.any(np.isnan(vals)) else float("nan")
            worst.append(Check(c.name, c.required, val, c.unit,
                               bool(np.isfinite(val) and val <= c.required)))
    return RobustVerification(samples=len(box), stable=len(stable), worst=tuple(worst))


def design_inner_loop(robot: Robot | str = "planar6_ansaldo", joint: int = 5, *,
                      requirements: Requirements | None = None, weights_kind: str = "derived",
                      cutoff: float = 500.0, backoff: float = 1.01,
                      robust: bool = True, method: str = "auto") -> InnerLoopDesign:
    """Design and verify the inner force controller of one joint.

    Parameters
    ----------
    robot, joint : the parameter set and the joint (1-based; joints 5, 6 of the prototype)
    requirements : Table 3.1 (default) or the designer's
    weights_kind : ``"derived"`` (from the requirements) or ``"paper"`` (B.5-B.10 printed)
    cutoff : modes of the controller above this frequency [rad/s] are residualised
    backoff : gamma back-off for the controller reconstruction (see :func:`hinf.hinf_lmi`)
    robust : also verify the reduced controller over the cable-parameter box
    method : H-infinity path, ``"auto"``, ``"lmi"`` or ``"riccati"`` (see
        :func:`hinf.hinf_syn`); the result's ``synthesis.method`` says which produced it.
        The generalised plant has the nominal plant's integrator (B.4) on the axis and not
        reached by r, so the Riccati path works on it with a small input disturbance added
        (:func:`hinf.hinf_riccati`); every level is verified on the plant itself.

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
    paper = weights_kind == "paper"
    w3, w3_note = (w.W_T, "W3 = B.8 as printed") if paper else third_weight(w, unc)
    gen, _ = generalised_plant(nom, w, unc, paper=paper)
    syn = hinf_syn(gen, nmeas=1, ncon=1, backoff=backoff, method=method)
    full = syn.controller
    reduced, red_note = least_order(reduce_fast_modes(full, cutoff), plants.loop, req)
    int_note = "no integrator restored (printed weights)"
    if not paper:
        eps = float(np.min(np.abs(control.ss(w.W1).poles())))
        candidate, int_note = restore_integrator(reduced, eps)
        if verify(candidate, plants.loop, req).passed or not verify(
                reduced, plants.loop, req).passed:
            reduced = candidate
        else:
            int_note += " -- not kept: the requirements were no longer met"
            int_note = int_note.replace("moved to the origin", "would move to the origin")
    v_full = verify(full, plants.loop, req)
    v_red = verify(reduced, plants.loop, req)
    v_rob = verify_robust(reduced, robot, joint, req) if robust else None
    notes = (*w.notes, w3_note, f"reduction: fast modes above {cutoff:g} rad/s "
             f"residualised, then {red_note}; {int_note}",
             f"gamma achieved {syn.gamma_achieved:.4g} by the {syn.method} path "
             f"(LMI level {syn.gamma_lmi:.4g}, Riccati {syn.gamma_riccati:.4g}; "
             f"{syn.status}): {syn.detail}")
    return InnerLoopDesign(joint=joint, plants=plants, nominal=nom, uncertainty=unc,
                           weights=w, W3=w3, synthesis=syn, full=full, reduced=reduced,
                           verification_full=v_full, verification_reduced=v_red,
                           weights_kind=weights_kind, time_s=time.perf_counter() - t0,
                           robust=v_rob, notes=notes)


__all__ = ["Check", "InnerLoopDesign", "RobustVerification", "SynthesisError", "Verification",
           "design_inner_loop", "least_order", "reduce_fast_modes", "restore_integrator",
           "step_metrics", "third_weight", "verify", "verify_robust"]
