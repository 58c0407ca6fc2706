"""Sliding-cable friction eq. (5.13) as a feed-forward of the chapter 3 cascade on a robot
with bushings (section 6.2: "test the control algorithm of chapter 3 including the
friction model of sliding cables as feedforward term"), through the validator.

The plant is the validator's model with the sliding-cable friction of eq. (5.13) in its
passive reading (:func:`~cdhr_design.validation.validator.plant_model` with ``bushing``:
one bushing per cable at the joint it drives, the set's ``[bushing_friction]``); the
design runs on it without and with its force-reference feed-forward of the same law at
the reference angle and sliding velocity
(:attr:`~cdhr_design.validation.design.CascadeDesign.bushing_feedforward`), and for
reference on the plant without the friction.  The figures are the validator's: the joint
tracking error q_d - q and the force-loop error dF_ref - dF per joint and phase.

Robustness: the feed-forward keeps the nominal coefficients while the plant's are drawn

- uniformly and independently within the identified 95 % intervals (Table 5.3's
  half-widths, :data:`~cdhr_design.analysis.gear_joint.PUBLISHED`), ``samples`` draws;
- scaled as a whole by ``scales`` (ASSUMED: the bench's coefficients transferred to
  another joint are known far less well than their fit intervals say; +-30 % by
  default).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..errors import InputError
from ..params import Robot
from ..results import Check, Result, Status
from ..validation.cascade import BAND_FRACTION, sliding_band
from .gear_joint import COEFFS, PUBLISHED

__all__ = ["BAND_FRACTION", "BushingFeedforwardStudy", "FeedforwardRun",
           "bushing_feedforward_study", "perturbed_bushing", "sliding_band"]



def _rms(e: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(e ** 2, axis=0))


@dataclass(frozen=True, eq=False)
class FeedforwardRun:
    """One validator run.

    Attributes
    ----------
    label : plant and controller in words
    report : the :class:`~cdhr_design.validation.validator.ValidationReport`
    """

    label: str
    report: Any

    @property
    def completed(self) -> bool:
        """The simulation reached the end of the move."""
        return self.report.q.size > 0

    def _per_joint(self, reduce, error) -> np.ndarray:
        if not self.completed:
            return np.full(len(self.report.joint_names), np.nan)
        return reduce(error(self.report))

    @property
    def tracking_rms(self) -> np.ndarray:
        """RMS of q_d - q per joint over the run [rad] (NaN when it did not complete)."""
        return self._per_joint(_rms, lambda r: r.q_ref - r.q)

    @property
    def tracking_max(self) -> np.ndarray:
        """max |q_d - q| per joint [rad] (NaN when it did not complete)."""
        return self._per_joint(lambda e: np.max(np.abs(e), axis=0), lambda r: r.q_ref - r.q)

    @property
    def force_rms(self) -> np.ndarray:
        """RMS of dF_ref - dF per joint [N] (NaN when it did not complete)."""
        return self._per_joint(_rms, lambda r: r.dF_ref - r.dF)

    @property
    def tracking_rms_all(self) -> float:
        """RMS of q_d - q over every joint and sample [rad]."""
        return float(np.sqrt(np.mean(self.tracking_rms ** 2)))

    def to_dict(self) -> dict[str, Any]:
        """Label, completion, failing metrics and the per-joint figures [rad, N]."""
        return {"label": self.label, "completed": self.completed,
                "failing": [m.name for m in self.report.failing],
                "n_metrics": len(self.report.metrics),
                "tracking_rms_rad": self.tracking_rms.tolist(),
                "tracking_max_rad": self.tracking_max.tolist(),
                "force_error_rms_N": self.force_rms.tolist()}


@dataclass(frozen=True, eq=False)
class BushingFeedforwardStudy(Result):
    """The cascade on a plant with sliding-cable friction, without and with the eq. (5.13)
    feed-forward (module docstring).

    Attributes
    ----------
    robot : the design's parameter set
    frictionless : the design on the plant without the friction (the reference)
    without, with_ff : on the plant with the friction, without and with the feed-forward
    sweep : per perturbed plant (label, without, with_ff)
    """

    robot: Robot
    frictionless: FeedforwardRun
    without: FeedforwardRun
    with_ff: FeedforwardRun
    sweep: tuple[tuple[str, FeedforwardRun, FeedforwardRun], ...] = ()

    @property
    def ratio(self) -> float:
        """Tracking-error RMS (every joint) without / with the feed-forward [-]."""
        return self.without.tracking_rms_all / self.with_ff.tracking_rms_all

    @property
    def friction_share_removed(self) -> float:
        """Of the tracking-error RMS the friction adds (without minus frictionless), the
        share the feed-forward removes [-] (1: all of it)."""
        added = self.without.tracking_rms_all - self.frictionless.tracking_rms_all
        left = self.with_ff.tracking_rms_all - self.frictionless.tracking_rms_all
        return float(1.0 - left / added) if added > 0 else float("nan")

    @property
    def sweep_ratios(self) -> np.ndarray:
        """The ratio on each perturbed plant [-]."""
        return np.array([w.tracking_rms_all / f.tracking_rms_all for _, w, f in self.sweep])

    @property
    def checks(self) -> tuple[Check, ...]:
        """Every run completed; the feed-forward lowers the tracking error (ratio > 1) on
        the nominal plant and on every perturbed one."""
        runs = [self.frictionless, self.without, self.with_ff] + \
            [r for _, a, b in self.sweep for r in (a, b)]
        out = [Check("runs completed", float(len(runs)),
                     float(sum(r.completed for r in runs)), "-", ">=")]
        out.append(Check("tracking RMS without / with 5.13 feed-forward", 1.0, self.ratio,
                         "-", ">="))
        if self.sweep:
            out.append(Check("same, worst perturbed plant", 1.0,
                             float(np.min(self.sweep_ratios)), "-", ">="))
        return tuple(out)

    @property
    def status(self) -> Status:
        """``PASSED`` when every check is met."""
        return Status.PASSED if all(c.passed for c in self.checks) else Status.FAILED

    def table(self) -> str:
        """Per joint the tracking RMS / max [mrad] and force-loop RMS [N] of the three runs,
        the validator's verdicts, the ratio and the sweep."""
        names = self.without.report.joint_names
        runs = (self.frictionless, self.without, self.with_ff)
        rows = ["sliding-cable friction eq. (5.13) as feed-forward (section 6.2; published: "
                "proposed, no value)",
                f"  {'':28s}" + "".join(f"{r.label[:22]:>24s}" for r in runs)]
        for i, nm in enumerate(names):
            rows.append(f"  {nm + ' e_q RMS / max [mrad]':28s}" + "".join(
                f"{1e3 * r.tracking_rms[i]:>12.3g} /{1e3 * r.tracking_max[i]:>9.3g}"
                for r in runs))
        for i, nm in enumerate(names):
            rows.append(f"  {nm + ' e_dF RMS [N]':28s}" + "".join(
                f"{r.force_rms[i]:>24.3g}" for r in runs))
        rows.append(f"  {'validator metrics over limit':28s}" + "".join(
            f"{len(r.report.failing):>18d} of {len(r.report.metrics):<3d}" for r in runs))
        rows.append(f"  tracking RMS (all joints) {1e3 * self.without.tracking_rms_all:.3g} -> "
                    f"{1e3 * self.with_ff.tracking_rms_all:.3g} mrad (frictionless "
                    f"{1e3 * self.frictionless.tracking_rms_all:.3g} mrad): ratio "
                    f"{self.ratio:.3g}, {100 * self.friction_share_removed:.0f} % of the "
                    "error the friction adds removed")
        for (label, a, b), ratio in zip(self.sweep, self.sweep_ratios, strict=True):
            rows.append(f"    plant {label}: {1e3 * a.tracking_rms_all:.3g} -> "
                        f"{1e3 * b.tracking_rms_all:.3g} mrad, ratio {ratio:.3g}")
        return "\n".join(rows)

    def to_dict(self) -> dict[str, Any]:
        """The runs (:meth:`FeedforwardRun.to_dict`), ratio, share removed, sweep, checks."""
        return {"robot": self.robot.name, "status": self.status.value,
                "frictionless": self.frictionless.to_dict(),
                "without": self.without.to_dict(), "with_feedforward": self.with_ff.to_dict(),
                "ratio": self.ratio, "friction_share_removed": self.friction_share_removed,
                "sweep": [{"plant": lbl, "without": a.to_dict(), "with_feedforward": b.to_dict(),
                           "ratio": float(ratio)}
                          for (lbl, a, b), ratio in zip(self.sweep, self.sweep_ratios,
                                                        strict=True)],
                "checks": {c.name: c.to_dict() for c in self.checks}}

    def plot(self, path=None, **kw):
        """Tracking errors of the three runs per joint
        (:func:`~cdhr_design.plotting.spatial.plot_bushing_feedforward`)."""
        from ..plotting.spatial import plot_bushing_feedforward

        return plot_bushing_feedforward(self, path, **kw)


def perturbed_bushing(robot: Robot, *, draw: np.ndarray | None = None,
                      scale: float = 1.0) -> Robot:
    """``robot`` with its ``[bushing_friction]`` coefficients moved: ``draw`` (16,) in
    [-1, 1] times Table 5.3's 95 % half-widths (cable 1 then 2, :data:`COEFFS` order),
    then a1, a2, b's multiplied by ``scale`` [-] (the breakpoints c stay)."""
    bf = robot.bushing_friction
    values = {c: np.asarray(getattr(bf, c), float).copy() for c in COEFFS}
    if draw is not None:
        draw = np.asarray(draw, float).reshape(2, len(COEFFS))
        for k in (0, 1):
            for j, c in enumerate(COEFFS):
                values[c][k] += draw[k, j] * PUBLISHED[f"cable{k + 1}.{c}"][1]
    for c in COEFFS:
        if not c.startswith("c"):
            values[c] *= scale
    return replace(robot, bushing_friction=replace(bf, **values))


def bushing_feedforward_study(design, trajectory, *, samples: int = 2,
                              scales: tuple[float, ...] = (0.7, 1.3), seed: int = 0,
                              band=None, progress=None) -> BushingFeedforwardStudy:
    """``design`` on ``trajectory`` through the validator on the plant without and with
    the sliding-cable friction, without and with its feed-forward (module docstring).

    Parameters
    ----------
    design : a :class:`~cdhr_design.validation.design.CascadeDesign` whose robot has a
        ``[bushing_friction]`` section (its own ``bushing_feedforward`` is ignored)
    trajectory : the move (:class:`~cdhr_design.validation.trajectory.JointTrajectory`)
    samples : plants drawn within Table 5.3's 95 % intervals (0: none)
    scales : whole-law scales of the plant's friction [-] (ASSUMED uncertainty)
    seed : seed of the draws
    band : the feed-forward's tanh width(s) [m/s]; default :func:`sliding_band` of the move
    progress : optional ``progress(message)`` callable

    Returns
    -------
    BushingFeedforwardStudy

    Raises
    ------
    InputError
        The design's robot has no ``[bushing_friction]``.
    """
    from ..validation.validator import validate

    say = progress or (lambda msg: None)
    robot = design.robot
    if robot.bushing_friction is None:
        raise InputError(f"{robot.name}: the sliding-cable feed-forward needs a "
                         "[bushing_friction] section in the parameter set")
    plain = design.with_(bushing_feedforward=False)
    ff = design.with_(bushing_feedforward=True,
                      bushing_band=sliding_band(robot, trajectory) if band is None else band)

    def pair(plant, label):
        say(f"5.13 feed-forward: plant {label} ...")
        return (FeedforwardRun(f"{label}, no 5.13 feed-forward",
                               validate(plain, trajectory, plant=plant, bushing=True)),
                FeedforwardRun(f"{label}, 5.13 feed-forward",
                               validate(ff, trajectory, plant=plant, bushing=True)))

    say("5.13 feed-forward: frictionless plant ...")
    ref = FeedforwardRun("no sliding friction", validate(plain, trajectory))
    without, with_ff = pair(robot, "with friction")
    rng = np.random.default_rng(seed)
    plants = [(f"Table 5.3 draw {k + 1}",
               perturbed_bushing(robot, draw=rng.uniform(-1, 1, 2 * len(COEFFS))))
              for k in range(samples)]
    plants += [(f"friction x {s:g}", perturbed_bushing(robot, scale=s)) for s in scales]
    sweep = tuple((lbl, *pair(p, lbl)) for lbl, p in plants)
    return BushingFeedforwardStudy(robot=robot, frictionless=ref, without=without,
                                   with_ff=with_ff, sweep=sweep)
