"""Inner force loop of one joint: weighted plant of Fig. 3.4, H-infinity synthesis,
reduction, verification (:func:`design_inner_loop`, :class:`InnerLoopDesign`).

Pipeline for one joint: plants from the models (:mod:`~.plant`), nominal plant (B.3/B.4),
uncertainty weight W_u eq. (3.13), weights from the requirements (or B.7-B.10 as printed),
W3 = max(|W_T|, |W_u|) on the shaped band (:func:`third_weight`), the weighted
mixed-sensitivity plant [W1 S; W2 G_c S; W3 T] (:func:`mixed_sensitivity_plant`,
python-control ``augw``), H-infinity synthesis (:func:`~.hinf.hinf_syn`: the LMI and, on
the input-regularised plant, the certified Riccati path, the better verified one kept),
reduction of the controller by removing its fast modes (DC gain matched, as "the
simplification of the high-frequency poles" of appendix B) and then balanced truncation to
the least order that still meets the requirements and the restoration of the integrator
that W1's near-integrator stands for (:mod:`~.reduction`), and verification of every
Table 3.1 requirement on the *real* plant G_p G_a (:mod:`~.verification`).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import control
import numpy as np

from ..errors import InputError
from ..params import Robot, load_robot
from ..results import Result, Status
from .export import state_space_json
from .hinf import HinfResult, hinf_syn
from .plant import JointPlants, NominalPlants, joint_plants, nominal
from .reduction import least_order, reduce_fast_modes, restore_integrator
from .requirements import Requirements, Weights, paper_weights, weights
from .uncertainty import UncertaintyWeight, fit_weight, uncertainty_weight
from .verification import (
    RobustVerification,
    Verification,
    step_metrics,
    verify,
    verify_robust,
)

__all__ = ["InnerLoopDesign", "RobustVerification", "Verification", "design_inner_loop",
           "least_order", "mixed_sensitivity_plant", "reduce_fast_modes",
           "restore_integrator", "step_metrics", "third_weight", "verify", "verify_robust"]


@dataclass(frozen=True, eq=False)
class InnerLoopDesign(Result):
    """Result of :func:`design_inner_loop`.

    Attributes
    ----------
    joint : int
        The joint (1-based number as in the parameter set).
    plants, nominal : JointPlants, NominalPlants
        The real plants and the nominal ones (B.3/B.4) the weights were built on.
    uncertainty : UncertaintyWeight
        W_u eq. (3.13).
    weights : Weights
        W1, W2, W_T.
    W3 : control.TransferFunction
        The third weight used (:func:`third_weight`).
    synthesis : HinfResult
        The H-infinity synthesis (its ``method`` says which path produced the controller).
    full, reduced : control.StateSpace
        The full-order and the reduced controller, force error [N] -> command [per mille].
    verification_full, verification_reduced : Verification
        Table 3.1 on the real plant with each.
    weights_kind : str
        ``"derived"`` or ``"paper"``.
    time_s : float
        Wall time of the design, s.
    robust : RobustVerification or None
        The reduced controller over the cable-parameter box, when checked.
    notes : tuple of str
        How each choice was made (weights, W3, reduction, synthesis).
    """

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
    def status(self) -> Status:
        """``PASSED`` when :attr:`passed`, else ``FAILED``."""
        ok = (self.verification_full.passed and self.verification_reduced.passed
              and (self.robust is None or self.robust.passed))
        return Status.PASSED if ok else Status.FAILED

    @property
    def passed(self) -> bool:
        """Full and reduced controllers meet Table 3.1 on the real plant (and over the
        parameter box when checked)."""
        return self.status.ok

    def table(self) -> str:
        """The level, the controller orders and Table 3.1 with each controller (and over
        the parameter box when checked)."""
        rows = [f"joint {self.joint}: gamma achieved {self.synthesis.gamma_achieved:.4g}, "
                f"controller {self.full.nstates} states, reduced to {self.reduced.nstates}",
                "full controller on the real plant:", self.verification_full.table(),
                "reduced controller on the real plant:", self.verification_reduced.table()]
        if self.robust is not None:
            rows.append(self.robust.table())
        return "\n".join(rows)

    def to_dict(self) -> dict[str, Any]:
        """The design as JSON-ready data: ``joint, weights, gamma_achieved, gamma_lmi,
        gamma_riccati, method, status, solver_status, full, reduced`` (controllers as
        ``{A, B, C, D}``), ``torque_command_unit, verification`` (reduced controller),
        ``verification_full, parameter_box`` (``None`` when not checked), ``passed,
        notes``."""
        syn = self.synthesis
        return {"joint": self.joint, "weights": self.weights_kind,
                "gamma_achieved": syn.gamma_achieved, "gamma_lmi": syn.gamma_lmi,
                "gamma_riccati": syn.gamma_riccati, "method": syn.method,
                "status": self.status.value, "solver_status": syn.solver_status,
                "full": state_space_json(self.full),
                "reduced": state_space_json(self.reduced),
                "torque_command_unit": "per mille of the rated torque k_m i_n",
                "verification": self.verification_reduced.to_dict(),
                "verification_full": self.verification_full.to_dict(),
                "parameter_box": self.robust.to_dict() if self.robust else None,
                "passed": self.passed, "notes": list(self.notes)}

    def plot(self, path: str | Path | None = None, reference=None,
             reference_label: str = "reference") -> Any:
        """Frequency-domain performance (Figs. 3.9f, B.2) and the step response on the real
        plant (Fig. 3.9a), a ``reference`` controller dashed
        (:func:`~cdhr_design.plotting.synthesis.plot_inner_loop`).

        With ``path`` (a directory) the two figures are written there and their paths
        returned; without, the two matplotlib figures are returned.
        """
        from ..plotting.synthesis import inner_loop_figures, plot_inner_loop

        if path is None:
            return inner_loop_figures(self, reference, reference_label)
        return plot_inner_loop(self, path, reference, reference_label)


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


def mixed_sensitivity_plant(nom: NominalPlants, w: Weights, unc: UncertaintyWeight | None,
                            paper: bool = False
                            ) -> tuple[control.StateSpace, control.TransferFunction]:
    """Weighted mixed-sensitivity plant of Fig. 3.4 for the inner loop, ``[W1 S; W2 K S;
    W3 T]`` of eq. (3.5), with W3 from :func:`third_weight` (eq. (B.8) as printed when
    ``paper``).

    Inputs ``[r; u]`` (reference [N], command [per mille]), outputs
    ``[W1 e; W2 u; W3 y; e]`` with ``e = r - P_n u`` [N] (python-control ``augw``; the
    generalized plant of :func:`~.hinf.hinf_syn` with one measurement and one control).

    Returns
    -------
    (control.StateSpace, control.TransferFunction)
        The plant and the W3 used.
    """
    w3 = w.W_T if paper else third_weight(w, unc)[0]
    with warnings.catch_warnings():       # python-control's augw uses its own connect()
        warnings.filterwarnings("ignore", category=FutureWarning)
        gen = control.augw(control.ss(nom.loop), control.ss(w.W1), control.ss(w.W2),
                           control.ss(w3))
    return gen, w3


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
        The generalised plant has the nominal plant's integrator eq. (B.4) on the axis and not
        reached by r, so the Riccati path works on it with a small input disturbance added
        (:func:`hinf.hinf_riccati`); every level is verified on the plant itself.

    Raises
    ------
    InputError
        An unknown ``weights_kind`` or ``method``, a joint the robot does not have.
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
        raise InputError(f"weights_kind must be 'derived' or 'paper', got {weights_kind!r}")
    paper = weights_kind == "paper"
    w3, w3_note = (w.W_T, "W3 = B.8 as printed") if paper else third_weight(w, unc)
    gen, _ = mixed_sensitivity_plant(nom, w, unc, paper=paper)
    syn = hinf_syn(gen, nmeas=1, ncon=1, backoff=backoff, method=method)
    full = syn.controller
    eps = None if paper else float(np.min(np.abs(control.ss(w.W1).poles())))
    reduced, red_note = least_order(reduce_fast_modes(full, cutoff), plants.loop, req,
                                    eps=eps)
    int_note = "no integrator restored (printed weights)"
    if not paper:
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
             f"{syn.solver_status}): {syn.detail}")
    return InnerLoopDesign(joint=joint, plants=plants, nominal=nom, uncertainty=unc,
                           weights=w, W3=w3, synthesis=syn, full=full, reduced=reduced,
                           verification_full=v_full, verification_reduced=v_red,
                           weights_kind=weights_kind, time_s=time.perf_counter() - t0,
                           robust=v_rob, notes=notes)
