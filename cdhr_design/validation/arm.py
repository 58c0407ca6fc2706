"""The whole-arm cascade design, end to end: per-joint LMI designs (chapter 3) as the
start, the coupled arm linearised at the design poses crossed with the ends of the
cable-damping range (:mod:`.coupled`), the decentralised inner loops tuned on all of them
at once (:func:`~cdhr_design.synthesis.arm.optimise_arm`), and the verification that the
arm design needs: per joint Table 3.1 on its own plant, per model the coupled closed
loop's least damping and the stable range of a common inner-gain scale.

This module lives with the validator because it chains the synthesis (below it) with the
validator's linearisation (beside it); the synthesis itself takes the linearisation as
data.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..params import Robot, load_robot
from ..results import Result, Status
from ..synthesis.arm import ArmDesign, least_damping, optimise_arm, requirement_table
from ..synthesis.requirements import Requirements
from .coupled import CoupledModels, coupled_models
from .design import (
    CascadeDesign,
    InnerController,
    ValidationError,
    joint_numbers,
    synthesised_design,
)
from .stability import GainMargin, stable_interval

__all__ = ["ArmDesignResult", "CoupledVerification", "arm_design", "damping_range_of",
           "coupled_gain_margin", "coupled_verification", "design_poses", "read_poses"]

#: acceptance of the coupled closed loop: least damping ratio and common inner-gain scale
DAMPING_REQUIRED = 0.01
SCALE_REQUIRED = 1.5


def damping_range_of(robot: Robot) -> tuple[float, float]:
    """The range of the cables' structural damping tau_d [s] a design must hold over: the
    interval of the robot's parameter set (``[material] damping_time_min_s`` ..
    ``damping_time_max_s``: 95 % when identified; the built-in Zylon set assumes
    5e-4..1e-2 s, since no data supports one value)."""
    return robot.cable_material.damping_interval


def design_poses(path_poses=None, q_min=None, q_max=None, n_grid: int = 8,
                 seed: int = 0) -> np.ndarray:
    """The design poses: the task's (``path_poses``, (K, n) [rad]) and ``n_grid`` poses
    spread over the joint limits [rad] (scrambled Halton points, ``seed``); either part
    may be absent."""
    parts = []
    if path_poses is not None:
        parts.append(np.atleast_2d(np.asarray(path_poses, float)))
    if n_grid and q_min is not None and q_max is not None:
        from scipy.stats import qmc

        lo, hi = np.asarray(q_min, float), np.asarray(q_max, float)
        u = qmc.Halton(d=lo.size, scramble=True, seed=seed).random(int(n_grid))
        parts.append(lo + u * (hi - lo))
    if not parts:
        raise ValidationError("design_poses: no poses (give the path's or the joint limits)")
    return np.vstack(parts)


def read_poses(path, n: int) -> np.ndarray:
    """Poses from a CSV file: header ``q1,...,qn``, one pose per row, joint angles [rad].

    Raises
    ------
    ParameterError
        One line naming the file, and the row or column that is wrong.
    """
    import csv
    from pathlib import Path

    from ..params import ParameterError

    p = Path(path)
    want = [f"q{i + 1}" for i in range(n)]
    from ..fileio import read_text

    text = read_text(p, ParameterError, "CSV")
    rows = [r for r in csv.reader(text.splitlines()) if r and any(c.strip() for c in r)]
    if not rows:
        raise ParameterError(f"{p}: empty; expected the header {','.join(want)} and one "
                             "pose per row [rad]")
    head = [c.strip() for c in rows[0]]
    if head != want:
        raise ParameterError(f"{p}: header {','.join(head)!r}; expected {','.join(want)} "
                             f"(one column per joint of the {n}-joint robot, radians)")
    out = []
    for k, row in enumerate(rows[1:], start=2):
        if len(row) != n:
            raise ParameterError(f"{p}: row {k} has {len(row)} values, expected {n}")
        try:
            vals = [float(c) for c in row]
        except ValueError:
            raise ParameterError(f"{p}: row {k}: expected numbers (joint angles in rad), "
                                 f"got {','.join(row)!r}") from None
        bad = [want[i] for i, v in enumerate(vals) if not (np.isfinite(v) and abs(v) <= 2 * np.pi)]
        if bad:
            raise ParameterError(f"{p}: row {k}, column {bad[0]}: expected a finite angle "
                                 "within +-2 pi rad")
        out.append(vals)
    if not out:
        raise ParameterError(f"{p}: no poses after the header")
    return np.array(out)


def coupled_gain_margin(models: CoupledModels, inner, scale_max: float = 4.0,
                        points: int = 40) -> GainMargin:
    """The stable range of a common scale k of the inner controllers' outputs on each
    coupled model (as :func:`~.stability.inner_gain_margin` on the period map): the
    closed-loop matrix is affine in k, searched on ``points`` values in
    (0, ``scale_max``] (an interval narrower than the step can be missed) and the ends
    refined by bisection to 1e-4."""
    lower, upper = [], []
    for m in models:
        m1 = m.closed_loop(inner)
        m2 = m.closed_loop([(c.A, c.B, 2 * c.C, 2 * c.D) if isinstance(c, InnerController)
                            else (c[0], c[1], 2 * c[2], 2 * c[3]) for c in inner])
        lo, hi = stable_interval(m1, m2 - m1, scale_max, points)
        lower.append(lo)
        upper.append(hi)
    return GainMargin(poses=np.array([m.q for m in models]), lower=np.array(lower),
                      upper=np.array(upper), scale_max=float(scale_max))


@dataclass(frozen=True, eq=False)
class CoupledVerification(Result):
    """A design's coupled closed loop on a set of models: per model the least damping
    ratio and the stable range of the common inner-gain scale, against the acceptance.

    Attributes
    ----------
    labels : per model, which one
    damping : (M,) least damping ratio of the oscillatory modes [-] (-1: a real mode
        outside the unit circle)
    margin : the stable inner-gain scales per model (None: not computed)
    damping_required, scale_required : the acceptance [-]
    """

    labels: tuple[str, ...]
    damping: np.ndarray
    margin: GainMargin | None
    damping_required: float = DAMPING_REQUIRED
    scale_required: float = SCALE_REQUIRED

    @property
    def failing(self) -> tuple[str, ...]:
        """What is not met, one phrase each."""
        out = []
        k = int(np.argmin(self.damping))
        if self.damping[k] < self.damping_required:
            out.append(f"coupled damping {self.damping[k]:+.4f} at {self.labels[k]} "
                       f"(required {self.damping_required:g})")
        if self.margin is not None:
            lo, hi = self.margin.interval
            if not (lo < 1.0 <= hi and hi >= self.scale_required):
                out.append(f"common inner-gain scale stable only in {lo:.3g}-{hi:.3g} at "
                           f"every model (required 1 to {self.scale_required:g})")
        return tuple(out)

    @property
    def stable_fraction(self) -> float:
        """Share of the models whose closed loop is stable (least damping > 0) [-]."""
        return float(np.mean(self.damping > 0))

    @property
    def status(self) -> Status:
        """``PASSED`` when the least damping and the gain-scale range are met at every
        model, else ``FAILED``."""
        return Status.FAILED if self.failing else Status.PASSED

    def table(self) -> str:
        """Per model its least damping and stable scales, then the verdict."""
        rows = [f"{'model':44s} {'least damping':>13s} {'stable scales':>15s}"]
        for k, label in enumerate(self.labels):
            scales = ("-" if self.margin is None else
                      f"{self.margin.lower[k]:6.3g}-{self.margin.upper[k]:<8.3g}")
            rows.append(f"{label:44s} {self.damping[k]:+13.4f} {scales:>15s}")
        rows.append(f"required: least damping {self.damping_required:g}, stable scales 1 to "
                    f"{self.scale_required:g}; stable models "
                    f"{100 * self.stable_fraction:.0f} %")
        rows.append("PASSED" if self.passed else "NOT MET: " + "; ".join(self.failing))
        return "\n".join(rows)

    def to_dict(self) -> dict:
        """Verdict, acceptance and per model the least damping and stable scales [-]."""
        out = {"status": self.status.value, "passed": self.passed,
               "failing": list(self.failing), "damping_required": self.damping_required,
               "scale_required": self.scale_required,
               "least_damping": float(np.min(self.damping)),
               "stable_fraction": self.stable_fraction,
               "models": [{"model": label, "least_damping": float(self.damping[k])}
                          for k, label in enumerate(self.labels)]}
        if self.margin is not None:
            out["stable_inner_gain_scales"] = list(self.margin.interval)
            for k, row in enumerate(out["models"]):
                row["stable_inner_gain_scales"] = [float(self.margin.lower[k]),
                                                   float(self.margin.upper[k])]
        return out

    def plot(self, path=None, **kw):
        """Least damping and stable inner-gain scales per model
        (:func:`~cdhr_design.plotting.arm.plot_coupled_verification`)."""
        from ..plotting.arm import plot_coupled_verification

        return plot_coupled_verification(self, path, **kw)


def coupled_verification(design: CascadeDesign, models: CoupledModels, labels=None, *,
                         damping_required: float = DAMPING_REQUIRED,
                         scale_required: float = SCALE_REQUIRED,
                         gain_margin: bool = True) -> CoupledVerification:
    """The coupled closed loop of ``design``'s inner controllers on every model (and, with
    ``gain_margin``, the stable range of the common inner-gain scale on each: the costly
    part, about 40 eigenvalue problems a model).

    Raises
    ------
    ValidationError
        If the models were linearised for another control law (outer gains, reading,
        feed-forward, pulleys): the inner controllers are all that may differ.
    """
    from .coupled import law_key

    key = law_key(design)
    if any(m.law and m.law != key for m in models):
        raise ValidationError("coupled_verification: the models were linearised for another "
                              "outer law (gains, reading, feed-forward or pulleys) than the "
                              "design's; build them with coupled_models(design, ...)")

    labels = tuple(labels) if labels is not None else tuple(
        f"tau_d {m.cable_damping_time:g} s, q = [{', '.join(f'{v:.2f}' for v in m.q)}]"
        for m in models)
    dt = 1.0 / design.rate
    damping = np.array([least_damping(m.closed_loop(design.inner), dt) for m in models])
    margin = coupled_gain_margin(models, design.inner) if gain_margin else None
    return CoupledVerification(labels=labels, damping=damping, margin=margin,
                               damping_required=damping_required,
                               scale_required=scale_required)


@dataclass(frozen=True, eq=False)
class ArmDesignResult(Result):
    """Result of :func:`arm_design`.

    Attributes
    ----------
    design : the cascade with the arm-tuned inner loops (what ``cdhr validate`` runs)
    per_joint : the cascade of the per-joint designs (chapter 3) it started from
    synthesis : the optimiser's result (Table 3.1 per joint, margins per model)
    poses : (K, n) design poses [rad]
    damping_range : (low, high) tau_d [s] of the plant models
    coupled, coupled_per_joint : the coupled closed loop of the arm design and of the
        per-joint start on every model (order: tau_d x poses)
    time_s : wall time [s]
    check : (check poses (K, n) [rad], least damping per check model (tau_d x poses))
        of the final design, or None when no joint limits were given
    """

    design: CascadeDesign
    per_joint: CascadeDesign
    synthesis: ArmDesign
    poses: np.ndarray
    damping_range: tuple[float, float]
    coupled: CoupledVerification
    coupled_per_joint: CoupledVerification
    time_s: float = 0.0
    check: tuple | None = None

    @property
    def labels(self) -> tuple[str, ...]:
        """Per model, "tau_d ... s, pose k"."""
        return self.coupled.labels

    @property
    def margin(self) -> GainMargin:
        """Stable inner-gain scales of the arm design per model."""
        return self.coupled.margin

    @property
    def margin_per_joint(self) -> GainMargin:
        """Stable inner-gain scales of the per-joint start per model."""
        return self.coupled_per_joint.margin

    @property
    def damping_required(self) -> float:
        """Least damping required [-]."""
        return self.coupled.damping_required

    @property
    def scale_required(self) -> float:
        """Common inner-gain scale that must still be stable [-]."""
        return self.coupled.scale_required

    @property
    def failing(self) -> tuple[str, ...]:
        """What is not met, one phrase each (empty: the design passes)."""
        out = []
        nums = joint_numbers(self.design.robot)
        for j, v in zip(nums, self.synthesis.verification, strict=True):
            if not v.stable:
                out.append(f"J{j} unstable on its own plant")
                continue
            out += [f"J{j} {c.name} {c.achieved:.4g} {c.unit} (required {c.required:.4g})"
                    for c in v.checks if not c.passed]
        out += list(self.coupled.failing)
        if self.check is not None and np.min(self.check[1]) < self.damping_required:
            out.append(f"coupled damping {np.min(self.check[1]):+.4f} at a check pose "
                       f"between the design poses (required {self.damping_required:g})")
        return tuple(out)

    @property
    def status(self) -> Status:
        """``PASSED`` when Table 3.1 holds on every joint and the coupled targets at every
        model (nothing :attr:`failing`), else ``FAILED``."""
        return Status.FAILED if self.failing else Status.PASSED

    def table(self) -> str:
        """The verification: Table 3.1 per joint, then the coupled loop per model."""
        nums = joint_numbers(self.design.robot)
        syn = self.synthesis
        rows = ["Table 3.1 per joint on its held-joint plant (! = not met):",
                requirement_table(syn, nums), "",
                f"coupled closed loop, {len(self.labels)} models (poses x tau_d "
                f"{self.damping_range[0]:g}-{self.damping_range[1]:g} s):",
                f"{'model':28s} {'least damping':>13s} {'stable scales':>15s}   "
                f"{'per-joint design':>22s}"]
        for k, label in enumerate(self.labels):
            pj = self.coupled_per_joint
            rows.append(f"{label:28s} {self.coupled.damping[k]:13.4f} "
                        f"{self.margin.lower[k]:6.3g}-{self.margin.upper[k]:<8.3g} "
                        f"{pj.damping[k]:+9.4f} {pj.margin.lower[k]:5.3g}-"
                        f"{pj.margin.upper[k]:<5.3g}")
        lo, hi = self.margin.interval
        plo, phi = self.margin_per_joint.interval
        rows += ["", f"least damping {self.coupled.damping.min():.4f} (required "
                 f"{self.damping_required:g}); common inner-gain scale stable at every model "
                 f"for {lo:.3g}-{hi:.3g} (required up to {self.scale_required:g})",
                 f"per-joint design (start): least damping "
                 f"{self.coupled_per_joint.damping.min():+.4f}, stable scales "
                 f"{plo:.3g}-{phi:.3g}",
                 *([] if self.check is None else [
                     f"check poses between the design poses: {len(self.check[0])} x "
                     f"{len(self.check[1]) // max(len(self.check[0]), 1)} tau_d, least "
                     f"damping {np.min(self.check[1]):.4f}"]),
                 f"optimiser: {syn.detail}; {syn.time_s:.1f} s",
                 "PASSED" if self.passed else "NOT MET: " + "; ".join(self.failing)]
        return "\n".join(rows)

    def to_dict(self) -> dict:
        """The design (continuous and discrete controllers, outer gains) and its
        verification as JSON-ready data (SI units; the controllers map force error [N] to
        command [per mille])."""
        import control

        from ..synthesis.export import state_space_json

        nums = joint_numbers(self.design.robot)
        inner = []
        for j, k, c, v in zip(nums, self.synthesis.controllers, self.design.inner,
                              self.synthesis.verification, strict=True):
            disc = control.ss(c.A, c.B, c.C, c.D, c.dt)
            inner.append({"joint": j, "continuous": state_space_json(k),
                          "discrete": state_space_json(disc),
                          "table_3_1": v.to_dict(), "stable_on_own_plant": v.stable})
        lo, hi = self.margin.interval
        return {
            "kind": "cdhr arm design", "status": self.status.value,
            "robot": self.design.robot.name,
            "rate_Hz": self.design.rate,
            "inner": inner,
            "outer": {"reading": self.design.outer_reading,
                      "K_P": self.design.outer.K_P.tolist(),
                      "K_D": self.design.outer.K_D.tolist(),
                      "units": ("K_P [N/rad], K_D [N s/m] (eq. (3.16) as printed)"
                                if self.design.outer_reading == "cable" else
                                "K_P [N m/rad], K_D [N m s/rad]")},
            "feedforward": {"friction": self.design.friction_feedforward,
                            "velocity": self.design.velocity_feedforward,
                            "sliding_cables": self.design.bushing_feedforward,
                            "gravity_compensation": self.design.gravity_compensation},
            "poses_rad": self.poses.tolist(),
            "cable_damping_range_s": list(self.damping_range),
            "verification": {
                "passed": self.passed, "failing": list(self.failing),
                "status": self.synthesis.outcome,
                "least_damping": float(self.coupled.damping.min()),
                "damping_required": self.damping_required,
                "stable_inner_gain_scales": [lo, hi],
                "scale_required": self.scale_required,
                "table_3_1_relaxation": self.synthesis.relaxation,
                "models": [{"model": label, "least_damping": float(self.coupled.damping[k]),
                            "frequency_Hz": m.frequency_hz,
                            "stable_inner_gain_scales": [float(self.margin.lower[k]),
                                                         float(self.margin.upper[k])]}
                           for k, (label, m) in enumerate(zip(self.labels,
                                                              self.synthesis.margins,
                                                              strict=True))],
                "per_joint_start": {
                    "least_damping": float(self.coupled_per_joint.damping.min()),
                    "stable_inner_gain_scales": list(self.margin_per_joint.interval),
                    "failing": list(self.coupled_per_joint.failing)}},
            "check": None if self.check is None else {
                "poses": len(self.check[0]), "least_damping": float(np.min(self.check[1]))},
            "optimiser": self.synthesis.detail, "time_s": self.time_s}

    def plot(self, path=None, **kw):
        """Least damping and stable inner-gain scales per model, arm design against the
        per-joint start (:func:`~cdhr_design.plotting.arm.plot_arm_design`)."""
        from ..plotting.arm import plot_arm_design

        return plot_arm_design(self, path, **kw)


def arm_design(robot: Robot | str, poses, *, damping_range=None,
               requirements: Requirements | None = None, kp: float | None = None,
               kd: float | None = None, synthesis: str = "riccati", max_iter: int = 40,
               per_joint: CascadeDesign | None = None, q_limits=None, n_check: int = 32,
               refine_rounds: int = 2, progress=None,
               designs: dict | None = None) -> ArmDesignResult:
    """Design the six (n) decentralised inner loops for the coupled arm.

    Parameters
    ----------
    robot : parameter set (or built-in name)
    poses : (K, n) design poses [rad] (:func:`design_poses`)
    damping_range : (low, high) cable structural damping tau_d [s]; both ends are models
        (default :func:`damping_range_of` the robot)
    requirements : Table 3.1 (default)
    kp, kd : outer gains in 3.16's printed reading [N/rad, N s/m]; default
        :func:`~cdhr_design.synthesis.outer.outer_gains` for the validator's default
        requirements (K_P = 2 x 10 N / 2e-3 rad = 1e4 N/rad, K_D = sqrt(2 K_P)); B.13 as
        printed is 225, 21.21
    synthesis : H-infinity path of the per-joint starting designs (the certified Riccati
        path by default: the start only, the optimiser reshapes it)
    max_iter : optimiser iterations
    per_joint : the per-joint cascade to start from (default: synthesised here)
    q_limits : (q_min, q_max) joint limits [rad]; with them the design is checked on
        ``n_check`` further poses spread over the limits (scrambled Halton, another
        sequence than :func:`design_poses`'), and up to ``refine_rounds`` times the (at
        most 4) worst check poses below the damping target join the design poses and the
        optimisation continues from its last result: the design poses are a sample, the
        check poses test what lies between them
    progress : optional ``progress(message)`` callable
    designs : per-joint designs (joint number ->
        :class:`~cdhr_design.synthesis.inner.InnerLoopDesign`, for ``requirements``)
        reused instead of synthesised again; missing joints are synthesised

    Returns
    -------
    ArmDesignResult
    """
    from ..synthesis.inner import design_inner_loop

    t0 = time.perf_counter()
    say = progress or (lambda msg: None)
    robot = load_robot(robot) if isinstance(robot, str) else robot
    req = requirements or Requirements()
    poses = np.atleast_2d(np.asarray(poses, float))
    lo, hi = (float(v) for v in (damping_range_of(robot) if damping_range is None
                                 else damping_range))
    if not (0 <= lo <= hi):
        raise ValidationError(f"damping range: expected 0 <= low <= high [s], got {lo:g}, "
                              f"{hi:g}")
    nums = joint_numbers(robot)
    say(f"per-joint designs of {', '.join(f'J{j}' for j in nums)} (chapter 3) ...")
    designs = {j: (designs or {}).get(j) or design_inner_loop(
        robot, j, requirements=req, robust=False, method=synthesis) for j in nums}
    if kp is None or kd is None:
        from ..synthesis.outer import outer_gains
        from .validator import ValidationRequirements

        vr = ValidationRequirements()
        rule = outer_gains(robot.n_joints, vr.force_error_constant_N,
                           vr.position_error_constant_rad)
        kp = rule.K_P[0, 0] if kp is None else kp
        kd = rule.K_D[0, 0] if kd is None else kd
    start = per_joint or synthesised_design(robot, kp=kp, kd=kd, designs=designs)
    taus = (lo,) if hi == lo else (lo, hi)
    say(f"coupled arm linearised at {len(poses)} poses x {len(taus)} cable dampings ...")
    models = coupled_models(start, poses, cable_damping_times=taus)
    labels = tuple(f"tau_d {t:g} s, pose {k + 1}" for t in taus for k in range(len(poses)))

    def report(it, total, relax, zeta):
        say(f"  iteration {it}/{total}: Table 3.1 relaxation {relax:+.3f}, least coupled "
            f"damping {zeta:+.4f}")

    plants = [designs[j].plants.loop for j in nums]
    syn = optimise_arm([designs[j].reduced for j in nums], plants, models.models,
                       requirements=req, rate=start.rate, max_iter=max_iter,
                       labels=labels, progress=report)
    check = None
    if q_limits is not None and n_check > 0:
        from scipy.stats import qmc

        q_lo, q_hi = (np.asarray(v, float) for v in q_limits)
        u = qmc.Halton(d=q_lo.size, scramble=True, seed=12345).random(int(n_check))
        check_poses = q_lo + u * (q_hi - q_lo)
        say(f"checking {len(check_poses)} poses between the design poses ...")
        check_models = coupled_models(start, check_poses, cable_damping_times=taus)
        for _round in range(int(refine_rounds) + 1):
            inner = [(a, b, c, d) for a, b, c, d in syn.discrete]
            zeta = np.array([least_damping(m.closed_loop(inner), 1.0 / start.rate)
                             for m in check_models])
            bad = np.flatnonzero(zeta < syn.damping_required)
            say(f"  check poses: least damping {zeta.min():+.4f}; {bad.size} below the "
                f"target {syn.damping_required:g}")
            if bad.size == 0 or _round == refine_rounds:
                break
            worst = bad[np.argsort(zeta[bad])][:4]
            add = np.unique(np.array([check_models.models[k].q for k in worst]), axis=0)
            poses = np.vstack([poses, add])
            new = coupled_models(start, add, cable_damping_times=taus)
            # keep the tau_d x poses order of the labels
            per_tau = len(models.models) // len(taus)
            merged = []
            for t_idx in range(len(taus)):
                merged += list(models.models[t_idx * per_tau:(t_idx + 1) * per_tau])
                merged += list(new.models[t_idx * len(add):(t_idx + 1) * len(add)])
            models = CoupledModels(tuple(merged))
            labels = tuple(f"tau_d {t:g} s, pose {k + 1}" for t in taus
                           for k in range(len(poses)))
            say(f"refining with {len(add)} more design poses ({len(poses)} in all) ...")
            syn = optimise_arm(list(syn.controllers), plants, models.models,
                               requirements=req, rate=start.rate, max_iter=max_iter,
                               labels=labels, progress=report, extra_blocks=0)
        check = (check_poses, zeta)
    inner = tuple(InnerController(j, *d, 1.0 / start.rate, source=f"arm design J{j}")
                  for j, d in zip(nums, syn.discrete, strict=True))
    design = start.with_(inner=inner)
    say("verifying the coupled closed loop of both designs ...")
    return ArmDesignResult(design=design, per_joint=start, synthesis=syn, poses=poses,
                           damping_range=(lo, hi), check=check,
                           coupled=coupled_verification(design, models, labels),
                           coupled_per_joint=coupled_verification(start, models, labels),
                           time_s=time.perf_counter() - t0)
